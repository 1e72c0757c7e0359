//! The lane engine: eight quadratures advanced together on AVX-512.
//!
//! One panel costs 15 or 31 integrand evaluations. Evaluated for one
//! integral at a time (two or four vectors of eight nodes), a panel is a
//! chain of dependent operations — `ln` or `exp`, a square root, the
//! Kronrod sums — and the core waits on latencies most of the time. Here
//! each of the eight f64 lanes belongs to a different integral: a step
//! evaluates one panel of each, node by node (15 or 31 independent vectors,
//! four at a time, so the core overlaps them), and the Kronrod and Gauss
//! sums run down the lanes. A lane whose integral is done takes the next
//! one from the list at once, so the lanes stay busy until the list runs
//! out.
//!
//! Every lane performs the same IEEE operations in the same order as
//! [`crate::gk::integrate`] does for that integral alone — the nodes of
//! [`crate::gk::nodes`], the sums of [`crate::gk::reduce`], the
//! integrand's scalar form, the same [`Adaptive`] state machine — so the
//! results are bit-identical to the scalar path's, whatever else shares the
//! vector (tested in [`crate::quadrature`]).

use core::arch::x86_64::*;

use crate::gk::{Adaptive, Integrand, Job, Outcome, Panel, Rule};

/// A family of integrands with two parameters, evaluated with one integral
/// (one pair of parameters) per lane.
pub(crate) trait LaneForm: Integrand + Copy {
    /// The two parameters of this integrand.
    fn params(&self) -> [f64; 2];
    /// f(x) on N vectors of eight lanes, in place, lane ℓ with parameters
    /// (p0[ℓ], p1[ℓ]): the same operations as [`Integrand::at`] on each lane.
    ///
    /// # Safety
    /// Needs AVX-512F.
    unsafe fn at8n<const N: usize>(p0: __m512d, p1: __m512d, x: &mut [__m512d; N]);
}

/// One panel of each lane's integral by `rule` (N = 2H − 1 nodes):
/// [`crate::gk::nodes`] and [`crate::gk::reduce`] down the lanes.
#[target_feature(enable = "avx512f")]
fn panel8<F: LaneForm, const H: usize, const G: usize, const P: usize, const N: usize>(
    rule: &Rule<H, G, P>,
    lo: &[f64; 8],
    hi: &[f64; 8],
    p: &[[f64; 8]; 2],
) -> [Panel; 8] {
    const { assert!(N == 2 * H - 1) };
    // SAFETY: the arrays hold 8 f64 each; AVX-512F is enabled on this function.
    let (vlo, vhi, p0, p1) = unsafe {
        (
            _mm512_loadu_pd(lo.as_ptr()),
            _mm512_loadu_pd(hi.as_ptr()),
            _mm512_loadu_pd(p[0].as_ptr()),
            _mm512_loadu_pd(p[1].as_ptr()),
        )
    };
    let half = _mm512_mul_pd(_mm512_set1_pd(0.5), _mm512_sub_pd(vhi, vlo));
    let mid = _mm512_add_pd(vlo, half);
    let mut xs = [mid; N];
    for i in 0..H - 1 {
        let dx = _mm512_mul_pd(half, _mm512_set1_pd(rule.xgk[i]));
        xs[1 + 2 * i] = _mm512_sub_pd(mid, dx);
        xs[2 + 2 * i] = _mm512_add_pd(mid, dx);
    }
    // SAFETY (calls of at8n): AVX-512F is enabled on this function.
    let mut fx = xs;
    // Four vectors at a time: four independent chains keep the FMA pipes
    // busy, and four fit in registers (whole-array steps spilled and copied
    // the arrays, about a tenth of the time at 31 nodes).
    let (blocks, rest) = fx.as_chunks_mut::<4>();
    for block in blocks {
        unsafe { F::at8n(p0, p1, block) };
    }
    if let Some(&first) = rest.first() {
        let mut pad = [first; 4];
        pad[..rest.len()].copy_from_slice(rest);
        unsafe { F::at8n(p0, p1, &mut pad) };
        rest.copy_from_slice(&pad[..rest.len()]);
    }
    let fc = fx[0];
    let wc = _mm512_set1_pd(rule.wgk[H - 1]);
    let mut k = _mm512_mul_pd(wc, fc);
    let mut g = _mm512_mul_pd(_mm512_set1_pd(rule.wg[G - 1]), fc);
    let mut abs = _mm512_mul_pd(wc, _mm512_abs_pd(fc));
    for i in 0..H - 1 {
        let (f1, f2) = (fx[1 + 2 * i], fx[2 + 2 * i]);
        let w = _mm512_set1_pd(rule.wgk[i]);
        let sum = _mm512_add_pd(f1, f2);
        k = _mm512_add_pd(k, _mm512_mul_pd(w, sum));
        abs = _mm512_add_pd(
            abs,
            _mm512_mul_pd(w, _mm512_add_pd(_mm512_abs_pd(f1), _mm512_abs_pd(f2))),
        );
        if i % 2 == 1 {
            g = _mm512_add_pd(g, _mm512_mul_pd(_mm512_set1_pd(rule.wg[i / 2]), sum));
        }
    }
    let mean = _mm512_mul_pd(_mm512_set1_pd(0.5), k);
    let mut asc = _mm512_mul_pd(wc, _mm512_abs_pd(_mm512_sub_pd(fc, mean)));
    for i in 0..H - 1 {
        let d1 = _mm512_abs_pd(_mm512_sub_pd(fx[1 + 2 * i], mean));
        let d2 = _mm512_abs_pd(_mm512_sub_pd(fx[2 + 2 * i], mean));
        asc = _mm512_add_pd(
            asc,
            _mm512_mul_pd(_mm512_set1_pd(rule.wgk[i]), _mm512_add_pd(d1, d2)),
        );
    }
    let ahalf = _mm512_abs_pd(half);
    let sums = [
        _mm512_mul_pd(k, half),
        _mm512_mul_pd(g, half),
        _mm512_mul_pd(abs, ahalf),
        _mm512_mul_pd(asc, ahalf),
    ];
    let mut out = [[0.0f64; 8]; 4];
    for (o, v) in out.iter_mut().zip(sums) {
        // SAFETY: `o` holds 8 f64.
        unsafe { _mm512_storeu_pd(o.as_mut_ptr(), v) };
    }
    core::array::from_fn(|l| {
        Panel::from_sums(lo[l], hi[l], out[0][l], out[1][l], out[2][l], out[3][l])
    })
}

/// Run every job and hand each outcome to `done(index, outcome)` (in the
/// order the jobs finish).
///
/// # Safety
/// Needs AVX-512F.
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn run<
    F: LaneForm,
    const H: usize,
    const G: usize,
    const P: usize,
    const N: usize,
>(
    rule: &Rule<H, G, P>,
    jobs: &[Job<F>],
    tolerance: f64,
    max_evaluations: usize,
    mut done: impl FnMut(usize, Outcome),
) {
    let mut states: Vec<Adaptive> = (0..8)
        .map(|_| Adaptive::new(tolerance, max_evaluations, N))
        .collect();
    let mut lanes = Lanes {
        jobs,
        job_of: [IDLE; 8],
        params: [[0.0f64; 8]; 2],
        next: 0,
    };
    for (l, state) in states.iter_mut().enumerate() {
        lanes.start(l, state);
        lanes.settle(l, state, &mut done);
    }
    loop {
        // Idle lanes integrate an empty dummy panel whose result is dropped.
        let mut lo = [0.0f64; 8];
        let mut hi = [0.0f64; 8];
        let mut busy = false;
        for (l, state) in states.iter().enumerate() {
            if lanes.job_of[l] != IDLE {
                if let Some((a, b)) = state.pending() {
                    lo[l] = a;
                    hi[l] = b;
                    busy = true;
                }
            }
        }
        if !busy {
            return;
        }
        let panels = panel8::<F, H, G, P, N>(rule, &lo, &hi, &lanes.params);
        for (l, state) in states.iter_mut().enumerate() {
            if lanes.job_of[l] != IDLE {
                state.accept(panels[l]);
                lanes.settle(l, state, &mut done);
            }
        }
    }
}

const IDLE: usize = usize::MAX;

/// The jobs, which one each lane runs, and the lanes' integrand parameters.
struct Lanes<'a, F> {
    jobs: &'a [Job<F>],
    job_of: [usize; 8],
    params: [[f64; 8]; 2],
    next: usize,
}

impl<F: LaneForm> Lanes<'_, F> {
    /// Give lane `l` the next job, or mark it idle when none is left.
    fn start(&mut self, l: usize, state: &mut Adaptive) {
        if let Some(job) = self.jobs.get(self.next) {
            state.start(job.lo, job.hi, &[]);
            let [p0, p1] = job.form.params();
            self.params[0][l] = p0;
            self.params[1][l] = p1;
            self.job_of[l] = self.next;
            self.next += 1;
        } else {
            self.job_of[l] = IDLE;
        }
    }

    /// Advance lane `l` until it has a panel to evaluate or runs dry,
    /// finishing integrals (and starting the next ones) on the way.
    fn settle(&mut self, l: usize, state: &mut Adaptive, done: &mut impl FnMut(usize, Outcome)) {
        while self.job_of[l] != IDLE && state.pending().is_none() {
            if let Some(outcome) = state.advance() {
                done(self.job_of[l], outcome);
                self.start(l, state);
            }
        }
    }
}
