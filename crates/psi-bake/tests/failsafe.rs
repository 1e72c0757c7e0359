//! Failed writes leave nothing behind: a writer that fails on purpose
//! (ENOSPC, as a full disk gives), a directory nothing can be created in, an
//! output that is a device, FIFO or symbolic link to a device, and Ctrl-C
//! during a bake. Each gives one clear error line and no partial output.

use std::collections::BTreeSet;
use std::io::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use assert_cmd::Command;
use psi_lookup::format::{temporary_path, write_atomically};
use tempfile::TempDir;

const BIN: &str = env!("CARGO_BIN_EXE_psi-bake");

fn entries(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

/// Exit code and the single stderr line of a failing psi-bake run.
fn fails(dir: &Path, args: &[&str]) -> (i32, String) {
    let out = Command::new(BIN)
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let code = out.status.code().expect("killed by a signal");
    assert_ne!(code, 0, "{args:?} succeeded");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
    assert!(stderr.starts_with("psi-bake: error: "), "{stderr}");
    (code, stderr.trim_end().to_owned())
}

#[test]
fn a_writer_that_fails_midway_leaves_nothing() {
    let dir = TempDir::new().unwrap();
    let path = dir.path().join("t.psit");
    let err = write_atomically(&path, |w| {
        w.write_all(&[7u8; 100_000])?;
        Err(std::io::Error::from(std::io::ErrorKind::StorageFull))
    })
    .unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::StorageFull);
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));

    // An existing file keeps its old content when the new write fails.
    std::fs::write(&path, b"old").unwrap();
    assert!(write_atomically(&path, |w| {
        w.write_all(b"new, but incomplete")?;
        Err(std::io::Error::other("disk full"))
    })
    .is_err());
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    assert!(!temporary_path(&path).exists());
    assert_eq!(entries(dir.path()), BTreeSet::from(["t.psit".to_string()]));
}

#[test]
fn a_device_fifo_or_link_to_a_device_is_not_replaced() {
    let dir = TempDir::new().unwrap();
    // A symbolic link to /dev/null: renaming over /dev/null itself (as root)
    // would have replaced the device node with a regular file.
    let link = dir.path().join("null.psit");
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    let (_, line) = fails(dir.path(), &["bake", "--size", "8", "-o", "null.psit"]);
    assert!(line.contains("not a regular file"), "{line}");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(!temporary_path(&link).exists());

    // A FIFO stays a FIFO.
    let fifo = dir.path().join("fifo.psit");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let (_, line) = fails(dir.path(), &["bake", "--size", "8", "-o", "fifo.psit"]);
        assert!(line.contains("not a regular file"), "{line}");
        use std::os::unix::fs::FileTypeExt as _;
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
    }
    // A directory.
    std::fs::create_dir(dir.path().join("d.psit")).unwrap();
    let (_, line) = fails(dir.path(), &["bake", "--size", "8", "-o", "d.psit"]);
    assert!(line.contains("d.psit"), "{line}");
    let mut want: BTreeSet<String> = ["null.psit", "d.psit"].map(String::from).into();
    if made {
        want.insert("fifo.psit".into());
    }
    assert_eq!(entries(dir.path()), want);
}

#[test]
fn the_full_device_and_unwritable_places_give_one_line() {
    let dir = TempDir::new().unwrap();
    // /dev/full itself: refused before writing (it is a device), so the
    // device node is left alone even when the tests run as root.
    let (_, line) = fails(dir.path(), &["bake", "--size", "8", "-o", "/dev/full"]);
    assert!(line.contains("/dev/full"), "{line}");
    use std::os::unix::fs::FileTypeExt as _;
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    // procfs: nothing can be created there, not even by root.
    let (_, line) = fails(
        dir.path(),
        &["bake", "--size", "8", "-o", "/proc/self/t.psit"],
    );
    assert!(line.contains("/proc/self/t.psit"), "{line}");
    // A missing directory.
    let (_, line) = fails(dir.path(), &["bake", "--size", "8", "-o", "no/such/t.exr"]);
    assert!(line.contains("no/such/t.exr"), "{line}");
    assert!(entries(dir.path()).is_empty());
}

#[test]
fn ctrl_c_during_a_bake_exits_130_and_leaves_nothing() {
    let dir = TempDir::new().unwrap();
    let child = std::process::Command::new(BIN)
        .current_dir(dir.path())
        .args(["bake", "--size", "2048", "--threads", "1", "-o", "big.psit"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(400));
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let start = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(start.elapsed() < Duration::from_secs(30));
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}
