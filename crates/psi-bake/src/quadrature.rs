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
//! integral is taken over the optical depth v = φ(u) instead:
//!
//! ```text
//! Ψ = ∫₀^T e^(−v) / w(v) dv,      w(v) = τ(u(v))·D = √(b² + 2(a − b)·v)
//! ```
//!
//! which no longer depends on where in u the mass lies. The tail v > V is
//! dropped where e^(−V) is far below the target (V = 40 + ln(1/tol)/… see
//! [`cut_depth`]): the dropped part is at most e^(−V), since the u-integrand
//! is at most e^(−v) there and u spans at most 1.
//!
//! w vanishes where the attenuation does (b = 0 at v = 0, or a = 0 at
//! v = T), giving 1/√v singularities. A second substitution removes them:
//! where a ≥ b (w smallest at v = 0) v = σ², and where a < b (w smallest at
//! the far end V' = min(T, V)) v = V' − σ². In σ the integrand is
//!
//! ```text
//! a ≥ b:  2σ·e^(−σ²)        / √(b² + 2(a − b)σ²)
//! a < b:  2σ·e^(σ² − V')    / √(w(V')² + 2(b − a)σ²)
//! ```
//!
//! smooth and bounded, a Gaussian times a gentle factor. It is integrated
//! with bilby's adaptive G7K15 (QUADPACK's error estimate, floored at
//! rounding), seeded with break points at σ = 1.5 and 3 within range that
//! split the Gaussian's dynamic range.

use bilby::{AdaptiveIntegrator, GKPair};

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

/// Rate of the exponential map v = −C·ln(1 − s); see the module docs.
pub const MAP_RATE: f64 = MAP_C;
const MAP_C: f64 = 4.0;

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
    let integrator = AdaptiveIntegrator::default()
        .with_pair(GKPair::G7K15)
        .with_abs_tol(tolerance)
        .with_rel_tol(0.0)
        .with_max_evals(MAX_EVALUATIONS);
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
        let b2 = b * b;
        integrator.integrate(0.0, s_end, |s: f64| {
            let r = 1.0 - s;
            let v = -MAP_C * (-s).ln_1p();
            let w2 = (b2 + 2.0 * delta * v).max(0.0);
            if w2 == 0.0 {
                0.0
            } else {
                MAP_C * (r * r * r) / w2.sqrt()
            }
        })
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
        let breaks: Vec<f64> = [2.0, 8.0, 20.0]
            .into_iter()
            .map(u_at)
            .filter(|&u| u < u_end * 0.999)
            .collect();
        integrator
            .integrate_with_breaks(0.0, u_end, &breaks, |u: f64| (-(b * u + d * u * u)).exp())
            .map(|mut r| {
                if t > cut {
                    r.error_estimate += (-cut).exp();
                }
                r
            })
    };
    match result {
        Ok(r) => Estimate {
            value: r.value,
            error: r.error_estimate,
            evaluations: r.num_evals,
            converged: r.converged || r.roundoff_limited,
        },
        // Only invalid settings make bilby refuse; report non-convergence.
        Err(_) => Estimate {
            value: f64::NAN,
            error: f64::INFINITY,
            evaluations: 0,
            converged: false,
        },
    }
}

/// Below this distance of 1/w's singularity from the range, the u-space form is used.
const SINGULAR_DISTANCE: f64 = 1.0;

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
