//! Brute-force reference: ray marching without Ψ.
//!
//! The same rays and the same cell walk and linear interpolation as
//! [`crate::integrate`], but no splitting and no pre-integration: every cell
//! segment of length D is cut into ⌈D·S⌉ equal steps (S samples per unit
//! length); each step takes τ and C from the transfer function at its
//! midpoint's scalar and is integrated exactly for those constants
//! (emission–absorption, dI/ds = τ(C − I) toward the eye):
//! I += T·C·(1 − e^{−τh}), T ·= e^{−τh}. It converges to the exact
//! integral as O(1/S²), which the tests check.

use crate::camera::Camera;
use crate::integrate::{for_tile_pixels, Image, RenderStats};
use crate::tf::TransferFunction;
use crate::traverse::{Frame, Scene};
use crate::Error;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Largest sample rate accepted.
pub const MAX_SAMPLES: f64 = 1e7;
/// Most samples across the mesh (the rate times its longest side): a ray
/// takes at most √3 times this plus one per cell it crosses. A mesh 1e20
/// across at one sample per unit length would have taken 1e20 a ray.
pub const MAX_SAMPLES_ACROSS: f64 = 1e8;

/// Render by ray marching at `samples` per unit length.
pub fn render(
    scene: &Scene,
    tf: &TransferFunction,
    camera: &Camera,
    width: usize,
    height: usize,
    samples: f64,
) -> Result<(Image, RenderStats), Error> {
    render_cancellable(
        scene,
        tf,
        camera,
        width,
        height,
        samples,
        &AtomicBool::new(false),
    )
}

/// [`render`], stopping with [`Error::Cancelled`] soon after `cancel` is set
/// (polled before every pixel).
pub fn render_cancellable(
    scene: &Scene,
    tf: &TransferFunction,
    camera: &Camera,
    width: usize,
    height: usize,
    samples: f64,
    cancel: &AtomicBool,
) -> Result<(Image, RenderStats), Error> {
    if !(samples.is_finite() && samples > 0.0 && samples <= MAX_SAMPLES) {
        return Err(Error::Usage(format!(
            "--reference {samples}: the sample rate must be a number in (0, {MAX_SAMPLES}]"
        )));
    }
    if samples * scene.size() > MAX_SAMPLES_ACROSS {
        return Err(Error::Usage(format!(
            "--reference {samples} over a mesh {:.3e} across is {:.3e} samples across it, \
             more than the {MAX_SAMPLES_ACROSS:e} a ray may take: lower the rate",
            scene.size(),
            samples * scene.size()
        )));
    }
    let start = Instant::now();
    let rendered = tf.for_rendering();
    let (tf, tau_unit) = (&*rendered.tf, rendered.attenuation_unit);
    let frame = Frame::new(scene, camera, width, height, rendered.scalar_origin)?;
    let unit = f64::from(frame.unit);
    let setup = start.elapsed();
    let ntiles = frame.tiles_x * frame.tiles_y;
    let tiles: Vec<(Vec<[f32; 3]>, u64)> = (0..ntiles)
        .into_par_iter()
        .map_init(Vec::new, |hits, tile| {
            let mut out = Vec::new();
            let mut cells = 0u64;
            for_tile_pixels(&frame, tile, |i, j| {
                if cancel.load(Ordering::Relaxed) {
                    out.push([0.0; 3]);
                    return;
                }
                hits.clear();
                let dir = frame.dir(i, j);
                frame.boundary_hits(tile, dir, hits);
                let mut st = frame.start(dir, hits, 0, hits.len() as u32);
                let mut color = [0.0f64; 3];
                let mut trans = 1.0f64;
                frame.advance(&mut st, hits, usize::MAX, |t0, t1, s0, s1| {
                    if cancel.load(Ordering::Relaxed) {
                        return; // (a ray may take 1e8 samples: stop within it)
                    }
                    cells += 1;
                    let d = f64::from(t1 - t0) * unit;
                    let n = (d * samples).ceil().max(1.0);
                    let h = d / n;
                    let (s0, ds) = (f64::from(s0), f64::from(s1) - f64::from(s0));
                    for k in 0..n as u64 {
                        let s = s0 + ds * ((k as f64 + 0.5) / n);
                        let v = tf.eval(s as f32);
                        let a = (-f64::from(v[0]) * tau_unit * h).exp();
                        let w = trans * (1.0 - a);
                        color[0] += w * f64::from(v[1]);
                        color[1] += w * f64::from(v[2]);
                        color[2] += w * f64::from(v[3]);
                        trans *= a;
                    }
                });
                out.push(color.map(|c| c as f32));
            });
            (out, cells)
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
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
    for (tile, (px, cells)) in tiles.into_iter().enumerate() {
        stats.cells_crossed += cells;
        let mut k = 0;
        for_tile_pixels(&frame, tile, |i, j| {
            image.pixels[j * width + i] = px[k];
            k += 1;
        });
    }
    stats.wall = start.elapsed();
    stats.traversal_secs = f64::NAN;
    stats.integration_secs = f64::NAN;
    Ok((image, stats))
}
