//! Ray traversal through a tetrahedral mesh.
//!
//! [`Scene`] holds what depends on the mesh alone: face adjacency (face f of
//! a tetrahedron is the one opposite its vertex f), face planes and the
//! linear scalar of every cell. [`Frame`] holds what depends on the camera
//! too: the planes and scalar rewritten relative to the eye, and the
//! boundary faces that face the eye binned into 8×8-pixel screen tiles.
//!
//! A ray starts in the cell holding the eye (if any) or at its nearest
//! entering boundary face, and walks from cell to cell: in a cell entered
//! through face e at parameter t, it leaves through the face f ≠ e with the
//! smallest t_f = k_f / (n_f·d) among the faces it moves toward (n_f·d > 0),
//! into the neighbor across f. The plane of a shared face is computed once
//! from its three points in sorted order, so both cells see bitwise the
//! same t: the walk is exact and crack-free. When the ray leaves through a
//! boundary face it resumes at the next entering boundary face behind that
//! point, so non-convex meshes and meshes with holes render correctly.

use crate::camera::{cross, dot, pow2_floor, pow2_normalized, sub, Camera, V3};
use crate::mesh::TetMesh;
use crate::overlap::{self, Overlap};
use crate::Error;
use std::path::PathBuf;

/// Smallest mesh rendered: its bounding box's longest side (f32's least
/// normal number; psi-render measures lengths in f32).
pub const MIN_MESH_SIZE: f64 = f32::MIN_POSITIVE as f64;
/// Largest mesh rendered: its bounding box's longest side (f32's largest).
pub const MAX_MESH_SIZE: f64 = f32::MAX as f64;

/// Candidate pairs a cell (plus 2²⁰ in all) beyond which [`Scene::new`]
/// does not test the cells for overlaps ([`Scene::overlaps_untested`]).
pub use crate::overlap::MAX_PAIRS_PER_CELL as MAX_OVERLAP_PAIRS_PER_CELL;

/// No neighbor across this face.
pub const NONE: u32 = u32::MAX;
/// Pixel side of the screen tiles.
pub const TILE: usize = 8;

/// Vertices of face f (opposite vertex f), in an order that keeps the
/// orientation consistent is not needed: planes are oriented explicitly.
pub(crate) const FACE_VERTS: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// Mesh-only data for traversal.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The mesh's points in units of [`Scene::unit`].
    pub(crate) mesh_points: Vec<V3>,
    /// A power of two near the mesh's size: the unit of everything here
    /// and in [`Frame`] (points, planes, gradients, the eye, ray parameters).
    pub(crate) unit: f64,
    /// The mesh's size: its bounding box's longest side ([`TetMesh::bounds`]:
    /// of the points its cells use), in mesh units.
    size: f64,
    pub(crate) tets: Vec<[u32; 4]>,
    pub(crate) scalars: Vec<f64>,
    /// Neighbor across face f, or [`NONE`].
    pub(crate) neighbor: Vec<[u32; 4]>,
    /// Which face of the neighbor is the shared one.
    pub(crate) neighbor_face: Vec<[u8; 4]>,
    /// Outward plane of every face: n·x = d.
    pub(crate) planes: Vec<[(V3, f64); 4]>,
    /// Scalar gradient and value at vertex 0.
    pub(crate) gradient: Vec<V3>,
    /// Boundary faces (tet, face).
    pub(crate) boundary: Vec<(u32, u8)>,
    /// Scalar range.
    pub scalar_range: (f64, f64),
    /// The candidate pairs, when there were too many to test for
    /// overlaps.
    overlaps_untested: Option<usize>,
    /// Low and high corners of the points the cells use
    /// ([`TetMesh::bounds`]), in mesh units.
    bounds: (V3, V3),
}

impl Scene {
    /// Build adjacency, planes and gradients. Errors on a non-manifold mesh
    /// (a face shared by more than two cells), a mesh outside the sizes
    /// f32 measures, a fold (two cells on the same side of a face they
    /// share) and two cells that overlap without sharing a face
    /// (`overlap.rs`: a ball 2⁻²⁰ of the mesh's size across fits in both).
    pub fn new(mesh: &TetMesh) -> Result<Scene, Error> {
        let nt = mesh.tets.len();
        // Sort (sorted face key, tet*4+face) to pair faces.
        let mut keys: Vec<([u32; 3], u32)> = Vec::with_capacity(nt * 4);
        for (c, t) in mesh.tets.iter().enumerate() {
            for (f, fv) in FACE_VERTS.iter().enumerate() {
                let mut k = [t[fv[0]], t[fv[1]], t[fv[2]]];
                k.sort_unstable();
                keys.push((k, (c * 4 + f) as u32));
            }
        }
        keys.sort_unstable();
        let mut neighbor = vec![[NONE; 4]; nt];
        let mut neighbor_face = vec![[4u8; 4]; nt];
        let mut boundary = Vec::new();
        let mut i = 0;
        while i < keys.len() {
            let mut j = i + 1;
            while j < keys.len() && keys[j].0 == keys[i].0 {
                j += 1;
            }
            match j - i {
                1 => {
                    let a = keys[i].1;
                    boundary.push((a / 4, (a % 4) as u8));
                }
                2 => {
                    let (a, b) = (keys[i].1, keys[i + 1].1);
                    let (ta, fa, tb, fb) = (
                        (a / 4) as usize,
                        (a % 4) as usize,
                        (b / 4) as usize,
                        (b % 4) as usize,
                    );
                    neighbor[ta][fa] = tb as u32;
                    neighbor_face[ta][fa] = fb as u8;
                    neighbor[tb][fb] = ta as u32;
                    neighbor_face[tb][fb] = fa as u8;
                }
                n => {
                    return Err(Error::Mesh {
                        path: PathBuf::from("<mesh>"),
                        message: format!(
                            "the face with points {:?} is shared by {n} cells (at most 2 may \
                             share a face): the mesh has overlapping or duplicate cells",
                            keys[i].0
                        ),
                    })
                }
            }
            i = j;
        }
        drop(keys);
        // Work in units of the power of two below the mesh's size, where
        // the f32 planes, products and ray parameters fit whatever that
        // size (a cube 1e20 or 1e-20 across had planes of ±∞ or 0 and
        // rendered empty without a word, session 29). Dividing by a power
        // of two is exact, so the walk is bit for bit what it was in
        // mesh units wherever that did not overflow or underflow.
        let (lo, hi) = mesh.bounds();
        let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max);
        if !(MIN_MESH_SIZE..=MAX_MESH_SIZE).contains(&size) {
            return Err(Error::Mesh {
                path: PathBuf::from("<mesh>"),
                message: format!(
                    "the mesh is {size:.3e} across (its bounding box's longest side), outside \
                     the {MIN_MESH_SIZE:.3e} to {MAX_MESH_SIZE:.3e} psi-render renders (the \
                     range of f32, in which it measures lengths): scale its points"
                ),
            });
        }
        let unit = pow2_floor(size);
        let points: Vec<V3> = mesh.points.iter().map(|q| q.map(|x| x / unit)).collect();
        let p = &points;
        let mut planes = Vec::with_capacity(nt);
        let mut gradient = Vec::with_capacity(nt);
        for t in &mesh.tets {
            let mut pl = [([0.0; 3], 0.0); 4];
            for (f, fv) in FACE_VERTS.iter().enumerate() {
                let mut k = [t[fv[0]], t[fv[1]], t[fv[2]]];
                k.sort_unstable();
                let (a, b, c) = (p[k[0] as usize], p[k[1] as usize], p[k[2] as usize]);
                // A normal far from 1 scaled into [1, 2) by a power of two
                // (exact): a cell's planes then fit f32 whatever its size
                // beside the mesh's (down to 1e-150 of it, where its edges'
                // products underflow f64), and t = k/(n·d) is what it was.
                // (Testing first costs less than scaling every normal: the
                // load took 3.2 % more instructions than before, not 5.1 %.)
                let mut n = cross(sub(b, a), sub(c, a));
                let (x, y, z) = (n[0].abs(), n[1].abs(), n[2].abs());
                if !((x > 1e-18 || y > 1e-18 || z > 1e-18) && x < 1e18 && y < 1e18 && z < 1e18) {
                    n = pow2_normalized(n);
                }
                let mut d = dot(n, a);
                // Which side the cell is on, from the opposite vertex's
                // offset from the face (n·(q − a), not n·q − d: for a small
                // cell far from the origin the two products are nearly
                // equal and their difference is rounding).
                let opposite = p[t[f] as usize];
                if dot(n, sub(opposite, a)) > 0.0 {
                    n = [-n[0], -n[1], -n[2]];
                    d = -d;
                }
                pl[f] = (n, d);
            }
            planes.push(pl);
            let q = t.map(|v| p[v as usize]);
            let s = t.map(|v| mesh.scalars[v as usize]);
            let (e1, e2, e3) = (sub(q[1], q[0]), sub(q[2], q[0]), sub(q[3], q[0]));
            let (c23, c31, c12) = (cross(e2, e3), cross(e3, e1), cross(e1, e2));
            let det = dot(e1, c23);
            let (d1, d2, d3) = (s[1] - s[0], s[2] - s[0], s[3] - s[0]);
            let g = [
                (d1 * c23[0] + d2 * c31[0] + d3 * c12[0]) / det,
                (d1 * c23[1] + d2 * c31[1] + d3 * c12[1]) / det,
                (d1 * c23[2] + d2 * c31[2] + d3 * c12[2]) / det,
            ];
            gradient.push(g);
        }
        // A shared face's two planes are one computation, negated for one
        // of the cells: equal, the two cells lie on the same side of their
        // face and overlap beside it (a fold, or duplicate cells). Their
        // walk would be through cells the ray is not in (session 30).
        for (ta, nb) in neighbor.iter().enumerate() {
            for (fa, &tb) in nb.iter().enumerate() {
                let fb = neighbor_face[ta][fa] as usize;
                let n = planes[ta][fa].0;
                // (A normal that underflowed to 0, of cells 1e-150 of the
                // mesh's size beside it, has no side to compare.)
                if tb != NONE && ta < tb as usize && n == planes[tb as usize][fb].0 && n != [0.0; 3]
                {
                    let t = mesh.tets[ta];
                    let mut face = FACE_VERTS[fa].map(|v| t[v]);
                    face.sort_unstable();
                    return Err(Error::Mesh {
                        path: PathBuf::from("<mesh>"),
                        message: format!(
                            "cells {ta} and {tb} lie on the same side of the face with points \
                             {face:?} that they share: the mesh folds over itself (inverted, \
                             overlapping or duplicate cells)"
                        ),
                    });
                }
            }
        }
        // Cells overlapping without a shared face (crate::overlap).
        let cell_bounds = [lo, hi].map(|c| c.map(|x| x / unit));
        let r = overlap::radius(&points, &mesh.tets, cell_bounds);
        let found = overlap::find(&points, &mesh.tets, &boundary, cell_bounds, r);
        let overlaps_untested = match found {
            Overlap::Unchecked { pairs } => Some(pairs),
            _ => None,
        };
        if let Overlap::Cells { a, b, radius } = found {
            return Err(Error::Mesh {
                path: PathBuf::from("<mesh>"),
                message: format!(
                    "cells {a} and {b} overlap (a ball {:.3e} across, {:.1e} of the mesh's \
                     size, fits inside both) though they share no face: the mesh has \
                     overlapping cells",
                    2.0 * radius * unit,
                    2.0 * radius * unit / size
                ),
            });
        }
        Ok(Scene {
            mesh_points: points,
            unit,
            size,
            tets: mesh.tets.clone(),
            scalars: mesh.scalars.clone(),
            neighbor,
            neighbor_face,
            planes,
            gradient,
            boundary,
            scalar_range: mesh.scalar_range(),
            overlaps_untested,
            bounds: (lo, hi),
        })
    }

    /// The mesh's size: its bounding box's longest side, in mesh units
    /// (between [`MIN_MESH_SIZE`] and [`MAX_MESH_SIZE`]).
    pub fn size(&self) -> f64 {
        self.size
    }

    /// Low and high corners of the points the cells use, in mesh units
    /// ([`TetMesh::bounds`], computed once here).
    pub fn bounds(&self) -> (V3, V3) {
        self.bounds
    }

    /// `None` when the cells were tested for overlaps (and none was found:
    /// [`Scene::new`] refuses a mesh with one); else the number of
    /// candidate pairs, over [`MAX_OVERLAP_PAIRS_PER_CELL`] a cell plus
    /// 2²⁰, for which the test was not run (cells fanned around a point).
    pub fn overlaps_untested(&self) -> Option<usize> {
        self.overlaps_untested
    }

    /// Number of tetrahedra.
    pub fn num_tets(&self) -> usize {
        self.tets.len()
    }

    /// Number of boundary faces.
    pub fn num_boundary_faces(&self) -> usize {
        self.boundary.len()
    }

    /// Linear scalar of cell `c` at point x (in units of [`Scene::unit`]).
    pub(crate) fn scalar_at(&self, c: usize, x: V3) -> f64 {
        let v0 = self.tets[c][0] as usize;
        self.scalars[v0] + dot(self.gradient[c], sub(x, self.mesh_points[v0]))
    }
}

/// Per-cell data relative to the eye, f32, laid out for the walk.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(16))]
pub(crate) struct TetF {
    nx: [f32; 4],
    ny: [f32; 4],
    nz: [f32; 4],
    /// k_f = d_f − n_f·eye: the ray o + t·d crosses plane f at t = k_f/(n_f·d).
    k: [f32; 4],
    /// Scalar gradient, and the scalar's linear function at the eye less
    /// the frame's scalar origin.
    g: [f32; 3],
    s_eye: f32,
    /// Neighbor across each face as (cell << 2) | its face index, or [`NONE`].
    nbr: [u32; 4],
}

/// An entering boundary face as the eye sees it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BFace {
    /// Edge planes through the eye: the ray hits iff all three have one sign.
    e: [[f32; 3]; 3],
    tet: u32,
    face: u8,
}

/// A boundary hit along a ray.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Hit {
    pub t: f32,
    pub tet: u32,
    pub face: u8,
}

/// Camera-dependent data for one image.
#[derive(Debug)]
pub struct Frame<'s> {
    /// The camera, its position in units of [`Frame::unit`].
    pub(crate) camera: Camera,
    /// The scene's unit, in which the ray parameters t are measured: a
    /// length is (t₁ − t₀)·unit.
    pub(crate) unit: f32,
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) tets: Vec<TetF>,
    _scene: std::marker::PhantomData<&'s Scene>,
    pub(crate) faces: Vec<BFace>,
    /// CSR: faces binned per screen tile.
    bin_start: Vec<u32>,
    bin_faces: Vec<u32>,
    /// Faces that cross the eye's plane: tested by every ray.
    global_faces: Vec<u32>,
    /// Cell holding the eye, if any.
    pub(crate) eye_cell: Option<u32>,
    pub(crate) tiles_x: usize,
    pub(crate) tiles_y: usize,
    max_steps: usize,
}

/// Least angle between neighboring pixels' rays, in radians: 2^-21, eight
/// steps of an f32 direction near 1. Rays closer than that are not told
/// apart in f32 (their directions and their ray parameters, whose
/// resolution at distance t is t·2^-24 against a pixel's t·angle): a mesh
/// framed by a view 1.26e-4° wide rendered 22/255 off at 128 rows, and at
/// 1.26e-5° (0.29 steps a pixel) empty. Down to five steps a pixel the
/// image stayed within 1/255 (session 29).
pub const MIN_PIXEL_ANGLE: f64 = 1.0 / (1u64 << 21) as f64;

/// Largest image side.
pub const MAX_SIDE: usize = 16384;
/// Most pixels in one image.
pub const MAX_PIXELS: usize = 1 << 26;

impl<'s> Frame<'s> {
    /// Prepare a `width`×`height` image of `scene` seen by `camera`, its
    /// scalars (walked in f32) measured from `scalar_origin`.
    pub fn new(
        scene: &'s Scene,
        camera: &Camera,
        width: usize,
        height: usize,
        scalar_origin: f64,
    ) -> Result<Frame<'s>, Error> {
        if width == 0
            || height == 0
            || width > MAX_SIDE
            || height > MAX_SIDE
            || width * height > MAX_PIXELS
        {
            return Err(Error::Camera(format!(
                "image size {width}x{height} must be at least 1x1, at most {MAX_SIDE} a side and {MAX_PIXELS} pixels"
            )));
        }
        let spacing = 2.0 * camera.tan_half() / height as f64;
        if spacing < MIN_PIXEL_ANGLE {
            let least = 2.0 * (MIN_PIXEL_ANGLE * height as f64 / 2.0).atan().to_degrees();
            return Err(Error::Camera(format!(
                "a {}° view over {height} rows puts pixels {spacing:.2e} radians apart, \
                 closer than the {MIN_PIXEL_ANGLE:.2e} f32 rays resolve: widen --view-angle \
                 to at least {least:.3e}° (and move the camera closer to keep the framing) or \
                 render fewer rows",
                camera.view_angle
            )));
        }
        // The camera in the scene's unit (its directions are unit vectors).
        let o = camera.position.map(|x| x / scene.unit);
        if o.iter().any(|x| !x.is_finite()) {
            return Err(Error::Camera(format!(
                "the camera at {:?} is too far from a mesh {:.3e} across",
                camera.position, scene.size
            )));
        }
        let [lo, hi] = [scene.bounds.0, scene.bounds.1].map(|c| c.map(|x| x / scene.unit));
        let diag = crate::camera::norm(sub(hi, lo));
        let (o, eye_cell) = place_eye(scene, o, diag);
        let camera = &Camera {
            position: o,
            ..*camera
        };
        let tets: Vec<TetF> = scene
            .planes
            .iter()
            .zip(&scene.gradient)
            .enumerate()
            .map(|(c, (pl, g))| {
                let mut t = TetF::default();
                for f in 0..4 {
                    let (n, d) = pl[f];
                    t.nx[f] = n[0] as f32;
                    t.ny[f] = n[1] as f32;
                    t.nz[f] = n[2] as f32;
                    t.k[f] = (d - dot(n, o)) as f32;
                }
                t.g = [g[0] as f32, g[1] as f32, g[2] as f32];
                t.s_eye = (scene.scalar_at(c, o) - scalar_origin) as f32;
                for f in 0..4 {
                    let n = scene.neighbor[c][f];
                    t.nbr[f] = if n == NONE {
                        NONE
                    } else {
                        (n << 2) | u32::from(scene.neighbor_face[c][f])
                    };
                }
                t
            })
            .collect();

        // Entering boundary faces, with watertight edge planes through the eye.
        let tiles_x = width.div_ceil(TILE);
        let tiles_y = height.div_ceil(TILE);
        let mut faces = Vec::new();
        let mut global_faces = Vec::new();
        let mut binned: Vec<(u32, u32)> = Vec::new(); // (tile, face)
        for &(c, f) in &scene.boundary {
            let (n, d) = scene.planes[c as usize][f as usize];
            if d - dot(n, o) >= 0.0 {
                continue; // back-facing: rays only leave through it
            }
            let t = scene.tets[c as usize];
            let mut k = FACE_VERTS[f as usize].map(|v| t[v]);
            k.sort_unstable();
            let pts = k.map(|v| sub(scene.mesh_points[v as usize], o));
            // Each edge plane scaled by its own power of two: the same edge
            // of two faces is the same vector (or its negation) either way,
            // so the test stays watertight, and it fits f32 at any distance.
            let e = [
                cross(pts[0], pts[1]),
                cross(pts[1], pts[2]),
                cross(pts[2], pts[0]),
            ]
            .map(|v| pow2_normalized(v).map(|x| x as f32));
            let id = faces.len() as u32;
            faces.push(BFace { e, tet: c, face: f });
            let world = k.map(|v| scene.mesh_points[v as usize]);
            let near = 1e-9 * diag.max(f64::MIN_POSITIVE);
            let Some((corners, n)) = front_part(camera, world, near, width, height) else {
                continue; // wholly behind the eye
            };
            let proj = &corners[..n];
            if proj
                .iter()
                .any(|p| p.2 <= 0.0 || !p.0.is_finite() || !p.1.is_finite())
            {
                global_faces.push(id);
                continue;
            }
            let x0 = proj.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) - 1.0;
            let x1 = proj.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max) + 1.0;
            let y0 = proj.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) - 1.0;
            let y1 = proj.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max) + 1.0;
            if x1 < 0.0 || y1 < 0.0 || x0 > width as f64 || y0 > height as f64 {
                continue;
            }
            let tx0 = (x0.max(0.0) as usize / TILE).min(tiles_x - 1);
            let tx1 = ((x1.min(width as f64)) as usize / TILE).min(tiles_x - 1);
            let ty0 = (y0.max(0.0) as usize / TILE).min(tiles_y - 1);
            let ty1 = ((y1.min(height as f64)) as usize / TILE).min(tiles_y - 1);
            for ty in ty0..=ty1 {
                for tx in tx0..=tx1 {
                    binned.push(((ty * tiles_x + tx) as u32, id));
                }
            }
        }
        binned.sort_unstable();
        let ntiles = tiles_x * tiles_y;
        let mut bin_start = vec![0u32; ntiles + 1];
        for &(tile, _) in &binned {
            bin_start[tile as usize + 1] += 1;
        }
        for i in 0..ntiles {
            bin_start[i + 1] += bin_start[i];
        }
        let bin_faces = binned.into_iter().map(|(_, f)| f).collect();
        Ok(Frame {
            camera: *camera,
            unit: scene.unit as f32,
            width,
            height,
            tets,
            _scene: std::marker::PhantomData,
            faces,
            bin_start,
            bin_faces,
            global_faces,
            eye_cell,
            tiles_x,
            tiles_y,
            max_steps: 4 * scene.tets.len() + 64,
        })
    }

    /// Image size.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Append the entering boundary hits of ray `dir` in tile `tile`, sorted by t.
    pub(crate) fn boundary_hits(&self, tile: usize, dir: [f32; 3], hits: &mut Vec<Hit>) {
        let start = hits.len();
        let (a, b) = (
            self.bin_start[tile] as usize,
            self.bin_start[tile + 1] as usize,
        );
        for &id in self.bin_faces[a..b].iter().chain(&self.global_faces) {
            let bf = &self.faces[id as usize];
            let w = bf.e.map(|e| e[0] * dir[0] + e[1] * dir[1] + e[2] * dir[2]);
            let inside = (w[0] >= 0.0 && w[1] >= 0.0 && w[2] >= 0.0)
                || (w[0] <= 0.0 && w[1] <= 0.0 && w[2] <= 0.0);
            if !inside {
                continue;
            }
            let tf = &self.tets[bf.tet as usize];
            let f = bf.face as usize;
            let den = tf.nx[f] * dir[0] + tf.ny[f] * dir[1] + tf.nz[f] * dir[2];
            if den >= 0.0 {
                continue;
            }
            let t = tf.k[f] / den;
            if t > 0.0 && t.is_finite() {
                hits.push(Hit {
                    t,
                    tet: bf.tet,
                    face: bf.face,
                });
            }
        }
        // Usually a handful of hits, but as many as the cells a ray crosses
        // in a mesh of disjoint cells: the insertion sort this was took
        // quadratic time in them (4,096 tetrahedra stacked along the view
        // took 3.1 s at 64², 16,384 over 40 s; fuzz/scale.py, session 10).
        // A stable sort keeps the insertion sort's order of equal t (the
        // t are finite and positive, so total_cmp is `<`).
        hits[start..].sort_by(|a, b| a.t.total_cmp(&b.t));
    }

    /// Ray direction of pixel (i, j) as f32.
    pub(crate) fn dir(&self, i: usize, j: usize) -> [f32; 3] {
        let d = self.camera.ray_dir(i, j, self.width, self.height);
        [d[0] as f32, d[1] as f32, d[2] as f32]
    }
}

/// The cell holding the eye (the one whose worst plane margin is best,
/// none if it is farther than 1e-9 of the mesh's diagonal outside every
/// cell), and the eye, moved by up to 1e-6 of the diagonal where it lies
/// within 1e-9 of its cell's boundary. An eye on a vertex or an edge is on
/// the planes of a ring of cells: each ray left cell after cell around it
/// at t = 0 until its step limit, and the blob seen from one of its
/// vertices rendered black but for a corner (2,104 cell segments against
/// 37,873 with the eye 1e-7 away; session 29).
fn place_eye(scene: &Scene, eye: V3, diag: f64) -> (V3, Option<u32>) {
    // A fixed unit direction, off every grid's planes (axis and diagonal).
    const AWAY: V3 = [0.48, 0.6, 0.64];
    let mut o = eye;
    let mut k = 0;
    loop {
        let mut cell = None;
        let mut best = f64::NEG_INFINITY;
        for (c, pl) in scene.planes.iter().enumerate() {
            let margin = pl
                .iter()
                .map(|(n, d)| (d - dot(*n, o)) / dot(*n, *n).sqrt())
                .fold(f64::INFINITY, f64::min);
            if margin > best {
                best = margin;
                cell = Some(c as u32);
            }
        }
        if best < -1e-9 * diag {
            return (o, None);
        }
        if best > 1e-9 * diag || k == 7 {
            return (o, cell);
        }
        let step = 4e-9 * diag * f64::from(1u32 << k);
        o = std::array::from_fn(|i| eye[i] + step * AWAY[i]);
        k += 1;
    }
}

/// A point's pixel x, y and depth, as [`Camera::project`] gives them.
type Projected = (f64, f64, f64);

/// The projections (pixel x, y and depth) of the part of triangle `tri`
/// in front of the plane at depth `2·near` before `camera`: the triangle's
/// own three when it lies wholly there, else the corners of the triangle
/// clipped at that plane (up to four, two of them on it); `None` when no
/// part of it is there. Binning a face by these instead of testing it for
/// every ray (as faces reaching behind the eye had been: 65,536 such cells
/// took 4.19 s at 64², `fuzz/scale.py`, session 10) misses only hits
/// within 2·near (2e-9 of the mesh's diagonal) of the eye's plane, the
/// band faces wholly within it were already culled for.
fn front_part(
    camera: &Camera,
    tri: [V3; 3],
    near: f64,
    width: usize,
    height: usize,
) -> Option<([Projected; 4], usize)> {
    let proj = tri.map(|p| camera.project(p, width, height));
    if proj.iter().all(|p| p.2 > near) {
        return Some(([proj[0], proj[1], proj[2], proj[2]], 3));
    }
    let cut = 2.0 * near;
    // (A triangle cut by a plane keeps at most four corners.)
    let (mut out, mut n) = ([(0.0, 0.0, 0.0); 4], 0);
    let mut push = |p| {
        out[n] = p;
        n += 1;
    };
    for a in 0..3 {
        let b = (a + 1) % 3;
        let (da, db) = (proj[a].2, proj[b].2);
        if da > cut {
            push(proj[a]);
        }
        if (da > cut) != (db > cut) {
            // The edge's crossing of the plane (depth is affine in the
            // point, so the crossing is at this fraction of the edge).
            let s = (da - cut) / (da - db);
            let q: V3 = std::array::from_fn(|i| tri[a][i] + s * (tri[b][i] - tri[a][i]));
            push(camera.project(q, width, height));
        }
    }
    (n > 0).then_some((out, n))
}

/// Where a ray is in its walk.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RayState {
    pub dir: [f32; 3],
    pub tet: u32,
    pub entry_face: u8,
    pub t: f32,
    /// Range of this ray's boundary hits in the caller's hit buffer.
    pub hit_next: u32,
    pub hit_end: u32,
    pub steps: u32,
    pub done: bool,
}

impl Frame<'_> {
    /// Start a ray: in the eye's cell, else at its first boundary hit.
    pub(crate) fn start(
        &self,
        dir: [f32; 3],
        hits: &[Hit],
        hit_begin: u32,
        hit_end: u32,
    ) -> RayState {
        let mut st = RayState {
            dir,
            tet: 0,
            entry_face: 4,
            t: 0.0,
            hit_next: hit_begin,
            hit_end,
            steps: 0,
            done: false,
        };
        if let Some(c) = self.eye_cell {
            st.tet = c;
        } else {
            self.reenter(&mut st, hits, 0.0);
        }
        st
    }

    /// Move to the first boundary hit not yet passed at t ≥ `after` less
    /// four f32 steps, or finish. (The steps: where the ray passes within
    /// rounding of an edge, a cell the ray leaves and the next one's
    /// boundary face can be met in the other order by a step or two of t.
    /// In a mesh whose cells share no points, exactly `after` had skipped
    /// that next cell: 2.7e-3 off at one pixel of Marschner–Lobb 40³,
    /// session 30.) A hit is taken at most once, so a cell is walked again
    /// only for those steps.
    #[inline]
    fn reenter(&self, st: &mut RayState, hits: &[Hit], after: f32) {
        let floor = after - after * (4.0 * f32::EPSILON);
        while st.hit_next < st.hit_end {
            let h = hits[st.hit_next as usize];
            st.hit_next += 1;
            if h.t >= floor {
                st.tet = h.tet;
                st.entry_face = h.face;
                st.t = h.t;
                return;
            }
        }
        st.done = true;
    }

    /// Walk up to `max_cells` cells, calling `emit(t_front, t_back, s_front,
    /// s_back)` for each cell crossed (t_front ≤ t_back).
    #[inline]
    pub(crate) fn advance(
        &self,
        st: &mut RayState,
        hits: &[Hit],
        max_cells: usize,
        mut emit: impl FnMut(f32, f32, f32, f32),
    ) {
        let d = st.dir;
        let mut n = 0;
        while !st.done && n < max_cells {
            n += 1;
            st.steps += 1;
            if st.steps as usize > self.max_steps {
                st.done = true;
                break;
            }
            let tf = &self.tets[st.tet as usize];
            let entry = st.entry_face as usize;
            // Branch-free over the four faces (vectorizes): the exit is the
            // nearest plane the ray moves toward, other than the entry face.
            let den: [f32; 4] =
                std::array::from_fn(|f| tf.nx[f] * d[0] + tf.ny[f] * d[1] + tf.nz[f] * d[2]);
            let tc: [f32; 4] = std::array::from_fn(|f| {
                if den[f] > 0.0 && f != entry {
                    tf.k[f] / den[f]
                } else {
                    f32::INFINITY
                }
            });
            let (mut exit, mut t_exit) = (0usize, tc[0]);
            for f in 1..4 {
                if tc[f] < t_exit {
                    t_exit = tc[f];
                    exit = f;
                }
            }
            if t_exit == f32::INFINITY {
                // Numerically flat cell: treat as leaving the mesh here.
                let t = st.t;
                self.reenter(st, hits, t);
                continue;
            }
            let t_exit = t_exit.max(st.t);
            // Both ends from this cell's own field, not the entry from the
            // cell before: a sliver's gradient is huge, its f32 scalars are
            // off by its rounding of s_eye, and the next cell took its
            // exit's error along the whole next segment (12.9/255 behind a
            // cell 1.2e-7 of its edges thick, found by the clipping
            // oracle, session 30).
            let gd = tf.g[0] * d[0] + tf.g[1] * d[1] + tf.g[2] * d[2];
            let s_exit = tf.s_eye + t_exit * gd;
            if t_exit > st.t {
                emit(st.t, t_exit, tf.s_eye + st.t * gd, s_exit);
            }
            let next = tf.nbr[exit];
            if next == NONE {
                self.reenter(st, hits, t_exit);
            } else {
                st.entry_face = (next & 3) as u8;
                st.tet = next >> 2;
                st.t = t_exit;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Disjoint tetrahedra around the eye's plane z = 10, some of them
    /// reaching behind it, in view of a wide camera among them: two over
    /// the halves of each 64th of the ring between radii 2 and 4.
    fn around_the_eye() -> TetMesh {
        let (mut points, mut tets, mut scalars) = (Vec::new(), Vec::new(), Vec::new());
        let at = |r: f64, a: f64, z: f64| [r * a.cos(), r * a.sin(), z];
        for i in 0..64 {
            let [a, b] = [i, i + 1].map(|k| k as f64 * std::f64::consts::TAU / 64.0);
            let [z, w] = [i, i + 2].map(|k| 8.5 + (k % 5) as f64 * 0.6);
            for q in [
                [
                    at(2.0, a, z),
                    at(4.0, a, z),
                    at(2.0, b, z),
                    at(2.0, a, z + 2.0),
                ],
                [
                    at(4.0, a, w),
                    at(4.0, b, w),
                    at(2.0, b, w),
                    at(4.0, b, w + 2.0),
                ],
            ] {
                let v = points.len() as u32;
                points.extend(q);
                scalars.extend([0.2, 0.4, 0.6, 0.8]);
                tets.push([v, v + 1, v + 2, v + 3]);
            }
        }
        TetMesh::new(points, tets, scalars, "density").unwrap()
    }

    #[test]
    fn faces_reaching_behind_the_eye_are_binned_without_losing_a_hit() {
        let scene = Scene::new(&around_the_eye()).unwrap();
        for (eye, at, angle) in [
            ([0.0, 0.0, 10.0], [0.0, 0.0, 0.0], 150.0),
            ([2.9, 0.3, 10.0], [3.5, 0.5, 0.0], 100.0),
            ([0.5, -0.5, 9.9], [4.0, 1.0, 11.0], 120.0),
        ] {
            let cam = Camera::new(eye, at, [0.0, 1.0, 0.0], angle).unwrap();
            let binned = Frame::new(&scene, &cam, 48, 40, 0.0).unwrap();
            // The same frame with every entering face tested for every ray,
            // as faces reaching behind the eye had been.
            let mut every = Frame::new(&scene, &cam, 48, 40, 0.0).unwrap();
            every.global_faces = (0..every.faces.len() as u32).collect();
            every.bin_faces.clear();
            every.bin_start.iter_mut().for_each(|b| *b = 0);
            assert!(binned.global_faces.len() < every.global_faces.len());
            let (mut hits, mut all) = (0, 0);
            for tile in 0..binned.tiles_x * binned.tiles_y {
                crate::integrate::for_tile_pixels(&binned, tile, |i, j| {
                    let dir = binned.dir(i, j);
                    let (mut a, mut b) = (Vec::new(), Vec::new());
                    binned.boundary_hits(tile, dir, &mut a);
                    every.boundary_hits(tile, dir, &mut b);
                    let key = |h: &Hit| (h.t.to_bits(), h.tet, h.face);
                    assert_eq!(
                        a.iter().map(key).collect::<Vec<_>>(),
                        b.iter().map(key).collect::<Vec<_>>(),
                        "{eye:?}: pixel ({i}, {j})"
                    );
                    hits += a.len();
                    all += 1;
                });
            }
            assert!(hits > all / 4, "{eye:?}: {hits} hits over {all} rays");
        }
    }

    /// Two cells on one face, with their far points `p` and `q`.
    fn on_one_face(p: V3, q: V3) -> Result<Scene, Error> {
        let points = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], p, q];
        let tets = vec![[0, 1, 2, 3], [0, 1, 2, 4]];
        Scene::new(&TetMesh::new(points, tets, vec![0.0; 5], "density").unwrap())
    }

    #[test]
    fn cells_overlapping_without_a_shared_face_are_refused_by_name() {
        // The unit tetrahedron and a copy shifted by `dx`, far from the
        // origin.
        let two = |dx: f64| {
            let q = [
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ];
            let far = |p: V3, dx: f64| [p[0] + 1e6 + dx, p[1], p[2]];
            let points = q.iter().map(|&p| far(p, 0.0));
            let points = points.chain(q.iter().map(|&p| far(p, dx))).collect();
            let tets = vec![[0, 1, 2, 3], [4, 5, 6, 7]];
            Scene::new(&TetMesh::new(points, tets, vec![0.0; 8], "density").unwrap())
        };
        // By a tenth: the message names both cells and the ball.
        let e = two(0.1).unwrap_err().to_string();
        assert!(e.contains("cells 0 and 1 overlap (a ball 3."), "{e}");
        assert!(e.contains("though they share no face"), "{e}");
        // By 1, they touch at a point: a mesh, and tested.
        assert_eq!(two(1.0).unwrap().overlaps_untested(), None);
    }

    #[test]
    fn a_point_no_cell_uses_does_not_set_the_mesh_size() {
        // Two overlapping cells and a point 1.8e19 away that neither uses
        // (finding 117: such a point, from `vtk_mutants`, made every
        // tolerance relative to the size 1e19 times too large; this
        // overlap was judged at 2^-20 of 1.8e19, and passed).
        let q = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mut points: Vec<V3> = q.iter().chain(&q).map(|p| [p[0], p[1], p[2]]).collect();
        points[4][0] += 0.1;
        points.push([1.8e19, 1.0, 2.0]);
        let mesh = TetMesh::new(
            points,
            vec![[0, 1, 2, 3], [4, 5, 6, 7]],
            vec![0.0; 9],
            "density",
        );
        let mesh = mesh.unwrap();
        assert_eq!(mesh.bounds(), ([0.0; 3], [1.0; 3]));
        let e = Scene::new(&mesh).unwrap_err().to_string();
        assert!(e.contains("cells 0 and 1 overlap"), "{e}");
    }

    #[test]
    fn cells_on_the_same_side_of_their_face_are_refused() {
        assert!(on_one_face([0.2, 0.2, 1.0], [0.3, 0.1, -1.0]).is_ok());
        for q in [[0.3, 0.1, 2.0], [0.3, 0.1, 0.5], [0.2, 0.2, 1.0]] {
            let e = on_one_face([0.2, 0.2, 1.0], q).unwrap_err().to_string();
            assert!(
                e.contains("cells 0 and 1 lie on the same side of the face with points [0, 1, 2]")
                    && e.contains("folds over itself"),
                "{e}"
            );
        }
        // Two cells 1e-170 across beside one 1 across: their normals
        // underflow f64 in the mesh's units, and are not compared.
        let s = 1e-170;
        let mut points = vec![[0.0, 0.0, 0.0], [s, 0.0, 0.0], [0.0, s, 0.0]];
        points.extend([[0.2 * s, 0.2 * s, s], [0.3 * s, 0.1 * s, -s]]);
        points.extend([
            [2.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [2.0, 0.0, 1.0],
        ]);
        let tets = vec![[0, 1, 2, 3], [0, 1, 2, 4], [5, 6, 7, 8]];
        let tiny = TetMesh::new(points, tets, vec![0.0; 9], "d").unwrap();
        assert!(Scene::new(&tiny).is_ok());
        // The same cell twice: all four faces shared, each on one side.
        let points = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mesh = TetMesh::new(points, vec![[0, 1, 2, 3], [3, 2, 1, 0]], vec![0.0; 4], "d");
        let e = Scene::new(&mesh.unwrap()).unwrap_err().to_string();
        assert!(e.contains("folds over itself"), "{e}");
    }

    /// A thin cell far from the origin: edges about 1 long at 1e7, the
    /// point over its first face one step of f64 there (2^-29) high, which
    /// `TetMesh::new` accepts (volume 3e-10 of its longest edge cubed).
    /// n·q and n·a, both ~1e7, differ by little more than their rounding:
    /// 24 of these 200 cells had a plane facing in when the side was taken
    /// from n·q − d. Every face's plane must face away from the cell.
    #[test]
    fn planes_face_out_of_thin_cells_far_from_the_origin() {
        const STEP: f64 = 1.0 / (1u64 << 29) as f64;
        let mut wrong = 0;
        for i in 0..200 {
            let o = 1e7 + i as f64 * 0.37;
            let z = 0.3 + (i % 7) as f64 * 0.1;
            let (b, c) = ([1.0, 0.2, z], [0.3, 1.0, 0.5]);
            let n = cross(b, c);
            let len = dot(n, n).sqrt();
            let q: V3 = std::array::from_fn(|k| (b[k] + c[k]) / 3.0 + STEP * n[k] / len);
            let points = vec![
                [o, o, o],
                b.map(|x| o + x),
                c.map(|x| o + x),
                q.map(|x| o + x),
            ];
            let mesh = TetMesh::new(points, vec![[0, 1, 2, 3]], vec![0.0; 4], "d").unwrap();
            let scene = Scene::new(&mesh).unwrap();
            let p = &scene.mesh_points;
            for (f, (n, _)) in scene.planes[0].iter().enumerate() {
                // The cell is [0, 1, 2, 3]: a face's least point comes first.
                let a = p[FACE_VERTS[f][0]];
                if dot(*n, sub(p[f], a)) >= 0.0 {
                    wrong += 1;
                }
            }
        }
        assert_eq!(wrong, 0);
    }
}
