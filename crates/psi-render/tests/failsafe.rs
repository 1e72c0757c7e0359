//! psi-render fails safe: Ctrl-C stops a render with exit 130 and nothing at
//! the output path; outputs that are devices or cannot be created give one
//! line and leave nothing; inputs found by fuzzing (a compressed header
//! promising 2⁶⁴ bytes, a transfer function whose slope overflows) are
//! refused with a message instead of aborting or drawing NaN.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use psi_render::{mesh, tf::TransferFunction};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_psi-render");

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn fuzz_regression(target: &str, name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions")
        .join(target)
        .join(name)
}

#[test]
fn ctrl_c_stops_a_render_with_130_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("m.vtu");
    let gen = std::process::Command::new(BIN)
        .args(["generate", "marschner-lobb", "--resolution", "24", "-o"])
        .arg(&mesh)
        .output()
        .unwrap();
    assert!(gen.status.success());
    let out = dir.path().join("big.png");
    let child = std::process::Command::new(BIN)
        .args(["render"])
        .arg(&mesh)
        .args(["--scalar", "density", "--size", "4096", "--threads", "1"])
        .args(["--repeat", "50", "-o"])
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let start = Instant::now();
    let result = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(start.elapsed() < Duration::from_secs(30), "slow to stop");
    assert_eq!(result.status.code(), Some(130), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert_eq!(entries(dir.path()), vec!["m.vtu".to_string()]);
}

fn fails(args: &[&str], needle: &str) {
    let out = std::process::Command::new(BIN).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code().is_some_and(|c| c != 0),
        "{args:?}: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
    assert!(stderr.contains(needle), "{args:?}: {stderr}");
}

#[test]
fn unwritable_outputs_give_one_line_and_leave_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("m.vtk");
    let gen = std::process::Command::new(BIN)
        .args([
            "generate",
            "blob",
            "--resolution",
            "3",
            "--encoding",
            "ascii",
            "-o",
        ])
        .arg(&mesh)
        .output()
        .unwrap();
    assert!(gen.status.success());
    let mesh = mesh.to_str().unwrap();
    let base = ["render", mesh, "--scalar", "density", "--size", "8"];
    // A device: refused before anything is written, the node left alone.
    let mut args = base.to_vec();
    args.extend(["-o", "/dev/full"]);
    fails(&args, "not a regular file");
    use std::os::unix::fs::FileTypeExt as _;
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    // A symbolic link to a device.
    let link = dir.path().join("out.png");
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    let mut args = base.to_vec();
    let link_s = link.to_str().unwrap().to_owned();
    args.extend(["-o", &link_s]);
    fails(&args, "not a regular file");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    // Nowhere to create the file (procfs refuses even root), or no directory.
    let mut args = base.to_vec();
    args.extend(["-o", "/proc/self/x.png"]);
    fails(&args, "/proc/self/x.png");
    let missing = dir.path().join("no/such/x.png");
    let missing_s = missing.to_str().unwrap().to_owned();
    let mut args = base.to_vec();
    args.extend(["-o", &missing_s]);
    fails(&args, "no/such/x.png");
    assert_eq!(
        entries(dir.path()),
        vec!["m.vtk".to_string(), "out.png".into()]
    );
}

#[test]
fn compressed_header_claiming_more_than_the_file_holds_is_refused() {
    // Found by fuzzing (fuzz target `vtu`): a zlib block header claiming
    // nu·(nb − 1) + np = 2⁶⁴ − 1 bytes made vtkio abort on allocation.
    let path = fuzz_regression("vtu", "oom-compressed-header-c13a7e2d");
    let bytes = std::fs::read(&path).unwrap();
    let err = mesh::from_bytes(&bytes, false, "density").unwrap_err();
    assert!(err.to_string().contains("claims"), "{err}");
    // The same through the file reader (it names the file).
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("claims.vtu");
    std::fs::copy(&path, &copy).unwrap();
    let err = mesh::read(&copy, "density").unwrap_err();
    assert!(err.to_string().contains("claims.vtu"), "{err}");
}

#[test]
fn transfer_function_with_overflowing_slope_is_refused() {
    // Found by fuzzing (fuzz target `tf`): control points 1e-40 apart gave
    // a slope of ∞ and eval(0) = ∞·0 = NaN.
    let path = fuzz_regression("tf", "slope-overflow-nan.json");
    let text = std::fs::read_to_string(path).unwrap();
    let err = TransferFunction::parse(&text).unwrap_err();
    assert!(err.to_string().contains("too close"), "{err}");
}
