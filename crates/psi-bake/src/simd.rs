//! AVX-512 evaluation of the quadrature's integrands, eight f64 lanes at a
//! time, so that a 15-point Gauss–Kronrod panel costs two vector
//! evaluations. The scalar forms in [`crate::quadrature`] are the reference;
//! the tests hold these to them (≤ 4 ulp) on every branch.
//!
//! `ln` and `exp` are our own, in the classic forms (Cody & Waite range
//! reduction; Tang, "Table-driven implementation of the exponential
//! function", 1989, without the table):
//!
//! - `ln(u)`, u > 0: u = 2ᵉ·m with m ∈ [√½, √2) (`vgetexppd`, `vgetmantpd`);
//!   ln m = 2·atanh(f), f = (m − 1)/(m + 1), |f| ≤ 0.1716, by its odd series
//!   to f²¹ (truncation < 4e-18 relative); ln u = e·ln2 + ln m with ln 2 in
//!   two parts. Error ≤ 2 ulp.
//! - `exp(x)`, −745 ≤ x ≤ 0: n = round(x/ln 2), r = x − n·ln 2 (two parts),
//!   |r| ≤ 0.347; eʳ by its Taylor polynomial to r¹³ (truncation < 5e-18
//!   relative); 2ⁿ applied by `vscalefpd`, which also gives subnormals and 0.
//!   Error ≤ 2 ulp.
//!
//! [`ln_scalar`] and [`exp_scalar`] perform the same IEEE operations in the
//! same order (fused multiply-adds as `f64::mul_add`), so the vector and the
//! scalar paths give the same bits, on every machine: the bake does not
//! depend on the CPU or on the platform's libm here.

#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;

/// ln 2 split so that e·LN2_HI is exact for |e| < 2¹¹.
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;

/// Whether this CPU can run the vector forms.
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// 1/(2k + 1) for the atanh series and 1/k! for the exp series.
fn atanh_coefficient(k: usize) -> f64 {
    1.0 / (2 * k + 1) as f64
}

fn inverse_factorials() -> [f64; 14] {
    let mut inv_fact = [1.0f64; 14];
    for k in 1..14 {
        inv_fact[k] = inv_fact[k - 1] / k as f64;
    }
    inv_fact
}

/// Linear seed of 1/x on [1 + √½, 1 + √2] (the range of m + 1 in `ln`),
/// minimax in relative error: |x·(C0 + C1·x) − 1| ≤ 0.01494.
const RECIP_C0: f64 = 0.985_061_500_048_344_743_313_642_390_777;
const RECIP_C1: f64 = -0.239_015_999_226_484_106_981_721_747_564;

/// 1/x for x ∈ [1 + √½, 1 + √2] without a division: the linear seed and
/// four Newton steps y ← y + y(1 − xy), each squaring the relative error
/// (0.0149 → 2.2e-4 → 5.0e-8 → 2.5e-15 → 6e-30), so the result is within
/// about 1 ulp. The vector form does the same operations.
#[must_use]
pub fn recip_scalar(x: f64) -> f64 {
    let mut y = RECIP_C1.mul_add(x, RECIP_C0);
    for _ in 0..4 {
        y = y.mul_add((-x).mul_add(y, 1.0), y);
    }
    y
}

/// The seed of 1/√x from the bits of x (Lomont's f64 constant): relative
/// error ≤ 3.42 % for normal x.
const RSQRT_MAGIC: u64 = 0x5fe6_eb50_c7b5_37a9;
/// `rsqrt_scalar` clamps its argument to [RSQRT_MIN, RSQRT_MAX], where the
/// seed is valid.
const RSQRT_MIN: f64 = 1e-300;
const RSQRT_MAX: f64 = 1e300;

/// 1/√x without a division or square root, for x > 0 (clamped to [1e-300,
/// 1e300]): the bit seed and four Newton steps y ← y(3/2 − (x/2)y²), the
/// relative error going 0.0342 → 1.8e-3 → 4.6e-6 → 3.2e-11 → 1.5e-21, so
/// the result is within a few ulp. The vector form does the same
/// operations.
#[must_use]
pub fn rsqrt_scalar(x: f64) -> f64 {
    let x = x.clamp(RSQRT_MIN, RSQRT_MAX);
    let mut y = f64::from_bits(RSQRT_MAGIC - (x.to_bits() >> 1));
    let hx = 0.5 * x;
    for _ in 0..4 {
        y *= (-hx).mul_add(y * y, 1.5);
    }
    y
}

/// The vector `ln` on one value, bit for bit (u > 0, normal, finite).
#[must_use]
pub fn ln_scalar(u: f64) -> f64 {
    let bits = u.to_bits();
    let mut e = (((bits >> 52) & 0x7ff) as i64 - 1023) as f64;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | (1023u64 << 52));
    if m > core::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1.0;
    }
    let f = (m - 1.0) * recip_scalar(m + 1.0);
    let f2 = f * f;
    let mut p = atanh_coefficient(10);
    for k in (1..10).rev() {
        p = p.mul_add(f2, atanh_coefficient(k));
    }
    let two_f = f + f;
    let ln_m = (two_f * f2).mul_add(p, two_f);
    e.mul_add(LN2_HI, e.mul_add(LN2_LO, ln_m))
}

/// The vector `exp` on one value, bit for bit (x ≤ 0).
#[must_use]
pub fn exp_scalar(x: f64) -> f64 {
    let x = x.max(-746.0);
    let n = (x * core::f64::consts::LOG2_E).round_ties_even();
    let r = (-n).mul_add(LN2_HI, x);
    let r = (-n).mul_add(LN2_LO, r);
    let inv_fact = inverse_factorials();
    let mut p = inv_fact[13];
    for k in (0..13).rev() {
        p = p.mul_add(r, inv_fact[k]);
    }
    // p·2ⁿ, rounded once as vscalefpd does: 2ⁿ in two exact steps when it
    // would be subnormal.
    let n = n as i32;
    if n >= -1022 {
        p * f64::from_bits(((n + 1023) as u64) << 52)
    } else {
        p * f64::from_bits(1u64 << 52) * f64::from_bits(((n + 2045) as u64) << 52)
    }
}

// The vector forms work on arrays of N vectors, one step at a time across
// the array: the steps of one value depend on each other (Newton and Horner
// chains of ~100 cycles), those of different values do not, so the core
// overlaps the N chains instead of waiting on one.

/// [`recip_scalar`] on N × 8 lanes.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn recip_n<const N: usize>(x: &[__m512d; N], y: &mut [__m512d; N]) {
    for j in 0..N {
        y[j] = _mm512_fmadd_pd(_mm512_set1_pd(RECIP_C1), x[j], _mm512_set1_pd(RECIP_C0));
    }
    for _ in 0..4 {
        for j in 0..N {
            let e = _mm512_fnmadd_pd(x[j], y[j], _mm512_set1_pd(1.0));
            y[j] = _mm512_fmadd_pd(y[j], e, y[j]);
        }
    }
}

/// [`rsqrt_scalar`] on N × 8 lanes.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn rsqrt_n<const N: usize>(x: &mut [__m512d; N]) {
    let mut y = *x;
    let mut hx = *x;
    for j in 0..N {
        let xc = _mm512_min_pd(
            _mm512_max_pd(x[j], _mm512_set1_pd(RSQRT_MIN)),
            _mm512_set1_pd(RSQRT_MAX),
        );
        let bits = _mm512_sub_epi64(
            _mm512_set1_epi64(RSQRT_MAGIC as i64),
            _mm512_srli_epi64::<1>(_mm512_castpd_si512(xc)),
        );
        y[j] = _mm512_castsi512_pd(bits);
        hx[j] = _mm512_mul_pd(_mm512_set1_pd(0.5), xc);
    }
    for _ in 0..4 {
        for j in 0..N {
            let t = _mm512_fnmadd_pd(hx[j], _mm512_mul_pd(y[j], y[j]), _mm512_set1_pd(1.5));
            y[j] = _mm512_mul_pd(y[j], t);
        }
    }
    *x = y;
}

/// ln(u) on N × 8 lanes, u > 0 (finite, not subnormal).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn ln_n<const N: usize>(u: &mut [__m512d; N]) {
    let one = _mm512_set1_pd(1.0);
    let mut e = *u;
    let mut m = *u;
    let mut m1 = *u;
    for j in 0..N {
        let ej = _mm512_getexp_pd(u[j]);
        let mj = _mm512_getmant_pd::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_ZERO>(u[j]);
        // Move m from [1, 2) to [√½, √2).
        let big = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(mj, _mm512_set1_pd(core::f64::consts::SQRT_2));
        m[j] = _mm512_mask_mul_pd(mj, big, mj, _mm512_set1_pd(0.5));
        e[j] = _mm512_mask_add_pd(ej, big, ej, one);
        m1[j] = _mm512_add_pd(m[j], one);
    }
    let mut inv = *u;
    recip_n(&m1, &mut inv);
    let mut f = *u;
    let mut f2 = *u;
    let mut p = *u;
    for j in 0..N {
        f[j] = _mm512_mul_pd(_mm512_sub_pd(m[j], one), inv[j]);
        f2[j] = _mm512_mul_pd(f[j], f[j]);
        p[j] = _mm512_set1_pd(atanh_coefficient(10));
    }
    // Σ f²ᵏ/(2k + 1) for k = 1..10, Horner in f².
    for k in (1..10).rev() {
        for j in 0..N {
            p[j] = _mm512_fmadd_pd(p[j], f2[j], _mm512_set1_pd(atanh_coefficient(k)));
        }
    }
    for j in 0..N {
        let two_f = _mm512_add_pd(f[j], f[j]);
        let ln_m = _mm512_fmadd_pd(_mm512_mul_pd(two_f, f2[j]), p[j], two_f);
        u[j] = _mm512_fmadd_pd(
            e[j],
            _mm512_set1_pd(LN2_HI),
            _mm512_fmadd_pd(e[j], _mm512_set1_pd(LN2_LO), ln_m),
        );
    }
}

/// eˣ on N × 8 lanes, x ≤ 0 (x < −745 gives 0).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn exp_n<const N: usize>(x: &mut [__m512d; N]) {
    let mut n = *x;
    let mut r = *x;
    for j in 0..N {
        let xj = _mm512_max_pd(x[j], _mm512_set1_pd(-746.0));
        n[j] = _mm512_roundscale_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
            _mm512_mul_pd(xj, _mm512_set1_pd(core::f64::consts::LOG2_E)),
        );
        let rj = _mm512_fnmadd_pd(n[j], _mm512_set1_pd(LN2_HI), xj);
        r[j] = _mm512_fnmadd_pd(n[j], _mm512_set1_pd(LN2_LO), rj);
    }
    // Σ rᵏ/k! for k = 0..13, Horner.
    let inv_fact = inverse_factorials();
    let mut p = [_mm512_set1_pd(inv_fact[13]); N];
    for k in (0..13).rev() {
        for j in 0..N {
            p[j] = _mm512_fmadd_pd(p[j], r[j], _mm512_set1_pd(inv_fact[k]));
        }
    }
    for j in 0..N {
        x[j] = _mm512_scalef_pd(p[j], n[j]);
    }
}

/// [`recip_scalar`] on eight lanes.
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx512f")]
fn recip(x: __m512d) -> __m512d {
    let mut y = [x];
    recip_n(&[x], &mut y);
    y[0]
}

/// [`rsqrt_scalar`] on eight lanes.
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx512f")]
fn rsqrt(x: __m512d) -> __m512d {
    let mut v = [x];
    rsqrt_n(&mut v);
    v[0]
}

/// ln(u) on eight lanes.
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx512f")]
fn ln(u: __m512d) -> __m512d {
    let mut v = [u];
    ln_n(&mut v);
    v[0]
}

/// eˣ on eight lanes.
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx512f")]
fn exp(x: __m512d) -> __m512d {
    let mut v = [x];
    exp_n(&mut v);
    v[0]
}

#[cfg(all(test, target_arch = "x86_64"))]
/// Load 8 lanes.
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn load(x: &[f64; 8]) -> __m512d {
    // SAFETY: an [f64; 8] is 64 readable bytes.
    unsafe { _mm512_loadu_pd(x.as_ptr()) }
}

#[cfg(all(test, target_arch = "x86_64"))]
/// Store 8 lanes.
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn store(v: __m512d, out: &mut [f64; 8]) {
    // SAFETY: an [f64; 8] is 64 writable bytes.
    unsafe { _mm512_storeu_pd(out.as_mut_ptr(), v) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_forms_are_accurate() {
        let mut x = 1e-300f64;
        while x < 1.0 {
            assert!(ulps(ln_scalar(x), x.ln()) <= 2.0, "ln({x})");
            x *= 1.0123;
        }
        let mut x = -745.0f64;
        while x < 0.0 {
            let (got, want) = (exp_scalar(x), x.exp());
            assert!(
                ulps(got, want) <= 2.0 || (got - want).abs() <= f64::from_bits(1),
                "exp({x}): {got} vs {want}"
            );
            x += 0.0731;
        }
        assert_eq!(exp_scalar(0.0), 1.0);
        assert_eq!(exp_scalar(-1000.0), 0.0);
        assert_eq!(ln_scalar(1.0), 0.0);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_and_scalar_forms_agree_bit_for_bit() {
        if !available() {
            eprintln!("skipped: no AVX-512F");
            return;
        }
        let mut x = 1e-300f64;
        while x < 1.0 {
            let xs = [
                x,
                x * 1.1,
                x * 1.3,
                x * 0.9,
                x * 0.7,
                x * 0.6,
                x * 0.55,
                x * 0.51,
            ];
            let neg = xs.map(|v| -v * 745.0);
            let (mut l, mut e) = ([0.0; 8], [0.0; 8]);
            // SAFETY: AVX-512F was detected above.
            unsafe {
                store(ln(load(&xs)), &mut l);
                store(exp(load(&neg)), &mut e);
            }
            for k in 0..8 {
                assert_eq!(l[k].to_bits(), ln_scalar(xs[k]).to_bits(), "ln({})", xs[k]);
                assert_eq!(
                    e[k].to_bits(),
                    exp_scalar(neg[k]).to_bits(),
                    "exp({})",
                    neg[k]
                );
            }
            x *= 1.07;
        }
    }

    #[test]
    fn recip_and_rsqrt_are_accurate() {
        // 1/x over the whole range `ln` uses, 1/√x over [1e-300, 1e300]:
        // against the correctly rounded division and square root.
        let (lo, hi) = (
            1.0 + core::f64::consts::FRAC_1_SQRT_2,
            1.0 + core::f64::consts::SQRT_2,
        );
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            let x = lo + (hi - lo) * f64::from(i) / 100_000.0;
            worst = worst.max(ulps(recip_scalar(x), 1.0 / x));
        }
        assert!(worst <= 1.0, "recip: {worst} ulp");
        let mut worst = 0.0f64;
        let mut x = 1e-300f64;
        while x < 1e300 {
            for y in [x, x * 1.618, x * 2.5, x * 3.9] {
                worst = worst.max(ulps(rsqrt_scalar(y), 1.0 / y.sqrt()));
            }
            x *= 7.3;
        }
        assert!(worst <= 2.0, "rsqrt: {worst} ulp");
        // Clamped outside, never NaN or infinite.
        assert!(rsqrt_scalar(0.0).is_finite() && rsqrt_scalar(f64::INFINITY) > 0.0);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_recip_and_rsqrt_match_scalar_bit_for_bit() {
        if !available() {
            eprintln!("skipped: no AVX-512F");
            return;
        }
        let mut x = 1e-310f64;
        while x < 1e308 {
            let xs = [
                x,
                x * 1.1,
                x * 1.3,
                x * 1.7,
                x * 2.3,
                x * 3.1,
                x * 0.7,
                x * 0.5,
            ];
            let ms = xs.map(|v| 1.7 + (v.ln().abs() % 0.7));
            let (mut r, mut q) = ([0.0; 8], [0.0; 8]);
            // SAFETY: AVX-512F was detected above.
            unsafe {
                store(rsqrt(load(&xs)), &mut r);
                store(recip(load(&ms)), &mut q);
            }
            for l in 0..8 {
                assert_eq!(
                    r[l].to_bits(),
                    rsqrt_scalar(xs[l]).to_bits(),
                    "rsqrt({})",
                    xs[l]
                );
                assert_eq!(
                    q[l].to_bits(),
                    recip_scalar(ms[l]).to_bits(),
                    "recip({})",
                    ms[l]
                );
            }
            x *= 3.7;
        }
    }

    fn ulps(a: f64, b: f64) -> f64 {
        ((a - b) / (b.abs() * f64::EPSILON)).abs()
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn ln_and_exp_within_2_ulp() {
        if !available() {
            eprintln!("skipped: no AVX-512F");
            return;
        }
        let mut worst = (0.0f64, 0.0f64);
        let mut x = 1e-300f64;
        while x <= 1.0 {
            let xs = [
                x,
                x * 1.1,
                x * 1.3,
                x * 1.7,
                x * 2.3,
                x * 3.1,
                x * 0.7,
                x * 0.5,
            ];
            let mut ln_out = [0.0; 8];
            let mut exp_out = [0.0; 8];
            // SAFETY: AVX-512F was detected above.
            unsafe {
                store(ln(load(&xs)), &mut ln_out);
                let neg = xs.map(|v| -(v.min(1.0)) * 700.0);
                store(exp(load(&neg)), &mut exp_out);
                for l in 0..8 {
                    if xs[l] < 1.0 {
                        worst.0 = worst.0.max(ulps(ln_out[l], xs[l].ln()));
                    }
                    if neg[l] > -700.0 {
                        worst.1 = worst.1.max(ulps(exp_out[l], neg[l].exp()));
                    }
                }
            }
            x *= 1.37;
        }
        assert!(
            worst.0 <= 2.0 && worst.1 <= 2.0,
            "ln {} ulp, exp {} ulp",
            worst.0,
            worst.1
        );
    }
}
