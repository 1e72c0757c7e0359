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
const XGK: [f64; 8] = [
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
const WGK: [f64; 8] = [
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
const WG: [f64; 4] = [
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
struct Panel {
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

/// K₁₅ and its error estimate on one panel.
fn panel(a: f64, b: f64, f: &impl Integrand) -> Panel {
    let half = 0.5 * (b - a);
    let mid = a + half;
    // Points: the centre, then −x and +x for each Kronrod abscissa, then a
    // spare (the centre again) to fill 16 lanes.
    let mut xs = [mid; 16];
    for i in 0..7 {
        let dx = half * XGK[i];
        xs[1 + 2 * i] = mid - dx;
        xs[2 + 2 * i] = mid + dx;
    }
    let mut fx = [0.0; 16];
    f.at16(&xs, &mut fx);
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
    Panel {
        a,
        b,
        value: k,
        error: error_estimate((k - g).abs(), asc, abs),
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
    let mut panels = [Panel::default(); MAX_PANELS];
    let mut n = 0;
    let mut lo = a;
    for &hi in breaks.iter().chain(std::iter::once(&b)) {
        if hi > lo && n < MAX_PANELS {
            panels[n] = panel(lo, hi, &f);
            n += 1;
            lo = hi;
        }
    }
    let mut evaluations = n * PANEL_EVALUATIONS;
    loop {
        let (value, error) = panels[..n]
            .iter()
            .fold((0.0, 0.0), |(v, e), p| (v + p.value, e + p.error));
        if error <= tolerance
            || n + 1 > MAX_PANELS
            || evaluations + 2 * PANEL_EVALUATIONS > max_evaluations
        {
            return Outcome {
                value,
                error,
                evaluations,
                converged: error <= tolerance,
            };
        }
        // Bisect the worst panel.
        let mut worst = 0;
        for i in 1..n {
            if panels[i].error > panels[worst].error {
                worst = i;
            }
        }
        let p = panels[worst];
        let mid = p.a + 0.5 * (p.b - p.a);
        if !(mid > p.a && mid < p.b) {
            // The panel cannot be split further in f64: accept what we have.
            return Outcome {
                value,
                error,
                evaluations,
                converged: error <= tolerance,
            };
        }
        panels[worst] = panel(p.a, mid, &f);
        panels[n] = panel(mid, p.b, &f);
        n += 1;
        evaluations += 2 * PANEL_EVALUATIONS;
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
