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

#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;

use crate::gk15::{self, Integrand, Job, Outcome};
#[cfg(target_arch = "x86_64")]
use crate::lanes::LaneForm;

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
    match plan(a, b, tolerance) {
        Plan::Done(e) => e,
        Plan::V(job) => finish(integrate_job(&job, tolerance), 0.0),
        Plan::U(job, tail) => finish(integrate_job(&job, tolerance), tail),
    }
}

/// Ψ at many points, to the error target `tolerance`: the same results, bit
/// for bit, as [`psi`] at each point, faster. With AVX-512 the quadratures
/// run eight at a time, one per vector lane ([`crate::lanes`]).
#[must_use]
pub fn psi_batch(points: &[(f64, f64)], tolerance: f64) -> Vec<Estimate> {
    let mut out = vec![
        Estimate {
            value: 0.0,
            error: 0.0,
            evaluations: 0,
            converged: false,
        };
        points.len()
    ];
    #[cfg(target_arch = "x86_64")]
    if simd_available() {
        let mut v_jobs = Vec::new();
        let mut v_index = Vec::new();
        let mut u_jobs = Vec::new();
        let mut u_index = Vec::new();
        for (i, &(a, b)) in points.iter().enumerate() {
            match plan(a, b, tolerance) {
                Plan::Done(e) => out[i] = e,
                Plan::V(job) => {
                    v_jobs.push(job);
                    v_index.push((i, 0.0));
                }
                Plan::U(job, tail) => {
                    u_jobs.push(job);
                    u_index.push((i, tail));
                }
            }
        }
        // SAFETY: `simd_available` checked AVX-512F.
        unsafe {
            crate::lanes::run(&v_jobs, tolerance, MAX_EVALUATIONS, |j, o| {
                let (i, tail) = v_index[j];
                out[i] = finish(o, tail);
            });
            crate::lanes::run(&u_jobs, tolerance, MAX_EVALUATIONS, |j, o| {
                let (i, tail) = u_index[j];
                out[i] = finish(o, tail);
            });
        }
        return out;
    }
    for (o, &(a, b)) in out.iter_mut().zip(points) {
        *o = psi(a, b, tolerance);
    }
    out
}

/// How one entry is computed.
enum Plan {
    /// A limit, no quadrature.
    Done(Estimate),
    /// The v-form.
    V(Job<VForm>),
    /// The u-form, and the dropped tail to add to its error estimate.
    U(Job<UForm>, f64),
}

fn integrate_job<F: Integrand + Copy>(job: &Job<F>, tolerance: f64) -> Outcome {
    let breaks = &job.breaks[..job.nb.min(job.breaks.len())];
    gk15::integrate(job.lo, job.hi, breaks, tolerance, MAX_EVALUATIONS, job.form)
}

fn finish(o: Outcome, tail: f64) -> Estimate {
    let Outcome {
        value,
        error,
        evaluations,
        converged,
    } = o;
    Estimate {
        value,
        error: if tail > 0.0 { error + tail } else { error },
        evaluations,
        converged,
    }
}

/// The form, range and break points of Ψ(a, b)'s quadrature.
fn plan(a: f64, b: f64, tolerance: f64) -> Plan {
    if a == f64::INFINITY || b == f64::INFINITY {
        return Plan::Done(Estimate {
            value: 0.0,
            error: 0.0,
            evaluations: 0,
            converged: true,
        });
    }
    if a == 0.0 && b == 0.0 {
        return Plan::Done(Estimate {
            value: 1.0,
            error: 0.0,
            evaluations: 0,
            converged: true,
        });
    }
    let t = 0.5 * a + 0.5 * b;
    let delta = a - b;
    let cut = cut_depth(tolerance);
    // Distance in v from the range [0, T] to the singularity of 1/w.
    let distance = if delta > 0.0 {
        b * b / (2.0 * delta)
    } else if delta < 0.0 {
        if t > cut {
            f64::INFINITY
        } else {
            a * a / (-2.0 * delta)
        }
    } else {
        f64::INFINITY
    };
    if distance >= SINGULAR_DISTANCE {
        // v-space, exponential map v = −C ln(1 − s): e^(−v) dv = C (1 − s)^(C−1) ds.
        let s_end = -(-t / MAP_C).exp_m1();
        return Plan::V(Job {
            form: VForm::new(b * b, delta),
            lo: 0.0,
            hi: s_end,
            breaks: [0.0; 3],
            nb: 0,
        });
    }
    // u-space: the integrand exp(−φ(u)) is entire; break where φ = 2, 8, 20
    // and stop where φ reaches the cut depth.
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
    let tail = if t > cut { (-cut).exp() } else { 0.0 };
    Plan::U(
        Job {
            form: UForm::new(b, d),
            lo: 0.0,
            hi: u_end,
            breaks,
            nb,
        },
        tail,
    )
}

/// The v-form integrand C(1 − s)^(C−1)/w(v(s)), v = −C·ln(1 − s),
/// w = √(b² + 2(a − b)v).
#[derive(Debug, Clone, Copy)]
struct VForm {
    b2: f64,
    two_delta: f64,
    simd: bool,
}

impl VForm {
    fn new(b2: f64, delta: f64) -> VForm {
        VForm {
            b2,
            two_delta: 2.0 * delta,
            simd: simd_available(),
        }
    }
}

impl Integrand for VForm {
    /// The same operations as [`VForm::at8`], lane for lane.
    fn at(&self, s: f64) -> f64 {
        let r = 1.0 - s;
        // ln(1 − s) with the rounding of 1 − s corrected, as log1p does.
        let ln1p = crate::simd::ln_scalar(r) - ((r - 1.0) + s) / r;
        let v = -MAP_C * ln1p;
        let w2 = self.two_delta.mul_add(v, self.b2).max(0.0);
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
            unsafe { at16_simd(self, x, out) };
            return;
        }
        for (o, &x) in out.iter_mut().zip(x) {
            *o = self.at(x);
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl LaneForm for VForm {
    fn params(&self) -> [f64; 2] {
        [self.b2, self.two_delta]
    }

    /// [`VForm::at`] on eight lanes, (p0, p1) = (b², 2(a − b)).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn at8(b2: __m512d, two_delta: __m512d, s: __m512d) -> __m512d {
        use crate::simd::ln;
        let one = _mm512_set1_pd(1.0);
        let r = _mm512_sub_pd(one, s);
        // ln(1 − s) with the rounding of 1 − s corrected, as log1p does:
        // ln(r) − ((r − 1) + s)/r.
        let corr = _mm512_div_pd(_mm512_add_pd(_mm512_sub_pd(r, one), s), r);
        let ln1p = _mm512_sub_pd(ln(r), corr);
        let v = _mm512_mul_pd(_mm512_set1_pd(-MAP_C), ln1p);
        let w2 = _mm512_max_pd(_mm512_fmadd_pd(two_delta, v, b2), _mm512_setzero_pd());
        let r2 = _mm512_mul_pd(r, r);
        let r4 = _mm512_mul_pd(r2, r2);
        let r7 = _mm512_mul_pd(_mm512_mul_pd(r4, r2), r);
        let val = _mm512_div_pd(_mm512_mul_pd(_mm512_set1_pd(MAP_C), r7), _mm512_sqrt_pd(w2));
        let zero = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(w2, _mm512_setzero_pd());
        _mm512_mask_blend_pd(zero, val, _mm512_setzero_pd())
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
    /// The same operations as [`UForm::at8`], lane for lane.
    fn at(&self, u: f64) -> f64 {
        crate::simd::exp_scalar(0.0 - (self.d * u).mul_add(u, self.b * u))
    }

    fn at16(&self, x: &[f64; 16], out: &mut [f64; 16]) {
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: `simd` is set only when AVX-512F was detected.
            unsafe { at16_simd(self, x, out) };
            return;
        }
        for (o, &x) in out.iter_mut().zip(x) {
            *o = self.at(x);
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl LaneForm for UForm {
    fn params(&self) -> [f64; 2] {
        [self.b, self.d]
    }

    /// [`UForm::at`] on eight lanes, (p0, p1) = (b, d).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn at8(b: __m512d, d: __m512d, u: __m512d) -> __m512d {
        let bu = _mm512_mul_pd(b, u);
        let phi = _mm512_fmadd_pd(_mm512_mul_pd(d, u), u, bu);
        crate::simd::exp(_mm512_sub_pd(_mm512_setzero_pd(), phi))
    }
}

/// One integrand on a panel's 16 points: two AVX-512 vectors.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn at16_simd<F: LaneForm>(f: &F, x: &[f64; 16], out: &mut [f64; 16]) {
    let [p0, p1] = f.params();
    let (p0, p1) = (_mm512_set1_pd(p0), _mm512_set1_pd(p1));
    for (xs, os) in x.chunks_exact(8).zip(out.chunks_exact_mut(8)) {
        // SAFETY: each chunk holds 8 f64; AVX-512F is enabled here.
        unsafe {
            let v = F::at8(p0, p1, _mm512_loadu_pd(xs.as_ptr()));
            _mm512_storeu_pd(os.as_mut_ptr(), v);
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
    fn batch_is_bit_identical_to_one_at_a_time() {
        // The lane engine must take exactly the steps of the scalar driver,
        // in every regime: a grid of depths from 0 to ∞ on both axes, and
        // pseudo-random points (fixed seed) near the form boundary.
        let depths: Vec<f64> = (0..40)
            .map(|i| {
                if i == 39 {
                    f64::INFINITY
                } else {
                    1e-9 * 3.1f64.powi(i) - 1e-9
                }
            })
            .collect();
        let mut points: Vec<(f64, f64)> = depths
            .iter()
            .flat_map(|&a| depths.iter().map(move |&b| (a, b)))
            .collect();
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let b = 10f64.powf(8.0 * next() - 4.0);
            // a around the branch-point distance b²/(2(a − b)) ≈ SINGULAR_DISTANCE.
            let a = b + b * b / (2.0 * SINGULAR_DISTANCE) * 10f64.powf(2.0 * next() - 1.0);
            points.push((a, b));
            points.push((b, a));
        }
        for tol in [1e-13, 1e-9] {
            let batch = psi_batch(&points, tol);
            for (&(a, b), got) in points.iter().zip(&batch) {
                let want = psi(a, b, tol);
                assert_eq!(got.value.to_bits(), want.value.to_bits(), "({a}, {b})");
                assert_eq!(got.error.to_bits(), want.error.to_bits(), "({a}, {b})");
                assert_eq!(got.evaluations, want.evaluations, "({a}, {b})");
                assert_eq!(got.converged, want.converged, "({a}, {b})");
            }
        }
    }

    #[test]
    fn limits() {
        assert_eq!(psi(0.0, 0.0, 1e-13).value, 1.0);
        assert_eq!(psi(f64::INFINITY, 1.0, 1e-13).value, 0.0);
        assert_eq!(psi(1.0, f64::INFINITY, 1e-13).value, 0.0);
    }
}
