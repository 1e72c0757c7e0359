//! The real binary: good runs, and every kind of bad input gives one clear
//! line on stderr, a non-zero exit, no panic and no output file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn bin() -> Command {
    Command::cargo_bin("psi-render").unwrap()
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

const TF: &str = r#"{"points": [
  {"scalar": 0.0, "color": [0, 0, 0], "attenuation": 0.0},
  {"scalar": 0.5, "color": [1.0, 0.6, 0.1], "attenuation": 4.0},
  {"scalar": 1.0, "color": [1, 1, 1], "attenuation": 8.0}]}"#;

struct Dir(tempfile::TempDir);

impl Dir {
    fn new() -> Dir {
        let d = Dir(tempfile::tempdir().unwrap());
        std::fs::write(d.path("tf.json"), TF).unwrap();
        d
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.path().join(name)
    }
}

fn render_args(mesh: &Path, tf: &Path, out: &Path) -> Vec<String> {
    [
        "render",
        mesh.to_str().unwrap(),
        "--scalar",
        "density",
        "--tf",
        tf.to_str().unwrap(),
        "--size",
        "24x16",
        "--camera-position",
        "2.2,1.9,2.6",
        "--focal-point",
        "0.5,0.5,0.5",
        "--view-up",
        "0,0,1",
        "--view-angle",
        "30",
        "--threads",
        "2",
        "-o",
        out.to_str().unwrap(),
    ]
    .map(String::from)
    .to_vec()
}

/// Run and expect failure with one `psi-render: error:` line mentioning `needle`.
fn fails(args: &[String], out: &Path, needle: &str) {
    let o = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected failure: {args:?}\n{err}");
    assert_eq!(err.lines().count(), 1, "one line on stderr: {err}");
    assert!(err.starts_with("psi-render: error: "), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{err}"
    );
    assert!(err.contains(needle), "expected \"{needle}\" in: {err}");
    assert!(!out.exists(), "no output file on failure");
    let parent = out.parent().unwrap();
    let leftovers: Vec<_> = std::fs::read_dir(parent)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn renders_every_vtk_written_format_identically() {
    let d = Dir::new();
    let mut images = Vec::new();
    for f in [
        "vtk-ascii.vtu",
        "vtk-binary.vtu",
        "vtk-binary-zlib.vtu",
        "vtk-appended-raw.vtu",
        "vtk-appended-raw-zlib.vtu",
        "vtk-appended-base64.vtu",
        "vtk-legacy-ascii.vtk",
        "vtk-legacy-binary.vtk",
    ] {
        let out = d.path(&format!("{f}.png"));
        let o = bin()
            .args(render_args(&data(f), &d.path("tf.json"), &out))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains("rays/s") && stdout.contains("170 tetrahedra"),
            "{stdout}"
        );
        assert!(
            stdout.contains("traversal") && stdout.contains("integration"),
            "{stdout}"
        );
        assert!(!stdout.contains("note:"), "{stdout}");
        images.push(std::fs::read(&out).unwrap());
    }
    // ASCII files round decimals, so compare decoded pixels loosely via `diff`.
    for f in [
        "vtk-binary.vtu",
        "vtk-legacy-ascii.vtk",
        "vtk-appended-raw.vtu",
    ] {
        let o = bin()
            .args(["diff"])
            .arg(d.path("vtk-ascii.vtu.png"))
            .arg(d.path(&format!("{f}.png")))
            .output()
            .unwrap();
        let s = String::from_utf8_lossy(&o.stdout);
        assert!(
            s.contains("max difference: 0/255") || s.contains("max difference: 1/255"),
            "{f}: {s}"
        );
    }
}

#[test]
fn generate_render_reference_and_diff() {
    let d = Dir::new();
    for (enc, file) in [
        ("binary", "ml.vtu"),
        ("zlib", "mlz.vtu"),
        ("ascii", "mla.vtk"),
        ("binary", "mlb.vtk"),
    ] {
        bin()
            .args([
                "generate",
                "marschner-lobb",
                "--resolution",
                "6",
                "--encoding",
                enc,
                "-o",
            ])
            .arg(d.path(file))
            .assert()
            .success();
    }
    let (a, b) = (d.path("a.png"), d.path("b.png"));
    for (i, file) in ["ml.vtu", "mlz.vtu", "mla.vtk", "mlb.vtk"]
        .iter()
        .enumerate()
    {
        let mut args = render_args(&d.path(file), &d.path("tf.json"), &a);
        args[9] = "2.6,-3.1,2.2".into();
        args[11] = "0,0,0".into();
        bin().args(&args).assert().success();
        if i == 0 {
            let out = args.len() - 1;
            args[out] = b.to_str().unwrap().into();
            args.extend(["--reference".into(), "800".into()]);
            bin().args(&args).assert().success();
        }
    }
    let o = bin().arg("diff").arg(&a).arg(&b).output().unwrap();
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("max difference: 0/255") || s.contains("max difference: 1/255"),
        "{s}"
    );
    // Defaults: no --tf, no camera.
    bin()
        .args([
            "render",
            d.path("ml.vtu").to_str().unwrap(),
            "--scalar",
            "density",
            "--size",
            "8",
            "-o",
        ])
        .arg(d.path("c.png"))
        .assert()
        .success();
}

fn legacy_ascii(points: &[[f64; 3]], cells: &[(u32, &[u32])], scalars: &str) -> String {
    let mut s =
        String::from("# vtk DataFile Version 4.2\ntest\nASCII\nDATASET UNSTRUCTURED_GRID\n");
    s += &format!("POINTS {} double\n", points.len());
    for p in points {
        s += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    let total: usize = cells.iter().map(|c| c.1.len() + 1).sum();
    s += &format!("CELLS {} {total}\n", cells.len());
    for c in cells {
        s += &format!(
            "{} {}\n",
            c.1.len(),
            c.1.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    s += &format!("CELL_TYPES {}\n", cells.len());
    for c in cells {
        s += &format!("{}\n", c.0);
    }
    s += &format!(
        "POINT_DATA {}\nSCALARS density double 1\nLOOKUP_TABLE default\n{scalars}\n",
        points.len()
    );
    s
}

/// Legacy binary (big-endian) file with one tetrahedron and given scalars.
fn legacy_binary_tet(scalars: [f64; 4]) -> Vec<u8> {
    let mut b =
        b"# vtk DataFile Version 4.2\ntest\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n"
            .to_vec();
    for p in [
        [0.0f64, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ] {
        for c in p {
            b.extend(c.to_be_bytes());
        }
    }
    b.extend(b"\nCELLS 1 5\n");
    for v in [4i32, 0, 1, 2, 3] {
        b.extend(v.to_be_bytes());
    }
    b.extend(b"\nCELL_TYPES 1\n");
    b.extend(10i32.to_be_bytes());
    b.extend(b"\nPOINT_DATA 4\nSCALARS density double 1\nLOOKUP_TABLE default\n");
    for s in scalars {
        b.extend(s.to_be_bytes());
    }
    b.push(b'\n');
    b
}

const TET: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];

#[test]
fn good_hand_written_legacy_files_render() {
    let d = Dir::new();
    std::fs::write(
        d.path("a.vtk"),
        legacy_ascii(&TET, &[(10, &[0, 1, 2, 3])], "0 0.5 1 0.2"),
    )
    .unwrap();
    std::fs::write(d.path("b.vtk"), legacy_binary_tet([0.0, 0.5, 1.0, 0.2])).unwrap();
    for f in ["a.vtk", "b.vtk"] {
        let out = d.path(&format!("{f}.png"));
        bin()
            .args(render_args(&d.path(f), &d.path("tf.json"), &out))
            .assert()
            .success();
    }
    let o = bin()
        .arg("diff")
        .arg(d.path("a.vtk.png"))
        .arg(d.path("b.vtk.png"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("max difference: 0/255"));
}

#[test]
fn bad_meshes_are_refused_cleanly() {
    let d = Dir::new();
    let out = d.path("out.png");
    let tf = d.path("tf.json");
    let good = std::fs::read(data("vtk-appended-raw-zlib.vtu")).unwrap();
    let good_b64 = std::fs::read(data("vtk-binary.vtu")).unwrap();
    let good_ascii = std::fs::read(data("vtk-ascii.vtu")).unwrap();
    let legacy_bin = std::fs::read(data("vtk-legacy-binary.vtk")).unwrap();
    let legacy_ascii_good = std::fs::read(data("vtk-legacy-ascii.vtk")).unwrap();
    let mut cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.vtu", vec![], "not a readable VTK file"),
        (
            "garbage.vtu",
            b"\x00\x01 hello, not xml at all".to_vec(),
            "not a readable VTK file",
        ),
        (
            "garbage.vtk",
            b"# vtk DataFile Version 2.0\nnope\n".to_vec(),
            "not a readable VTK file",
        ),
    ];
    for (name, bytes) in [
        ("trunc-raw.vtu", &good),
        ("trunc-b64.vtu", &good_b64),
        ("trunc-ascii.vtu", &good_ascii),
        ("trunc-bin.vtk", &legacy_bin),
        ("trunc-ascii.vtk", &legacy_ascii_good),
    ] {
        for frac in [0.3, 0.6, 0.9] {
            let cut = (bytes.len() as f64 * frac) as usize;
            let leaked: &'static str = Box::leak(format!("{frac}-{name}").into_boxed_str());
            cases.push((leaked, bytes[..cut].to_vec(), ""));
        }
    }
    // A corrupted byte in the middle of the raw appended data.
    let mut corrupt = good.clone();
    let at = corrupt.len() - 200;
    corrupt[at..at + 40].iter_mut().for_each(|b| *b = 0xff);
    cases.push(("corrupt-raw.vtu", corrupt, ""));
    cases.push((
        "hexa.vtu",
        std::fs::read(data("vtk-hexahedra.vtu")).unwrap(),
        "psi-render renders tetrahedra (type 10) only",
    ));
    let wedge_pts = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    cases.push((
        "wedge.vtk",
        legacy_ascii(&wedge_pts, &[(13, &[0, 1, 2, 3, 4, 5])], "0 1 2 3 4 5").into_bytes(),
        "Wedge (VTK cell type 13)",
    ));
    let flat = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    cases.push((
        "flat.vtk",
        legacy_ascii(&flat, &[(10, &[0, 1, 2, 3])], "0 1 2 3").into_bytes(),
        "degenerate tetrahedron",
    ));
    cases.push((
        "repeat.vtk",
        legacy_ascii(&TET, &[(10, &[0, 1, 2, 2])], "0 1 2 3").into_bytes(),
        "degenerate tetrahedron",
    ));
    cases.push((
        "index.vtk",
        legacy_ascii(&TET, &[(10, &[0, 1, 2, 7])], "0 1 2 3").into_bytes(),
        "refers to point 7",
    ));
    cases.push((
        "dup.vtk",
        legacy_ascii(
            &TET,
            &[
                (10, &[0, 1, 2, 3]),
                (10, &[3, 2, 1, 0]),
                (10, &[0, 2, 1, 3]),
            ],
            "0 1 2 3",
        )
        .into_bytes(),
        "shared by 3 cells",
    ));
    cases.push((
        "twice.vtk",
        legacy_ascii(&TET, &[(10, &[0, 1, 2, 3]), (10, &[3, 2, 1, 0])], "0 1 2 3").into_bytes(),
        "the mesh folds over itself",
    ));
    let fold = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.2, 0.2, 1.0],
        [0.3, 0.1, 0.5],
    ];
    cases.push((
        "fold.vtk",
        legacy_ascii(
            &fold,
            &[(10, &[0, 1, 2, 3]), (10, &[0, 1, 2, 4])],
            "0 1 2 3 4",
        )
        .into_bytes(),
        "cells 0 and 1 lie on the same side of the face with points [0, 1, 2]",
    ));
    // A small cell inside the unit tetrahedron, sharing no point with it.
    let inside = [
        TET[0],
        TET[1],
        TET[2],
        TET[3],
        [0.1, 0.1, 0.1],
        [0.3, 0.1, 0.1],
        [0.1, 0.3, 0.1],
        [0.1, 0.1, 0.3],
    ];
    cases.push((
        "inside.vtk",
        legacy_ascii(
            &inside,
            &[(10, &[0, 1, 2, 3]), (10, &[4, 5, 6, 7])],
            "0 1 2 3 4 5 6 7",
        )
        .into_bytes(),
        "cells 0 and 1 overlap (a ball",
    ));
    cases.push((
        "nan.vtk",
        legacy_binary_tet([0.0, f64::NAN, 1.0, 0.5]),
        "every value must be finite",
    ));
    cases.push((
        "inf.vtk",
        legacy_binary_tet([0.0, f64::INFINITY, 1.0, 0.5]),
        "every value must be finite",
    ));
    cases.push(("mesh.txt", b"hello".to_vec(), "unknown file type"));
    for (name, bytes, needle) in &cases {
        let p = d.path(name);
        std::fs::write(&p, bytes).unwrap();
        fails(&render_args(&p, &tf, &out), &out, needle);
    }
    // A missing scalar name lists the arrays there are.
    let mut args = render_args(&data("vtk-binary.vtu"), &tf, &out);
    args[3] = "pressure".into();
    fails(
        &args,
        &out,
        "no point-data array named \"pressure\"; the file has: density",
    );
    // A missing file.
    fails(
        &render_args(&d.path("nope.vtu"), &tf, &out),
        &out,
        "nope.vtu",
    );
}

#[test]
fn bad_transfer_functions_and_arguments_are_refused_cleanly() {
    let d = Dir::new();
    let out = d.path("out.png");
    let mesh = data("vtk-binary.vtu");
    for (i, (tf, needle)) in [
        ("", "bad transfer function"),
        ("{", "bad transfer function"),
        (r#"{"points": []}"#, "at least one control point"),
        (r#"{"pts": []}"#, "bad transfer function"),
        (r#"{"points": [{"scalar": 0, "color": [0,0,0], "attenuation": -1}]}"#, "non-negative"),
        (r#"{"points": [{"scalar": 0, "color": [0,0], "attenuation": 1}]}"#, "bad transfer function"),
        (r#"{"points": [{"scalar": 0, "color": [0,0,-1], "attenuation": 1}]}"#, "color"),
        (r#"{"points": [{"scalar": 1, "color": [0,0,0], "attenuation": 1}, {"scalar": 0, "color": [0,0,0], "attenuation": 1}]}"#, "strictly increasing"),
        (r#"{"points": [{"scalar": "x", "color": [0,0,0], "attenuation": 1}]}"#, "bad transfer function"),
        (r#"{"points": [{"scalar": 1e400, "color": [0,0,0], "attenuation": 1}]}"#, "bad transfer function"),
    ]
    .iter()
    .enumerate()
    {
        let p = d.path(&format!("tf{i}.json"));
        std::fs::write(&p, tf).unwrap();
        fails(&render_args(&mesh, &p, &out), &out, needle);
    }
    fails(
        &render_args(&mesh, &d.path("missing.json"), &out),
        &out,
        "missing.json",
    );
    let tf = d.path("tf.json");
    for (k, v, needle) in [
        (7, "0", "--size"),
        (7, "12x", "--size"),
        (7, "99999", "--size"),
        (9, "1,2", "--camera-position"),
        (9, "0.5,0.5,0.5", "must differ"),
        (11, "a,b,c", "--focal-point"),
        (13, "-1.7,-1.4,-2.1", "parallel"),
        (15, "180", "--view-angle"),
        (15, "-5", "--view-angle"),
        // Pixels closer than f32 rays resolve (session 29).
        (15, "1e-4", "--view-angle"),
    ] {
        let mut args = render_args(&mesh, &tf, &out);
        args[k] = v.into();
        fails(&args, &out, needle);
    }
    let mut args = render_args(&mesh, &tf, &out);
    args.extend(["--reference".into(), "-3".into()]);
    fails(&args, &out, "--reference");
    // A mesh smaller than f32 measures (session 29).
    let tiny = d.path("tiny.vtk");
    std::fs::write(
        &tiny,
        "# vtk DataFile Version 4.2\ntiny\nASCII\nDATASET UNSTRUCTURED_GRID\n\
         POINTS 4 double\n0 0 0 1e-40 0 0 0 1e-40 0 0 0 1e-40\nCELLS 1 5\n4 0 1 2 3\n\
         CELL_TYPES 1\n10\nPOINT_DATA 4\nSCALARS density double 1\nLOOKUP_TABLE default\n\
         0 0.3 0.6 1\n",
    )
    .unwrap();
    fails(&render_args(&tiny, &tf, &out), &out, "1.000e-40 across");
    let mut args = render_args(&mesh, &tf, &out);
    args.extend(["--table".into(), d.path("tf.json").to_str().unwrap().into()]);
    fails(&args, &out, "");
    // Output into a missing directory.
    let bad_out = d.path("no/such/dir/out.png");
    let o = bin()
        .args(render_args(&mesh, &tf, &bad_out))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stderr).lines().count(), 1);
    // generate: unknown name, bad resolution, bad extension.
    for args in [
        vec!["generate", "teapot", "-o", "x.vtu"],
        vec!["generate", "blob", "--resolution", "0", "-o", "x.vtu"],
        vec!["generate", "blob", "-o", "x.obj"],
        vec!["generate", "blob", "--encoding", "ascii", "-o", "x.vtu"],
    ] {
        let o = bin().current_dir(d.0.path()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success()
                && err.starts_with("psi-render: error: ")
                && err.lines().count() == 1,
            "{err}"
        );
        assert!(!d.path("x.vtu").exists());
    }
}

/// Meshes at the ends of f32 (fuzz seeds from fuzz/make_seeds.py) render
/// with a transfer function of their own; without one, the reason there is
/// no default is said in one line.
#[test]
fn meshes_at_the_ends_of_f32_need_their_own_transfer_function() {
    let d = Dir::new();
    let seed = |name: &str| {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fuzz/corpus/vtk")
            .join(name)
    };
    for (mesh, tf, needle) in [
        (
            "seed-huge-scalars-binary.vtk",
            r#"{"points": [{"scalar": -1e30, "color": [0, 0, 1], "attenuation": 0},
                           {"scalar": 1e30, "color": [1, 0.5, 0], "attenuation": 2}]}"#,
            "no default one: pass --tf",
        ),
        (
            "seed-tiny-binary.vtk",
            r#"{"points": [{"scalar": 0, "color": [0, 0, 1], "attenuation": 0},
                           {"scalar": 1, "color": [1, 0.5, 0], "attenuation": 1e30}]}"#,
            "too small for the default transfer function",
        ),
    ] {
        let out = d.path(&format!("{mesh}.png"));
        let render = |extra: &[&str]| {
            bin()
                .args([
                    "render",
                    seed(mesh).to_str().unwrap(),
                    "--scalar",
                    "density",
                ])
                .args(["--size", "8x8", "-o", out.to_str().unwrap()])
                .args(extra)
                .output()
                .unwrap()
        };
        let o = render(&[]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && stderr.contains(needle),
            "{mesh}: {stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(!out.exists());
        let tf_path = d.path(&format!("{mesh}.json"));
        std::fs::write(&tf_path, tf).unwrap();
        let o = render(&["--tf", tf_path.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{mesh}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.exists());
    }
    // And the cube near f32::MAX in size renders with the default, and is
    // seen (until session 29 its f32 planes were ∞ and the image black).
    let out = d.path("huge.png");
    let o = bin()
        .args(["render", seed("seed-huge-binary.vtk").to_str().unwrap()])
        .args([
            "--scalar",
            "density",
            "--size",
            "8x8",
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = psi_render::image::read_png(&out).unwrap();
    let lit = img
        .pixels
        .iter()
        .filter(|p| p.iter().any(|&c| c > 0.05))
        .count();
    assert!(lit >= 16, "{lit} of 64 pixels lit"); // (16, as the same cube 1 across)
}

#[test]
fn a_mesh_too_fanned_to_test_for_overlaps_renders_with_a_note() {
    // 4,000 cells around the point (0.5, 0.5, 1), sharing no face: every
    // pair's boxes meet there, too many pairs to test.
    let d = Dir::new();
    let n = 4000;
    let mut points = vec![[0.5, 0.5, 1.0]];
    let mut cells = Vec::new();
    for i in 0..n {
        let [a, b] = [i, i + 1].map(|k| k as f64 / n as f64 * std::f64::consts::TAU);
        let p = points.len() as u32;
        points.push([0.5 + 0.5 * a.cos(), 0.5 + 0.5 * a.sin(), 0.0]);
        points.push([0.5 + 0.5 * b.cos(), 0.5 + 0.5 * b.sin(), 0.0]);
        points.push([0.5, 0.5, 0.0]);
        cells.push([0, p, p + 1, p + 2]);
    }
    let cells: Vec<(u32, &[u32])> = cells.iter().map(|c| (10, &c[..])).collect();
    let scalars = vec!["0.5"; points.len()].join(" ");
    let mesh = d.path("fan.vtk");
    std::fs::write(&mesh, legacy_ascii(&points, &cells, &scalars)).unwrap();
    let out = d.path("fan.png");
    let o = bin()
        .args(render_args(&mesh, &d.path("tf.json"), &out))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("note: cells not tested for overlaps (")
            && stdout.contains("more than 64 a cell)"),
        "{stdout}"
    );
    assert!(out.exists());
}
