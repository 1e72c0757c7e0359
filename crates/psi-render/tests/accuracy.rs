//! Ψ rendering agrees with brute-force ray marching within 1/255, and the
//! reference converges as its sample rate grows.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use psi_render::camera::Camera;
use psi_render::integrate::{self, Image};
use psi_render::tf::TransferFunction;
use psi_render::traverse::Scene;
use psi_render::{generate, mesh, reference};
use std::path::Path;

const N: usize = 48;

fn tf() -> TransferFunction {
    TransferFunction::parse(
        r#"{"points": [
            {"scalar": 0.0,  "color": [0, 0, 0],       "attenuation": 0.0},
            {"scalar": 0.3,  "color": [0.1, 0.3, 1.0], "attenuation": 1.5},
            {"scalar": 0.5,  "color": [0.9, 0.2, 0.6], "attenuation": 0.5},
            {"scalar": 0.65, "color": [1.0, 0.6, 0.1], "attenuation": 5.0},
            {"scalar": 1.0,  "color": [1.0, 1.0, 0.9], "attenuation": 9.0}]}"#,
    )
    .unwrap()
}

fn camera(pos: [f64; 3], focal: [f64; 3]) -> Camera {
    Camera::new(pos, focal, [0.0, 0.0, 1.0], 35.0).unwrap()
}

fn psi(scene: &Scene, tf: &TransferFunction, cam: &Camera) -> Image {
    integrate::render(scene, tf, cam, N, N, psi_lookup::PsiTable::embedded())
        .unwrap()
        .0
}

fn reference(scene: &Scene, tf: &TransferFunction, cam: &Camera, s: f64) -> Image {
    reference::render(scene, tf, cam, N, N, s).unwrap().0
}

fn brightness(img: &Image) -> f32 {
    img.pixels.iter().flatten().sum::<f32>() / img.pixels.len() as f32
}

fn check(scene: &Scene, cam: &Camera, what: &str) {
    let tf = tf();
    let a = psi(scene, &tf, cam);
    let b = reference(scene, &tf, cam, 1500.0);
    let d = a.max_abs_diff(&b).unwrap();
    eprintln!(
        "{what}: max diff {:.3}/255, brightness {:.3}",
        d * 255.0,
        brightness(&b)
    );
    assert!(brightness(&b) > 0.02, "{what}: the image is nearly black");
    assert!(
        d <= 1.0 / 255.0,
        "{what}: max |Ψ − reference| = {} /255",
        d * 255.0
    );
}

#[test]
fn generated_meshes_match_reference() {
    for (name, res) in [("marschner-lobb", 8), ("blob", 10), ("torus", 12)] {
        let m = generate::generate(name, res).unwrap();
        let scene = Scene::new(&m).unwrap();
        check(&scene, &camera([2.6, -3.1, 2.2], [0.0; 3]), name);
    }
}

#[test]
fn camera_inside_the_mesh_matches_reference() {
    let m = generate::generate("marschner-lobb", 8).unwrap();
    let scene = Scene::new(&m).unwrap();
    check(
        &scene,
        &camera([0.33, -0.71, 0.12], [0.0, 1.0, 0.3]),
        "eye inside",
    );
}

#[test]
fn vtk_written_mesh_matches_reference() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let m = mesh::read(&dir.join("vtk-appended-raw-zlib.vtu"), "density").unwrap();
    let scene = Scene::new(&m).unwrap();
    // The density of this mesh lies in [0, 0.8]; stretch the transfer function to it.
    check(
        &scene,
        &camera([2.2, 1.9, 2.6], [0.5, 0.5, 0.5]),
        "vtk delaunay",
    );
}

#[test]
fn reference_converges() {
    let m = generate::generate("marschner-lobb", 6).unwrap();
    let scene = Scene::new(&m).unwrap();
    let (tf, cam) = (tf(), camera([2.6, -3.1, 2.2], [0.0; 3]));
    let fine = reference(&scene, &tf, &cam, 4000.0);
    let errs: Vec<f32> = [2.0, 8.0, 32.0, 128.0]
        .iter()
        .map(|&s| reference(&scene, &tf, &cam, s).max_abs_diff(&fine).unwrap())
        .collect();
    eprintln!("reference errors vs S=4000 at S=2,8,32,128: {errs:?}");
    for w in errs.windows(2) {
        assert!(w[1] < w[0], "errors must shrink as S grows: {errs:?}");
    }
    assert!(errs[3] < errs[0] / 20.0, "second order: {errs:?}");
    assert!(errs[3] < 1.0 / 255.0, "{errs:?}");
    // And Ψ is closer to the converged image than the coarse references.
    let p = psi(&scene, &tf, &cam).max_abs_diff(&fine).unwrap();
    assert!(
        p < errs[1],
        "Ψ error {p} vs reference S=8 error {}",
        errs[1]
    );
}

/// Independent of the walk: a constant-density cube, whose image is
/// C·(1 − e^{−τL}) with L the ray's chord through the box.
#[test]
fn constant_cube_matches_analytic_chords() {
    let mut m = generate::generate("marschner-lobb", 5).unwrap();
    m.scalars.iter_mut().for_each(|s| *s = 0.5);
    let scene = Scene::new(&m).unwrap();
    let tf = tf();
    let v = tf.eval(0.5);
    let cam = camera([2.6, -3.1, 2.2], [0.1, 0.0, -0.1]);
    let img = psi(&scene, &tf, &cam);
    let mut worst = 0.0f64;
    for j in 0..N {
        for i in 0..N {
            let d = cam.ray_dir(i, j, N, N);
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            for k in 0..3 {
                let (a, b) = (
                    (-1.0 - cam.position[k]) / d[k],
                    (1.0 - cam.position[k]) / d[k],
                );
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
            let len = (t1 - t0).max(0.0);
            let expect = f64::from(v[1]) * (1.0 - (-f64::from(v[0]) * len).exp());
            worst = worst.max((expect - f64::from(img.pixels[j * N + i][0])).abs());
        }
    }
    assert!(worst <= 1.0 / 255.0, "max error {} /255", worst * 255.0);
}
