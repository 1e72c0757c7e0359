//! AVX-512F backend, 16 lanes. Same steps as [`super::scalar`]; see there and
//! [`super::avx2`] for the lane-wise handling of NaN and of ζ. The tail of a
//! slice uses masked loads and stores (masked-off lanes never touch memory).

use core::arch::x86_64::*;

use super::{Axis, View};
use crate::batch::{LightBatch, SegmentBatch};
use crate::mapping::PowerKind;

const LANES: usize = 16;

/// z^(−½) to about 1 ulp for 1 ≤ z ≤ 2¹⁰⁰: `vrsqrt14ps` (relative error
/// < 2⁻¹⁴) and one Newton step y·(3 − z·y²)/2, which squares the error to
/// < 2⁻²⁷.
#[inline(always)]
unsafe fn rsqrt(z: __m512) -> __m512 {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        let y = _mm512_rsqrt14_ps(z);
        let h = _mm512_fnmadd_ps(_mm512_mul_ps(z, y), y, _mm512_set1_ps(3.0));
        _mm512_mul_ps(_mm512_mul_ps(y, _mm512_set1_ps(0.5)), h)
    }
}

/// The lower node of the cell (as a float, exact) and the fraction within
/// it, on one axis, for sanitised depths (x ≥ 0, no NaN).
#[inline(always)]
unsafe fn cell(ax: &Axis, x: __m512) -> (__m512, __m512) {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        let one = _mm512_set1_ps(1.0);
        // z is capped at 2¹⁰⁰ so that z·y² stays finite; γ rounds to 1 long before.
        let z = _mm512_min_ps(
            _mm512_fmadd_ps(x, _mm512_set1_ps(ax.inv_scale), one),
            _mm512_set1_ps(1.267_650_6e30),
        );
        let r = match ax.kind {
            PowerKind::One => _mm512_div_ps(one, z),
            PowerKind::Half => rsqrt(z),
            // z^(−¼) = (z·z^(−½))^(−½).
            _ => rsqrt(_mm512_mul_ps(z, rsqrt(z))),
        };
        // x = 0 must land exactly on node 0 (r may round to 1 − 2⁻²⁴).
        let r = _mm512_mask_blend_ps(
            _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(x, _mm512_setzero_ps()),
            r,
            one,
        );
        let last = _mm512_set1_ps(ax.last);
        let t = _mm512_min_ps(
            _mm512_max_ps(
                _mm512_mul_ps(_mm512_sub_ps(one, r), last),
                _mm512_setzero_ps(),
            ),
            last,
        );
        // floor(t), at most n − 2 so that the cell's far corner exists.
        let node = _mm512_min_ps(
            _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(t),
            _mm512_set1_ps(ax.last - 1.0),
        );
        (node, _mm512_sub_ps(t, node))
    }
}

#[inline(always)]
unsafe fn lookup(view: &View<'_>, a: __m512, b: __m512) -> __m512 {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        let (i, fx) = cell(&view.back, a);
        let (j, fy) = cell(&view.front, b);
        // Cell index j·(width − 1) + i, exact in f32 (below MAX_ENTRIES = 2²⁴).
        let k = _mm512_cvtps_epi32(_mm512_fmadd_ps(j, _mm512_set1_ps(view.back.last), i));
        let mut idx = [0u32; LANES];
        // SAFETY: `idx` holds 16 u32, the size of one unaligned 512-bit store.
        _mm512_storeu_si512(idx.as_mut_ptr().cast(), k);
        let q = view.quads.as_ptr();
        let load = |l: usize| -> __m128 {
            // SAFETY: 0 ≤ i ≤ width − 2 and 0 ≤ j ≤ height − 2 by construction in
            // `cell`, so k = j(width − 1) + i ≤ (width − 1)(height − 1) − 1, the
            // last cell of `quads`; each cell is a [f32; 4], 16 readable bytes.
            _mm_loadu_ps((*q.add(idx[l] as usize)).as_ptr())
        };
        // Z_m holds lanes m, 4 + m, 8 + m, 12 + m (one cell's corners per 128 bits);
        // two rounds of unpacks then leave v00, v10, v01, v11 in lane order.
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
        let v10 = ps(_mm512_unpackhi_pd(pd(t0), pd(t2)));
        let v01 = ps(_mm512_unpacklo_pd(pd(t1), pd(t3)));
        let v11 = ps(_mm512_unpackhi_pd(pd(t1), pd(t3)));
        let lo = _mm512_fmadd_ps(fx, _mm512_sub_ps(v10, v00), v00);
        let hi = _mm512_fmadd_ps(fx, _mm512_sub_ps(v11, v01), v01);
        _mm512_fmadd_ps(fy, _mm512_sub_ps(hi, lo), lo)
    }
}

/// e^x for x ≤ 0 (and −∞), as [`super::avx2::exp`].
#[inline(always)]
unsafe fn exp(x: __m512) -> __m512 {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        let min = _mm512_set1_ps(-87.336_55);
        let under = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(x, min);
        let x = _mm512_max_ps(x, min);
        let n = _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
            _mm512_mul_ps(x, _mm512_set1_ps(core::f32::consts::LOG2_E)),
        );
        let r = _mm512_fnmadd_ps(n, _mm512_set1_ps(0.693_359_375), x);
        let r = _mm512_fnmadd_ps(n, _mm512_set1_ps(-2.121_944_4e-4), r);
        let mut y = _mm512_set1_ps(1.987_569_1e-4);
        for c in [
            1.398_199_9e-3,
            8.333_452e-3,
            4.166_579_6e-2,
            1.666_666_5e-1,
            5.000_000_1e-1,
        ] {
            y = _mm512_fmadd_ps(y, r, _mm512_set1_ps(c));
        }
        let r2 = _mm512_mul_ps(r, r);
        y = _mm512_fmadd_ps(y, r2, _mm512_add_ps(r, _mm512_set1_ps(1.0)));
        let pow2 = _mm512_slli_epi32::<23>(_mm512_add_epi32(
            _mm512_cvtps_epi32(n),
            _mm512_set1_epi32(127),
        ));
        let out = _mm512_mul_ps(y, _mm512_castsi512_ps(pow2));
        _mm512_mask_blend_ps(under, out, _mm512_setzero_ps())
    }
}

#[inline(always)]
unsafe fn sanitize(a: __m512, b: __m512) -> (__mmask16, __m512, __m512) {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        let nan = _mm512_cmp_ps_mask::<_CMP_UNORD_Q>(a, b);
        let zero = _mm512_setzero_ps();
        // vmaxps returns its second operand when the first is NaN: NaN → 0, −0 → +0.
        (nan, _mm512_max_ps(a, zero), _mm512_max_ps(b, zero))
    }
}

fn tail_mask(m: usize) -> __mmask16 {
    ((1u32 << m) - 1) as __mmask16
}

/// Load lanes `k..k + 16` of `p` (only those in `mask` when `MASKED`).
///
/// # Safety
/// `k + 16 ≤ p.len()`, or `MASKED` and every lane in `mask` is below `p.len()`.
#[inline(always)]
unsafe fn load<const MASKED: bool>(p: &[f32], k: usize, mask: __mmask16) -> __m512 {
    // SAFETY: per the contract; masked-off lanes are never read. Zen 4 runs
    // masked loads and stores far slower than plain ones, so full chunks
    // use plain ones.
    unsafe {
        if MASKED {
            _mm512_maskz_loadu_ps(mask, p.as_ptr().add(k))
        } else {
            _mm512_loadu_ps(p.as_ptr().add(k))
        }
    }
}

/// Store lanes `k..k + 16` of `p`; contract as [`load`].
#[inline(always)]
unsafe fn store<const MASKED: bool>(p: &mut [f32], k: usize, mask: __mmask16, v: __m512) {
    // SAFETY: per the contract; masked-off lanes are never written.
    unsafe {
        if MASKED {
            _mm512_mask_storeu_ps(p.as_mut_ptr().add(k), mask, v)
        } else {
            _mm512_storeu_ps(p.as_mut_ptr().add(k), v)
        }
    }
}

/// Ψ for lanes `k..k + 16` (or those in `mask`).
#[inline(always)]
unsafe fn psi16<const MASKED: bool>(
    view: &View<'_>,
    a: &[f32],
    b: &[f32],
    out: &mut [f32],
    k: usize,
    mask: __mmask16,
) {
    // SAFETY: forwarded contract of `load`/`store`; the slices have one length.
    unsafe {
        let (nan, x, y) = sanitize(load::<MASKED>(a, k, mask), load::<MASKED>(b, k, mask));
        let psi = _mm512_mask_blend_ps(nan, lookup(view, x, y), _mm512_set1_ps(f32::NAN));
        store::<MASKED>(out, k, mask, psi);
    }
}

/// Ψ for each pair; lengths checked by the caller.
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn psi_batch(view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32]) {
    let n = out.len();
    let full = n - n % LANES;
    let mut k = 0;
    // SAFETY: k + 16 ≤ n in the loop; the tail's mask covers lanes < n only.
    unsafe {
        while k < full {
            psi16::<false>(view, a, b, out, k, 0);
            k += LANES;
        }
        if k < n {
            psi16::<true>(view, a, b, out, k, tail_mask(n - k));
        }
    }
}

/// One chunk of segments, lanes `k..k + 16` (or those in `mask`).
#[inline(always)]
unsafe fn segment16<const MASKED: bool>(
    view: &View<'_>,
    s: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
    k: usize,
    mask: __mmask16,
) {
    // SAFETY: forwarded contract of `load`/`store`; all slices have one length.
    unsafe {
        let len = load::<MASKED>(s.length, k, mask);
        let (nan, a, b) = sanitize(
            _mm512_mul_ps(load::<MASKED>(s.tau_back, k, mask), len),
            _mm512_mul_ps(load::<MASKED>(s.tau_front, k, mask), len),
        );
        let psi = lookup(view, a, b);
        let half = _mm512_set1_ps(0.5);
        let zeta = exp(_mm512_sub_ps(
            _mm512_setzero_ps(),
            _mm512_fmadd_ps(half, a, _mm512_mul_ps(half, b)),
        ));
        // Ψ clamped into [ζ, 1] (Eq. 1.5 weights stay ≥ 0).
        let one = _mm512_set1_ps(1.0);
        let psi = _mm512_min_ps(_mm512_max_ps(psi, zeta), one);
        let wb = _mm512_sub_ps(psi, zeta);
        let wf = _mm512_sub_ps(one, psi);
        let qnan = _mm512_set1_ps(f32::NAN);
        for c in 0..3 {
            let col = _mm512_fmadd_ps(
                load::<MASKED>(s.color_back[c], k, mask),
                wb,
                _mm512_mul_ps(load::<MASKED>(s.color_front[c], k, mask), wf),
            );
            store::<MASKED>(out.color[c], k, mask, _mm512_mask_blend_ps(nan, col, qnan));
        }
        store::<MASKED>(
            out.transmittance,
            k,
            mask,
            _mm512_mask_blend_ps(nan, zeta, qnan),
        );
    }
}

/// Every segment of a batch; lengths checked by the caller.
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn integrate_batch(
    view: &View<'_>,
    s: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
) {
    let n = s.len();
    let full = n - n % LANES;
    let mut k = 0;
    // SAFETY: every slice has length n (checked by the caller); k + 16 ≤ n in
    // the loop; the tail's mask covers lanes < n only.
    unsafe {
        while k < full {
            segment16::<false>(view, s, out, k, 0);
            k += LANES;
        }
        if k < n {
            segment16::<true>(view, s, out, k, tail_mask(n - k));
        }
    }
}
