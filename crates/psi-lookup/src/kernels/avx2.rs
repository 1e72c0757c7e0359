//! AVX2 + FMA backend, 8 lanes. Same steps as [`super::scalar`]; see there.
//!
//! Like `avx512.rs`, each block of 256 segments is done in two passes: the
//! cells and fractions (and ζ) first, into a small scratch in L1, then the
//! corner loads — one 16-byte load of the cell's quad a lane, no gathers —
//! and Eq. 1.5. NaN inputs are replaced by 0 for the index arithmetic (so
//! every load is in range) and come back as a NaN fraction and a NaN ζ,
//! which carry into every output. ζ uses [`exp`], a Cephes-style `expf`
//! (about 2 ulp on [−87.3, 0], flushing to 0 below, where the scalar path
//! returns subnormals < 1.2e-38). The tail of a slice (fewer than 8
//! elements) runs through the same code on a zero-padded stack buffer.

use core::arch::x86_64::*;

use super::{Axis, Scratch, View, BLOCK};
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

/// First pass for 8 lanes at scratch offset `o`.
///
/// # Safety
/// AVX2 and FMA (checked by the dispatcher); `o + 8 ≤ BLOCK`.
#[inline(always)]
unsafe fn locate(view: &View<'_>, a: __m256, b: __m256, nan: __m256, s: &mut Scratch, o: usize) {
    // SAFETY: the caller guarantees the features and o + 8 ≤ BLOCK.
    unsafe {
        let (i, fx) = cell(&view.back, a);
        let (j, fy) = cell(&view.front, b);
        // Cell index j·(width − 1) + i, exact in f32 (below MAX_ENTRIES = 2²⁴),
        // stored as the byte offset of its quad.
        let k = _mm256_cvtps_epi32(_mm256_fmadd_ps(j, _mm256_set1_ps(view.back.last), i));
        _mm256_storeu_si256(s.cell.as_mut_ptr().add(o).cast(), _mm256_slli_epi32::<4>(k));
        let fx = _mm256_blendv_ps(fx, _mm256_set1_ps(f32::NAN), nan);
        _mm256_storeu_ps(s.fx.as_mut_ptr().add(o).cast(), fx);
        _mm256_storeu_ps(s.fy.as_mut_ptr().add(o).cast(), fy);
    }
}

/// Second pass for 8 lanes at scratch offset `o`: corners and bilinear value.
///
/// # Safety
/// AVX2 and FMA; `o + 8 ≤ BLOCK`; the lanes were written by [`locate`].
#[inline(always)]
unsafe fn interpolate(view: &View<'_>, s: &Scratch, o: usize) -> __m256 {
    // SAFETY: as the contract says; `cell` makes 0 ≤ i ≤ width − 2 and
    // 0 ≤ j ≤ height − 2, so every index is at most (width − 1)(height − 1) − 1,
    // the last cell of `quads`; each cell is a [f32; 4], 16 readable bytes.
    unsafe {
        let q = view.quads.as_ptr();
        let c = s.cell.as_ptr().add(o).cast::<u32>();
        let load = |l: usize| _mm_loadu_ps(q.byte_add(*c.add(l) as usize).cast());
        // Z_m holds lanes m and 4 + m; two rounds of unpacks leave v00, d0,
        // v01, d1 in lane order (see avx512.rs).
        let z = |m: usize| _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(load(m)), load(4 + m));
        let (z0, z1, z2, z3) = (z(0), z(1), z(2), z(3));
        let t0 = _mm256_unpacklo_ps(z0, z1);
        let t1 = _mm256_unpackhi_ps(z0, z1);
        let t2 = _mm256_unpacklo_ps(z2, z3);
        let t3 = _mm256_unpackhi_ps(z2, z3);
        let pd = _mm256_castps_pd;
        let ps = _mm256_castpd_ps;
        let v00 = ps(_mm256_unpacklo_pd(pd(t0), pd(t2)));
        let d0 = ps(_mm256_unpackhi_pd(pd(t0), pd(t2)));
        let v01 = ps(_mm256_unpacklo_pd(pd(t1), pd(t3)));
        let d1 = ps(_mm256_unpackhi_pd(pd(t1), pd(t3)));
        let fx = _mm256_loadu_ps(s.fx.as_ptr().add(o).cast());
        let fy = _mm256_loadu_ps(s.fy.as_ptr().add(o).cast());
        let lo = _mm256_fmadd_ps(fx, d0, v00);
        let hi = _mm256_fmadd_ps(fx, d1, v01);
        _mm256_fmadd_ps(fy, _mm256_sub_ps(hi, lo), lo)
    }
}

/// Ψ for lanes `0..n` of the slices, n a multiple of 8.
///
/// # Safety
/// AVX2 and FMA; `n ≤` every slice's length and `n % 8 == 0`.
#[inline(always)]
unsafe fn psi_full(view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32], n: usize) {
    let mut s = Scratch::new();
    // SAFETY: per the contract, every k + 8 ≤ n; offsets o + 8 ≤ BLOCK.
    unsafe {
        for start in (0..n).step_by(BLOCK) {
            let m = (n - start).min(BLOCK);
            for o in (0..m).step_by(LANES) {
                let k = start + o;
                let (nan, x, y) = sanitize(
                    _mm256_loadu_ps(a.as_ptr().add(k)),
                    _mm256_loadu_ps(b.as_ptr().add(k)),
                );
                locate(view, x, y, nan, &mut s, o);
            }
            for o in (0..m).step_by(LANES) {
                _mm256_storeu_ps(out.as_mut_ptr().add(start + o), interpolate(view, &s, o));
            }
        }
    }
}

/// Ψ for each pair; lengths checked by the caller.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn psi_batch(view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32]) {
    let n = out.len();
    let full = n - n % LANES;
    // SAFETY: AVX2 and FMA are enabled; the slices have length n ≥ full.
    unsafe { psi_full(view, a, b, out, full) };
    if full < n {
        let m = n - full;
        let (mut ta, mut tb, mut to) = ([0f32; LANES], [0f32; LANES], [0f32; LANES]);
        ta[..m].copy_from_slice(&a[full..]);
        tb[..m].copy_from_slice(&b[full..]);
        // SAFETY: as above; the padded buffers hold 8 lanes.
        unsafe { psi_full(view, &ta, &tb, &mut to, LANES) };
        out[full..].copy_from_slice(&to[..m]);
    }
}

/// Every segment `0..n` of a batch, n a multiple of 8.
///
/// # Safety
/// AVX2 and FMA; `n ≤` every slice's length and `n % 8 == 0`.
#[inline(always)]
unsafe fn integrate_full(
    view: &View<'_>,
    seg: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
    n: usize,
) {
    let mut s = Scratch::new();
    // SAFETY: per the contract, every k + 8 ≤ n; offsets o + 8 ≤ BLOCK.
    unsafe {
        let half = _mm256_set1_ps(0.5);
        let one = _mm256_set1_ps(1.0);
        let ld = |p: &[f32], k: usize| _mm256_loadu_ps(p.as_ptr().add(k));
        for start in (0..n).step_by(BLOCK) {
            let m = (n - start).min(BLOCK);
            // Pass 1: optical depths, cells, and ζ (NaN where an input is).
            for o in (0..m).step_by(LANES) {
                let k = start + o;
                let len = ld(seg.length, k);
                let (nan, a, b) = sanitize(
                    _mm256_mul_ps(ld(seg.tau_back, k), len),
                    _mm256_mul_ps(ld(seg.tau_front, k), len),
                );
                locate(view, a, b, nan, &mut s, o);
                let zeta = exp(_mm256_sub_ps(
                    _mm256_setzero_ps(),
                    _mm256_fmadd_ps(half, a, _mm256_mul_ps(half, b)),
                ));
                let zeta = _mm256_blendv_ps(zeta, _mm256_set1_ps(f32::NAN), nan);
                _mm256_storeu_ps(out.transmittance.as_mut_ptr().add(k), zeta);
            }
            // Pass 2: Ψ clamped into [ζ, 1] (the operand order carries a NaN ζ
            // through) and the colors of Eq. 1.5.
            for o in (0..m).step_by(LANES) {
                let k = start + o;
                let zeta = ld(out.transmittance, k);
                let psi = _mm256_min_ps(one, _mm256_max_ps(interpolate(view, &s, o), zeta));
                let wb = _mm256_sub_ps(psi, zeta);
                let wf = _mm256_sub_ps(one, psi);
                for c in 0..3 {
                    let col = _mm256_fmadd_ps(
                        ld(seg.color_back[c], k),
                        wb,
                        _mm256_mul_ps(ld(seg.color_front[c], k), wf),
                    );
                    _mm256_storeu_ps(out.color[c].as_mut_ptr().add(k), col);
                }
            }
        }
    }
}

/// Every segment of a batch; lengths checked by the caller.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn integrate_batch(
    view: &View<'_>,
    s: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
) {
    let n = s.len();
    let full = n - n % LANES;
    // SAFETY: AVX2 and FMA are enabled; every slice has length n ≥ full.
    unsafe { integrate_full(view, s, out, full) };
    if full < n {
        let m = n - full;
        let mut inp = [[0f32; LANES]; 9];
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
            dst[..m].copy_from_slice(&src[full..]);
        }
        let tail = SegmentBatch {
            length: &inp[0],
            tau_back: &inp[1],
            tau_front: &inp[2],
            color_back: [&inp[3], &inp[4], &inp[5]],
            color_front: [&inp[6], &inp[7], &inp[8]],
        };
        let mut outp = [[0f32; LANES]; 4];
        {
            let [o0, o1, o2, o3] = &mut outp;
            let mut tail_out = LightBatch {
                color: [o0, o1, o2],
                transmittance: o3,
            };
            // SAFETY: as above; the padded buffers hold 8 lanes.
            unsafe { integrate_full(view, &tail, &mut tail_out, LANES) };
        }
        for (dst, src) in out.color.iter_mut().zip(&outp) {
            dst[full..].copy_from_slice(&src[..m]);
        }
        out.transmittance[full..].copy_from_slice(&outp[3][..m]);
    }
}
