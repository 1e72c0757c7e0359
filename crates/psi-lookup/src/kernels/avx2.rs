//! AVX2 + FMA backend, 8 lanes. Same steps as [`super::scalar`]; see there.
//!
//! Lanes that the scalar path would treat specially are handled by masks:
//! NaN inputs are replaced by 0 for the index arithmetic (so every gather
//! index is in range) and the NaN is blended back into the outputs; ζ uses
//! [`exp`], a Cephes-style `expf` (max error about 2 ulp on [−87.3, 0],
//! flushing to 0 below, where the scalar path returns subnormals < 1.2e-38).
//! The tail of a slice (fewer than 8 elements) runs through the same code on
//! a zero-padded stack buffer.

use core::arch::x86_64::*;

use super::{Axis, View};
use crate::batch::{LightBatch, SegmentBatch};
use crate::mapping::PowerKind;

const LANES: usize = 8;

/// The lower node of the cell (as a float, exact) and the fraction within
/// it, on one axis, for sanitised depths (x ≥ 0, no NaN). Exact `sqrt` and
/// division: AVX2's 12-bit `rsqrt` would need two Newton steps.
///
/// # Safety
/// The CPU must have AVX2 and FMA (checked by the dispatcher).
#[inline(always)]
unsafe fn cell(ax: &Axis, x: __m256) -> (__m256, __m256) {
    // SAFETY: the caller guarantees AVX2 and FMA.
    unsafe {
        let one = _mm256_set1_ps(1.0);
        let z = _mm256_fmadd_ps(x, _mm256_set1_ps(ax.inv_scale), one);
        let r = match ax.kind {
            PowerKind::One => _mm256_div_ps(one, z),
            PowerKind::Half => _mm256_div_ps(one, _mm256_sqrt_ps(z)),
            // P = ¼ (General never reaches a SIMD kernel: the dispatcher sends it to scalar).
            _ => _mm256_div_ps(one, _mm256_sqrt_ps(_mm256_sqrt_ps(z))),
        };
        let last = _mm256_set1_ps(ax.last);
        let t = _mm256_min_ps(
            _mm256_max_ps(
                _mm256_mul_ps(_mm256_sub_ps(one, r), last),
                _mm256_setzero_ps(),
            ),
            last,
        );
        // floor(t), at most n − 2 so that the cell's far corner exists.
        let node = _mm256_min_ps(
            _mm256_round_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(t),
            _mm256_set1_ps(ax.last - 1.0),
        );
        (node, _mm256_sub_ps(t, node))
    }
}

/// Bilinear Ψ for sanitised depths, from the table's cell quads.
///
/// # Safety
/// The CPU must have AVX2 and FMA (checked by the dispatcher).
#[inline(always)]
unsafe fn lookup(view: &View<'_>, a: __m256, b: __m256) -> __m256 {
    // SAFETY: the caller guarantees AVX2 and FMA; memory accesses as noted.
    unsafe {
        let (i, fx) = cell(&view.back, a);
        let (j, fy) = cell(&view.front, b);
        // Cell index j·(width − 1) + i, exact in f32 (below MAX_ENTRIES = 2²⁴).
        let k = _mm256_cvtps_epi32(_mm256_fmadd_ps(j, _mm256_set1_ps(view.back.last), i));
        let mut idx = [0u32; LANES];
        _mm256_storeu_si256(idx.as_mut_ptr().cast(), k);
        let q = view.quads.as_ptr();
        // 0 ≤ i ≤ width − 2 and 0 ≤ j ≤ height − 2 by construction in `cell`,
        // so k ≤ (width − 1)(height − 1) − 1, the last cell of `quads`; each
        // cell is a [f32; 4], 16 readable bytes.
        let load = |l: usize| _mm_loadu_ps((*q.add(idx[l] as usize)).as_ptr());
        // Z_m holds lanes m and 4 + m; two rounds of unpacks leave the corners
        // v00, v10, v01, v11 in lane order (see avx512.rs).
        let z = |m: usize| _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(load(m)), load(4 + m));
        let (z0, z1, z2, z3) = (z(0), z(1), z(2), z(3));
        let t0 = _mm256_unpacklo_ps(z0, z1);
        let t1 = _mm256_unpackhi_ps(z0, z1);
        let t2 = _mm256_unpacklo_ps(z2, z3);
        let t3 = _mm256_unpackhi_ps(z2, z3);
        let pd = _mm256_castps_pd;
        let ps = _mm256_castpd_ps;
        let v00 = ps(_mm256_unpacklo_pd(pd(t0), pd(t2)));
        let v10 = ps(_mm256_unpackhi_pd(pd(t0), pd(t2)));
        let v01 = ps(_mm256_unpacklo_pd(pd(t1), pd(t3)));
        let v11 = ps(_mm256_unpackhi_pd(pd(t1), pd(t3)));
        let lo = _mm256_fmadd_ps(fx, _mm256_sub_ps(v10, v00), v00);
        let hi = _mm256_fmadd_ps(fx, _mm256_sub_ps(v11, v01), v01);
        _mm256_fmadd_ps(fy, _mm256_sub_ps(hi, lo), lo)
    }
}

/// e^x for x ≤ 0 (and −∞): Cephes `expf` range reduction and polynomial.
#[inline(always)]
pub(super) unsafe fn exp(x: __m256) -> __m256 {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        let min = _mm256_set1_ps(-87.336_55); // ln(f32::MIN_POSITIVE)
        let under = _mm256_cmp_ps::<_CMP_LT_OQ>(x, min);
        let x = _mm256_max_ps(x, min);
        let n = _mm256_round_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
            _mm256_mul_ps(x, _mm256_set1_ps(core::f32::consts::LOG2_E)),
        );
        let r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693_359_375), x);
        let r = _mm256_fnmadd_ps(n, _mm256_set1_ps(-2.121_944_4e-4), r);
        let mut y = _mm256_set1_ps(1.987_569_1e-4);
        for c in [
            1.398_199_9e-3,
            8.333_452e-3,
            4.166_579_6e-2,
            1.666_666_5e-1,
            5.000_000_1e-1,
        ] {
            y = _mm256_fmadd_ps(y, r, _mm256_set1_ps(c));
        }
        let r2 = _mm256_mul_ps(r, r);
        y = _mm256_fmadd_ps(y, r2, _mm256_add_ps(r, _mm256_set1_ps(1.0)));
        let pow2 = _mm256_slli_epi32::<23>(_mm256_add_epi32(
            _mm256_cvtps_epi32(n),
            _mm256_set1_epi32(127),
        ));
        let out = _mm256_mul_ps(y, _mm256_castsi256_ps(pow2));
        _mm256_andnot_ps(under, out)
    }
}

/// (NaN mask, sanitised a, sanitised b).
#[inline(always)]
unsafe fn sanitize(a: __m256, b: __m256) -> (__m256, __m256, __m256) {
    // SAFETY: only called from the entry points below, whose
    // #[target_feature] the dispatcher checked at run time.
    unsafe {
        let nan = _mm256_cmp_ps::<_CMP_UNORD_Q>(a, b);
        let zero = _mm256_setzero_ps();
        // maxps returns its second operand when the first is NaN: NaN → 0, −0 → +0.
        (nan, _mm256_max_ps(a, zero), _mm256_max_ps(b, zero))
    }
}

#[inline(always)]
unsafe fn psi8(view: &View<'_>, a: *const f32, b: *const f32, out: *mut f32) {
    unsafe {
        let (nan, a, b) = sanitize(_mm256_loadu_ps(a), _mm256_loadu_ps(b));
        let psi = lookup(view, a, b);
        _mm256_storeu_ps(out, _mm256_blendv_ps(psi, _mm256_set1_ps(f32::NAN), nan));
    }
}

/// Ψ for each pair; lengths checked by the caller.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn psi_batch(view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32]) {
    unsafe {
        let n = out.len();
        let full = n - n % LANES;
        let mut k = 0;
        while k < full {
            // SAFETY: k + 8 ≤ n for all three slices (equal lengths).
            psi8(
                view,
                a.as_ptr().add(k),
                b.as_ptr().add(k),
                out.as_mut_ptr().add(k),
            );
            k += LANES;
        }
        if k < n {
            let mut ta = [0f32; LANES];
            let mut tb = [0f32; LANES];
            let mut to = [0f32; LANES];
            ta[..n - k].copy_from_slice(&a[k..]);
            tb[..n - k].copy_from_slice(&b[k..]);
            psi8(view, ta.as_ptr(), tb.as_ptr(), to.as_mut_ptr());
            out[k..].copy_from_slice(&to[..n - k]);
        }
    }
}

/// Pointers to lane `k` of every input and output of a batch.
struct Lanes {
    length: *const f32,
    tau_back: *const f32,
    tau_front: *const f32,
    color_back: [*const f32; 3],
    color_front: [*const f32; 3],
    color: [*mut f32; 3],
    transmittance: *mut f32,
}

#[inline(always)]
unsafe fn segment8(view: &View<'_>, p: &Lanes) {
    unsafe {
        let len = _mm256_loadu_ps(p.length);
        let (nan, a, b) = sanitize(
            _mm256_mul_ps(_mm256_loadu_ps(p.tau_back), len),
            _mm256_mul_ps(_mm256_loadu_ps(p.tau_front), len),
        );
        let psi = lookup(view, a, b);
        let half = _mm256_set1_ps(0.5);
        let zeta = exp(_mm256_sub_ps(
            _mm256_setzero_ps(),
            _mm256_fmadd_ps(half, a, _mm256_mul_ps(half, b)),
        ));
        // Ψ clamped into [ζ, 1] (Eq. 1.5 weights stay ≥ 0).
        let one = _mm256_set1_ps(1.0);
        let psi = _mm256_min_ps(_mm256_max_ps(psi, zeta), one);
        let wb = _mm256_sub_ps(psi, zeta);
        let wf = _mm256_sub_ps(one, psi);
        let qnan = _mm256_set1_ps(f32::NAN);
        for c in 0..3 {
            let cb = _mm256_loadu_ps(p.color_back[c]);
            let cf = _mm256_loadu_ps(p.color_front[c]);
            let col = _mm256_fmadd_ps(cb, wb, _mm256_mul_ps(cf, wf));
            _mm256_storeu_ps(p.color[c], _mm256_blendv_ps(col, qnan, nan));
        }
        _mm256_storeu_ps(p.transmittance, _mm256_blendv_ps(zeta, qnan, nan));
    }
}

/// Every segment of a batch; lengths checked by the caller.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn integrate_batch(
    view: &View<'_>,
    s: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
) {
    unsafe {
        let n = s.len();
        let full = n - n % LANES;
        let mut k = 0;
        while k < full {
            // SAFETY: every slice has length n (checked by the caller) and k + 8 ≤ n.
            let p = Lanes {
                length: s.length.as_ptr().add(k),
                tau_back: s.tau_back.as_ptr().add(k),
                tau_front: s.tau_front.as_ptr().add(k),
                color_back: [0, 1, 2].map(|c| s.color_back[c].as_ptr().add(k)),
                color_front: [0, 1, 2].map(|c| s.color_front[c].as_ptr().add(k)),
                color: [
                    out.color[0].as_mut_ptr().add(k),
                    out.color[1].as_mut_ptr().add(k),
                    out.color[2].as_mut_ptr().add(k),
                ],
                transmittance: out.transmittance.as_mut_ptr().add(k),
            };
            segment8(view, &p);
            k += LANES;
        }
        if k < n {
            let m = n - k;
            let mut inp = [[0f32; LANES]; 9];
            let mut outp = [[0f32; LANES]; 4];
            let srcs: [&[f32]; 9] = [
                s.length,
                s.tau_back,
                s.tau_front,
                s.color_back[0],
                s.color_back[1],
                s.color_back[2],
                s.color_front[0],
                s.color_front[1],
                s.color_front[2],
            ];
            for (dst, src) in inp.iter_mut().zip(srcs) {
                dst[..m].copy_from_slice(&src[k..]);
            }
            let [o0, o1, o2, o3] = &mut outp;
            let p = Lanes {
                length: inp[0].as_ptr(),
                tau_back: inp[1].as_ptr(),
                tau_front: inp[2].as_ptr(),
                color_back: [inp[3].as_ptr(), inp[4].as_ptr(), inp[5].as_ptr()],
                color_front: [inp[6].as_ptr(), inp[7].as_ptr(), inp[8].as_ptr()],
                color: [o0.as_mut_ptr(), o1.as_mut_ptr(), o2.as_mut_ptr()],
                transmittance: o3.as_mut_ptr(),
            };
            segment8(view, &p);
            for (dst, src) in out.color.iter_mut().zip(&outp) {
                dst[k..].copy_from_slice(&src[..m]);
            }
            out.transmittance[k..].copy_from_slice(&outp[3][..m]);
        }
    }
}
