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

/// `n` disjoint tetrahedra, one behind the other along z, each covering the
/// square [0, 1]² as seen from +z, in the given order of their z.
fn stacked(n: usize, order: impl Iterator<Item = usize>) -> mesh::TetMesh {
    let (mut points, mut tets, mut scalars) = (Vec::new(), Vec::new(), Vec::new());
    for i in order {
        let (z, h) = (2.0 * i as f64 / n as f64, 1.0 / n as f64);
        let v = points.len() as u32;
        points.extend([
            [0.0, 0.0, z],
            [1.0, 0.0, z],
            [0.0, 1.0, z],
            [0.3, 0.3, z + h],
        ]);
        scalars.extend([0.2, 0.4, 0.6, 0.8]);
        tets.push([v, v + 1, v + 2, v + 3]);
    }
    mesh::TetMesh::new(points, tets, scalars, "density").unwrap()
}

#[test]
fn rays_crossing_many_disjoint_cells_take_time_linear_in_them() {
    // Each ray meets every cell's boundary: 16,384 entering hits to sort.
    // The insertion sort they had took quadratic time (fuzz/scale.py,
    // session 10: 4,096 cells at 64² took 3.1 s, 16,384 over 40 s in the
    // release build). The debug build took 320 s for the two renders
    // here (16 rays each) with the insertion sort, 1.9 s without.
    use psi_render::{camera::Camera, integrate, traverse::Scene};
    let n = 16_384;
    let tf = TransferFunction::parse(
        r#"{"points": [{"scalar": 0, "color": [1, 0.5, 0], "attenuation": 0.5},
                       {"scalar": 1, "color": [0, 0.5, 1], "attenuation": 2}]}"#,
    )
    .unwrap();
    let cam = Camera::new([0.3, 0.3, 10.0], [0.3, 0.3, 0.0], [0.0, 1.0, 0.0], 2.0).unwrap();
    let table = psi_lookup::PsiTable::embedded();
    let start = Instant::now();
    let image = |m: &mesh::TetMesh| {
        let scene = Scene::new(m).unwrap();
        integrate::render(&scene, &tf, &cam, 4, 4, table).unwrap().0
    };
    // Nearest cells first, and farthest first: the same picture.
    let (near_first, far_first) = (image(&stacked(n, (0..n).rev())), image(&stacked(n, 0..n)));
    let took = start.elapsed();
    assert_eq!(near_first.max_abs_diff(&far_first), Some(0.0));
    assert!(near_first.pixels.iter().all(|p| p[0] > 0.0));
    assert!(took < Duration::from_secs(8), "{took:?}");
}
