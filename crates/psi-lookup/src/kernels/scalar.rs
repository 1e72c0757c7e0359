//! The scalar reference kernels: safe, always compiled, and the definition
//! every SIMD backend is tested against.
//!
//! For one lookup (Moreland's table lookup, dissertation §4.3, with our mapping):
//!
//! 1. NaN in either argument gives NaN. Negative and −0 count as 0.
//! 2. Each axis: γ = 1 − (1 + x/S)^(−P) (see [`crate::mapping`]), t = γ·(n − 1),
//!    i = min(⌊t⌋, n − 2), f = t − i. +∞ and huge finite values give γ = 1,
//!    the last node (Ψ = 0 there), so no index leaves the table.
//! 3. Bilinear interpolation of the four stored corners.
//!
//! For a segment: optical depths by [`crate::segment::optical_depths`], ζ by
//! `exp`, then [`crate::segment::light_from`] (Eq. 1.5 with Ψ clamped to [ζ, 1]).

use super::{Axis, View};
use crate::batch::{LightBatch, SegmentBatch};
use crate::segment::{light_from, optical_depths, sanitize};

impl Axis {
    /// Cell index and fraction for a sanitised depth (x ≥ 0 or +∞).
    #[inline]
    pub(crate) fn cell(&self, x: f32) -> (usize, f32) {
        let g = self.mapping.gamma_f32(x);
        let t = (g * self.last).clamp(0.0, self.last);
        // t ∈ [0, n − 1]; the cast saturates and the min keeps i + 1 in range.
        let i = (t as usize).min(self.cells - 1);
        (i, t - i as f32)
    }
}

/// Bilinear Ψ at sanitised depths.
#[inline]
pub(crate) fn lookup(view: &View<'_>, a: f32, b: f32) -> f32 {
    let (i, fx) = view.back.cell(a);
    let (j, fy) = view.front.cell(b);
    let w = view.width;
    let row0 = j * w + i;
    let row1 = row0 + w;
    let v = view.values;
    let (v00, v10, v01, v11) = (v[row0], v[row0 + 1], v[row1], v[row1 + 1]);
    let lo = v00 + fx * (v10 - v00);
    let hi = v01 + fx * (v11 - v01);
    lo + fy * (hi - lo)
}

/// Ψ for one pair of raw depths (steps 1–3).
#[inline]
pub(crate) fn psi_one(view: &View<'_>, tau_back_d: f32, tau_front_d: f32) -> f32 {
    if tau_back_d.is_nan() || tau_front_d.is_nan() {
        return f32::NAN;
    }
    lookup(view, sanitize(tau_back_d), sanitize(tau_front_d))
}

/// Ψ for each pair; the caller has checked the lengths.
pub(crate) fn psi_batch(view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32]) {
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        *o = psi_one(view, x, y);
    }
}

/// One segment's light.
#[inline]
pub(crate) fn integrate_one(
    view: &View<'_>,
    length: f32,
    tau_back: f32,
    tau_front: f32,
    color_back: [f32; 3],
    color_front: [f32; 3],
) -> ([f32; 3], f32) {
    let (a, b) = optical_depths(length, tau_back, tau_front);
    let psi = psi_one(view, a, b);
    let zeta = (-(0.5 * a + 0.5 * b)).exp();
    let light = light_from(psi, zeta, color_back, color_front);
    (light.color, light.transmittance)
}

/// Segments `range` of a batch; the caller has checked the lengths.
pub(crate) fn integrate_range(
    view: &View<'_>,
    s: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
    range: std::ops::Range<usize>,
) {
    for k in range {
        let (color, t) = integrate_one(
            view,
            s.length[k],
            s.tau_back[k],
            s.tau_front[k],
            [s.color_back[0][k], s.color_back[1][k], s.color_back[2][k]],
            [
                s.color_front[0][k],
                s.color_front[1][k],
                s.color_front[2][k],
            ],
        );
        out.color[0][k] = color[0];
        out.color[1][k] = color[1];
        out.color[2][k] = color[2];
        out.transmittance[k] = t;
    }
}

/// Every segment of a batch; the caller has checked the lengths.
pub(crate) fn integrate_batch(view: &View<'_>, s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    integrate_range(view, s, out, 0..s.len());
}
