//! A mesh renders the same at any size f32 can measure and with its
//! scalars offset, and what f32 cannot resolve is refused, not rendered
//! wrong (session 29: a blob 1e20 or 1e-20 across rendered empty, one
//! framed by a view 1.3e-5° wide too, and one whose scalars were offset by
//! 1e6 17/255 off, each without a word).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use psi_render::camera::Camera;
use psi_render::integrate::{self, Image};
use psi_render::mesh::TetMesh;
use psi_render::tf::{ControlPoint, TransferFunction};
use psi_render::traverse::{Scene, MAX_MESH_SIZE, MIN_MESH_SIZE, MIN_PIXEL_ANGLE};
use psi_render::{generate, reference, Error};

const N: usize = 40;

/// The blob, its points times `s` and its scalars plus `offset`, and a
/// transfer function whose attenuation is divided by `s` and whose scalars
/// are moved by `offset`: the same image, seen by the camera times `s`.
fn blob_view(s: f64, offset: f64) -> (Scene, TransferFunction, Camera) {
    let blob = generate::generate("blob", 6).unwrap();
    let points = blob.points.iter().map(|p| p.map(|x| x * s)).collect();
    let scalars = blob.scalars.iter().map(|v| v + offset).collect();
    let mesh = TetMesh::new(points, blob.tets, scalars, "density").unwrap();
    let tf = TransferFunction::new(
        [
            (0.0, [0.0, 0.0, 0.0], 0.0),
            (0.5, [1.0, 0.5, 0.2], 2.0),
            (1.0, [1.0, 1.0, 1.0], 6.0),
        ]
        .map(|(scalar, color, attenuation)| ControlPoint {
            scalar: scalar + offset,
            color,
            attenuation: attenuation / s,
        })
        .to_vec(),
    )
    .unwrap();
    let camera = Camera::new(
        [0.3 * s, -0.4 * s, 5.0 * s],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        30.0,
    )
    .unwrap();
    (Scene::new(&mesh).unwrap(), tf, camera)
}

/// [`blob_view`] unmoved.
fn scaled(s: f64) -> (Scene, TransferFunction, Camera) {
    blob_view(s, 0.0)
}

fn render(s: f64) -> (Image, u64) {
    let (scene, tf, camera) = scaled(s);
    let (img, stats) =
        integrate::render(&scene, &tf, &camera, N, N, psi_lookup::PsiTable::embedded()).unwrap();
    (img, stats.segments)
}

#[test]
fn a_mesh_scaled_by_a_power_of_two_renders_bit_for_bit_the_same() {
    let (one, segments) = render(1.0);
    assert!(segments > 1000, "{segments} segments");
    assert!(one.pixels.iter().flatten().any(|&c| c > 0.1));
    // 2^-96 keeps the attenuation (6·2^96) under the 1e30 a transfer
    // function takes. At 2^126 the attenuation, 6·2^-126, interpolated into
    // f32's subnormals (7.6e-6/255 off) until the renderers measured it in
    // units of its largest value.
    for k in [
        -96, -80, -64, -40, -20, -1, 1, 20, 40, 64, 80, 100, 120, 126,
    ] {
        let (img, _) = render(2f64.powi(k));
        assert!(
            img == one,
            "2^{k}: {:?} / 255",
            img.max_abs_diff(&one).map(|d| d * 255.0)
        );
    }
}

#[test]
fn a_mesh_scaled_by_a_power_of_ten_renders_within_one_step() {
    let (one, _) = render(1.0);
    for k in [-28, -20, -10, -3, 3, 10, 20, 30, 38] {
        let (img, segments) = render(10f64.powi(k));
        let d = img.max_abs_diff(&one).unwrap();
        assert!(
            d <= 1.0 / 255.0,
            "1e{k}: {} / 255 ({segments} segments)",
            d * 255.0
        );
    }
}

#[test]
fn the_reference_renders_a_scaled_mesh_the_same_too() {
    let (scene, tf, camera) = scaled(1.0);
    let one = reference::render(&scene, &tf, &camera, N, N, 300.0)
        .unwrap()
        .0;
    for k in [-4, 20, 36] {
        let s = 10f64.powi(k);
        let (scene, tf, camera) = scaled(s);
        let img = reference::render(&scene, &tf, &camera, N, N, 300.0 / s)
            .unwrap()
            .0;
        let d = img.max_abs_diff(&one).unwrap();
        assert!(d <= 1.0 / 255.0, "1e{k}: {} / 255", d * 255.0);
    }
    // A rate that would take more than 1e8 samples across is refused.
    let (scene, tf, camera) = scaled(1e10);
    let e = reference::render(&scene, &tf, &camera, N, N, 1.0).unwrap_err();
    assert!(
        matches!(&e, Error::Usage(m) if m.contains("samples across")),
        "{e}"
    );
}

#[test]
fn meshes_beyond_what_f32_measures_are_refused_by_their_size() {
    let tet = |s: f64| {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        TetMesh::new(
            points.iter().map(|p| p.map(|x| x * s)).collect(),
            vec![[0, 1, 2, 3]],
            vec![0.0, 0.3, 0.6, 1.0],
            "density",
        )
        .unwrap()
    };
    for s in [1e-300, 1e-100, 1e-39, 3.5e38, 1e100, 1e300] {
        // Read (VTK reads them too), but not rendered.
        let e = Scene::new(&tet(s)).unwrap_err();
        assert!(e.to_string().contains("across"), "{s:e}: {e}");
    }
    for s in [MIN_MESH_SIZE, 1e-30, 1.0, 1e30, MAX_MESH_SIZE] {
        let scene = Scene::new(&tet(s)).unwrap();
        assert_eq!(scene.size(), s);
    }
}

#[test]
fn a_view_too_narrow_for_f32_rays_is_refused() {
    let (scene, tf, _) = scaled(1.0);
    let table = psi_lookup::PsiTable::embedded();
    // The blob framed from ever farther away by an ever narrower view:
    // within 1/255 of the nearest while the pixels are far enough apart,
    // refused once they are not.
    let framed = |dist: f64| {
        let angle = 2.0 * (1.1 / dist).atan().to_degrees();
        let camera = Camera::new([0.0, 0.0, dist], [0.0; 3], [0.0, 1.0, 0.0], angle).unwrap();
        integrate::render(&scene, &tf, &camera, 128, 128, table).map(|r| r.0)
    };
    let near = framed(1e3).unwrap();
    let mut refused = 0;
    for dist in [1e4, 3e4, 1e5, 1e6, 1e7, 1e9] {
        let pixel = 2.0 * 1.1 / dist / 128.0;
        match framed(dist) {
            Ok(img) => {
                assert!(pixel >= MIN_PIXEL_ANGLE, "{dist:e}");
                let d = img.max_abs_diff(&near).unwrap();
                assert!(d <= 1.0 / 255.0, "{dist:e}: {} / 255", d * 255.0);
            }
            Err(Error::Camera(m)) => {
                assert!(pixel < MIN_PIXEL_ANGLE, "{dist:e}: {m}");
                assert!(m.contains("--view-angle"), "{m}");
                refused += 1;
            }
            Err(e) => panic!("{dist:e}: {e}"),
        }
    }
    assert_eq!(refused, 4);
}

#[test]
fn cells_tiny_or_huge_are_judged_by_their_shape() {
    let cell = |s: f64, flat: f64| {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.3, 0.3, flat],
        ];
        TetMesh::new(
            points.iter().map(|p| p.map(|x| x * s)).collect(),
            vec![[0, 1, 2, 3]],
            vec![0.0; 4],
            "density",
        )
    };
    for s in [1e-300, 1e-200, 1e-100, 1.0, 1e100, 1e200, 1e300] {
        assert!(cell(s, 1.0).is_ok(), "{s:e}");
        let e = cell(s, 1e-12).unwrap_err().to_string();
        assert!(e.contains("coplanar"), "{s:e}: {e}");
    }
    // Edges that overflow a double are refused as such, not passed as NaN.
    let points = vec![
        [-1e308, 0.0, 0.0],
        [1e308, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let e = TetMesh::new(points, vec![[0, 1, 2, 3]], vec![0.0; 4], "density").unwrap_err();
    assert!(e.to_string().contains("more than a double can hold"), "{e}");
}

#[test]
fn scalars_offset_from_zero_render_the_same() {
    let table = psi_lookup::PsiTable::embedded();
    let render = |offset: f64, reference: bool| {
        let (scene, tf, camera) = blob_view(1.0, offset);
        if reference {
            reference::render(&scene, &tf, &camera, N, N, 300.0)
                .unwrap()
                .0
        } else {
            integrate::render(&scene, &tf, &camera, N, N, table)
                .unwrap()
                .0
        }
    };
    for reference in [false, true] {
        let zero = render(0.0, reference);
        for offset in [-1e6, -3.0, 0.25, 1e3, 1e5, 1e6] {
            let d = render(offset, reference).max_abs_diff(&zero).unwrap();
            assert!(
                d <= 1.0 / 255.0,
                "{offset:e} (reference {reference}): {} / 255",
                d * 255.0
            );
        }
    }
}

#[test]
fn an_eye_on_a_vertex_edge_or_face_sees_what_an_eye_beside_it_sees() {
    // Session 29: from one of the blob's vertices every ray left cell after
    // cell around it at t = 0 until its step limit, and the image was black
    // but for a corner (211/255 off the eye 1e-7 away).
    let (scene, tf, _) = scaled(1.0);
    let blob = generate::generate("blob", 6).unwrap();
    let table = psi_lookup::PsiTable::embedded();
    let image = |eye: [f64; 3]| {
        let camera = Camera::new(eye, [5.0, 3.0, 2.0], [0.0, 1.0, 0.0], 90.0).unwrap();
        integrate::render(&scene, &tf, &camera, 24, 24, table)
            .unwrap()
            .0
    };
    let inside = |p: &[f64; 3]| p.iter().all(|c| c.abs() < 0.5);
    let mut eyes: Vec<[f64; 3]> = blob.points.iter().copied().filter(inside).collect();
    for t in blob.tets.iter().take(300) {
        let q = t.map(|v| blob.points[v as usize]);
        eyes.push(std::array::from_fn(|k| 0.5 * (q[0][k] + q[1][k])));
        eyes.push(std::array::from_fn(|k| (q[0][k] + q[1][k] + q[2][k]) / 3.0));
    }
    eyes.retain(inside);
    assert!(eyes.len() > 100, "{} eyes", eyes.len());
    for eye in eyes {
        let at = image(eye);
        let beside = image([eye[0] + 1e-7, eye[1] - 0.7e-7, eye[2] + 0.4e-7]);
        let d = at.max_abs_diff(&beside).unwrap();
        assert!(d <= 2.0 / 255.0, "eye {eye:?}: {} / 255", d * 255.0);
    }
}
