//! Globally adaptive Gauss–Kronrod quadrature with QUADPACK's error
//! estimate, allocation-free, with two rules: 7/15 points and 15/31 points.
//!
//! Nodes and weights are QUADPACK's `qk15` and `qk31` (Piessens, de
//! Doncker-Kapenga, Überhuber & Kahaner, *QUADPACK*, Springer 1983), also in
//! Boost.Math and bilby. K₁₅ integrates polynomials of degree ≤ 22 exactly
//! and its G₇ those of degree ≤ 13; K₃₁ degree ≤ 46 and its G₁₅ degree ≤ 29
//! (tested below).
//!
//! Method: integrate every initial interval (split at the break points)
//! with the Kronrod and the Gauss rule; while the sum of the panel estimates
//! (QUADPACK's, see `error_estimate`) exceeds the target, bisect the panel
//! with the largest estimate. Panels live in a fixed array, so a call
//! allocates nothing; when the array or the evaluation budget is exhausted
//! the best value is returned with `converged = false`.
//!
//! Why not bilby's `AdaptiveIntegrator`: see [`crate::quadrature`].

/// A Gauss–Kronrod pair with an odd number of Gauss nodes (so the centre is
/// a node of both): `H` Kronrod abscissae on [0, 1] (2H − 1 nodes on
/// [−1, 1]), `G` Gauss weights, panels padded to `P` = 2H points.
#[derive(Debug, Clone, Copy)]
pub struct Rule<const H: usize, const G: usize, const P: usize> {
    /// Positive Kronrod abscissae on [−1, 1], outermost first; odd indices
    /// and the centre (the last) are the Gauss nodes.
    pub xgk: [f64; H],
    /// Kronrod weights for `xgk`.
    pub wgk: [f64; H],
    /// Gauss weights for `xgk[1]`, `xgk[3]`, … and the centre.
    pub wg: [f64; G],
}

impl<const H: usize, const G: usize, const P: usize> Rule<H, G, P> {
    /// Integrand evaluations one panel takes.
    pub const EVALUATIONS: usize = 2 * H - 1;
    /// The shape the code relies on, checked when the rule is used.
    const SHAPE: () = assert!(P == 2 * H && 2 * G == H && H >= 2);
}

/// The 7/15-point pair (QUADPACK `qk15`).
pub const GK15: Rule<8, 4, 16> = Rule {
    xgk: [
        0.991_455_371_120_812_639_206_854_697_526_329,
        0.949_107_912_342_758_524_526_189_684_047_851,
        0.864_864_423_359_769_072_789_712_788_640_926,
        0.741_531_185_599_394_439_863_864_773_280_788,
        0.586_087_235_467_691_130_294_144_845_693_013,
        0.405_845_151_377_397_166_906_606_412_076_961,
        0.207_784_955_007_898_467_600_689_403_773_245,
        0.0,
    ],
    wgk: [
        0.022_935_322_010_529_224_963_732_008_058_970,
        0.063_092_092_629_978_553_290_700_663_189_204,
        0.104_790_010_322_250_183_839_876_322_541_518,
        0.140_653_259_715_525_918_745_189_590_510_238,
        0.169_004_726_639_267_902_826_583_426_598_550,
        0.190_350_578_064_785_409_913_256_402_421_014,
        0.204_432_940_075_298_892_414_161_999_234_649,
        0.209_482_141_084_727_828_012_999_174_891_714,
    ],
    wg: [
        0.129_484_966_168_869_693_270_611_432_679_082,
        0.279_705_391_489_276_667_901_467_771_423_780,
        0.381_830_050_505_118_944_950_369_775_488_975,
        0.417_959_183_673_469_387_755_102_040_816_327,
    ],
};

/// The 15/31-point pair (QUADPACK `qk31`).
pub const GK31: Rule<16, 8, 32> = Rule {
    xgk: [
        0.998_002_298_693_397_060_285_172_840_152_3,
        0.987_992_518_020_485_428_495_651_865_186_8,
        0.967_739_075_679_139_134_257_347_987_843_4,
        0.937_273_392_400_705_904_307_783_492_782_1,
        0.897_264_532_344_081_900_882_509_656_454_5,
        0.848_206_583_410_427_216_200_648_207_782_2,
        0.790_418_501_442_465_932_976_649_481_799_5,
        0.724_417_731_360_170_047_416_160_653_516_9,
        0.650_996_741_297_416_970_533_735_895_313_3,
        0.570_972_172_608_538_847_537_226_389_539_1,
        0.485_081_863_640_239_680_693_655_440_232_5,
        0.394_151_347_077_563_368_972_072_039_810_5,
        0.299_180_007_153_168_812_166_802_822_462_7,
        0.201_194_093_997_434_522_300_628_303_459_6,
        0.101_142_066_918_717_499_027_074_123_143_9,
        0.000_000_000_000_000_000_000_000_000_000_0,
    ],
    wgk: [
        0.005_377_479_872_923_348_987_920_705_141_3,
        0.015_007_947_329_316_122_538_374_763_075_8,
        0.025_460_847_326_715_320_186_874_001_019_7,
        0.035_346_360_791_375_846_222_039_784_843_6,
        0.044_589_751_324_764_876_608_227_299_372_8,
        0.053_481_524_690_928_087_265_343_147_239_4,
        0.062_009_567_800_670_640_285_139_230_608_0,
        0.069_854_121_318_728_258_709_500_779_991_5,
        0.076_849_680_757_720_378_894_327_724_826_6,
        0.083_080_502_823_133_021_038_289_247_286_1,
        0.088_564_443_056_211_770_647_275_443_693_8,
        0.093_126_598_170_825_321_225_248_687_273_5,
        0.096_642_726_983_623_678_505_179_062_725_9,
        0.099_173_598_721_791_959_332_393_173_984_6,
        0.100_769_845_523_875_595_044_926_661_757_0,
        0.101_330_007_014_791_549_017_374_792_674_9,
    ],
    wg: [
        0.030_753_241_996_117_268_354_628_393_577_2,
        0.070_366_047_488_108_124_709_267_416_450_7,
        0.107_159_220_467_171_935_011_869_546_856_9,
        0.139_570_677_926_154_314_448_047_945_110_3,
        0.166_269_205_816_993_935_532_008_604_812_1,
        0.186_161_000_015_562_211_026_800_561_864_2,
        0.198_431_485_327_111_576_456_118_326_438_4,
        0.202_578_241_925_561_272_880_601_999_675_2,
    ],
};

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

/// Something to integrate: one point at a time, or a panel's points at
/// once, which an implementation may vectorise.
pub trait Integrand {
    /// f(x).
    fn at(&self, x: f64) -> f64;
    /// f at every point of `x` into `out` (of the same length); the default
    /// calls [`Integrand::at`] on each.
    fn at_all(&self, x: &[f64], out: &mut [f64]) {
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

/// One integral to compute: ∫ of `form` over [lo, hi].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Job<F> {
    pub(crate) form: F,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

/// The P points of a panel on [a, b]: the centre, then −x and +x for each
/// Kronrod abscissa, then a spare (the centre again). The lane engine
/// (`lanes.rs`) places its nodes by the same operations.
#[inline]
pub(crate) fn nodes<const H: usize, const G: usize, const P: usize>(
    rule: &Rule<H, G, P>,
    a: f64,
    b: f64,
) -> [f64; P] {
    let () = Rule::<H, G, P>::SHAPE;
    let half = 0.5 * (b - a);
    let mid = a + half;
    let mut xs = [mid; P];
    for i in 0..H - 1 {
        let dx = half * rule.xgk[i];
        xs[1 + 2 * i] = mid - dx;
        xs[2 + 2 * i] = mid + dx;
    }
    xs
}

/// The Kronrod value and its error estimate from the integrand at
/// [`nodes`]`(a, b)`. The lane engine performs the same operations in the
/// same order.
#[inline]
pub(crate) fn reduce<const H: usize, const G: usize, const P: usize>(
    rule: &Rule<H, G, P>,
    a: f64,
    b: f64,
    fx: &[f64; P],
) -> Panel {
    let half = 0.5 * (b - a);
    let fc = fx[0];
    let mut k = rule.wgk[H - 1] * fc;
    let mut g = rule.wg[G - 1] * fc;
    let mut abs = rule.wgk[H - 1] * fc.abs();
    for i in 0..H - 1 {
        let (f1, f2) = (fx[1 + 2 * i], fx[2 + 2 * i]);
        k += rule.wgk[i] * (f1 + f2);
        abs += rule.wgk[i] * (f1.abs() + f2.abs());
        if i % 2 == 1 {
            g += rule.wg[i / 2] * (f1 + f2);
        }
    }
    // ∫|f − mean| by the Kronrod rule, the scale of QUADPACK's estimate.
    let mean = 0.5 * k;
    let mut asc = rule.wgk[H - 1] * (fc - mean).abs();
    for i in 0..H - 1 {
        asc += rule.wgk[i] * ((fx[1 + 2 * i] - mean).abs() + (fx[2 + 2 * i] - mean).abs());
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

/// The Kronrod value and error estimate on one panel.
fn panel<const H: usize, const G: usize, const P: usize>(
    rule: &Rule<H, G, P>,
    a: f64,
    b: f64,
    f: &impl Integrand,
) -> Panel {
    let xs = nodes(rule, a, b);
    let mut fx = [0.0; P];
    f.at_all(&xs, &mut fx);
    reduce(rule, a, b, &fx)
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
    panel_evaluations: usize,
    tolerance: f64,
    max_evaluations: usize,
}

impl Adaptive {
    /// A state for integrals by a rule of `panel_evaluations` points, to
    /// an absolute `tolerance`, using at most `max_evaluations` each; idle
    /// until [`Adaptive::start`].
    pub(crate) fn new(
        tolerance: f64,
        max_evaluations: usize,
        panel_evaluations: usize,
    ) -> Adaptive {
        Adaptive {
            panels: [Panel::default(); MAX_PANELS],
            n: 0,
            queue: [0; MAX_PANELS],
            head: 0,
            len: 0,
            evaluations: 0,
            panel_evaluations,
            tolerance,
            max_evaluations,
        }
    }

    /// Start ∫ₐᵇ, split first at `breaks`, dropping whatever integral the
    /// state held (the panel array is not cleared: slots at and above `n`
    /// are never read).
    pub(crate) fn start(&mut self, a: f64, b: f64, breaks: &[f64]) {
        self.n = 0;
        self.head = 0;
        self.len = 0;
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
        self.evaluations = self.n * self.panel_evaluations;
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
            || self.evaluations + 2 * self.panel_evaluations > self.max_evaluations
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
        self.evaluations += 2 * self.panel_evaluations;
        None
    }
}

/// ∫ₐᵇ f by `rule` to an absolute `tolerance`, split first at `breaks`
/// (which must lie inside (a, b), ascending), using at most
/// `max_evaluations`.
pub fn integrate<const H: usize, const G: usize, const P: usize>(
    rule: &Rule<H, G, P>,
    a: f64,
    b: f64,
    breaks: &[f64],
    tolerance: f64,
    max_evaluations: usize,
    f: impl Integrand,
) -> Outcome {
    let mut s = Adaptive::new(tolerance, max_evaluations, Rule::<H, G, P>::EVALUATIONS);
    s.start(a, b, breaks);
    loop {
        while let Some((lo, hi)) = s.pending() {
            s.accept(panel(rule, lo, hi, &f));
        }
        if let Some(out) = s.advance() {
            return out;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// K is exact to degree `k_degree` and its G to `g_degree`: on [0, 1],
    /// xᵐ integrates to 1/(m + 1).
    fn check_degrees<const H: usize, const G: usize, const P: usize>(
        rule: &Rule<H, G, P>,
        k_degree: i32,
        g_degree: i32,
    ) {
        for m in 0..=k_degree {
            let p = panel(rule, 0.0, 1.0, &|x: f64| x.powi(m));
            let want = 1.0 / (m as f64 + 1.0);
            assert!(
                (p.value - want).abs() < 1e-15,
                "K{} degree {m}: {} vs {want}",
                2 * H - 1,
                p.value
            );
            if m <= g_degree {
                assert!(
                    p.error <= 1.2e-14,
                    "G{G}·2−1 degree {m} should be exact: error {}",
                    p.error
                );
            }
        }
    }

    #[test]
    fn exact_degrees() {
        check_degrees(&GK15, 22, 13);
        check_degrees(&GK31, 46, 29);
        // …and not beyond (for G15 the error at degree 30 is 1e-18, below
        // what f64 can show, so only G7 is checked).
        let p = panel(&GK15, 0.0, 1.0, &|x: f64| x.powi(14));
        assert!(p.error > 1e-9, "G7 must not be exact for degree 14");
    }

    #[test]
    fn known_integrals() {
        let r = integrate(
            &GK15,
            0.0,
            std::f64::consts::PI,
            &[],
            1e-13,
            10_000,
            f64::sin,
        );
        assert!((r.value - 2.0).abs() < 1e-13 && r.converged, "{r:?}");
        // A sharp peak: adaptivity must find it.
        let r = integrate(&GK15, -1.0, 1.0, &[], 1e-12, 10_000, |x| {
            1.0 / (1e-4 + x * x)
        });
        let want = 2.0 * 100.0 * (100.0f64).atan();
        assert!((r.value - want).abs() < 1e-9, "{r:?} vs {want}");
        // Break points are honoured.
        let r = integrate(&GK15, 0.0, 2.0, &[1.0], 1e-13, 10_000, |x| {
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
        // The same rules and estimate as bilby's adaptive G7K15 and G15K31,
        // written allocation-free: the values and the work must agree.
        type Case = (f64, f64, fn(f64) -> f64);
        let cases: [Case; 3] = [
            (0.0, 1.0, |x| (-30.0 * x).exp()),
            (0.0, 5.0, |x| (-x * x).exp() * x.cos()),
            (0.0, 1.0, |x| (1.0 - x).powi(7) / (1.0 + 50.0 * x).sqrt()),
        ];
        for (a, b, f) in cases {
            let ours = [
                integrate(&GK15, a, b, &[], 1e-13, 20_000, f),
                integrate(&GK31, a, b, &[], 1e-13, 20_000, f),
            ];
            for (ours, pair) in ours
                .iter()
                .zip([bilby::GKPair::G7K15, bilby::GKPair::G15K31])
            {
                let theirs = bilby::AdaptiveIntegrator::default()
                    .with_pair(pair)
                    .with_abs_tol(1e-13)
                    .with_rel_tol(0.0)
                    .integrate(a, b, f)
                    .unwrap();
                assert!(
                    (ours.value - theirs.value).abs() < 2e-13,
                    "{pair:?}: {ours:?} vs {theirs:?}"
                );
                assert_eq!(ours.evaluations, theirs.num_evals, "{pair:?}");
                assert!(ours.converged);
            }
        }
    }

    #[test]
    fn budget_is_respected() {
        let r = integrate(&GK15, 0.0, 1.0, &[], 1e-300, 100, |x: f64| x.sqrt());
        assert!(!r.converged && r.evaluations <= 100, "{r:?}");
    }
}
