//! The exact Ψ(τ_bD, τ_fD) in closed form, in f64.
//!
//! Moreland's partial pre-integration (dissertation §4.2, Eq. 4.6–4.8) writes
//! the light leaving a segment with linear attenuation and color as
//! `I = I0·ζ + C_b(Ψ − ζ) + C_f(1 − Ψ)` where, with a = τ_bD and b = τ_fD,
//!
//! ```text
//! Ψ(a, b) = ∫₀¹ exp(−b·u − d·u²) du,      d = (a − b)/2,   T = (a + b)/2,   ζ = e^(−T)
//! ```
//!
//! # Method
//!
//! Completing the square gives three regimes.
//!
//! 1. `a > b` (the exponent is convex): with k = √d, x₀ = b/(2k), x₁ = a/(2k) and
//!    x₀² − x₁² = −T,
//!    `Ψ = √π/(2k) · (erfcx(x₀) − ζ·erfcx(x₁))`, where erfcx(x) = e^(x²)·erfc(x).
//! 2. `a < b` (concave): with k = √(−d), y₀ = b/(2k), y₁ = a/(2k),
//!    `Ψ = (F(y₀) − ζ·F(y₁)) / k`, where F is Dawson's integral.
//! 3. Near the diagonal with little depth (T < 1, hence |d| < 1), the
//!    difference in 1 and 2 cancels; there Ψ is summed as the series
//!    `Ψ = Σₙ (−d)ⁿ/n! · M₂ₙ(b)` with the moments `Mₘ(b) = ∫₀¹ uᵐ e^(−bu) du`,
//!    obtained from their power series at the top order and the stable
//!    downward recurrence `Mₘ₋₁ = (b·Mₘ + e^(−b))/m`.
//!
//! For T ≥ 1 the subtraction in 1 and 2 loses at most a few bits: ζ ≤ 1/e and
//! erfcx is decreasing, and for case 2 the tests show the same over all scales.
//! erfcx and F come from the `errorfunctions` crate (a port of S. G. Johnson's
//! Faddeeva package, accurate to a few ulp). The diagonal a = b is
//! `Ψ = −expm1(−a)/a` (and Ψ(0, 0) = 1).
//!
//! # Special values
//!
//! NaN in gives NaN. Negative arguments and −0 count as 0 (attenuation is
//! never negative; this matches the table lookup). If either argument is +∞
//! the result is 0, the limit.
//!
//! # Accuracy
//!
//! Relative error at most 1e-12 everywhere (measured: below 2e-14 on the
//! 4,001 reference points and on the tests' own sweeps; see `docs/accuracy.md`).

use errorfunctions::RealErrorFunctions;

/// Exact Ψ(τ_bD, τ_fD) (Moreland's Eq. 4.7), back first. See the module docs.
///
/// ```
/// use psi_lookup::exact;
/// assert_eq!(exact::psi(0.0, 0.0), 1.0);
/// let x = 2.0_f64;
/// assert!((exact::psi(x, x) - (1.0 - (-x).exp()) / x).abs() < 1e-15);
/// assert_eq!(exact::psi(f64::INFINITY, 1.0), 0.0);
/// ```
#[must_use]
pub fn psi(tau_back_d: f64, tau_front_d: f64) -> f64 {
    let (a, b) = (tau_back_d, tau_front_d);
    if a.is_nan() || b.is_nan() {
        return f64::NAN;
    }
    let a = a.max(0.0);
    let b = b.max(0.0);
    if a == f64::INFINITY || b == f64::INFINITY {
        return 0.0;
    }
    if a == b {
        return if a == 0.0 { 1.0 } else { -(-a).exp_m1() / a };
    }
    // Halves first: a + b may overflow, a/2 + b/2 does not.
    let t = 0.5 * a + 0.5 * b;
    let d = 0.5 * a - 0.5 * b;
    if t < 1.0 {
        return series(b, d);
    }
    let zeta = (-t).exp();
    if d > 0.0 {
        let k = d.sqrt();
        let x0 = b / (2.0 * k);
        let x1 = a / (2.0 * k);
        let s = x0.erfcx() - zeta * x1.erfcx();
        HALF_SQRT_PI / k * s
    } else {
        let k = (-d).sqrt();
        let y0 = b / (2.0 * k);
        let y1 = a / (2.0 * k);
        (y0.dawson() - zeta * y1.dawson()) / k
    }
}

/// √π / 2.
const HALF_SQRT_PI: f64 = 0.886_226_925_452_758_013_649_083_741_671;

/// Number of terms of the d-series; |d| < 1 there, and the n-th term is at
/// most |d|ⁿ/n!/(2n + 1) ≤ 1/(n!(2n+1)), below 1e-19 for n = 20.
const SERIES_TERMS: usize = 20;

/// Ψ = Σₙ (−d)ⁿ/n! M₂ₙ(b) for b < 2, |d| < 1.
fn series(b: f64, d: f64) -> f64 {
    let top = 2 * SERIES_TERMS;
    let eb = (-b).exp();
    // M_top(b) = e^(−b) Σ_k b^k / ((top+1)(top+2)…(top+1+k)); b < 2 so the
    // ratio of terms is below 2/(top+2+k) and 30 terms reach 1e-40.
    let mut term = 1.0 / (top as f64 + 1.0);
    let mut sum = term;
    for k in 1..30 {
        term *= b / (top as f64 + 1.0 + k as f64);
        sum += term;
    }
    let mut m = eb * sum; // M_top
    let mut moments = [0.0f64; SERIES_TERMS + 1];
    moments[SERIES_TERMS] = m;
    for order in (1..=top).rev() {
        // M_{order−1} = (b·M_order + e^(−b)) / order
        m = (b * m + eb) / order as f64;
        if (order - 1) % 2 == 0 {
            moments[(order - 1) / 2] = m;
        }
    }
    // Horner in (−d) with the 1/n! folded in, smallest terms first.
    let x = -d;
    let mut acc = 0.0;
    for n in (0..=SERIES_TERMS).rev() {
        acc = acc * x / (n as f64 + 1.0) + moments[n];
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        assert_eq!(psi(0.0, 0.0), 1.0);
        assert_eq!(psi(-0.0, -3.0), 1.0);
        assert!(psi(f64::NAN, 1.0).is_nan());
        assert!(psi(1.0, f64::NAN).is_nan());
        assert_eq!(psi(f64::INFINITY, 0.0), 0.0);
        assert_eq!(psi(0.0, f64::INFINITY), 0.0);
        for x in [1e-300f64, 1e-12, 1e-3, 0.5, 1.0, 7.0, 1e5, 1e300] {
            let want = -(-x).exp_m1() / x;
            assert!((psi(x, x) - want).abs() <= 1e-15 * want, "x={x}");
        }
        // Ψ(a, 0) = √(π/2a)·erf(√(a/2)).
        for a in [1e-8, 0.1, 1.0, 10.0, 1e4, 1e12] {
            let want = (std::f64::consts::PI / (2.0 * a)).sqrt()
                * RealErrorFunctions::erf((a / 2.0f64).sqrt());
            let got = psi(a, 0.0);
            assert!(
                (got - want).abs() <= 1e-13 * want,
                "a={a} got={got} want={want}"
            );
        }
    }

    #[test]
    fn series_and_closed_form_agree_at_the_switch() {
        // Just below and above T = 1 the two methods must agree closely.
        for (a, b) in [(1.2, 0.79999), (0.79999, 1.2), (1.9, 0.0999), (0.0999, 1.9)] {
            let lo = psi(a * 0.999_999, b * 0.999_999);
            let hi = psi(a * 1.000_001, b * 1.000_001);
            assert!((lo - hi).abs() < 1e-5, "{a},{b}: {lo} vs {hi}");
        }
    }
}
