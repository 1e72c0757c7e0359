//! AVX-512 evaluation of the quadrature's integrands, eight f64 lanes a
//! vector, for the lane engine (`lanes.rs`) and for single panels.
//! The scalar forms here ([`ln_scalar`], [`exp_scalar`]) are the
//! reference; the tests hold the vector forms to them bit for bit.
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
//! The scalar forms perform the same IEEE operations in the same order
//! (fused multiply-adds as `f64::mul_add`), so the vector and the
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
    let f = (m - 1.0) / (m + 1.0);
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
// the array: the steps of one value depend on each other (Horner chains of
// ~50 cycles), those of different values do not, so the core overlaps the
// N chains instead of waiting on one.

/// ln(u) on N × 8 lanes, u > 0 (finite, not subnormal).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) fn ln_n<const N: usize>(u: &mut [__m512d; N]) {
    let one = _mm512_set1_pd(1.0);
    let mut e = *u;
    let mut m = *u;
    for j in 0..N {
        let ej = _mm512_getexp_pd(u[j]);
        let mj = _mm512_getmant_pd::<_MM_MANT_NORM_1_2, _MM_MANT_SIGN_ZERO>(u[j]);
        // Move m from [1, 2) to [√½, √2).
        let big = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(mj, _mm512_set1_pd(core::f64::consts::SQRT_2));
        m[j] = _mm512_mask_mul_pd(mj, big, mj, _mm512_set1_pd(0.5));
        e[j] = _mm512_mask_add_pd(ej, big, ej, one);
    }
    let mut f = *u;
    let mut f2 = *u;
    let mut p = *u;
    for j in 0..N {
        f[j] = _mm512_div_pd(_mm512_sub_pd(m[j], one), _mm512_add_pd(m[j], one));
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
