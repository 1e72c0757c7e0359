//! aarch64 NEON backend, 4 lanes. Same steps as [`super::scalar`]; each
//! lane's cell corners come from the table's quads (one 16-byte read a lane). NaN handling and
//! ζ as in [`super::avx2`]. The tail runs through the same code on a
//! zero-padded stack buffer.
//!
//! Tested against the scalar kernel under qemu-aarch64 (`.ci/run` does it
//! when the cross tools are installed); not benchmarked on real hardware.

use core::arch::aarch64::*;

use super::{Axis, View};
use crate::batch::{LightBatch, SegmentBatch};
use crate::mapping::PowerKind;

const LANES: usize = 4;

#[inline]
#[target_feature(enable = "neon")]
fn cell(ax: &Axis, x: float32x4_t) -> (uint32x4_t, float32x4_t) {
    let one = vdupq_n_f32(1.0);
    let z = vfmaq_f32(one, x, vdupq_n_f32(ax.inv_scale));
    let r = match ax.kind {
        PowerKind::One => vdivq_f32(one, z),
        PowerKind::Half => vdivq_f32(one, vsqrtq_f32(z)),
        _ => vdivq_f32(one, vsqrtq_f32(vsqrtq_f32(z))),
    };
    let g = vsubq_f32(one, r);
    let last = vdupq_n_f32(ax.last);
    let t = vminq_f32(vmaxq_f32(vmulq_f32(g, last), vdupq_n_f32(0.0)), last);
    let i = vminq_u32(vcvtq_u32_f32(t), vdupq_n_u32(ax.cells as u32 - 1));
    (i, vsubq_f32(t, vcvtq_f32_u32(i)))
}

#[inline]
#[target_feature(enable = "neon")]
fn lookup(view: &View<'_>, a: float32x4_t, b: float32x4_t) -> float32x4_t {
    unsafe {
        let (i, fx) = cell(&view.back, a);
        let (j, fy) = cell(&view.front, b);
        // Cell index j·(width − 1) + i; 0 ≤ i ≤ width − 2 and 0 ≤ j ≤ height − 2 by
        // construction in `cell`, so it indexes `quads` in bounds (checked anyway).
        let k = vmlaq_u32(i, j, vdupq_n_u32(view.width as u32 - 1));
        let mut idx = [0u32; LANES];
        vst1q_u32(idx.as_mut_ptr(), k);
        let mut corners = [[0f32; 4]; LANES];
        for l in 0..LANES {
            corners[l] = view.quads[idx[l] as usize];
        }
        // Transpose the four quads [v00 d0 v01 d1] into one vector per entry.
        let column = |c: usize| {
            let t = [corners[0][c], corners[1][c], corners[2][c], corners[3][c]];
            vld1q_f32(t.as_ptr())
        };
        let (v00, d0, v01, d1) = (column(0), column(1), column(2), column(3));
        let lo = vfmaq_f32(v00, fx, d0);
        let hi = vfmaq_f32(v01, fx, d1);
        vfmaq_f32(lo, fy, vsubq_f32(hi, lo))
    }
}

#[inline]
#[target_feature(enable = "neon")]
fn exp(x: float32x4_t) -> float32x4_t {
    let min = vdupq_n_f32(-87.336_55);
    let under = vcltq_f32(x, min);
    let x = vmaxq_f32(x, min);
    let n = vrndnq_f32(vmulq_f32(x, vdupq_n_f32(core::f32::consts::LOG2_E)));
    let r = vfmsq_f32(x, n, vdupq_n_f32(0.693_359_375));
    let r = vfmsq_f32(r, n, vdupq_n_f32(-2.121_944_4e-4));
    let mut y = vdupq_n_f32(1.987_569_1e-4);
    for c in [
        1.398_199_9e-3,
        8.333_452e-3,
        4.166_579_6e-2,
        1.666_666_5e-1,
        5.000_000_1e-1,
    ] {
        y = vfmaq_f32(vdupq_n_f32(c), y, r);
    }
    let r2 = vmulq_f32(r, r);
    y = vfmaq_f32(vaddq_f32(r, vdupq_n_f32(1.0)), y, r2);
    let pow2 = vshlq_n_s32::<23>(vaddq_s32(vcvtq_s32_f32(n), vdupq_n_s32(127)));
    let out = vmulq_f32(y, vreinterpretq_f32_s32(pow2));
    vbslq_f32(under, vdupq_n_f32(0.0), out)
}

#[inline]
#[target_feature(enable = "neon")]
fn sanitize(a: float32x4_t, b: float32x4_t) -> (uint32x4_t, float32x4_t, float32x4_t) {
    // x == x is false only for NaN.
    let ok = vandq_u32(vceqq_f32(a, a), vceqq_f32(b, b));
    let nan = vmvnq_u32(ok);
    let zero = vdupq_n_f32(0.0);
    // Replace NaN by 0 explicitly (vmaxq propagates NaN), then clamp below at +0.
    let a = vbslq_f32(nan, zero, a);
    let b = vbslq_f32(nan, zero, b);
    let pos = |x: float32x4_t| vbslq_f32(vcgtq_f32(x, zero), x, zero);
    (nan, pos(a), pos(b))
}

#[inline]
#[target_feature(enable = "neon")]
unsafe fn psi4(view: &View<'_>, a: &[f32; LANES], b: &[f32; LANES], out: &mut [f32; LANES]) {
    unsafe {
        let (nan, x, y) = sanitize(vld1q_f32(a.as_ptr()), vld1q_f32(b.as_ptr()));
        let psi = vbslq_f32(nan, vdupq_n_f32(f32::NAN), lookup(view, x, y));
        vst1q_f32(out.as_mut_ptr(), psi);
    }
}

/// Ψ for each pair; lengths checked by the caller.
#[target_feature(enable = "neon")]
pub(super) unsafe fn psi_batch(view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32]) {
    unsafe {
        let mut k = 0;
        let n = out.len();
        while k < n {
            let m = (n - k).min(LANES);
            let (mut ta, mut tb, mut to) = ([0f32; LANES], [0f32; LANES], [0f32; LANES]);
            ta[..m].copy_from_slice(&a[k..k + m]);
            tb[..m].copy_from_slice(&b[k..k + m]);
            psi4(view, &ta, &tb, &mut to);
            out[k..k + m].copy_from_slice(&to[..m]);
            k += m;
        }
    }
}

/// Every segment of a batch; lengths checked by the caller.
#[target_feature(enable = "neon")]
pub(super) unsafe fn integrate_batch(
    view: &View<'_>,
    s: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
) {
    unsafe {
        let n = s.len();
        let mut k = 0;
        let one = vdupq_n_f32(1.0);
        let half = vdupq_n_f32(0.5);
        let qnan = vdupq_n_f32(f32::NAN);
        while k < n {
            let m = (n - k).min(LANES);
            let load = |src: &[f32]| {
                let mut t = [0f32; LANES];
                t[..m].copy_from_slice(&src[k..k + m]);
                vld1q_f32(t.as_ptr())
            };
            let len = load(s.length);
            let (nan, a, b) = sanitize(
                vmulq_f32(load(s.tau_back), len),
                vmulq_f32(load(s.tau_front), len),
            );
            let psi = lookup(view, a, b);
            let zeta = exp(vnegq_f32(vfmaq_f32(vmulq_f32(half, b), half, a)));
            let psi = vminq_f32(vmaxq_f32(psi, zeta), one);
            let wb = vsubq_f32(psi, zeta);
            let wf = vsubq_f32(one, psi);
            let store = |dst: &mut [f32], v: float32x4_t| {
                let mut t = [0f32; LANES];
                vst1q_f32(t.as_mut_ptr(), vbslq_f32(nan, qnan, v));
                dst[k..k + m].copy_from_slice(&t[..m]);
            };
            for c in 0..3 {
                let col = vfmaq_f32(
                    vmulq_f32(load(s.color_front[c]), wf),
                    load(s.color_back[c]),
                    wb,
                );
                store(out.color[c], col);
            }
            store(out.transmittance, zeta);
            k += m;
        }
    }
}
