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

#[test]
fn vtk_files_that_are_not_point_data_tetrahedra_are_refused_with_what_they_hold() {
    // Files written by VTK 9.7.2 (fuzz/make_seeds.py), committed as fuzz
    // seeds; source coverage showed that no earlier seed reached these refusals.
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    let refused = |target: &str, name: &str, needle: &str| {
        let bytes = std::fs::read(corpus.join(target).join(name)).unwrap();
        let err = mesh::from_bytes(&bytes, target == "vtk", "density").unwrap_err();
        assert!(err.to_string().contains(needle), "{name}: {err}");
    };
    for (kind, needle) in [
        ("image", "image data (vtkImageData)"),
        ("structured", "a structured grid"),
        ("rectilinear", "a rectilinear grid"),
        ("poly", "polygonal data"),
    ] {
        for enc in ["ascii", "binary"] {
            refused("vtk", &format!("seed-{kind}-{enc}.vtk"), needle);
        }
        let ext = match kind {
            "image" => "vti",
            "structured" => "vts",
            "rectilinear" => "vtr",
            _ => "vtp",
        };
        let encodings: &[&str] = if kind == "poly" {
            &["ascii", "binary"]
        } else {
            &["ascii", "binary", "zlib"]
        };
        for enc in encodings {
            refused("vtu", &format!("seed-{kind}-{enc}.{ext}"), needle);
        }
    }
    // Except that VTK's compressed poly data has empty arrays (no lines, no
    // strips), which vtkio cannot read: refused before vtkio aborts on them.
    refused(
        "vtu",
        "seed-poly-zlib.vtp",
        "an empty compressed data array",
    );
    for enc in ["ascii", "binary"] {
        let name = format!("seed-cell-scalar-{enc}.vtk");
        refused("vtk", &name, "\"density\" is cell data");
        refused(
            "vtk",
            &format!("seed-other-name-{enc}.vtk"),
            "the file has: pressure",
        );
    }
    for enc in ["ascii", "binary", "zlib"] {
        let name = format!("seed-cell-scalar-{enc}.vtu");
        refused("vtu", &name, "\"density\" is cell data");
        refused(
            "vtu",
            &format!("seed-other-name-{enc}.vtu"),
            "the file has: pressure",
        );
        refused("vtu", &format!("seed-field-{enc}.vtu"), "no point data");
    }
    refused(
        "vtu",
        "seed-parallel.pvtu",
        "parallel (.pvtu) files are not supported",
    );
    // The same cube with "density" beside other arrays loads, in every encoding.
    for (target, name) in [
        ("vtk", "seed-two-arrays-ascii.vtk"),
        ("vtk", "seed-two-arrays-binary.vtk"),
        ("vtu", "seed-two-arrays-ascii.vtu"),
        ("vtu", "seed-two-arrays-binary.vtu"),
        ("vtu", "seed-two-arrays-zlib.vtu"),
    ] {
        let bytes = std::fs::read(corpus.join(target).join(name)).unwrap();
        let m = mesh::from_bytes(&bytes, target == "vtk", "density").unwrap();
        assert_eq!((m.points.len(), m.tets.len()), (8, 5), "{name}");
        let want: Vec<f64> = (1..=8).map(|i| f64::from(0.1f32 * i as f32)).collect();
        assert_eq!(m.scalars, want, "{name}");
    }
}
