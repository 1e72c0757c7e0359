//! The `psi-bake` binary end to end: every bad input is one line on stderr, a
//! non-zero exit and no file left behind; the good paths write tables that
//! load, verify, describe and plot, independent of the thread count.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use assert_cmd::Command;
use psi_lookup::{Precision, PsiTable};
use tempfile::TempDir;

const BIN: &str = env!("CARGO_BIN_EXE_psi-bake");

fn cmd(dir: &Path) -> Command {
    let mut c = Command::new(BIN);
    c.current_dir(dir);
    c
}

/// Run in `dir` and return (exit code, stdout, stderr).
fn run(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let out = cmd(dir).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Run a command that must succeed; returns (stdout, stderr).
fn ok(dir: &Path, args: &[&str]) -> (String, String) {
    let (code, stdout, stderr) = run(dir, args);
    assert_eq!(code, Some(0), "{args:?} failed:\n{stderr}");
    (stdout, stderr)
}

/// Run a command that must fail with our own error line: a non-zero exit
/// (`code` if given), stderr exactly one line `psi-bake: error: …`, and no
/// panic. Returns the line.
fn fails(dir: &Path, args: &[&str], code: Option<i32>) -> String {
    let (got, _stdout, stderr) = run(dir, args);
    assert_ne!(got, Some(0), "{args:?} succeeded");
    assert!(got.is_some(), "{args:?} died of a signal");
    if code.is_some() {
        assert_eq!(got, code, "{args:?}: {stderr}");
    }
    assert!(!stderr.contains("panicked"), "{args:?} panicked:\n{stderr}");
    assert!(
        stderr.starts_with("psi-bake: error: ") && stderr.ends_with('\n'),
        "{args:?}: stderr is not a psi-bake error line:\n{stderr}"
    );
    assert_eq!(
        stderr.lines().count(),
        1,
        "{args:?}: more than one line:\n{stderr}"
    );
    stderr.trim_end().to_owned()
}

/// A command rejected by the argument parser: non-zero exit, no panic.
fn refused_by_parser(dir: &Path, args: &[&str]) {
    let (got, _stdout, stderr) = run(dir, args);
    assert!(got.is_some_and(|c| c != 0), "{args:?}: {got:?}");
    assert!(!stderr.contains("panicked"), "{args:?} panicked:\n{stderr}");
    assert!(stderr.contains("error"), "{args:?}: {stderr}");
}

fn entries(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

/// The directory holds exactly `names`: no output, no `.*.tmp` file.
fn assert_only(dir: &Path, names: &[&str]) {
    let want: BTreeSet<String> = names.iter().map(|s| s.to_string()).collect();
    assert_eq!(entries(dir), want, "unexpected files in {}", dir.display());
}

/// A scratch directory with a tiny valid table of each format and the bad
/// files the read commands must refuse.
struct Fixture {
    dir: TempDir,
}

const BAD_FILES: [&str; 7] = [
    "missing.psit",
    "empty.psit",
    "junk.psit",
    "truncated.psit",
    "truncated.exr",
    "flipped.psit",
    "junk.exr",
];

impl Fixture {
    fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        ok(d, &["bake", "--size", "8", "-o", "good.psit"]);
        ok(d, &["bake", "--size", "8", "-o", "good.exr"]);
        let psit = std::fs::read(d.join("good.psit")).unwrap();
        let exr = std::fs::read(d.join("good.exr")).unwrap();
        std::fs::write(d.join("empty.psit"), b"").unwrap();
        // SplitMix64 junk, fixed seed.
        let mut x = 0x5eed_u64;
        let junk: Vec<u8> = (0..777)
            .map(|_| {
                x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
                let mut z = x;
                z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
                (z ^ (z >> 31)) as u8
            })
            .collect();
        std::fs::write(d.join("junk.psit"), &junk).unwrap();
        let mut junk_exr = psi_lookup::format::EXR_MAGIC.to_vec();
        junk_exr.extend_from_slice(&junk);
        std::fs::write(d.join("junk.exr"), &junk_exr).unwrap();
        std::fs::write(d.join("truncated.psit"), &psit[..100]).unwrap();
        std::fs::write(d.join("truncated.exr"), &exr[..100]).unwrap();
        let mut flipped = psit.clone();
        let at = 128 + (flipped.len() - 128) / 2;
        flipped[at] ^= 0x04;
        std::fs::write(d.join("flipped.psit"), &flipped).unwrap();
        Fixture { dir }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    const FILES: [&'static str; 8] = [
        "good.psit",
        "good.exr",
        "empty.psit",
        "junk.psit",
        "junk.exr",
        "truncated.psit",
        "truncated.exr",
        "flipped.psit",
    ];
}

// ------------------------------------------------------------------ bad input

#[test]
fn bad_bake_arguments_write_nothing() {
    let f = Fixture::new();
    let d = f.path();
    let cases: &[(&[&str], &str)] = &[
        (&["--size", "0"], "--size 0"),
        (&["--size", "1"], "--size 1"),
        (&["--size", "100000"], "--size 100000"),
        (&["--size", "8193"], "--size 8193"),
        (
            &["--width", "8192", "--height", "4096"],
            "exceeds the limit",
        ),
        (&["--width", "8", "--height", "1"], "--height 1"),
        (&["--size", "8", "--tolerance=-1"], "--tolerance -1"),
        (&["--size", "8", "--tolerance", "-1"], "--tolerance -1"),
        (&["--size", "8", "--threads", "0"], "--threads 0"),
        (&["--size", "8", "--threads", "100000"], "--threads 100000"),
        (&["--size", "8", "--tolerance", "NaN"], "--tolerance NaN"),
        (&["--size", "8", "--tolerance", "0"], "--tolerance 0"),
        (&["--size", "8", "--tolerance", "inf"], "--tolerance inf"),
        (&["--size", "8", "--tolerance", "0.5"], "--tolerance 0.5"),
        (&["--size", "8", "--mapping", "bogus"], "malformed mapping"),
        (&["--size", "8", "--mapping", "power:2"], "outside (0, 1]"),
        (&["--size", "8", "--mapping", "power:0"], "outside (0, 1]"),
        (
            &["--size", "8", "--mapping", "gamma:1"],
            "unknown mapping family",
        ),
        (
            &["--size", "8", "--mapping", "power:0.5,scale=0"],
            "not a finite positive number",
        ),
        (
            &["--size", "8", "--mapping-back", "power:1.5"],
            "--mapping-back",
        ),
        (
            &["--size", "8", "--mapping-front", "nope:1"],
            "--mapping-front",
        ),
        (&["--size", "8", "--precision", "f64"], "unknown precision"),
    ];
    for (args, needle) in cases {
        for out in ["t.psit", "t.exr"] {
            let mut all = vec!["bake"];
            all.extend_from_slice(args);
            all.extend(["-o", out]);
            let line = fails(d, &all, Some(2));
            assert!(line.contains(needle), "{all:?}: {line}");
            assert_only(d, &Fixture::FILES);
        }
    }
}

#[test]
fn bad_bake_outputs_write_nothing() {
    let f = Fixture::new();
    let d = f.path();
    let line = fails(d, &["bake", "--size", "8", "-o", "t.txt"], Some(2));
    assert!(line.contains("unknown output extension"), "{line}");
    fails(d, &["bake", "--size", "8", "-o", "t"], Some(2));
    fails(d, &["bake", "--size", "8", "-o", "t.png"], Some(2));
    let line = fails(
        d,
        &["bake", "--size", "8", "-o", "/nonexistent/dir/t.psit"],
        Some(2),
    );
    assert!(line.contains("does not exist"), "{line}");
    assert!(!Path::new("/nonexistent/dir/t.psit").exists());
    let line = fails(d, &["bake", "--size", "8", "-o", "no/such/t.exr"], Some(2));
    assert!(line.contains("does not exist"), "{line}");
    // The output is a directory: the rename fails, the temp file goes.
    std::fs::create_dir(d.join("dir.psit")).unwrap();
    fails(d, &["bake", "--size", "8", "-o", "dir.psit"], Some(2));
    assert!(d.join("dir.psit").is_dir());
    std::fs::remove_dir(d.join("dir.psit")).unwrap();
    assert_only(d, &Fixture::FILES);
}

#[test]
fn a_failed_bake_leaves_an_existing_file_alone() {
    let f = Fixture::new();
    let d = f.path();
    let before = std::fs::read(d.join("good.psit")).unwrap();
    fails(d, &["bake", "--size", "1", "-o", "good.psit"], Some(2));
    fails(
        d,
        &[
            "bake",
            "--size",
            "8",
            "--mapping",
            "power:2",
            "-o",
            "good.psit",
        ],
        Some(2),
    );
    assert_eq!(std::fs::read(d.join("good.psit")).unwrap(), before);
    assert_only(d, &Fixture::FILES);
}

#[test]
fn malformed_command_lines_are_refused_by_the_parser() {
    let f = Fixture::new();
    let d = f.path();
    for args in [
        &["bake", "--width", "3", "-o", "t.psit"][..],
        &["bake", "--height", "3", "-o", "t.psit"],
        &[
            "bake", "--size", "8", "--width", "8", "--height", "8", "-o", "t.psit",
        ],
        &["bake", "--size", "-1", "-o", "t.psit"],
        &["bake", "--size", "eight", "-o", "t.psit"],
        &["bake", "--size", "8", "--tolerance", "-1", "-o", "t.psit"],
        &["bake", "--size", "8", "--tolerance", "tiny", "-o", "t.psit"],
        &[
            "bake",
            "--size",
            "8",
            "--mapping",
            "power:1",
            "--mapping-back",
            "power:1",
            "-o",
            "t.psit",
        ],
        &["bake", "--size", "8"],
        &["bake", "--size", "8", "--threads", "-2", "-o", "t.psit"],
        &["verify"],
        &["verify", "good.psit", "--samples", "x"],
        &["plot", "good.psit"],
        &["frobnicate"],
        &[],
    ] {
        refused_by_parser(d, args);
        assert_only(d, &Fixture::FILES);
    }
}

#[test]
fn bad_table_files_are_refused_by_every_command() {
    let f = Fixture::new();
    let d = f.path();
    for file in BAD_FILES {
        for args in [
            vec!["verify", file],
            vec!["verify", file, "--max-error", "1"],
            vec!["info", file],
            vec!["plot", file, "-o", "out.png"],
        ] {
            let line = fails(d, &args, Some(2));
            assert!(line.contains(file), "{args:?}: {line}");
            assert_only(d, &Fixture::FILES);
        }
    }
    // The messages say what is wrong.
    let why = |file: &str| fails(d, &["info", file], Some(2));
    assert!(why("missing.psit").contains("No such file"));
    assert!(why("empty.psit").contains("not a Ψ table"));
    assert!(why("junk.psit").contains("not a Ψ table"));
    assert!(why("truncated.psit").contains("truncated"));
    assert!(why("truncated.exr").contains("OpenEXR"));
    assert!(why("flipped.psit").contains("payload checksum mismatch"));
    // A directory is not a table either.
    std::fs::create_dir(d.join("sub.psit")).unwrap();
    fails(d, &["info", "sub.psit"], Some(2));
    std::fs::remove_dir(d.join("sub.psit")).unwrap();
}

#[test]
fn bad_verify_and_plot_options() {
    let f = Fixture::new();
    let d = f.path();
    for args in [
        &["verify", "good.psit", "--max-error=-1"][..],
        &["verify", "good.psit", "--max-error", "NaN"],
        &["verify", "good.psit", "--max-error", "inf"],
        &["verify", "good.psit", "--samples", "0"],
        &["verify", "good.psit", "--samples", "65"],
    ] {
        fails(d, args, Some(2));
    }
    for out in ["out.jpg", "out", "out.png.tmp", "out.psit"] {
        let line = fails(d, &["plot", "good.psit", "-o", out], Some(2));
        assert!(line.contains(".png"), "{line}");
    }
    let line = fails(
        d,
        &["plot", "good.psit", "-o", "no/such/dir/out.png"],
        Some(2),
    );
    assert!(line.contains("does not exist"), "{line}");
    assert_only(d, &Fixture::FILES);
}

// ----------------------------------------------------------------- good paths

#[test]
fn bake_both_formats_both_precisions() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, precision) in [
        ("a.psit", Precision::F32),
        ("a.exr", Precision::F32),
        ("h.psit", Precision::F16),
        ("h.exr", Precision::F16),
    ] {
        let p = precision.to_string();
        let (stdout, stderr) = ok(d, &["bake", "--size", "16", "--precision", &p, "-o", name]);
        assert!(stdout.is_empty(), "{stdout}");
        assert!(
            stderr.starts_with(&format!("wrote {name} (16×16, {p}")),
            "{stderr}"
        );
        let t = PsiTable::load(d.join(name)).unwrap();
        let m = t.meta();
        assert_eq!((m.width, m.height, m.precision), (16, 16, precision));
        assert_eq!(m.mapping_back.to_string(), "power:0.25,scale=2");
        assert_eq!(m.mapping_front.to_string(), "power:0.5,scale=3");
        assert_eq!(m.tolerance, 1e-13);
        assert!(m.max_error_estimate <= 1e-13);
        assert!(m.generator.starts_with("psi-bake "), "{}", m.generator);
        // Ψ(0, 0) = 1 and Ψ = 0 at the infinite nodes.
        assert_eq!(t.node(0, 0), Some(1.0));
        assert_eq!(t.node(15, 0), Some(0.0));
        assert_eq!(t.node(0, 15), Some(0.0));
        for &v in t.values() {
            assert_eq!(precision.round(v), v);
        }
    }
    assert_only(d, &["a.psit", "a.exr", "h.psit", "h.exr"]);
    // Same bake, same entries in either format.
    for (a, b) in [("a.psit", "a.exr"), ("h.psit", "h.exr")] {
        let (a, b) = (
            PsiTable::load(d.join(a)).unwrap(),
            PsiTable::load(d.join(b)).unwrap(),
        );
        assert_eq!(a.meta(), b.meta());
        assert_eq!(a.values(), b.values());
    }
    // f16 is f32 rounded.
    let (f, h) = (
        PsiTable::load(d.join("a.psit")).unwrap(),
        PsiTable::load(d.join("h.psit")).unwrap(),
    );
    for (x, y) in f.values().iter().zip(h.values()) {
        assert_eq!(Precision::F16.round(*x), *y);
    }
}

#[test]
fn non_square_tables_and_separate_mappings() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &[
            "bake",
            "--width",
            "9",
            "--height",
            "5",
            "--mapping-back",
            "power:1",
            "--mapping-front",
            "power:0.37,scale=0.5",
            "--tolerance",
            "1e-10",
            "-o",
            "n.exr",
        ],
    );
    let t = PsiTable::load(d.join("n.exr")).unwrap();
    assert_eq!((t.width(), t.height()), (9, 5));
    assert_eq!(t.meta().mapping_back.to_string(), "power:1");
    assert_eq!(t.meta().mapping_front.to_string(), "power:0.37,scale=0.5");
    assert_eq!(t.meta().tolerance, 1e-10);
    let (stdout, _) = ok(d, &["info", "n.exr"]);
    assert!(stdout.contains("9 × 5 (back × front)"), "{stdout}");
    // One --mapping sets both axes.
    ok(
        d,
        &[
            "bake",
            "--size",
            "4",
            "--mapping",
            "power:0.5",
            "-o",
            "m.psit",
        ],
    );
    let t = PsiTable::load(d.join("m.psit")).unwrap();
    assert_eq!(t.meta().mapping_back, t.meta().mapping_front);
    assert_eq!(t.meta().mapping_back.to_string(), "power:0.5");
    // The smallest table.
    ok(d, &["bake", "--size", "2", "-o", "two.psit"]);
    assert_eq!(
        PsiTable::load(d.join("two.psit")).unwrap().values().len(),
        4
    );
}

#[test]
fn info_prints_the_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &[
            "bake",
            "--size",
            "16",
            "--mapping",
            "power:0.5,scale=3",
            "-o",
            "t.psit",
        ],
    );
    ok(
        d,
        &["bake", "--size", "16", "--precision", "f16", "-o", "t.exr"],
    );
    let (stdout, stderr) = ok(d, &["info", "t.psit"]);
    assert!(stderr.is_empty(), "{stderr}");
    let len = std::fs::metadata(d.join("t.psit")).unwrap().len();
    assert_eq!(len, 128 + 16 * 16 * 4);
    for line in [
        format!("file:                 t.psit ({len} bytes)"),
        "format version:       1".into(),
        "size:                 16 × 16 (back × front)".into(),
        "mapping back:         power:0.5,scale=3".into(),
        "mapping front:        power:0.5,scale=3".into(),
        "precision:            f32".into(),
        "tolerance:            1e-13".into(),
        "generator:            psi-bake ".into(),
    ] {
        assert!(stdout.contains(&line), "missing {line:?} in\n{stdout}");
    }
    let (stdout, _) = ok(d, &["info", "t.exr"]);
    assert!(
        stdout.contains("mapping back:         power:0.25,scale=2"),
        "{stdout}"
    );
    assert!(
        stdout.contains("mapping front:        power:0.5,scale=3"),
        "{stdout}"
    );
    assert!(stdout.contains("precision:            f16"), "{stdout}");
    assert!(stdout.contains("16 × 16"), "{stdout}");
}

#[test]
fn verify_passes_and_fails_by_threshold() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(d, &["bake", "--size", "16", "-o", "t.psit"]);
    ok(
        d,
        &["bake", "--size", "16", "--precision", "f16", "-o", "t.exr"],
    );
    for file in ["t.psit", "t.exr"] {
        let (stdout, _) = ok(d, &["verify", file, "--max-error", "1"]);
        assert!(stdout.starts_with(&format!("{file}\n")), "{stdout}");
        assert!(stdout.contains("stored nodes"), "{stdout}");
        assert!(stdout.contains("bilinear lookup"), "{stdout}");
        assert!(
            stdout.contains(" max ") && stdout.contains(" rms "),
            "{stdout}"
        );
        assert!(stdout.contains("ok: within 1e0"), "{stdout}");
        ok(d, &["verify", file, "--max-error", "1", "--samples", "1"]);
        // A 16² table is far coarser than 1e-12.
        let line = fails(d, &["verify", file, "--max-error", "1e-12"], Some(1));
        assert!(line.contains("exceeds --max-error 1e-12"), "{line}");
        let (code, stdout, _) = run(d, &["verify", file, "--max-error", "1e-12"]);
        assert_eq!(code, Some(1));
        assert!(
            stdout.contains(" max ") && !stdout.contains("ok:"),
            "{stdout}"
        );
    }
    assert_only(d, &["t.psit", "t.exr"]);
}

#[test]
fn plot_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &["bake", "--width", "16", "--height", "8", "-o", "t.psit"],
    );
    let (_, stderr) = ok(d, &["plot", "t.psit", "-o", "t.png"]);
    assert_eq!(stderr, "wrote t.png\n");
    ok(d, &["plot", "t.psit", "-o", "T.PNG"]);
    for name in ["t.png", "T.PNG"] {
        let png = std::fs::read(d.join(name)).unwrap();
        assert_eq!(png[..8], *b"\x89PNG\r\n\x1a\n");
        assert_eq!(&png[12..16], b"IHDR");
        // Width: 16 nodes + 4 gap + 15 cells; height: 8 rows.
        assert_eq!(
            u32::from_be_bytes(png[16..20].try_into().unwrap()),
            16 + 4 + 15
        );
        assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), 8);
        assert_eq!(&png[png.len() - 8..png.len() - 4], b"IEND");
    }
    assert_only(d, &["t.psit", "t.png", "T.PNG"]);
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for ext in ["psit", "exr"] {
        let mut files = Vec::new();
        for threads in ["1", "2", "3"] {
            let name = format!("t{threads}.{ext}");
            ok(
                d,
                &[
                    "bake",
                    "--width",
                    "16",
                    "--height",
                    "12",
                    "--threads",
                    threads,
                    "-o",
                    &name,
                ],
            );
            files.push(std::fs::read(d.join(&name)).unwrap());
        }
        assert_eq!(files[0], files[1], ".{ext}: 1 vs 2 threads");
        assert_eq!(files[0], files[2], ".{ext}: 1 vs 3 threads");
    }
    // A re-bake over an existing file replaces it with the same bytes.
    let before = std::fs::read(d.join("t1.psit")).unwrap();
    ok(
        d,
        &["bake", "--width", "16", "--height", "12", "-o", "t1.psit"],
    );
    assert_eq!(std::fs::read(d.join("t1.psit")).unwrap(), before);
}

#[test]
fn scalar_and_vector_integrands_give_the_same_bytes() {
    // `PSI_BAKE_SCALAR=1` forces the scalar integrands and the one-at-a-time
    // driver; without it, on AVX-512 machines, the lane engine runs. The
    // bytes must agree (on other machines both runs are scalar).
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = [
        "bake",
        "--width",
        "61",
        "--height",
        "47",
        "--mapping-back",
        "power:0.3,scale=0.7",
        "--mapping-front",
        "power:0.6",
        "-o",
    ];
    ok(d, &[&args[..], &["vector.psit"]].concat());
    let out = cmd(d)
        .args([&args[..], &["scalar.psit"]].concat())
        .env("PSI_BAKE_SCALAR", "1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read(d.join("vector.psit")).unwrap(),
        std::fs::read(d.join("scalar.psit")).unwrap()
    );
}

// ---------------------------------------------------------------------- Ctrl-C

fn stray_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect()
}

#[test]
fn ctrl_c_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 4096² is the largest table (MAX_ENTRIES) and takes many seconds.
    let mut child = std::process::Command::new(BIN)
        .current_dir(d)
        .args(["bake", "--size", "4096", "--threads", "2", "-o", "big.psit"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(400));
    // Nothing appears at the target while the bake runs.
    assert!(!d.join("big.psit").exists());
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let start = Instant::now();
    let out = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("the bake did not stop within 60 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    if out.success() {
        // Finished before the signal: then the file must be complete.
        let t = PsiTable::load(d.join("big.psit")).unwrap();
        assert_eq!((t.width(), t.height()), (4096, 4096));
        eprintln!("note: the bake finished before SIGINT arrived");
        return;
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    // Some(130) if the handler ran; None if the signal came before it was
    // installed and killed the process: nothing written either way.
    if let Some(code) = out.code() {
        assert_eq!(code, 130, "{stderr}");
        assert_eq!(stderr, "psi-bake: error: interrupted; nothing written\n");
    }
    assert!(
        stray_files(d).is_empty(),
        "left behind: {:?}",
        stray_files(d)
    );
}

// --------------------------------------------- the readers in the format doc

const FORMAT_DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/table-format.md");
const DEFAULT_TABLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tables/default-512.psit");

/// The body of the first fenced block of `lang` in the format doc.
fn doc_block(lang: &str) -> String {
    let doc = std::fs::read_to_string(FORMAT_DOC).unwrap();
    let open = format!("\n```{lang}\n");
    let start = doc
        .find(&open)
        .unwrap_or_else(|| panic!("no ```{lang} block"))
        + open.len();
    let len = doc[start..].find("\n```\n").unwrap();
    format!("{}\n", &doc[start..start + len])
}

fn tool_works(program: &str, args: &[&str]) -> bool {
    std::process::Command::new(program)
        .args(args)
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Tables for the doc readers: two baked (f32 non-square, f16 with a
/// general P) and the shipped default, plus two bad files.
fn doc_reader_tables(d: &Path) -> Vec<PathBuf> {
    ok(
        d,
        &["bake", "--width", "8", "--height", "5", "-o", "a.psit"],
    );
    ok(
        d,
        &[
            "bake",
            "--size",
            "16",
            "--precision",
            "f16",
            "--mapping-back",
            "power:0.37,scale=0.5",
            "--mapping-front",
            "power:1",
            "-o",
            "h.psit",
        ],
    );
    let good = std::fs::read(d.join("a.psit")).unwrap();
    std::fs::write(d.join("short.psit"), &good[..100]).unwrap();
    std::fs::write(d.join("cut.psit"), &good[..good.len() - 1]).unwrap();
    let mut long = good.clone();
    long.push(0);
    std::fs::write(d.join("long.psit"), &long).unwrap();
    let mut flipped = good.clone();
    flipped[128 + 7] ^= 0x20;
    std::fs::write(d.join("flipped.psit"), &flipped).unwrap();
    // Scales psi-lookup refuses (outside [1e-30, 1e30]: 1/S is infinite or
    // 0 in f32); the documented readers had taken them, until comparing
    // them with psi-lookup on the fuzz corpora found it (session 8).
    let regressions =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/table_bytes");
    for (from, to) in [
        ("nan-scale-1e300.psit", "huge-scale.psit"),
        ("nan-scale-1e-300.psit", "tiny-scale.psit"),
    ] {
        std::fs::copy(regressions.join(from), d.join(to)).unwrap();
    }
    vec![
        d.join("a.psit"),
        d.join("h.psit"),
        PathBuf::from(DEFAULT_TABLE),
    ]
}

const BAD_READS: [(&str, &str); 6] = [
    ("short.psit", "truncated header"),
    ("cut.psit", "truncated payload"),
    ("long.psit", "trailing bytes"),
    ("flipped.psit", "payload checksum mismatch"),
    ("huge-scale.psit", "bad mapping"),
    ("tiny-scale.psit", "bad mapping"),
];

#[test]
fn doc_readers_read_baked_tables() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tables = doc_reader_tables(d);
    let mut ran = 0;

    if tool_works("python3", &["-c", "import numpy"]) {
        ran += 1;
        std::fs::write(d.join("read_psit.py"), doc_block("python")).unwrap();
        std::fs::write(
            d.join("driver.py"),
            r#"import sys
from read_psit import read_psit, node_depths
psi, m = read_psit(sys.argv[1])
assert psi.shape == (m["height"], m["width"]) and psi.dtype == "float32"
open(sys.argv[2], "wb").write(psi.astype("<f4").tobytes())
for n, (p, s), k in ((m["width"], m["back"], "back"), (m["height"], m["front"], "front")):
    open(sys.argv[2] + "." + k, "wb").write(node_depths(p, s, n).astype("<f8").tobytes())
print(m["width"], m["height"], m["bits"], *(repr(v) for v in (*m["back"], *m["front"])),
      repr(m["tolerance"]), repr(m["max_error_estimate"]))
print(m["generator"])
"#,
        )
        .unwrap();
        for table in &tables {
            let t = PsiTable::load(table).unwrap();
            let m = t.meta();
            let out = d.join("values.bin");
            let run = std::process::Command::new("python3")
                .current_dir(d)
                .arg("driver.py")
                .arg(table)
                .arg(&out)
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&run.stderr);
            assert!(run.status.success(), "{}: {stderr}", table.display());
            let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
            let mut lines = stdout.lines();
            let fields: Vec<&str> = lines.next().unwrap().split(' ').collect();
            let num = |k: usize| fields[k].parse::<f64>().unwrap();
            assert_eq!(fields[0], m.width.to_string());
            assert_eq!(fields[1], m.height.to_string());
            assert_eq!(fields[2], m.precision.bits().to_string());
            assert_eq!(num(3), m.mapping_back.exponent());
            assert_eq!(num(4), m.mapping_back.scale());
            assert_eq!(num(5), m.mapping_front.exponent());
            assert_eq!(num(6), m.mapping_front.scale());
            assert_eq!(num(7), m.tolerance);
            assert_eq!(num(8), m.max_error_estimate);
            assert_eq!(lines.next(), Some(m.generator.as_str()));
            let bytes = std::fs::read(&out).unwrap();
            let values: Vec<f32> = bytes
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect();
            assert_eq!(values.len(), t.values().len());
            for (k, (a, b)) in values.iter().zip(t.values()).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "{}: entry {k}", table.display());
            }
            for (axis, mapping, n) in [
                ("back", m.mapping_back, m.width),
                ("front", m.mapping_front, m.height),
            ] {
                let raw = std::fs::read(format!("{}.{axis}", out.display())).unwrap();
                for (i, c) in raw.chunks_exact(8).enumerate() {
                    let got = f64::from_le_bytes(c.try_into().unwrap());
                    let want = mapping.node_depth(i, n);
                    assert!(
                        got == want || ((got - want) / want).abs() < 1e-13,
                        "{axis} node {i}: {got} vs {want}"
                    );
                }
            }
        }
        for (name, why) in BAD_READS {
            let run = std::process::Command::new("python3")
                .current_dir(d)
                .args(["read_psit.py", name])
                .output()
                .unwrap();
            assert!(!run.status.success(), "{name} was read");
            let stderr = String::from_utf8_lossy(&run.stderr);
            assert!(stderr.contains(why), "{name}: {stderr}");
        }
    } else {
        eprintln!("note: python3 with numpy missing; the numpy reader was not run");
    }

    if tool_works("cc", &["--version"]) {
        ran += 1;
        std::fs::write(d.join("read_psit.c"), doc_block("c")).unwrap();
        let cc = std::process::Command::new("cc")
            .current_dir(d)
            .args([
                "-std=c99",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-O1",
            ])
            .args(["-o", "read_psit", "read_psit.c", "-lm"])
            .output()
            .unwrap();
        assert!(
            cc.status.success(),
            "the C reader does not compile:\n{}",
            String::from_utf8_lossy(&cc.stderr)
        );
        for table in &tables {
            let t = PsiTable::load(table).unwrap();
            let run = std::process::Command::new(d.join("read_psit"))
                .arg(table)
                .output()
                .unwrap();
            let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
            assert!(run.status.success(), "{}: {stdout}", table.display());
            let f: Vec<&str> = stdout.split_whitespace().collect();
            assert_eq!(f[0], t.width().to_string());
            assert_eq!(f[1], t.height().to_string());
            assert_eq!(f[2], t.meta().precision.bits().to_string());
            let sum: f64 = t.values().iter().map(|&v| f64::from(v)).sum();
            let got: f64 = f[3].parse().unwrap();
            assert!((got - sum).abs() <= 1e-12 * sum, "sum {got} vs {sum}");
            assert_eq!(f[4].parse::<f32>().unwrap(), t.node(2, 1).unwrap());
        }
        for (name, why) in BAD_READS {
            let run = std::process::Command::new(d.join("read_psit"))
                .current_dir(d)
                .arg(name)
                .output()
                .unwrap();
            assert_eq!(run.status.code(), Some(1), "{name}");
            let stderr = String::from_utf8_lossy(&run.stderr);
            assert!(stderr.contains(why), "{name}: {stderr}");
        }
    } else {
        eprintln!("note: no C compiler; the C reader was not run");
    }
    if ran == 0 {
        eprintln!("note: doc_readers_read_baked_tables checked nothing here");
    }
}
