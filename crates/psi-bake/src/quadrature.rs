//! Ψ(a, b) by adaptive Gauss–Kronrod quadrature in f64.
//!
//! Ψ(a, b) = ∫₀¹ exp(−φ(u)) du with φ(u) = b·u + (a − b)·u²/2, the optical
//! depth from the front face to the point u of the segment (the inner
//! integral of Moreland's Ψ, done analytically). φ is increasing, with
//! φ'(u) = τ(u)D = b(1 − u) + a·u, from 0 to T = (a + b)/2.
//!
//! # Change of variable
//!
//! A Gauss–Kronrod panel over u ∈ [0, 1] misses the integrand when it lives
//! in a sliver near u = 0 (b or a of 1e12), yet reports a tiny error. So the
//! integral is taken over the optical depth v = φ(u) instead,
//!
//! ```text
//! Ψ = ∫₀^T e^(−v) / w(v) dv,      w(v) = τ(u(v))·D = √(b² + 2(a − b)·v),
//! ```
//!
//! which no longer depends on where in u the mass lies, through the
//! exponential map v = −8·ln(1 − s): e^(−v) dv = 8(1 − s)⁷ ds on
//! s ∈ [0, 1 − e^(−T/8)]. The range is finite for every T (∞ included), the
//! integrand 8(1 − s)⁷/w(v(s)) vanishes smoothly at s = 1, and nothing is cut.
//!
//! 1/w has a branch point at v = −b²/(2(a − b)) (a > b) or, when T is within
//! reach, at a²/(2(b − a)) beyond T (a < b). Where it lies within
//! [`SINGULAR_DISTANCE`] of the range (a thin face next to a thick one, where
//! w passes near 0) the v-form is not smooth, and the u-form exp(−φ(u)), an
//! entire function, is integrated directly: on [0, u(V)] with V =
//! [`cut_depth`] (the dropped tail is at most e^(−V), since the integrand is
//! at most e^(−v) there and u spans at most 1; it is added to the error
//! estimate), split where φ = 2, 8 and 20.
//!
//! # Rule and error estimate
//!
//! Globally adaptive 7/15-point Gauss–Kronrod ([`crate::gk15`]) with
//! QUADPACK's error estimate: the panel with the largest estimate is bisected
//! until the sum of estimates is within the target. bilby's
//! `AdaptiveIntegrator` computes the same thing and was used first; it falls
//! short only in speed, because it builds its rule and a heap on every call,
//! about a quarter of the bake's time (docs/performance.md). A panel's 15
//! points are evaluated together ([`gk15::Integrand::at16`]), eight lanes at a
//! time on AVX-512. The tests hold the estimate to the true error on 7,000
//! reference points.

use crate::gk15::{self, Integrand, Outcome};

/// The result of one quadrature: the value, its error estimate, the work.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Ψ.
    pub value: f64,
    /// Estimated absolute error, including the dropped tail.
    pub error: f64,
    /// Integrand evaluations.
    pub evaluations: usize,
    /// Whether the error target was met.
    pub converged: bool,
}

/// The optical depth past which the integrand is dropped: e^(−V) ≤ tol/1000.
#[must_use]
pub fn cut_depth(tolerance: f64) -> f64 {
    (1000.0 / tolerance).ln().max(1.0)
}

/// Largest number of integrand evaluations one entry may use.
pub const MAX_EVALUATIONS: usize = 20_000;

/// Rate C of the exponential map v = −C·ln(1 − s); the integrand carries
/// (1 − s)^(C − 1).
const MAP_C: f64 = 8.0;

/// Ψ(a, b) to an absolute error target `tolerance` (> 0). Arguments as in
/// `psi_lookup::exact::psi`: ∞ in either gives 0 exactly (the limit); the
/// caller passes non-negative, non-NaN depths.
#[must_use]
pub fn psi(a: f64, b: f64, tolerance: f64) -> Estimate {
    if a == f64::INFINITY || b == f64::INFINITY {
        return Estimate {
            value: 0.0,
            error: 0.0,
            evaluations: 0,
            converged: true,
        };
    }
    if a == 0.0 && b == 0.0 {
        return Estimate {
            value: 1.0,
            error: 0.0,
            evaluations: 0,
            converged: true,
        };
    }
    let t = 0.5 * a + 0.5 * b;
    let delta = a - b;
    // Distance in v from the range [0, T] to the singularity of 1/w.
    let distance = if delta > 0.0 {
        b * b / (2.0 * delta)
    } else if delta < 0.0 {
        if t > cut_depth(tolerance) {
            f64::INFINITY
        } else {
            a * a / (-2.0 * delta)
        }
    } else {
        f64::INFINITY
    };
    let result = if distance >= SINGULAR_DISTANCE {
        // v-space, exponential map v = −C ln(1 − s): e^(−v) dv = C (1 − s)^(C−1) ds.
        let s_end = -(-t / MAP_C).exp_m1();
        let form = VForm::new(b * b, delta);
        gk15::integrate(0.0, s_end, &[], tolerance, MAX_EVALUATIONS, form)
    } else {
        // u-space: the integrand exp(−φ(u)) is entire; break where φ = 2, 8, 20
        // and stop where φ reaches the cut depth.
        let cut = cut_depth(tolerance);
        let d = 0.5 * delta;
        let u_at = |phi: f64| -> f64 {
            // smallest u ≥ 0 with b u + d u² = φ
            if d.abs() < 1e-300 {
                phi / b
            } else {
                let disc = b * b + 4.0 * d * phi;
                if disc <= 0.0 {
                    f64::INFINITY
                } else {
                    2.0 * phi / (b + disc.sqrt())
                }
            }
        };
        let u_end = if t > cut { u_at(cut).min(1.0) } else { 1.0 };
        let mut breaks = [0.0f64; 3];
        let mut nb = 0;
        for u in [2.0, 8.0, 20.0].map(u_at) {
            if u < u_end * 0.999 {
                breaks[nb] = u;
                nb += 1;
            }
        }
        let mut r = gk15::integrate(
            0.0,
            u_end,
            &breaks[..nb],
            tolerance,
            MAX_EVALUATIONS,
            UForm::new(b, d),
        );
        if t > cut {
            r.error += (-cut).exp();
        }
        r
    };
    let Outcome {
        value,
        error,
        evaluations,
        converged,
    } = result;
    Estimate {
        value,
        error,
        evaluations,
        converged,
    }
}

/// The v-form integrand C(1 − s)^(C−1)/w(v(s)), v = −C·ln(1 − s),
/// w = √(b² + 2(a − b)v).
#[derive(Debug, Clone, Copy)]
struct VForm {
    b2: f64,
    delta: f64,
    simd: bool,
}

impl VForm {
    fn new(b2: f64, delta: f64) -> VForm {
        VForm {
            b2,
            delta,
            simd: simd_available(),
        }
    }
}

impl Integrand for VForm {
    /// The same operations as [`vform16`], lane for lane.
    fn at(&self, s: f64) -> f64 {
        let r = 1.0 - s;
        // ln(1 − s) with the rounding of 1 − s corrected, as log1p does.
        let ln1p = crate::simd::ln_scalar(r) - ((r - 1.0) + s) / r;
        let v = -MAP_C * ln1p;
        let w2 = (2.0 * self.delta).mul_add(v, self.b2).max(0.0);
        if w2 == 0.0 {
            0.0
        } else {
            let r2 = r * r;
            let r4 = r2 * r2;
            MAP_C * (r4 * r2 * r) / w2.sqrt()
        }
    }

    fn at16(&self, x: &[f64; 16], out: &mut [f64; 16]) {
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: `simd` is set only when AVX-512F was detected.
            unsafe { vform16(self, x, out) };
            return;
        }
        for (o, &x) in out.iter_mut().zip(x) {
            *o = self.at(x);
        }
    }
}

/// The u-form integrand exp(−(b·u + d·u²)).
#[derive(Debug, Clone, Copy)]
struct UForm {
    b: f64,
    d: f64,
    simd: bool,
}

impl UForm {
    fn new(b: f64, d: f64) -> UForm {
        UForm {
            b,
            d,
            simd: simd_available(),
        }
    }
}

impl Integrand for UForm {
    /// The same operations as [`uform16`], lane for lane.
    fn at(&self, u: f64) -> f64 {
        crate::simd::exp_scalar(0.0 - (self.d * u).mul_add(u, self.b * u))
    }

    fn at16(&self, x: &[f64; 16], out: &mut [f64; 16]) {
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: `simd` is set only when AVX-512F was detected.
            unsafe { uform16(self, x, out) };
            return;
        }
        for (o, &x) in out.iter_mut().zip(x) {
            *o = self.at(x);
        }
    }
}

/// Whether the integrands run eight lanes at a time (AVX-512F), unless
/// `PSI_BAKE_SCALAR` is set.
fn simd_available() -> bool {
    static AVAILABLE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVAILABLE.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            std::env::var_os("PSI_BAKE_SCALAR").is_none() && crate::simd::available()
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    })
}

/// [`VForm::at`] on 16 points, two AVX-512 vectors.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn vform16(f: &VForm, x: &[f64; 16], out: &mut [f64; 16]) {
    use crate::simd::{ln, load, store};
    use core::arch::x86_64::*;
    for h in 0..2 {
        let mut lane = [0.0; 8];
        lane.copy_from_slice(&x[8 * h..8 * h + 8]);
        let s = load(&lane);
        let one = _mm512_set1_pd(1.0);
        let r = _mm512_sub_pd(one, s);
        // ln(1 − s) with the rounding of 1 − s corrected, as log1p does:
        // ln(r) − ((r − 1) + s)/r.
        let corr = _mm512_div_pd(_mm512_add_pd(_mm512_sub_pd(r, one), s), r);
        let ln1p = _mm512_sub_pd(ln(r), corr);
        let v = _mm512_mul_pd(_mm512_set1_pd(-MAP_C), ln1p);
        let w2 = _mm512_max_pd(
            _mm512_fmadd_pd(_mm512_set1_pd(2.0 * f.delta), v, _mm512_set1_pd(f.b2)),
            _mm512_setzero_pd(),
        );
        let r2 = _mm512_mul_pd(r, r);
        let r4 = _mm512_mul_pd(r2, r2);
        let r7 = _mm512_mul_pd(_mm512_mul_pd(r4, r2), r);
        let val = _mm512_div_pd(_mm512_mul_pd(_mm512_set1_pd(MAP_C), r7), _mm512_sqrt_pd(w2));
        let zero = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(w2, _mm512_setzero_pd());
        let val = _mm512_mask_blend_pd(zero, val, _mm512_setzero_pd());
        store(val, &mut lane);
        out[8 * h..8 * h + 8].copy_from_slice(&lane);
    }
}

/// [`UForm::at`] on 16 points, two AVX-512 vectors.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn uform16(f: &UForm, x: &[f64; 16], out: &mut [f64; 16]) {
    use crate::simd::{exp, load, store};
    use core::arch::x86_64::*;
    for h in 0..2 {
        let mut lane = [0.0; 8];
        lane.copy_from_slice(&x[8 * h..8 * h + 8]);
        let u = load(&lane);
        let bu = _mm512_mul_pd(_mm512_set1_pd(f.b), u);
        let phi = _mm512_fmadd_pd(_mm512_mul_pd(_mm512_set1_pd(f.d), u), u, bu);
        store(exp(_mm512_sub_pd(_mm512_setzero_pd(), phi)), &mut lane);
        out[8 * h..8 * h + 8].copy_from_slice(&lane);
    }
}

/// Below this distance of 1/w's branch point from the range, the u-form is used
/// (3 measured best, 52 evaluations an entry on a 256² default grid, against
/// 67 at 0.1 and 58 at 100).
pub const SINGULAR_DISTANCE: f64 = 3.0;

#[cfg(test)]
mod tests {
    use super::*;
    use psi_lookup::exact;

    #[test]
    fn closed_forms() {
        // Ψ(x, x) = (1 − e^(−x))/x and Ψ(a, 0) = √(π/2a)·erf(√(a/2)).
        for x in [1e-9, 1e-3, 0.3, 1.0, 5.0, 40.0, 1e3, 1e8, 1e14] {
            let q = psi(x, x, 1e-13);
            let want = -(-x).exp_m1() / x;
            assert!((q.value - want).abs() < 2e-13, "x={x}: {q:?} vs {want}");
            assert!(q.converged);
        }
        for (a, b) in [
            (1e12, 0.0),
            (0.0, 1e12),
            (1e12, 1e-3),
            (1e-3, 1e12),
            (3.0, 0.0),
            (0.0, 3.0),
        ] {
            let q = psi(a, b, 1e-13);
            let want = exact::psi(a, b);
            assert!((q.value - want).abs() < 2e-13, "({a},{b}): {q:?} vs {want}");
            assert!(q.error <= 1e-13, "({a},{b}): {q:?}");
        }
    }

    #[test]
    fn limits() {
        assert_eq!(psi(0.0, 0.0, 1e-13).value, 1.0);
        assert_eq!(psi(f64::INFINITY, 1.0, 1e-13).value, 0.0);
        assert_eq!(psi(1.0, f64::INFINITY, 1e-13).value, 0.0);
    }
}
