//! AVX-512F backend, 16 lanes. Same steps as [`super::scalar`]. A NaN depth
//! needs no mask here: it travels through the mapping and `exp2` to a NaN Ψ
//! and ζ by the operand order of the clamps (see [`cell`]), while the cell it
//! indexes stays in bounds. The tail of a slice uses masked loads and stores
//! (masked-off lanes never touch memory).

use core::arch::x86_64::*;

use super::{Axis, Scratch, View, BLOCK};
use crate::batch::{LightBatch, SegmentBatch};
use crate::mapping::PowerKind;

const LANES: usize = 16;

/// The lower node of the cell (as a float, exact) and the fraction within
/// it, on one axis, for sanitised depths (x ≥ 0 or NaN).
///
/// t = γ·(n − 1) = (1 − r)(n − 1) with r = z^(−P), z = 1 + x/S (the mapping
/// of [`crate::mapping`]). For P = ½ and ¼, r comes from `vrsqrt14ps`
/// (relative error < 2⁻¹⁴) and one Newton step, and the step's last product
/// is fused into t:
///
/// - P = ½: y ≈ z^(−½), r = y(3 − z·y²)/2 (error 1.5ε², < 2⁻²⁷), so
///   t = (n − 1) − (y(n − 1)/2)·(3 − z·y²).
/// - P = ¼: y = rsqrt(z·rsqrt(z)) ≈ z^(−¼) (error < 1.5·2⁻¹⁴); Newton on
///   y⁻⁴ = z gives r = y(5 − z·y⁴)/4 (error 2.5ε², < 2⁻²⁵), so
///   t = (n − 1) − y·((n − 1)(1.25 − ¼·z·y⁴)).
///
/// Either way r is within a few ulps of the scalar path's r (`sqrt`s and a
/// division), so t is within about (n − 1)·2⁻²² of its t: 1 − r cancels at
/// small γ, in both paths alike. Measured over 10⁶ depths from 1e-5 to 1e3
/// (P = ¼ and ½, n = 64 and 512): at most 3.5·(n − 1)·2⁻²⁴ apart, and from
/// the exact t 1.8–2.4·(n − 1)·2⁻²⁴ here against 2.4–2.5 for the scalar
/// path. On a Ψ table that moves Ψ by
/// far less than the 1e-6 the kernel tests hold; on arbitrary entries by
/// that times the change across a cell (`lookup_slack` in
/// fuzz/src/checks.rs, docs/reliability.md, session 5). For P = 1
/// (Moreland's axis) r = 1/z and t = (1 − r)(n − 1) in the scalar path's
/// order: near γ = 1 a cell of that table spans 0.06 in Ψ, and one ulp of t
/// there (3e-5 at n = 512) would show.
///
/// A NaN x gives node n − 2 and a NaN fraction, so that Ψ comes out NaN with
/// no mask: `vminps`/`vmaxps` return their second operand when either is
/// NaN, so every clamp here takes the value that may be NaN second, except
/// the node's, which takes it first and so stays in bounds.
#[inline(always)]
unsafe fn cell(ax: &Axis, x: __m512) -> (__m512, __m512) {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        let one = _mm512_set1_ps(1.0);
        let last = _mm512_set1_ps(ax.last);
        // z is capped at 2¹⁰⁰ so that z·y⁴ stays finite; γ rounds to 1 long before.
        let z = _mm512_min_ps(
            _mm512_set1_ps(1.267_650_6e30),
            _mm512_fmadd_ps(x, _mm512_set1_ps(ax.inv_scale), one),
        );
        let t = match ax.kind {
            PowerKind::One => _mm512_mul_ps(_mm512_sub_ps(one, _mm512_div_ps(one, z)), last),
            PowerKind::Half => {
                let y = _mm512_rsqrt14_ps(z);
                let h = _mm512_fnmadd_ps(_mm512_mul_ps(z, y), y, _mm512_set1_ps(3.0));
                _mm512_fnmadd_ps(_mm512_mul_ps(y, _mm512_set1_ps(0.5 * ax.last)), h, last)
            }
            _ => {
                let y = _mm512_rsqrt14_ps(_mm512_mul_ps(z, _mm512_rsqrt14_ps(z)));
                let y2 = _mm512_mul_ps(y, y);
                let zy4 = _mm512_mul_ps(_mm512_mul_ps(z, y2), y2);
                // (n − 1)·(1.25 − ¼·z·y⁴), the constants scaled beforehand.
                let h = _mm512_fnmadd_ps(
                    zy4,
                    _mm512_set1_ps(0.25 * ax.last),
                    _mm512_set1_ps(1.25 * ax.last),
                );
                _mm512_fnmadd_ps(y, h, last)
            }
        };
        // t ∈ [0, n − 1] or NaN: r ≥ 0 bounds t above, the max catches an r
        // rounded a hair above 1, and x = 0 lands exactly on node 0 whatever
        // r rounded to (lanes with x = ±0 are zeroed by the mask).
        let t = _mm512_maskz_max_ps(
            _mm512_cmp_ps_mask::<_CMP_NEQ_UQ>(x, _mm512_setzero_ps()),
            _mm512_setzero_ps(),
            t,
        );
        // floor(t), at most n − 2 so that the cell's far corner exists (and
        // n − 2 for a NaN t, the min's second operand).
        let node = _mm512_min_ps(
            _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(t),
            _mm512_set1_ps(ax.last - 1.0),
        );
        (node, _mm512_sub_ps(t, node))
    }
}

/// 2^u for u ≤ 0 (and −∞; NaN gives NaN). u = n + f with n = round(u) and
/// |f| ≤ ½; 2^f from a degree-6 polynomial, a near-minimax fit on [−½, ½]
/// with the constant term pinned to 1 so that 2⁰ = 1 (docs/math.md §6:
/// relative error 2.0e-9, 1.3 ulp evaluated in f32); 2ⁿ applied by
/// `vscalefps`, which also gives the subnormal and zero results that the
/// AVX2 version flushes. Base 2 spares the Cody–Waite reduction of e^x: ζ's
/// argument arrives multiplied by log₂e, whose rounding costs at most
/// |u|·2⁻²⁴ relative, under 5e-8 in ζ.
#[inline(always)]
unsafe fn exp2(u: __m512) -> __m512 {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        // Below −151, 2^u rounds to 0; the clamp keeps −∞ from making
        // f = −∞ + ∞, and lets a NaN through (the second operand).
        let u = _mm512_max_ps(_mm512_set1_ps(-151.0), u);
        let n = _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(u);
        let f = _mm512_sub_ps(u, n); // exact
        let mut p = _mm512_set1_ps(1.535_332_8e-4);
        for c in [
            1.339_886_8e-3,
            9.618_438e-3,
            5.550_332_4e-2,
            2.402_264_8e-1,
            6.931_472e-1,
            1.0,
        ] {
            p = _mm512_fmadd_ps(p, f, _mm512_set1_ps(c));
        }
        _mm512_scalef_ps(p, n)
    }
}

/// Depths as [`cell`] and [`exp2`] take them: negative → 0, NaN kept (it
/// makes Ψ and ζ NaN on its way through, as in the scalar path), ±0 kept
/// (both map to node 0 and ζ = 1).
#[inline(always)]
unsafe fn sanitize(a: __m512, b: __m512) -> (__m512, __m512) {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        // vmaxps returns its second operand when either is NaN or both are zero.
        let zero = _mm512_setzero_ps();
        (_mm512_max_ps(zero, a), _mm512_max_ps(zero, b))
    }
}

fn tail_mask(m: usize) -> __mmask16 {
    ((1u32 << m) - 1) as __mmask16
}

/// First pass for 16 lanes at scratch offset `o`: the cell and fractions of
/// sanitised depths `a`, `b` (a NaN depth gives a NaN fraction).
///
/// # Safety
/// AVX-512F (checked by the dispatcher); `o + 16 ≤ BLOCK`.
#[inline(always)]
unsafe fn locate(view: &View<'_>, a: __m512, b: __m512, s: &mut Scratch, o: usize) {
    // SAFETY: the caller guarantees AVX-512F and o + 16 ≤ BLOCK, so every
    // store below writes inside its 256-element array.
    unsafe {
        let (i, fx) = cell(&view.back, a);
        let (j, fy) = cell(&view.front, b);
        // Cell index j·(width − 1) + i, exact in f32 (below MAX_ENTRIES = 2²⁴),
        // stored as the byte offset of its quad.
        let k = _mm512_cvtps_epi32(_mm512_fmadd_ps(j, _mm512_set1_ps(view.back.last), i));
        _mm512_storeu_si512(s.cell.as_mut_ptr().add(o).cast(), _mm512_slli_epi32::<4>(k));
        _mm512_storeu_ps(s.fx.as_mut_ptr().add(o).cast(), fx);
        _mm512_storeu_ps(s.fy.as_mut_ptr().add(o).cast(), fy);
    }
}

/// Second pass for 16 lanes at scratch offset `o`: the four corners of each
/// lane's cell, one 16-byte load a lane, and the bilinear value.
///
/// # Safety
/// AVX-512F (checked by the dispatcher); `o + 16 ≤ BLOCK`; the lanes were
/// written by [`locate`] for this view.
#[inline(always)]
unsafe fn interpolate(view: &View<'_>, s: &Scratch, o: usize) -> __m512 {
    // SAFETY: as the contract says; the quad loads are in bounds because
    // `cell` makes 0 ≤ i ≤ width − 2 and 0 ≤ j ≤ height − 2, so every index
    // is at most (width − 1)(height − 1) − 1, the last cell of `quads`, and
    // each cell is a [f32; 4], 16 readable bytes.
    unsafe {
        let q = view.quads.as_ptr();
        let c = s.cell.as_ptr().add(o).cast::<u32>();
        let load = |l: usize| _mm_loadu_ps(q.byte_add(*c.add(l) as usize).cast());
        // Z_m holds lanes m, 4 + m, 8 + m, 12 + m (one cell's quad per 128
        // bits: v00, d0 = v10 − v00, v01, d1 = v11 − v01); two rounds of
        // unpacks leave v00, d0, v01, d1 in lane order.
        let z = |m: usize| {
            let v = _mm512_castps128_ps512(load(m));
            let v = _mm512_insertf32x4::<1>(v, load(4 + m));
            let v = _mm512_insertf32x4::<2>(v, load(8 + m));
            _mm512_insertf32x4::<3>(v, load(12 + m))
        };
        let (z0, z1, z2, z3) = (z(0), z(1), z(2), z(3));
        let t0 = _mm512_unpacklo_ps(z0, z1);
        let t1 = _mm512_unpackhi_ps(z0, z1);
        let t2 = _mm512_unpacklo_ps(z2, z3);
        let t3 = _mm512_unpackhi_ps(z2, z3);
        let pd = _mm512_castps_pd;
        let ps = _mm512_castpd_ps;
        let v00 = ps(_mm512_unpacklo_pd(pd(t0), pd(t2)));
        let d0 = ps(_mm512_unpackhi_pd(pd(t0), pd(t2)));
        let v01 = ps(_mm512_unpacklo_pd(pd(t1), pd(t3)));
        let d1 = ps(_mm512_unpackhi_pd(pd(t1), pd(t3)));
        let fx = _mm512_loadu_ps(s.fx.as_ptr().add(o).cast());
        let fy = _mm512_loadu_ps(s.fy.as_ptr().add(o).cast());
        let lo = _mm512_fmadd_ps(fx, d0, v00);
        let hi = _mm512_fmadd_ps(fx, d1, v01);
        _mm512_fmadd_ps(fy, _mm512_sub_ps(hi, lo), lo)
    }
}

/// Load lanes `k..k + 16` of `p`, or only those in `mask` (the rest read as 0).
///
/// # Safety
/// AVX-512F; every lane in `mask` is below `p.len()`.
#[inline(always)]
unsafe fn load(p: &[f32], k: usize, mask: __mmask16) -> __m512 {
    // SAFETY: per the contract; masked-off lanes are never read. Zen 4 runs
    // masked loads and stores far slower than plain ones, so full vectors
    // use plain ones.
    unsafe {
        if mask == 0xffff {
            _mm512_loadu_ps(p.as_ptr().add(k))
        } else {
            _mm512_maskz_loadu_ps(mask, p.as_ptr().add(k))
        }
    }
}

/// Store lanes `k..k + 16` of `p`, or only those in `mask`; contract as [`load`].
#[inline(always)]
unsafe fn store(p: &mut [f32], k: usize, mask: __mmask16, v: __m512) {
    // SAFETY: per the contract; masked-off lanes are never written.
    unsafe {
        if mask == 0xffff {
            _mm512_storeu_ps(p.as_mut_ptr().add(k), v)
        } else {
            _mm512_mask_storeu_ps(p.as_mut_ptr().add(k), mask, v)
        }
    }
}

/// The vectors of the block starting at `start`: (offset in block, mask).
fn vectors(start: usize, n: usize) -> impl Iterator<Item = (usize, __mmask16)> {
    let m = (n - start).min(BLOCK);
    (0..m.div_ceil(LANES)).map(move |v| (v * LANES, tail_mask((m - v * LANES).min(LANES))))
}

/// Ψ for each pair; lengths checked by the caller.
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn psi_batch(view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32]) {
    let n = out.len();
    let mut s = Scratch::new();
    // SAFETY: AVX-512F is enabled; `vectors` yields offsets o < BLOCK with
    // o + 16 ≤ BLOCK (BLOCK is a multiple of 16) and masks covering only
    // lanes start + o + l < n, the common length of the slices.
    unsafe {
        for start in (0..n).step_by(BLOCK) {
            for (o, mask) in vectors(start, n) {
                let (x, y) = sanitize(load(a, start + o, mask), load(b, start + o, mask));
                locate(view, x, y, &mut s, o);
            }
            for (o, mask) in vectors(start, n) {
                store(out, start + o, mask, interpolate(view, &s, o));
            }
        }
    }
}

/// Batches at least this long are streamed: their inputs are prefetched
/// [`AHEAD`] segments ahead and their outputs written with non-temporal
/// stores, which at 8 M segments gave +20–40 % (docs/performance.md). Shorter
/// batches, whose light a renderer reads back at once, leave the caches be.
const STREAMING: usize = 1 << 20;

/// Prefetch distance of streamed batches, in segments (1 KiB a stream).
const AHEAD: usize = 256;

/// Every segment of a batch; lengths checked by the caller.
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn integrate_batch(
    view: &View<'_>,
    seg: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
) {
    let n = seg.len();
    // SAFETY (all three calls): AVX-512F is enabled; lo ≤ hi ≤ n, the
    // common length of the slices (checked by the caller).
    unsafe {
        if n < STREAMING {
            return integrate_range(view, seg, out, 0, n, false);
        }
        // Non-temporal stores need 64-byte alignment: peel the segments
        // before the first color output's next 64-byte boundary.
        let peel = (64 - out.color[0].as_ptr() as usize % 64) % 64 / 4;
        integrate_range(view, seg, out, 0, peel, false);
        integrate_range(view, seg, out, peel, n, true);
        _mm_sfence();
    }
}

/// Segments `lo..hi` of a batch, streamed or not (see [`STREAMING`]).
///
/// # Safety
/// AVX-512F; `lo ≤ hi ≤` the common length of the slices.
#[inline(always)]
unsafe fn integrate_range(
    view: &View<'_>,
    seg: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
    lo: usize,
    hi: usize,
    streamed: bool,
) {
    let mut s = Scratch::new();
    // Which outputs (colors, then ζ) take non-temporal stores: those 64-byte aligned
    // at `lo` (then at every full vector after it, BLOCK being a multiple
    // of 16).
    let nt = [
        &out.color[0],
        &out.color[1],
        &out.color[2],
        &out.transmittance,
    ]
    .map(|c| streamed && (c.as_ptr().wrapping_add(lo) as usize).is_multiple_of(64));
    // SAFETY: AVX-512F is enabled; `vectors(start, hi)` yields offsets o
    // with o + 16 ≤ BLOCK and masks covering only lanes start + o + l < hi,
    // within every slice; prefetches are issued only for k + AHEAD < hi.
    unsafe {
        let h = _mm512_set1_ps(0.5 * core::f32::consts::LOG2_E);
        let neg_h = _mm512_set1_ps(-0.5 * core::f32::consts::LOG2_E);
        let one = _mm512_set1_ps(1.0);
        for start in (lo..hi).step_by(BLOCK) {
            // Pass 1: optical depths, cells, and ζ (NaN where an input is),
            // into the scratch.
            for (o, mask) in vectors(start, hi) {
                let k = start + o;
                if streamed && k + AHEAD < hi {
                    // One line of each input stream, into L2.
                    let inputs = [seg.length, seg.tau_back, seg.tau_front];
                    for p in inputs.iter().chain(&seg.color_back).chain(&seg.color_front) {
                        _mm_prefetch::<_MM_HINT_T1>(p.as_ptr().add(k + AHEAD).cast());
                    }
                }
                let len = load(seg.length, k, mask);
                let (a, b) = sanitize(
                    _mm512_mul_ps(load(seg.tau_back, k, mask), len),
                    _mm512_mul_ps(load(seg.tau_front, k, mask), len),
                );
                locate(view, a, b, &mut s, o);
                // ζ = 2^u, u = −(a/2 + b/2)·log₂e (NaN if a or b is).
                let zeta = exp2(_mm512_fnmadd_ps(h, a, _mm512_mul_ps(neg_h, b)));
                _mm512_storeu_ps(s.zeta.as_mut_ptr().add(o).cast(), zeta);
            }
            // Pass 2: Ψ, clamped into [ζ, 1] (Eq. 1.5 weights stay ≥ 0; the
            // operand order carries a NaN ζ through), and the colors.
            for (o, mask) in vectors(start, hi) {
                let k = start + o;
                let zeta = _mm512_loadu_ps(s.zeta.as_ptr().add(o).cast());
                if nt[3] && mask == 0xffff {
                    _mm512_stream_ps(out.transmittance.as_mut_ptr().add(k), zeta);
                } else {
                    store(out.transmittance, k, mask, zeta);
                }
                let psi = _mm512_min_ps(one, _mm512_max_ps(interpolate(view, &s, o), zeta));
                let wb = _mm512_sub_ps(psi, zeta);
                let wf = _mm512_sub_ps(one, psi);
                for c in 0..3 {
                    let col = _mm512_fmadd_ps(
                        load(seg.color_back[c], k, mask),
                        wb,
                        _mm512_mul_ps(load(seg.color_front[c], k, mask), wf),
                    );
                    if nt[c] && mask == 0xffff {
                        _mm512_stream_ps(out.color[c].as_mut_ptr().add(k), col);
                    } else {
                        store(out.color[c], k, mask, col);
                    }
                }
            }
        }
    }
}
