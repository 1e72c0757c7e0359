//! Test meshes that need nothing downloaded: a cube of N³ voxels, each cut
//! into six tetrahedra (Kuhn/Freudenthal subdivision, conforming across
//! voxels), optionally carved to a non-convex shape, with an analytic
//! scalar at the points.

use crate::camera::V3;
use crate::mesh::TetMesh;
use crate::Error;
use std::f64::consts::PI;

/// Names [`generate`] knows, with a description.
pub const NAMES: &[(&str, &str)] = &[
    (
        "marschner-lobb",
        "the Marschner-Lobb test signal (f_M = 6, alpha = 0.25) on [-1,1]^3, scalar \"density\" in [0,1]",
    ),
    (
        "blob",
        "a smooth lumpy blob: voxels of [-1,1]^3 inside a bumpy sphere (a non-convex, staircase boundary), scalar \"density\"",
    ),
    (
        "torus",
        "a solid torus (R = 0.6, r = 0.3) in [-1,1]^3: rays leave and re-enter it, scalar \"density\"",
    ),
];

/// Largest resolution accepted.
pub const MAX_RESOLUTION: usize = 256;

/// The Marschner–Lobb signal ρ(x, y, z) on [−1, 1]³, in [0, 1].
pub fn marschner_lobb(p: V3) -> f64 {
    let (fm, alpha) = (6.0, 0.25);
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let rho_r = (2.0 * PI * fm * (PI * r / 2.0).cos()).cos();
    (1.0 - (PI * p[2] / 2.0).sin() + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha))
}

fn blob_density(p: V3) -> f64 {
    let bumps = [
        ([0.35, 0.2, 0.1], 0.45),
        ([-0.3, -0.25, 0.2], 0.4),
        ([0.05, 0.1, -0.4], 0.35),
    ];
    bumps
        .iter()
        .map(|(c, w): &(V3, f64)| {
            let d2 = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
            (-d2 / (w * w)).exp()
        })
        .sum::<f64>()
        .min(1.5)
        / 1.5
}

fn blob_inside(p: V3) -> bool {
    let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    let (theta, phi) = (
        p[2].atan2((p[0] * p[0] + p[1] * p[1]).sqrt()),
        p[1].atan2(p[0]),
    );
    r < 0.75 + 0.15 * (3.0 * phi).sin() * (2.0 * theta).cos()
}

fn torus_sdf(p: V3) -> f64 {
    let q = (p[0] * p[0] + p[1] * p[1]).sqrt() - 0.6;
    (q * q + p[2] * p[2]).sqrt() - 0.3
}

/// Build the named mesh with `n` voxels a side.
pub fn generate(name: &str, n: usize) -> Result<TetMesh, Error> {
    if !(1..=MAX_RESOLUTION).contains(&n) {
        return Err(Error::Usage(format!(
            "--resolution {n} must be between 1 and {MAX_RESOLUTION}"
        )));
    }
    type Inside = fn(V3) -> bool;
    let (scalar, inside): (fn(V3) -> f64, Option<Inside>) = match name {
        "marschner-lobb" => (marschner_lobb, None),
        "blob" => (blob_density, Some(blob_inside)),
        "torus" => (
            |p| (-torus_sdf(p) / 0.3).clamp(0.0, 1.0),
            Some(|p| torus_sdf(p) < 0.0),
        ),
        _ => {
            let names: Vec<&str> = NAMES.iter().map(|n| n.0).collect();
            return Err(Error::Usage(format!(
                "unknown mesh \"{name}\"; choose one of: {}",
                names.join(", ")
            )));
        }
    };
    let m = n + 1;
    let coord = |i: usize| -1.0 + 2.0 * i as f64 / n as f64;
    let mut points = Vec::with_capacity(m * m * m);
    for k in 0..m {
        for j in 0..m {
            for i in 0..m {
                points.push([coord(i), coord(j), coord(k)]);
            }
        }
    }
    let id = |i: usize, j: usize, k: usize| ((k * m + j) * m + i) as u32;
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut tets = Vec::with_capacity(n * n * n * 6);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                if let Some(inside) = inside {
                    let c = [
                        coord(i) + 1.0 / n as f64,
                        coord(j) + 1.0 / n as f64,
                        coord(k) + 1.0 / n as f64,
                    ];
                    if !inside(c) {
                        continue;
                    }
                }
                for p in perms {
                    let mut v = [i, j, k];
                    let mut t = [id(i, j, k); 4];
                    for (step, &axis) in p.iter().enumerate() {
                        v[axis] += 1;
                        t[step + 1] = id(v[0], v[1], v[2]);
                    }
                    tets.push(t);
                }
            }
        }
    }
    // Drop unused points (carved shapes) and renumber.
    let mut used = vec![u32::MAX; points.len()];
    let mut kept = Vec::new();
    for t in &mut tets {
        for v in t.iter_mut() {
            if used[*v as usize] == u32::MAX {
                used[*v as usize] = kept.len() as u32;
                kept.push(points[*v as usize]);
            }
            *v = used[*v as usize];
        }
    }
    let scalars = kept.iter().map(|&p| scalar(p)).collect();
    TetMesh::new(kept, tets, scalars, "density")
}

/// The same field on finer cells: every cell `keep(c)` selects is cut into
/// four at its centroid, where the scalar is the mean of its corners, the
/// value of the cell's linear field there. Each new cell replaces one corner
/// by the centroid, so it keeps the original's orientation; the boundary is
/// unchanged. Rendering the result gives the same image as the original (the
/// segment formula is exact for linear profiles; only the traversal and the
/// number of pieces composited differ): `tests/split.rs` and the fuzz
/// targets' split oracle hold psi-render to that.
///
/// Refused, as [`TetMesh::new`] refuses, when the result exceeds the mesh
/// limits or a new cell is degenerate (cutting a near-flat cell can give a
/// flat one).
pub fn split_at_centroids(mesh: &TetMesh, keep: impl Fn(usize) -> bool) -> Result<TetMesh, Error> {
    let mut points = mesh.points.clone();
    let mut scalars = mesh.scalars.clone();
    let mut tets = Vec::new();
    for (c, t) in mesh.tets.iter().enumerate() {
        if !keep(c) {
            tets.push(*t);
            continue;
        }
        // Past u32, TetMesh::new refuses the count before any index is used.
        let m = u32::try_from(points.len()).unwrap_or(u32::MAX);
        let centroid: V3 = std::array::from_fn(|k| {
            t.iter()
                .map(|&v| 0.25 * mesh.points[v as usize][k])
                .sum::<f64>()
        });
        points.push(centroid);
        scalars.push(
            t.iter()
                .map(|&v| 0.25 * mesh.scalars[v as usize])
                .sum::<f64>(),
        );
        for k in 0..4 {
            let mut u = *t;
            u[k] = m;
            tets.push(u);
        }
        if points.len() > crate::mesh::MAX_POINTS || tets.len() > crate::mesh::MAX_CELLS {
            break;
        }
    }
    TetMesh::new(points, tets, scalars, &mesh.scalar_name)
}
