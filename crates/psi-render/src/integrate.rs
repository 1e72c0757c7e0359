//! Rendering with partial pre-integration.
//!
//! Rays are processed in 8×8-pixel tiles, in parallel over tiles (rayon).
//! Per tile, in rounds: every live ray walks up to [`CELLS_PER_ROUND`]
//! cells; each cell segment is split where the scalar crosses a transfer
//! function control point, so that τ and C are linear along every piece;
//! the pieces of all the tile's rays go into one structure-of-arrays batch,
//! integrated by one [`PsiTable::integrate_batch`] call; each ray composites
//! its pieces front to back and stops once its transmittance is below
//! [`OPAQUE`].

use crate::camera::Camera;
use crate::tf::TransferFunction;
use crate::traverse::{Frame, Hit, RayState, Scene, TILE};
use crate::Error;
use psi_lookup::{PsiTable, Segment, SegmentArrays};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Cells a ray walks per round before its pieces are integrated.
pub const CELLS_PER_ROUND: usize = 64;
/// A ray whose transmittance falls below this stops (its remaining
/// contribution is below 1e-4 of full scale, far under one 8-bit step).
pub const OPAQUE: f32 = 1e-4;

/// A linear-RGB image, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major pixels.
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    /// Largest per-channel difference from another image of the same size.
    pub fn max_abs_diff(&self, other: &Image) -> Option<f32> {
        if self.width != other.width || self.height != other.height {
            return None;
        }
        Some(
            self.pixels
                .iter()
                .zip(&other.pixels)
                .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
                .fold(0.0, f32::max),
        )
    }
}

/// What a render did and how long it took.
#[derive(Debug, Clone, Default)]
pub struct RenderStats {
    /// Rays cast (pixels).
    pub rays: u64,
    /// Tetrahedra in the mesh.
    pub tets: u64,
    /// Cell segments: (ray, cell) crossings.
    pub cells_crossed: u64,
    /// Pieces integrated after splitting at control points (τ > 0 only).
    pub segments: u64,
    /// Wall-clock time of the frame (frame setup included).
    pub wall: Duration,
    /// Time of the per-camera setup (planes, boundary bins, eye cell).
    pub setup: Duration,
    /// Thread-seconds spent walking cells and splitting (incl. boundary hits).
    pub traversal_secs: f64,
    /// Thread-seconds spent in integrate_batch and compositing.
    pub integration_secs: f64,
    /// Worker threads.
    pub threads: usize,
}

impl RenderStats {
    /// Rays per second of wall time.
    pub fn rays_per_sec(&self) -> f64 {
        self.rays as f64 / self.wall.as_secs_f64()
    }
    /// Mesh tetrahedra rendered per second (tets × frames/s), as Moreland counts.
    pub fn tets_per_sec(&self) -> f64 {
        self.tets as f64 / self.wall.as_secs_f64()
    }
}

/// Structure-of-arrays pieces and their light, in psi-lookup's
/// [`SegmentArrays`] (the layout its kernels run fastest on).
#[derive(Debug, Default)]
pub(crate) struct SegBuf {
    arrays: SegmentArrays,
}

impl SegBuf {
    fn clear(&mut self) {
        self.arrays.clear();
    }

    #[inline]
    fn n(&self) -> usize {
        self.arrays.len()
    }

    #[inline]
    fn push(&mut self, length: f32, back: [f32; 4], front: [f32; 4]) {
        if length.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
            || (back[0] <= 0.0 && front[0] <= 0.0)
        {
            return;
        }
        self.arrays.push(&Segment {
            length,
            tau_back: back[0],
            tau_front: front[0],
            color_back: [back[1], back[2], back[3]],
            color_front: [front[1], front[2], front[3]],
        });
    }

    /// Push the cell segment [t0, t1] (t0 nearer the eye; a Δt of ray
    /// parameter is a length of Δt·`unit`, in the units of `tf`'s
    /// attenuation) whose scalar runs linearly from s0 to s1, split at the
    /// control points it crosses.
    #[inline]
    pub(crate) fn push_split(
        &mut self,
        tf: &TransferFunction,
        unit: f32,
        [t0, t1]: [f32; 2],
        [s0, s1]: [f32; 2],
    ) {
        // (A length past f32::MAX saturates there rather than reach ∞,
        // whose product with a τ of 0 is NaN.)
        let length = |dt: f32| (dt * unit).min(f32::MAX);
        let r0 = tf.rank(s0);
        let r1 = tf.rank(s1);
        let v0 = tf.eval_ranked(s0, r0);
        if r0 == r1 {
            let v1 = tf.eval_ranked(s1, r1);
            self.push(length(t1 - t0), v1, v0);
            return;
        }
        let inv = (t1 - t0) / (s1 - s0);
        let mut ta = t0;
        let mut va = v0;
        let mut cross = |k: usize, this: &mut SegBuf| {
            // max/min, not clamp: with t0 and t1 near ±f32::MAX, inv is ∞
            // and tk may be ∞·0 = NaN, which max drops (clamp panicked;
            // found by fuzzing, regression vtk/huge-point-clamp-nan-e02b3cc5.vtk).
            let tk = (t0 + (tf.x[k] - s0) * inv).max(ta).min(t1);
            let vk = tf.v[k];
            this.push(length(tk - ta), vk, va);
            ta = tk;
            va = vk;
        };
        if r1 > r0 {
            for k in r0..r1 {
                cross(k, self);
            }
        } else {
            for k in (r1..r0).rev() {
                cross(k, self);
            }
        }
        let v1 = tf.eval_ranked(s1, r1);
        self.push(length(t1 - ta), v1, va);
    }

    fn integrate(&mut self, table: &PsiTable) {
        self.arrays.integrate(table);
    }
}

#[derive(Debug)]
struct TileRay {
    st: RayState,
    color: [f32; 3],
    trans: f32,
    seg_a: u32,
    seg_b: u32,
}

#[derive(Debug, Default)]
struct Scratch {
    hits: Vec<Hit>,
    rays: Vec<TileRay>,
    seg: SegBuf,
}

#[derive(Debug, Default, Clone, Copy)]
struct TileStats {
    cells: u64,
    segments: u64,
    traversal: Duration,
    integration: Duration,
}

/// Render `scene` with partial pre-integration on the current rayon pool.
pub fn render(
    scene: &Scene,
    tf: &TransferFunction,
    camera: &Camera,
    width: usize,
    height: usize,
    table: &PsiTable,
) -> Result<(Image, RenderStats), Error> {
    render_cancellable(
        scene,
        tf,
        camera,
        width,
        height,
        table,
        &AtomicBool::new(false),
    )
}

/// [`render`], stopping with [`Error::Cancelled`] soon after `cancel` is set
/// (it is polled before every tile and every round of a tile): the Ctrl-C
/// handler of the `psi-render` command sets it.
pub fn render_cancellable(
    scene: &Scene,
    tf: &TransferFunction,
    camera: &Camera,
    width: usize,
    height: usize,
    table: &PsiTable,
    cancel: &AtomicBool,
) -> Result<(Image, RenderStats), Error> {
    let start = Instant::now();
    let rendered = tf.for_rendering();
    let tf = &*rendered.tf;
    let frame = Frame::new(scene, camera, width, height, rendered.scalar_origin)?;
    // A piece's Δt times this is its length in units of the attenuation's
    // unit (saturating: the optical depth is then past opaque anyway).
    let length_unit =
        (f64::from(frame.unit) * rendered.attenuation_unit).min(f64::from(f32::MAX)) as f32;
    let setup = start.elapsed();
    let ntiles = frame.tiles_x * frame.tiles_y;
    type TileResult = Result<(Vec<[f32; 3]>, TileStats), Error>;
    let tiles: Vec<TileResult> = (0..ntiles)
        .into_par_iter()
        .map_init(Scratch::default, |sc, tile| {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            render_tile(&frame, tf, length_unit, table, tile, sc, cancel)
        })
        .collect();
    let mut image = Image {
        width,
        height,
        pixels: vec![[0.0; 3]; width * height],
    };
    let mut stats = RenderStats {
        rays: (width * height) as u64,
        tets: scene.num_tets() as u64,
        threads: rayon::current_num_threads(),
        setup,
        ..RenderStats::default()
    };
    for (tile, r) in tiles.into_iter().enumerate() {
        let (px, ts) = r?;
        stats.cells_crossed += ts.cells;
        stats.segments += ts.segments;
        stats.traversal_secs += ts.traversal.as_secs_f64();
        stats.integration_secs += ts.integration.as_secs_f64();
        let mut k = 0;
        for_tile_pixels(&frame, tile, |i, j| {
            image.pixels[j * width + i] = px[k];
            k += 1;
        });
    }
    stats.wall = start.elapsed();
    Ok((image, stats))
}

pub(crate) fn for_tile_pixels(frame: &Frame<'_>, tile: usize, mut f: impl FnMut(usize, usize)) {
    let (tx, ty) = (tile % frame.tiles_x, tile / frame.tiles_x);
    for j in ty * TILE..((ty + 1) * TILE).min(frame.height) {
        for i in tx * TILE..((tx + 1) * TILE).min(frame.width) {
            f(i, j);
        }
    }
}

fn render_tile(
    frame: &Frame<'_>,
    tf: &TransferFunction,
    length_unit: f32,
    table: &PsiTable,
    tile: usize,
    sc: &mut Scratch,
    cancel: &AtomicBool,
) -> Result<(Vec<[f32; 3]>, TileStats), Error> {
    let mut stats = TileStats::default();
    let t_start = Instant::now();
    sc.hits.clear();
    sc.rays.clear();
    let Scratch { hits, rays, seg } = sc;
    for_tile_pixels(frame, tile, |i, j| {
        let dir = frame.dir(i, j);
        let a = hits.len() as u32;
        frame.boundary_hits(tile, dir, hits);
        let b = hits.len() as u32;
        let st = frame.start(dir, hits, a, b);
        rays.push(TileRay {
            st,
            color: [0.0; 3],
            trans: 1.0,
            seg_a: 0,
            seg_b: 0,
        });
    });
    let mut t_mark = t_start;
    loop {
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        seg.clear();
        let mut live = false;
        for r in rays.iter_mut() {
            r.seg_a = seg.n() as u32;
            if !r.st.done {
                let mut cells = 0u64;
                frame.advance(&mut r.st, hits, CELLS_PER_ROUND, |t0, t1, s0, s1| {
                    cells += 1;
                    seg.push_split(tf, length_unit, [t0, t1], [s0, s1]);
                });
                stats.cells += cells;
            }
            r.seg_b = seg.n() as u32;
        }
        let t_walked = Instant::now();
        stats.traversal += t_walked - t_mark;
        stats.segments += seg.n() as u64;
        if seg.n() > 0 {
            seg.integrate(table);
        }
        let ([c0, c1, c2], z) = (seg.arrays.colors(), seg.arrays.transmittance());
        for r in rays.iter_mut() {
            for k in r.seg_a as usize..r.seg_b as usize {
                let tr = r.trans;
                r.color[0] += tr * c0[k];
                r.color[1] += tr * c1[k];
                r.color[2] += tr * c2[k];
                r.trans = tr * z[k];
            }
            if r.trans < OPAQUE {
                r.st.done = true;
            }
            live |= !r.st.done;
        }
        t_mark = Instant::now();
        stats.integration += t_mark - t_walked;
        if !live {
            break;
        }
    }
    Ok((rays.iter().map(|r| r.color).collect(), stats))
}

#[cfg(test)]
mod tests {
    use super::SegBuf;
    use crate::tf::{ControlPoint, TransferFunction};

    /// Found by fuzzing (target `vtk`, a point near f32::MAX): a cell
    /// segment from t0 = −3e38 to t1 = 3.2e38 crossing a control point made
    /// inv = (t1 − t0)/(s1 − s0) infinite and the crossing ∞·0 = NaN, and
    /// `clamp` with a NaN bound panicked. The pieces are now in order, of
    /// non-negative length, and none NaN.
    #[test]
    fn segments_spanning_most_of_f32_split_without_panicking() {
        let point = |scalar, attenuation| ControlPoint {
            scalar,
            color: [1.0, 0.5, 0.25],
            attenuation,
        };
        let tf =
            TransferFunction::new(vec![point(0.0, 1.0), point(1.0, 2.0), point(2.0, 0.5)]).unwrap();
        for (t0, t1, s0, s1) in [
            (-3e38, 3.2e38, 1.0, 0.0),
            (-3e38, 3.2e38, 0.5, 1.5),
            (-3e38, 3.2e38, -0.5, 2.5),
            (0.0, f32::MAX, 1.0, 2.0),
            (1.0, 2.0, 0.0, 2.0),
        ] {
            let mut seg = SegBuf::default();
            seg.push_split(&tf, 1.0, [t0, t1], [s0, s1]);
            assert!(seg.n() >= 1, "{t0} {t1} {s0} {s1}");
            for k in 0..seg.n() {
                let s = seg.arrays.segment(k).unwrap();
                assert!(s.length > 0.0, "{t0} {t1} {s0} {s1}: piece {k} is {s:?}");
            }
        }
    }
}
