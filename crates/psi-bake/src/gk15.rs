//! Globally adaptive 7/15-point Gauss–Kronrod quadrature with QUADPACK's
//! error estimate, allocation-free.
//!
//! Nodes and weights are QUADPACK's `qk15` (Piessens, de Doncker-Kapenga,
//! Überhuber & Kahaner, *QUADPACK*, Springer 1983), also in Boost.Math and
//! bilby. The Kronrod rule K₁₅ integrates polynomials of degree ≤ 22 exactly,
//! the embedded Gauss rule G₇ those of degree ≤ 13 (tested below).
//!
//! Method: integrate every initial interval (split at the break points)
//! with K₁₅ and G₇; while the sum of the panel estimates (QUADPACK's, see
//! `error_estimate`) exceeds the target, bisect the panel with the largest
//! estimate. Panels live in a fixed array, so a call allocates
//! nothing; when the array or the evaluation budget is exhausted the best
//! value is returned with `converged = false`.
//!
//! Why not bilby's `AdaptiveIntegrator`: see [`crate::quadrature`].

/// Positive Kronrod abscissae on [−1, 1], outermost first; odd indices
/// (1, 3, 5) and the centre (7) are the Gauss nodes.
pub(crate) const XGK: [f64; 8] = [
    0.991_455_371_120_812_639_206_854_697_526_329,
    0.949_107_912_342_758_524_526_189_684_047_851,
    0.864_864_423_359_769_072_789_712_788_640_926,
    0.741_531_185_599_394_439_863_864_773_280_788,
    0.586_087_235_467_691_130_294_144_845_693_013,
    0.405_845_151_377_397_166_906_606_412_076_961,
    0.207_784_955_007_898_467_600_689_403_773_245,
    0.0,
];
/// Kronrod weights for `XGK`.
pub(crate) const WGK: [f64; 8] = [
    0.022_935_322_010_529_224_963_732_008_058_970,
    0.063_092_092_629_978_553_290_700_663_189_204,
    0.104_790_010_322_250_183_839_876_322_541_518,
    0.140_653_259_715_525_918_745_189_590_510_238,
    0.169_004_726_639_267_902_826_583_426_598_550,
    0.190_350_578_064_785_409_913_256_402_421_014,
    0.204_432_940_075_298_892_414_161_999_234_649,
    0.209_482_141_084_727_828_012_999_174_891_714,
];
/// Gauss weights for `XGK[1]`, `XGK[3]`, `XGK[5]` and the centre.
pub(crate) const WG: [f64; 4] = [
    0.129_484_966_168_869_693_270_611_432_679_082,
    0.279_705_391_489_276_667_901_467_771_423_780,
    0.381_830_050_505_118_944_950_369_775_488_975,
    0.417_959_183_673_469_387_755_102_040_816_327,
];

/// Evaluations one panel takes.
pub const PANEL_EVALUATIONS: usize = 15;
/// Most panels held at once.
const MAX_PANELS: usize = 128;

/// The result of [`integrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The integral (sum of the panels' Kronrod values).
    pub value: f64,
    /// The sum of the panels' error estimates.
    pub error: f64,
    /// Integrand evaluations.
    pub evaluations: usize,
    /// Whether `error` ≤ the target.
    pub converged: bool,
}

#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Panel {
    a: f64,
    b: f64,
    value: f64,
    error: f64,
}

/// QUADPACK's estimate (dqk15): δ = |K − G| scaled as asc·min(1, (200δ/asc)^1.5),
/// where asc = ∫|f − f̄|, and floored at 50·ε·∫|f|.
fn error_estimate(delta: f64, asc: f64, abs: f64) -> f64 {
    let mut e = delta;
    if asc != 0.0 && e != 0.0 {
        // (200δ/asc)^1.5, as x·√x (powf costs as much as a panel's arithmetic).
        let x = 200.0 * e / asc;
        e = asc * (x * x.sqrt()).min(1.0);
    }
    if abs > f64::MIN_POSITIVE / (50.0 * f64::EPSILON) {
        e = e.max(50.0 * f64::EPSILON * abs);
    }
    e
}

/// Something to integrate: one point at a time, or the 15 points of a
/// panel at once (padded to 16), which an implementation may vectorise.
pub trait Integrand {
    /// f(x).
    fn at(&self, x: f64) -> f64;
    /// f at 16 points; the default calls [`Integrand::at`] on each.
    fn at16(&self, x: &[f64; 16], out: &mut [f64; 16]) {
        for (o, &x) in out.iter_mut().zip(x) {
            *o = self.at(x);
        }
    }
}

impl<F: Fn(f64) -> f64> Integrand for F {
    fn at(&self, x: f64) -> f64 {
        self(x)
    }
}

/// One integral to compute: ∫ over [lo, hi] split at `breaks[..nb]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Job<F> {
    pub(crate) form: F,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) breaks: [f64; 3],
    pub(crate) nb: usize,
}

/// The 16 points of a panel on [a, b]: the centre, then −x and +x for each
/// Kronrod abscissa, then a spare (the centre again). Shared with the lane
/// engine ([`crate::lanes`]), which must place the nodes identically.
#[inline]
pub(crate) fn nodes(a: f64, b: f64) -> [f64; 16] {
    let half = 0.5 * (b - a);
    let mid = a + half;
    let mut xs = [mid; 16];
    for i in 0..7 {
        let dx = half * XGK[i];
        xs[1 + 2 * i] = mid - dx;
        xs[2 + 2 * i] = mid + dx;
    }
    xs
}

/// K₁₅ and its error estimate from the integrand at [`nodes`]`(a, b)`.
/// The lane engine performs the same operations in the same order.
#[inline]
pub(crate) fn reduce(a: f64, b: f64, fx: &[f64; 16]) -> Panel {
    let half = 0.5 * (b - a);
    let fc = fx[0];
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    let mut abs = WGK[7] * fc.abs();
    for i in 0..7 {
        let (f1, f2) = (fx[1 + 2 * i], fx[2 + 2 * i]);
        k += WGK[i] * (f1 + f2);
        abs += WGK[i] * (f1.abs() + f2.abs());
        if i % 2 == 1 {
            g += WG[i / 2] * (f1 + f2);
        }
    }
    // ∫|f − mean| by the Kronrod rule, the scale of QUADPACK's estimate.
    let mean = 0.5 * k;
    let mut asc = WGK[7] * (fc - mean).abs();
    for i in 0..7 {
        asc += WGK[i] * ((fx[1 + 2 * i] - mean).abs() + (fx[2 + 2 * i] - mean).abs());
    }
    let (k, g, abs, asc) = (k * half, g * half, abs * half.abs(), asc * half.abs());
    Panel::from_sums(a, b, k, g, abs, asc)
}

impl Panel {
    /// The panel on [a, b] from its Kronrod value `k`, Gauss value `g`,
    /// ∫|f| and ∫|f − mean|.
    #[inline]
    pub(crate) fn from_sums(a: f64, b: f64, k: f64, g: f64, abs: f64, asc: f64) -> Panel {
        Panel {
            a,
            b,
            value: k,
            error: error_estimate((k - g).abs(), asc, abs),
        }
    }
}

/// K₁₅ and its error estimate on one panel.
fn panel(a: f64, b: f64, f: &impl Integrand) -> Panel {
    let xs = nodes(a, b);
    let mut fx = [0.0; 16];
    f.at16(&xs, &mut fx);
    reduce(a, b, &fx)
}

/// The globally adaptive loop as a state machine, so that one driver can
/// advance several integrals at once (the lane engine evaluates one panel
/// of each of eight integrals per step) while every integral takes exactly
/// the steps it would take alone.
///
/// Drive it as [`integrate`] does: while [`Adaptive::pending`] gives an
/// interval, evaluate that panel and [`Adaptive::accept`] it; then
/// [`Adaptive::advance`] either queues the two halves of the worst panel or
/// returns the outcome.
#[derive(Debug, Clone)]
pub(crate) struct Adaptive {
    panels: [Panel; MAX_PANELS],
    n: usize,
    /// Slots whose panel is still to be evaluated, in order.
    queue: [u8; MAX_PANELS],
    head: usize,
    len: usize,
    evaluations: usize,
    tolerance: f64,
    max_evaluations: usize,
}

impl Adaptive {
    /// Start ∫ₐᵇ, split first at `breaks`.
    pub(crate) fn new(
        a: f64,
        b: f64,
        breaks: &[f64],
        tolerance: f64,
        max_evaluations: usize,
    ) -> Adaptive {
        let mut s = Adaptive {
            panels: [Panel::default(); MAX_PANELS],
            n: 0,
            queue: [0; MAX_PANELS],
            head: 0,
            len: 0,
            evaluations: 0,
            tolerance,
            max_evaluations,
        };
        s.reset(a, b, breaks, tolerance, max_evaluations);
        s
    }

    /// Start a new integral in this state (as [`Adaptive::new`], without
    /// clearing the panel array: slots at and above `n` are never read).
    pub(crate) fn reset(
        &mut self,
        a: f64,
        b: f64,
        breaks: &[f64],
        tolerance: f64,
        max_evaluations: usize,
    ) {
        self.n = 0;
        self.head = 0;
        self.len = 0;
        self.tolerance = tolerance;
        self.max_evaluations = max_evaluations;
        let mut lo = a;
        for &hi in breaks.iter().chain(std::iter::once(&b)) {
            if hi > lo && self.n < MAX_PANELS {
                self.panels[self.n] = Panel {
                    a: lo,
                    b: hi,
                    ..Panel::default()
                };
                self.push(self.n);
                self.n += 1;
                lo = hi;
            }
        }
        self.evaluations = self.n * PANEL_EVALUATIONS;
    }

    fn push(&mut self, slot: usize) {
        // At most MAX_PANELS slots are ever queued at once, and slot < MAX_PANELS.
        self.queue[(self.head + self.len) % MAX_PANELS] = slot as u8;
        self.len += 1;
    }

    /// The next interval to evaluate, if any.
    pub(crate) fn pending(&self) -> Option<(f64, f64)> {
        (self.len > 0).then(|| {
            let p = &self.panels[usize::from(self.queue[self.head])];
            (p.a, p.b)
        })
    }

    /// The panel of the interval [`Adaptive::pending`] gave.
    pub(crate) fn accept(&mut self, p: Panel) {
        if self.len > 0 {
            self.panels[usize::from(self.queue[self.head])] = p;
            self.head = (self.head + 1) % MAX_PANELS;
            self.len -= 1;
        }
    }

    /// With nothing pending: the outcome if the target or a limit is
    /// reached, else `None` with the halves of the worst panel queued.
    pub(crate) fn advance(&mut self) -> Option<Outcome> {
        let n = self.n;
        let (value, error) = self.panels[..n]
            .iter()
            .fold((0.0, 0.0), |(v, e), p| (v + p.value, e + p.error));
        let done = Outcome {
            value,
            error,
            evaluations: self.evaluations,
            converged: error <= self.tolerance,
        };
        if error <= self.tolerance
            || n + 1 > MAX_PANELS
            || self.evaluations + 2 * PANEL_EVALUATIONS > self.max_evaluations
        {
            return Some(done);
        }
        // Bisect the worst panel.
        let mut worst = 0;
        for i in 1..n {
            if self.panels[i].error > self.panels[worst].error {
                worst = i;
            }
        }
        let p = self.panels[worst];
        let mid = p.a + 0.5 * (p.b - p.a);
        if !(mid > p.a && mid < p.b) {
            // The panel cannot be split further in f64: accept what we have.
            return Some(done);
        }
        self.panels[worst] = Panel { b: mid, ..p };
        self.panels[n] = Panel { a: mid, ..p };
        self.n += 1;
        self.push(worst);
        self.push(n);
        self.evaluations += 2 * PANEL_EVALUATIONS;
        None
    }
}

/// ∫ₐᵇ f to an absolute `tolerance`, split first at `breaks` (which must lie
/// inside (a, b), ascending), using at most `max_evaluations`.
pub fn integrate(
    a: f64,
    b: f64,
    breaks: &[f64],
    tolerance: f64,
    max_evaluations: usize,
    f: impl Integrand,
) -> Outcome {
    let mut s = Adaptive::new(a, b, breaks, tolerance, max_evaluations);
    loop {
        while let Some((lo, hi)) = s.pending() {
            s.accept(panel(lo, hi, &f));
        }
        if let Some(out) = s.advance() {
            return out;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_degrees() {
        // K15 is exact to degree 22 and G7 to degree 13: on [0, 1], xᵐ
        // integrates to 1/(m + 1).
        for m in 0..=22 {
            let p = panel(0.0, 1.0, &|x: f64| x.powi(m));
            let want = 1.0 / (m as f64 + 1.0);
            assert!(
                (p.value - want).abs() < 1e-15,
                "K15 degree {m}: {} vs {want}",
                p.value
            );
            if m <= 13 {
                assert!(
                    p.error <= 1.2e-14,
                    "G7 degree {m} should be exact: error {}",
                    p.error
                );
            }
        }
        let p = panel(0.0, 1.0, &|x: f64| x.powi(14));
        assert!(p.error > 1e-9, "G7 must not be exact for degree 14");
    }

    #[test]
    fn known_integrals() {
        let r = integrate(0.0, std::f64::consts::PI, &[], 1e-13, 10_000, f64::sin);
        assert!((r.value - 2.0).abs() < 1e-13 && r.converged, "{r:?}");
        // A sharp peak: adaptivity must find it.
        let r = integrate(-1.0, 1.0, &[], 1e-12, 10_000, |x| 1.0 / (1e-4 + x * x));
        let want = 2.0 * 100.0 * (100.0f64).atan();
        assert!((r.value - want).abs() < 1e-9, "{r:?} vs {want}");
        // Break points are honoured.
        let r = integrate(0.0, 2.0, &[1.0], 1e-13, 10_000, |x| {
            if x < 1.0 {
                1.0
            } else {
                3.0
            }
        });
        assert!(
            (r.value - 4.0).abs() < 1e-14 && r.evaluations == 30,
            "{r:?}"
        );
    }

    #[test]
    fn agrees_with_bilby() {
        // The same rule and estimate as bilby's adaptive G7K15, written
        // allocation-free: the values must agree.
        type Case = (f64, f64, fn(f64) -> f64);
        let cases: [Case; 3] = [
            (0.0, 1.0, |x| (-30.0 * x).exp()),
            (0.0, 5.0, |x| (-x * x).exp() * x.cos()),
            (0.0, 1.0, |x| (1.0 - x).powi(7) / (1.0 + 50.0 * x).sqrt()),
        ];
        for (a, b, f) in cases {
            let ours = integrate(a, b, &[], 1e-13, 20_000, f);
            let theirs = bilby::AdaptiveIntegrator::default()
                .with_pair(bilby::GKPair::G7K15)
                .with_abs_tol(1e-13)
                .with_rel_tol(0.0)
                .integrate(a, b, f)
                .unwrap();
            assert!(
                (ours.value - theirs.value).abs() < 2e-13,
                "{ours:?} vs {theirs:?}"
            );
            assert!(ours.converged);
        }
    }

    #[test]
    fn budget_is_respected() {
        let r = integrate(0.0, 1.0, &[], 1e-300, 100, |x: f64| x.sqrt());
        assert!(!r.converged && r.evaluations <= 100, "{r:?}");
    }
}
