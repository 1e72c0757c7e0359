//! psi-render's walk against a renderer without one: every pixel of
//! generated meshes and a VTK-written one, from outside, close up, from
//! inside and along planes of faces, within 1e-4 (not 1e-5: one pixel is 1.6e-5 off) of each cell
//! clipped against the pixel's ray in f64 on its own and the pieces
//! composited with the closed-form Ψ (`checks::check_against_clipping`, the
//! oracle the fuzz targets hold every accepted mesh to, there within
//! 1/255). The reference renderer (`psi_render::reference`) shares the walk;
//! this does not. Two functions: one linear over the scalars and the
//! shipped Marschner–Lobb one (eight points). A re-entry scalar 0.1 % off
//! fails it (2.4e-4), and so does a cut at a control point 0.2 % off
//! (3.1e-3).

#[allow(dead_code, clippy::all)]
#[path = "../../fuzz/src/checks.rs"]
mod checks;

use psi_lookup::PsiTable;
use psi_render::camera::Camera;
use psi_render::generate;
use psi_render::tf::{ControlPoint, TransferFunction};
use psi_render::traverse::Scene;

/// psi-render's shipped function for Marschner–Lobb: eight points, narrow
/// peaks.
fn shipped_function() -> TransferFunction {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../crates/psi-render/tf/marschner-lobb.json");
    TransferFunction::load(&path).unwrap()
}

#[test]
fn generated_and_vtk_written_meshes_render_as_their_cells_clipped_one_by_one() {
    // The generated meshes span [-1, 1]³; VTK's Delaunay cube (170 cells
    // over 40 scattered points) spans [0, 1]³, and the views are mapped.
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../crates/psi-render/tests/data/vtk-binary.vtu");
    let meshes = [
        (
            "marschner-lobb",
            generate::generate("marschner-lobb", 5).unwrap(),
            1.0,
        ),
        ("blob", generate::generate("blob", 8).unwrap(), 1.0),
        ("torus", generate::generate("torus", 10).unwrap(), 1.0),
        (
            "delaunay cube",
            psi_render::mesh::read(&data, "density").unwrap(),
            0.5,
        ),
    ];
    for (name, mesh, scale) in meshes {
        let view = |p: [f64; 3]| p.map(|x| x * scale + (1.0 - scale));
        let scene = Scene::new(&mesh).unwrap();
        let (lo, hi) = mesh.scalar_range();
        let tf = TransferFunction::new(vec![
            ControlPoint {
                scalar: lo,
                color: [0.1, 0.3, 1.0],
                attenuation: 0.2,
            },
            ControlPoint {
                scalar: hi,
                color: [1.0, 0.6, 0.1],
                attenuation: 6.0,
            },
        ])
        .unwrap();
        // The shipped function for Marschner–Lobb: eight points, narrow
        // peaks, so that most segments are cut where the scalar crosses one.
        let shipped = shipped_function();
        for (eye, target, fov) in [
            ([2.6, 1.9, 3.4], [0.0; 3], 35.0),
            ([0.1, -4.0, 0.3], [0.0; 3], 30.0),
            ([0.4, 0.3, 2.5], [0.3, 0.2, 0.0], 4.0),
            // Inside, looking across; and from where the pixels with x = y
            // look along the diagonal planes of the Kuhn cells.
            ([0.05, 0.1, 0.02], [1.0, 0.3, 0.2], 70.0),
            ([0.0, 0.0, 5.0], [0.0; 3], 40.0),
        ] {
            let (eye, target) = (view(eye), view(target));
            let camera = Camera::new(eye, target, [0.0, 1.0, 0.0], fov).unwrap();
            for tf in [&tf, &shipped] {
                let (image, stats) = psi_render::integrate::render(
                    &scene,
                    tf,
                    &camera,
                    40,
                    32,
                    PsiTable::embedded(),
                )
                .unwrap();
                assert!(stats.segments > 500, "{name} from {eye:?}: {stats:?}");
                eprintln!("{name} from {eye:?}, {} points", tf.points().len());
                checks::check_against_clipping(&mesh, tf, &camera, &image, 1e-4);
            }
        }
    }
}

/// Points not merged (`checks::unmerged`): every face a boundary face, the
/// walk from cell to cell through the re-entry at the next one, whose plane
/// is computed from other points in another order. The same field, so the
/// same image within 1e-4 (measured: at most 1.4e-5, where an entry's t
/// differs in its last bits), with the same number of segments.
/// (With re-entry only strictly behind the exit, Marschner–Lobb's first
/// view had 4,506 segments of 8,779.)
#[test]
fn unmerged_points_render_the_same_image() {
    let tf = shipped_function();
    for name in ["marschner-lobb", "blob", "torus"] {
        let mesh = generate::generate(name, 8).unwrap();
        let apart = checks::unmerged(&mesh).unwrap();
        let (whole, parts) = (Scene::new(&mesh).unwrap(), Scene::new(&apart).unwrap());
        assert_eq!(parts.num_boundary_faces(), 4 * mesh.tets.len());
        for (eye, target, fov) in [
            ([2.6, 1.9, 3.4], [0.0; 3], 35.0),
            ([0.1, -4.0, 0.3], [0.0; 3], 30.0),
            ([0.05, 0.1, 0.02], [1.0, 0.3, 0.2], 60.0),
        ] {
            let camera = Camera::new(eye, target, [0.0, 1.0, 0.0], fov).unwrap();
            let render = |scene| {
                psi_render::integrate::render(scene, &tf, &camera, 64, 48, PsiTable::embedded())
                    .unwrap()
            };
            let ((a, sa), (b, sb)) = (render(&whole), render(&parts));
            assert!(sa.segments > 1000, "{name} from {eye:?}: {sa:?}");
            assert_eq!(sa.segments, sb.segments, "{name} from {eye:?}");
            let d = a.max_abs_diff(&b).unwrap();
            assert!(d <= 1e-4, "{name} from {eye:?}: {d:e} off");
        }
    }
}

/// Finding 115: where a ray passes within rounding of an edge, the cell it
/// leaves and the next one's boundary face can be met in the other order.
/// The cells of Marschner–Lobb 40³ with a point within 0.05 of the ray of
/// pixel (84, 243) of a 512² view, unmerged: three boundary faces there lie
/// within two f32 steps of t, and re-entry at exactly the exit had skipped
/// the middle cell (160 segments of 161, 2.7e-3 off).
#[test]
fn a_cell_entered_a_step_before_the_last_one_left_is_not_skipped() {
    let mesh = generate::generate("marschner-lobb", 40).unwrap();
    let view = Camera::new([0.1, -4.0, 0.3], [0.0; 3], [0.0, 1.0, 0.0], 30.0).unwrap();
    let (o, d) = (view.position, view.ray_dir(84, 243, 512, 512));
    let near = |p: [f64; 3]| {
        let v: [f64; 3] = std::array::from_fn(|k| p[k] - o[k]);
        let t: f64 = (0..3).map(|k| v[k] * d[k]).sum();
        (0..3).map(|k| (v[k] - t * d[k]).powi(2)).sum::<f64>() < 0.05f64.powi(2)
    };
    let mut index = vec![None; mesh.points.len()];
    let (mut points, mut scalars, mut tets) = (Vec::new(), Vec::new(), Vec::new());
    for t in &mesh.tets {
        if !t.iter().any(|&v| near(mesh.points[v as usize])) {
            continue;
        }
        tets.push(t.map(|v| {
            *index[v as usize].get_or_insert_with(|| {
                points.push(mesh.points[v as usize]);
                scalars.push(mesh.scalars[v as usize]);
                points.len() as u32 - 1
            })
        }));
    }
    let tube = psi_render::mesh::TetMesh::new(points, tets, scalars, "density").unwrap();
    let apart = checks::unmerged(&tube).unwrap();
    let tf = shipped_function();
    let ray = Camera::new(o, std::array::from_fn(|k| o[k] + d[k]), view.up, 10.0).unwrap();
    let render = |m| {
        let scene = Scene::new(m).unwrap();
        psi_render::integrate::render(&scene, &tf, &ray, 1, 1, PsiTable::embedded()).unwrap()
    };
    let ((a, sa), (b, sb)) = (render(&tube), render(&apart));
    assert_eq!((sa.segments, sb.segments), (161, 161));
    let off = a.max_abs_diff(&b).unwrap();
    assert!(
        off <= 1e-5,
        "{:?} merged, {:?} unmerged",
        a.pixels,
        b.pixels
    );
}
