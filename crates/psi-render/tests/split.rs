//! Rendering a mesh and the same mesh with its cells split gives the same
//! image within 1/255: the scalar is linear in every tetrahedron, so cutting
//! a cell into four at its centroid (scalar = the mean of its corners) leaves
//! the field unchanged; only the traversal (more, shorter segments) and the
//! compositing of more pieces differ. Checked for several meshes, views and
//! split patterns (every cell, every other cell), and twice split.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use psi_render::camera::Camera;
use psi_render::generate;
use psi_render::image::to_u8;
use psi_render::integrate::{self, Image};
use psi_render::mesh::TetMesh;
use psi_render::tf::TransferFunction;
use psi_render::traverse::Scene;

const N: usize = 40;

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

/// Cut every cell `keep(c)` selects into four at its centroid.
fn split(mesh: &TetMesh, keep: impl Fn(usize) -> bool) -> TetMesh {
    generate::split_at_centroids(mesh, keep).unwrap()
}

fn render(mesh: &TetMesh, cam: &Camera) -> Image {
    let scene = Scene::new(mesh).unwrap();
    integrate::render(&scene, &tf(), cam, N, N, psi_lookup::PsiTable::embedded())
        .unwrap()
        .0
}

/// Largest difference in 8-bit steps.
fn steps(a: &Image, b: &Image) -> i32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| {
            (0..3).map(move |c| (i32::from(to_u8(p[c])) - i32::from(to_u8(q[c]))).abs())
        })
        .max()
        .unwrap()
}

fn brightness(img: &Image) -> f32 {
    img.pixels.iter().map(|p| p[0] + p[1] + p[2]).sum::<f32>() / img.pixels.len() as f32
}

#[test]
fn split_cells_render_the_same_image_within_one_step() {
    let cams = [
        Camera::new([2.6, 1.9, 3.4], [0.0; 3], [0.0, 0.0, 1.0], 35.0).unwrap(),
        Camera::new([0.1, -4.0, 0.3], [0.0; 3], [0.0, 0.0, 1.0], 30.0).unwrap(),
        // The eye inside the mesh.
        Camera::new([0.05, 0.1, 0.02], [1.0, 0.3, 0.2], [0.0, 0.0, 1.0], 60.0).unwrap(),
    ];
    for (name, res) in [("marschner-lobb", 6), ("blob", 8)] {
        let mesh = generate::generate(name, res).unwrap();
        let all = split(&mesh, |_| true);
        let half = split(&mesh, |c| c % 2 == 0);
        let twice = split(&all, |c| c % 3 == 1);
        assert_eq!(all.tets.len(), 4 * mesh.tets.len());
        for (k, cam) in cams.iter().enumerate() {
            let whole = render(&mesh, cam);
            assert!(brightness(&whole) > 0.01, "{name} view {k}: blank image");
            for (what, m) in [("all", &all), ("every other", &half), ("twice", &twice)] {
                let d = steps(&whole, &render(m, cam));
                assert!(d <= 1, "{name} view {k}, {what} split: {d}/255");
            }
        }
    }
}
