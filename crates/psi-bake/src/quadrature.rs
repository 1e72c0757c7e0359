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
//! estimate).
//!
//! # Rules and error estimate
//!
//! Globally adaptive Gauss–Kronrod ([`crate::gk`]) with QUADPACK's error
//! estimate: the panel with the largest estimate is bisected until the sum
//! of estimates is within the target. The v-form takes the 7/15-point pair
//! (one panel does for most entries); the u-form, whose integrand falls by
//! e^(−V) across its range, the 15/31-point pair, which resolves it in one
//! panel about three times in four where the 15-point pair needed four
//! panels split at φ = 2, 8, 20 (study: `rule_study` below; figures in
//! docs/performance.md). bilby's `AdaptiveIntegrator` computes the same
//! thing and was used first (a test holds ours to it); it falls short only
//! in speed, because it builds its rule and a heap on every call.
//!
//! # Speed
//!
//! [`psi_batch`] runs the quadratures eight at a time on AVX-512, one per
//! vector lane (`lanes.rs`), with our own `ln` and `exp`
//! ([`crate::simd`]); the scalar path performs the same IEEE
//! operations, so both give the same bits (tested), and [`psi`] is the
//! one-at-a-time reference. The tests hold the estimate to the true error on
//! 7,000 reference points.

#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;

use crate::gk::{self, Integrand, Job, Outcome, Rule, GK15, GK31};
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
        Plan::V(job) => finish(integrate_v(&job, tolerance), 0.0),
        Plan::U(job, tail) => finish(integrate_u(&job, tolerance), tail),
    }
}

/// Ψ at many points, to the error target `tolerance`: the same results, bit
/// for bit, as [`psi`] at each point, faster. With AVX-512 the quadratures
/// run eight at a time, one per vector lane (`lanes.rs`).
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
        let n = points.len();
        let mut v_jobs = Vec::with_capacity(n);
        let mut v_index = Vec::with_capacity(n);
        let mut u_jobs = Vec::with_capacity(n);
        let mut u_index = Vec::with_capacity(n);
        for (i, &(a, b)) in points.iter().enumerate() {
            match plan(a, b, tolerance) {
                Plan::Done(e) => out[i] = e,
                Plan::V(job) => {
                    v_jobs.push(job);
                    v_index.push(i);
                }
                Plan::U(job, tail) => {
                    u_jobs.push(job);
                    u_index.push((i, tail));
                }
            }
        }
        // SAFETY: `simd_available` checked AVX-512F.
        unsafe {
            // N = 2H − 1 nodes of V_RULE and U_RULE (checked at compile time).
            crate::lanes::run::<_, 8, 4, 16, 15>(
                &V_RULE,
                &v_jobs,
                tolerance,
                MAX_EVALUATIONS,
                |j, o| out[v_index[j]] = finish(o, 0.0),
            );
            crate::lanes::run::<_, 16, 8, 32, 31>(
                &U_RULE,
                &u_jobs,
                tolerance,
                MAX_EVALUATIONS,
                |j, o| {
                    let (i, tail) = u_index[j];
                    out[i] = finish(o, tail);
                },
            );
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

/// The v-form's rule, G7K15: its integrand is smooth, one panel usually
/// does.
const V_RULE: Rule<8, 4, 16> = GK15;
/// The u-form's rule, G15K31: its integrand falls by e^(−V) across the
/// range (V = [`cut_depth`], ~37), which one 31-point panel usually
/// resolves and a 15-point one does not (docs/performance.md).
const U_RULE: Rule<16, 8, 32> = GK31;

fn integrate_v(job: &Job<VForm>, tolerance: f64) -> Outcome {
    gk::integrate(
        &V_RULE,
        job.lo,
        job.hi,
        &[],
        tolerance,
        MAX_EVALUATIONS,
        job.form,
    )
}

fn integrate_u(job: &Job<UForm>, tolerance: f64) -> Outcome {
    gk::integrate(
        &U_RULE,
        job.lo,
        job.hi,
        &[],
        tolerance,
        MAX_EVALUATIONS,
        job.form,
    )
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

/// Below this optical depth T = (a + b)/2, Ψ is its two-term Taylor
/// series (error ≤ T²/2 < 1e-40).
const TINY_DEPTH: f64 = 1e-20;

/// The form and range of Ψ(a, b)'s quadrature.
fn plan(a: f64, b: f64, tolerance: f64) -> Plan {
    plan_with(a, b, tolerance, SINGULAR_DISTANCE)
}

/// [`plan`] with the branch-point distance below which the u-form is used
/// as a parameter (the rule study varies it).
fn plan_with(a: f64, b: f64, tolerance: f64, singular_distance: f64) -> Plan {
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
    if t < TINY_DEPTH {
        // Ψ = 1 − (a/6 + b/3) + R with 0 ≤ R ≤ T²/2: the quadratures would
        // square depths this small into underflow (b² = 0 made the v-form's
        // integrand vanish, and Ψ(1e-200, 1e-200) came out 0).
        return Plan::Done(Estimate {
            value: 1.0 - (a / 6.0 + b / 3.0),
            error: 0.5 * t * t,
            evaluations: 0,
            converged: true,
        });
    }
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
    if distance >= singular_distance {
        // v-space, exponential map v = −C ln(1 − s): e^(−v) dv = C (1 − s)^(C−1) ds.
        let s_end = -(-t / MAP_C).exp_m1();
        return Plan::V(Job {
            form: VForm {
                b2: b * b,
                two_delta: 2.0 * delta,
            },
            lo: 0.0,
            hi: s_end,
        });
    }
    // u-space: the integrand exp(−φ(u)) is entire; stop where φ reaches
    // the cut depth.
    let d = 0.5 * delta;
    let u_end = if t > cut {
        // The smallest u ≥ 0 with b u + d u² = cut.
        let u = if d.abs() < 1e-300 {
            cut / b
        } else {
            let disc = b * b + 4.0 * d * cut;
            if disc <= 0.0 {
                f64::INFINITY
            } else {
                2.0 * cut / (b + disc.sqrt())
            }
        };
        u.min(1.0)
    } else {
        1.0
    };
    let tail = if t > cut { (-cut).exp() } else { 0.0 };
    Plan::U(
        Job {
            form: UForm { b, d },
            lo: 0.0,
            hi: u_end,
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
}

impl Integrand for VForm {
    /// The same operations as the vector form (`at8n`), lane for lane.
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

    fn at_all(&self, x: &[f64], out: &mut [f64]) {
        at_all(self, x, out);
    }
}

#[cfg(target_arch = "x86_64")]
impl LaneForm for VForm {
    fn params(&self) -> [f64; 2] {
        [self.b2, self.two_delta]
    }

    /// [`VForm::at`] on N × 8 lanes, (p0, p1) = (b², 2(a − b)).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn at8n<const N: usize>(b2: __m512d, two_delta: __m512d, x: &mut [__m512d; N]) {
        use crate::simd::ln_n;
        let one = _mm512_set1_pd(1.0);
        let mut r = *x;
        let mut corr = *x;
        for j in 0..N {
            r[j] = _mm512_sub_pd(one, x[j]);
            // ln(1 − s) with the rounding of 1 − s corrected (see `at`).
            corr[j] = _mm512_div_pd(_mm512_add_pd(_mm512_sub_pd(r[j], one), x[j]), r[j]);
        }
        let mut ln_r = r;
        ln_n(&mut ln_r);
        let mut w2 = r;
        let mut r7 = r;
        for j in 0..N {
            let ln1p = _mm512_sub_pd(ln_r[j], corr[j]);
            let v = _mm512_mul_pd(_mm512_set1_pd(-MAP_C), ln1p);
            w2[j] = _mm512_max_pd(_mm512_fmadd_pd(two_delta, v, b2), _mm512_setzero_pd());
            let r2 = _mm512_mul_pd(r[j], r[j]);
            let r4 = _mm512_mul_pd(r2, r2);
            r7[j] = _mm512_mul_pd(_mm512_mul_pd(r4, r2), r[j]);
        }
        for j in 0..N {
            let val = _mm512_div_pd(
                _mm512_mul_pd(_mm512_set1_pd(MAP_C), r7[j]),
                _mm512_sqrt_pd(w2[j]),
            );
            let zero = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(w2[j], _mm512_setzero_pd());
            x[j] = _mm512_mask_blend_pd(zero, val, _mm512_setzero_pd());
        }
    }
}

/// The u-form integrand exp(−(b·u + d·u²)).
#[derive(Debug, Clone, Copy)]
struct UForm {
    b: f64,
    d: f64,
}

impl Integrand for UForm {
    /// The same operations as the vector form (`at8n`), lane for lane.
    fn at(&self, u: f64) -> f64 {
        crate::simd::exp_scalar(0.0 - (self.d * u).mul_add(u, self.b * u))
    }

    fn at_all(&self, x: &[f64], out: &mut [f64]) {
        at_all(self, x, out);
    }
}

#[cfg(target_arch = "x86_64")]
impl LaneForm for UForm {
    fn params(&self) -> [f64; 2] {
        [self.b, self.d]
    }

    /// [`UForm::at`] on N × 8 lanes, (p0, p1) = (b, d).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn at8n<const N: usize>(b: __m512d, d: __m512d, u: &mut [__m512d; N]) {
        for j in 0..N {
            let bu = _mm512_mul_pd(b, u[j]);
            let phi = _mm512_fmadd_pd(_mm512_mul_pd(d, u[j]), u[j], bu);
            u[j] = _mm512_sub_pd(_mm512_setzero_pd(), phi);
        }
        crate::simd::exp_n(u);
    }
}

/// One integrand at many points: eight lanes at a time where AVX-512F is
/// available (and `PSI_BAKE_SCALAR` unset), else by the scalar form, which
/// gives the same bits.
#[cfg(target_arch = "x86_64")]
fn at_all<F: LaneForm>(f: &F, x: &[f64], out: &mut [f64]) {
    if simd_available() {
        // SAFETY: `simd_available` checked AVX-512F.
        unsafe { at_all_simd(f, x, out) };
    } else {
        for (o, &x) in out.iter_mut().zip(x) {
            *o = f.at(x);
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn at_all<F: Integrand>(f: &F, x: &[f64], out: &mut [f64]) {
    for (o, &x) in out.iter_mut().zip(x) {
        *o = f.at(x);
    }
}

/// [`at_all`] on AVX-512 (the tail, if any, by the scalar form).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn at_all_simd<F: LaneForm>(f: &F, x: &[f64], out: &mut [f64]) {
    let [p0, p1] = f.params();
    let (p0, p1) = (_mm512_set1_pd(p0), _mm512_set1_pd(p1));
    let mut xs = x.chunks_exact(8);
    let mut os = out.chunks_exact_mut(8);
    for (xc, oc) in (&mut xs).zip(&mut os) {
        // SAFETY: each chunk holds 8 f64; AVX-512F is enabled here.
        unsafe {
            let mut v = [_mm512_loadu_pd(xc.as_ptr())];
            F::at8n(p0, p1, &mut v);
            _mm512_storeu_pd(oc.as_mut_ptr(), v[0]);
        }
    }
    for (o, &x) in os.into_remainder().iter_mut().zip(xs.remainder()) {
        *o = f.at(x);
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

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_integrands_match_the_scalar_ones_bit_for_bit() {
        if !crate::simd::available() {
            eprintln!("skipped: no AVX-512F");
            return;
        }
        let mut checked = 0;
        for &b in &[0.0, 1e-30, 3e-7, 0.02, 0.4, 1.0, 7.0, 300.0, 1e6, 1e12] {
            for &a in &[0.0, 1e-30, 1e-5, 0.3, 1.0, 9.0, 500.0, 2e6, 1e13] {
                let v = VForm {
                    b2: b * b,
                    two_delta: 2.0 * (a - b),
                };
                let u = UForm {
                    b,
                    d: 0.5 * (a - b),
                };
                for k in 0..64 {
                    // Points across [0, 1) with full mantissas (so that
                    // 1 − x rounds), dense near 0 and near 1.
                    let xs: [f64; 16] = core::array::from_fn(|l| {
                        let x = (f64::from(k) * 0.618_033_988_749_894_9
                            + f64::from(l as u8) * 0.414_213_562_373_095_1)
                            .fract();
                        if l % 2 == 0 {
                            x * x * x
                        } else {
                            1.0 - (1.0 - x).powi(5)
                        }
                    });
                    for (name, f) in [("v", &v as &dyn Integrand), ("u", &u as &dyn Integrand)] {
                        let mut out = [0.0; 16];
                        match name {
                            "v" => unsafe { at_all_simd(&v, &xs, &mut out) },
                            _ => unsafe { at_all_simd(&u, &xs, &mut out) },
                        }
                        for l in 0..16 {
                            let want = f.at(xs[l]);
                            assert_eq!(
                                out[l].to_bits(),
                                want.to_bits(),
                                "{name}-form a={a} b={b} x={}: {} vs {want}",
                                xs[l],
                                out[l]
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 10 * 9 * 64 * 2 * 16);
    }

    #[test]
    fn limits() {
        assert_eq!(psi(0.0, 0.0, 1e-13).value, 1.0);
        // Depths so small that their squares underflow (a bug once: 0).
        for (a, b) in [
            (1e-200, 1e-200),
            (1e-300, 0.0),
            (0.0, 5e-324),
            (1e-21, 3e-21),
        ] {
            let q = psi(a, b, 1e-13);
            assert!(
                (q.value - exact::psi(a, b)).abs() < 1e-15 && q.converged,
                "({a}, {b}): {q:?}"
            );
        }
        // Just above the series' threshold, the quadratures agree with it.
        for (a, b) in [(1e-19, 1e-19), (3e-18, 0.0), (0.0, 2e-19), (1e-150, 1e-150)] {
            let q = psi(a, b, 1e-13);
            assert!(
                (q.value - 1.0).abs() < 1e-13 && q.converged,
                "({a}, {b}): {q:?}"
            );
        }
        assert_eq!(psi(f64::INFINITY, 1.0, 1e-13).value, 0.0);
        assert_eq!(psi(1.0, f64::INFINITY, 1e-13).value, 0.0);
    }
}

/// The study behind the choice of rules and of [`SINGULAR_DISTANCE`]
/// (docs/performance.md): `cargo test --release -p psi-bake --lib
/// rule_study -- --ignored --nocapture`.
#[cfg(test)]
mod rule_study {
    use super::*;

    #[test]
    #[ignore]
    fn mixed_rules() {
        let m_b: psi_lookup::AxisMapping = "power:0.25,scale=2".parse().unwrap();
        let m_f: psi_lookup::AxisMapping = "power:0.5,scale=3".parse().unwrap();
        let n = 128;
        for sd in [0.3, 1.0, 3.0, 10.0, 30.0] {
            for (vp, up) in [
                (bilby::GKPair::G7K15, bilby::GKPair::G15K31),
                (bilby::GKPair::G7K15, bilby::GKPair::G10K21),
                (bilby::GKPair::G10K21, bilby::GKPair::G15K31),
            ] {
                let (mut ev_v, mut nv, mut ev_u, mut nu, mut worst) =
                    (0usize, 0usize, 0usize, 0usize, 0.0f64);
                let (mut pv, mut pu) = (0usize, 0usize);
                for j in 0..n - 1 {
                    for i in 0..n - 1 {
                        let (a, b) = (m_b.node_depth(i, n), m_f.node_depth(j, n));
                        let (lo, hi, is_v, f): (f64, f64, bool, Box<dyn Fn(f64) -> f64>) =
                            match plan_with(a, b, 1e-13, sd) {
                                Plan::Done(_) => continue,
                                Plan::V(job) => {
                                    (job.lo, job.hi, true, Box::new(move |x| job.form.at(x)))
                                }
                                Plan::U(job, _) => {
                                    (job.lo, job.hi, false, Box::new(move |x| job.form.at(x)))
                                }
                            };
                        let pair = if is_v { vp } else { up };
                        let r = bilby::AdaptiveIntegrator::default()
                            .with_pair(pair)
                            .with_abs_tol(1e-13)
                            .with_rel_tol(0.0)
                            .with_max_evals(100_000)
                            .integrate(lo, hi, &f)
                            .unwrap();
                        worst = worst.max((r.value - psi_lookup::exact::psi(a, b)).abs());
                        if is_v {
                            ev_v += r.num_evals;
                            nv += 1;
                            pv += r.num_evals / pair.kronrod_order()
                        } else {
                            ev_u += r.num_evals;
                            nu += 1;
                            pu += r.num_evals / pair.kronrod_order()
                        }
                    }
                }
                println!("sd {sd} {vp:?}/{up:?}: v {nv} {:.1} evals {:.2} panels, u {nu} {:.1} evals {:.2} panels, all {:.1}; worst {worst:.1e}",
                ev_v as f64 / nv as f64, pv as f64 / nv as f64, ev_u as f64 / nu as f64, pu as f64 / nu as f64, (ev_v + ev_u) as f64 / (nv + nu) as f64);
            }
        }
    }
}
