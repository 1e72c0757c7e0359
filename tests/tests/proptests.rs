//! Property tests (proptest) of the math: the shape of Ψ, lookups at and
//! between nodes, batch kernels against the scalar path, and splitting a
//! segment. Case counts are fixed per test (`CASES`); set `PROPTEST_CASES` to
//! run more. The generator seed is fixed ([`SEED`]), so every run, on every
//! machine, tries the same cases; set `PROPTEST_RNG_SEED=<u64>` to explore
//! others. Failures are also persisted under `tests/proptest-regressions/`
//! and replayed first on every later run.

use proptest::prelude::*;
use proptest::test_runner::Config;
use psi_lookup::{
    composite_front_to_back, exact, zeta, AxisMapping, Kernel, LightBatch, Precision, PsiTable,
    Segment, SegmentBatch, TableMeta,
};

/// Cases per property.
const CASES: u32 = 2048;
/// The generator seed, unless `PROPTEST_RNG_SEED` says otherwise.
const SEED: u64 = 0x5eed_2026_1214;

fn config(cases: u32) -> Config {
    let env = |name: &str| std::env::var(name).ok();
    let cases = env("PROPTEST_CASES")
        .and_then(|s| s.parse().ok())
        .unwrap_or(cases);
    let seed = env("PROPTEST_RNG_SEED")
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED);
    Config {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        // Fixed failure persistence beside the tests, so a failure found on
        // one machine replays everywhere once committed.
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/proptest-regressions/proptests.txt"
            )),
        )),
        ..Config::default()
    }
}

/// Optical depths over every scale a renderer produces, 0 and very thick
/// included, plus the exact f32 values around them.
fn depth() -> impl Strategy<Value = f32> {
    prop_oneof![
        1 => Just(0.0f32),
        1 => Just(f32::INFINITY),
        1 => Just(f32::MAX),
        8 => (-8.0f32..8.0).prop_map(|e| 10f32.powf(e)),
        4 => 0.0f32..20.0,
    ]
}

fn depth_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0f64),
        8 => (-8.0f64..8.0).prop_map(|e| 10f64.powf(e)),
        4 => 0.0f64..20.0,
    ]
}

fn mapping() -> impl Strategy<Value = AxisMapping> {
    (
        prop_oneof![Just(1.0f64), Just(0.5), Just(0.25), 0.05f64..1.0],
        prop_oneof![Just(1.0f64), 0.1f64..10.0],
    )
        .prop_map(|(p, s)| AxisMapping::power(p, s).unwrap())
}

/// A small table of arbitrary entries in [0, 1] with arbitrary mappings.
fn random_table() -> impl Strategy<Value = PsiTable> {
    (2usize..40, 2usize..40, mapping(), mapping())
        .prop_flat_map(|(w, h, mb, mf)| {
            (
                Just((w, h, mb, mf)),
                proptest::collection::vec(0.0f32..=1.0, w * h),
            )
        })
        .prop_map(|((w, h, mb, mf), values)| PsiTable::new(meta(w, h, mb, mf), values).unwrap())
}

fn meta(w: usize, h: usize, mb: AxisMapping, mf: AxisMapping) -> TableMeta {
    TableMeta {
        width: w,
        height: h,
        mapping_back: mb,
        mapping_front: mf,
        precision: Precision::F32,
        tolerance: 0.0,
        max_error_estimate: 0.0,
        generator: "proptests".into(),
    }
}

/// The embedded table's lookup error bound (documented ≤ 2.6e-6).
const TABLE_ERROR: f32 = 2.6e-6;

proptest! {
    #![proptest_config(config(CASES))]

    /// Ψ from `exact::psi` is non-increasing in each argument and in [ζ, 1].
    #[test]
    fn exact_psi_is_monotone_and_between_zeta_and_one(
        a in depth_f64(), b in depth_f64(), da in depth_f64(), db in depth_f64()
    ) {
        let p = exact::psi(a, b);
        let z = (-(a + b) / 2.0).exp();
        prop_assert!(p <= 1.0 && p >= z * (1.0 - 1e-12), "Ψ({a}, {b}) = {p}, ζ = {z}");
        let pa = exact::psi(a + da, b);
        let pb = exact::psi(a, b + db);
        prop_assert!(pa <= p * (1.0 + 1e-12), "Ψ({}, {b}) = {pa} > Ψ({a}, {b}) = {p}", a + da);
        prop_assert!(pb <= p * (1.0 + 1e-12), "Ψ({a}, {}) = {pb} > Ψ({a}, {b}) = {p}", b + db);
    }

    /// Ψ from the embedded table is non-increasing in each argument (up to
    /// the rounding of f32 interpolation) and within its error of [ζ, 1].
    #[test]
    fn table_psi_is_monotone_and_between_zeta_and_one(
        a in depth(), b in depth(), da in depth(), db in depth()
    ) {
        let t = PsiTable::embedded();
        let p = t.psi(a, b);
        let z = zeta(a, b);
        prop_assert!(p <= 1.0 && p >= z - TABLE_ERROR, "Ψ({a}, {b}) = {p}, ζ = {z}");
        let pa = t.psi(a + da, b);
        let pb = t.psi(a, b + db);
        prop_assert!(pa <= p + 2e-7, "Ψ({}, {b}) = {pa} > Ψ({a}, {b}) = {p}", a + da);
        prop_assert!(pb <= p + 2e-7, "Ψ({a}, {}) = {pb} > Ψ({a}, {b}) = {p}", b + db);
    }

    /// The quadrature (`psi_bake::quadrature`, one at a time and in
    /// batches) within its target of `exact::psi` at every scale f64 holds,
    /// 1e-300 to 1e300 (tiny depths once gave 0 instead of 1), with an error
    /// estimate that covers the true error.
    #[test]
    fn quadrature_matches_the_closed_form_at_every_scale(
        pts in proptest::collection::vec(
            (
                prop_oneof![1 => Just(0.0f64), 6 => (-300.0f64..300.0).prop_map(|e| 10f64.powf(e))],
                prop_oneof![1 => Just(0.0f64), 6 => (-300.0f64..300.0).prop_map(|e| 10f64.powf(e))],
                // τ_b = τ_f exactly, where the v-form is used at any scale.
                proptest::bool::weighted(0.2),
            )
                .prop_map(|(a, b, same)| if same { (a, a) } else { (a, b) }),
            1..20,
        )
    ) {
        let batch = psi_bake::quadrature::psi_batch(&pts, 1e-13);
        for (&(a, b), q) in pts.iter().zip(&batch) {
            let one = psi_bake::quadrature::psi(a, b, 1e-13);
            prop_assert_eq!(one.value.to_bits(), q.value.to_bits(), "({}, {}): batch differs", a, b);
            let err = (q.value - exact::psi(a, b)).abs();
            prop_assert!(q.converged && err <= 2e-13, "Ψ({a}, {b}): {q:?}, error {err:e}");
            prop_assert!(q.error + 1e-15 >= err, "Ψ({a}, {b}): estimate {} < error {err:e}", q.error);
        }
    }

    /// The embedded table within its error of `exact::psi`.
    #[test]
    fn table_psi_is_within_its_error_of_exact(a in depth(), b in depth()) {
        let t = PsiTable::embedded();
        let err = (f64::from(t.psi(a, b)) - exact::psi(f64::from(a), f64::from(b))).abs();
        prop_assert!(err <= f64::from(TABLE_ERROR), "Ψ({a}, {b}): error {err:e}");
    }
}

proptest! {
    #![proptest_config(config(256))]

    /// A lookup at a node returns the stored value (to the rounding of the
    /// node's f32 depth and of γ in f32); a lookup inside a cell stays
    /// between the cell's four corners.
    #[test]
    fn lookup_at_nodes_and_between(
        t in random_table(),
        picks in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.01f64..0.99, 0.01f64..0.99), 32)
    ) {
        let (w, h) = (t.width(), t.height());
        let (mb, mf) = (t.meta().mapping_back, t.meta().mapping_front);
        for &(u, v, fx, fy) in &picks {
            let i = ((u * w as f64) as usize).min(w - 1);
            let j = ((v * h as f64) as usize).min(h - 1);
            let a = mb.node_depth(i, w) as f32;
            let b = mf.node_depth(j, h) as f32;
            let stored = t.node(i, j).unwrap();
            // A neighbour step bounds what a tiny offset in t can change.
            let mut step = 0.0f32;
            for (di, dj) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1), (1, 1), (-1, -1), (1, -1), (-1, 1)] {
                if let Some(n) = t.node((i as i64 + di) as usize, (j as i64 + dj) as usize) {
                    step = step.max((n - stored).abs());
                }
            }
            let got = t.psi(a, b);
            prop_assert!(
                (got - stored).abs() <= 1e-4 * step + 1e-7,
                "node ({i}, {j}) of {w}×{h} at ({a}, {b}): {got} vs stored {stored}"
            );
            // Inside cell (ci, cj), away from its edges.
            let (ci, cj) = (i.min(w - 2), j.min(h - 2));
            let a = mb.depth_at((ci as f64 + fx) / (w - 1) as f64) as f32;
            let b = mf.depth_at((cj as f64 + fy) / (h - 1) as f64) as f32;
            let corners = [
                t.node(ci, cj).unwrap(),
                t.node(ci + 1, cj).unwrap(),
                t.node(ci, cj + 1).unwrap(),
                t.node(ci + 1, cj + 1).unwrap(),
            ];
            let lo = corners.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = corners.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let got = t.psi(a, b);
            prop_assert!(
                got >= lo - 1e-6 && got <= hi + 1e-6,
                "cell ({ci}, {cj}) of {w}×{h} at ({a}, {b}): {got} outside [{lo}, {hi}]"
            );
        }
    }
}

/// One lane of a random batch.
fn segment() -> impl Strategy<Value = Segment> {
    let tau = prop_oneof![
        1 => Just(0.0f32),
        1 => Just(f32::INFINITY),
        1 => Just(-1.0f32),
        1 => Just(f32::NAN),
        8 => (-6.0f32..4.0).prop_map(|e| 10f32.powf(e)),
    ];
    let length = prop_oneof![
        1 => Just(0.0f32),
        1 => Just(f32::INFINITY),
        8 => (-6.0f32..3.0).prop_map(|e| 10f32.powf(e)),
    ];
    let color = proptest::array::uniform3(0.0f32..2.0);
    (length, tau.clone(), tau, color.clone(), color).prop_map(|(length, tb, tf, cb, cf)| Segment {
        length,
        tau_back: tb,
        tau_front: tf,
        color_back: cb,
        color_front: cf,
    })
}

fn tiny_tables() -> Vec<PsiTable> {
    let mut v = vec![PsiTable::embedded().clone()];
    for m in ["power:1", "power:0.5,scale=3", "power:0.4"] {
        let mapping: AxisMapping = m.parse().unwrap();
        let (w, h) = (9, 6);
        let values = (0..h)
            .flat_map(|j| {
                (0..w).map(move |i| {
                    exact::psi(mapping.node_depth(i, w), mapping.node_depth(j, h)) as f32
                })
            })
            .collect();
        v.push(PsiTable::new(meta(w, h, mapping, mapping), values).unwrap());
    }
    v
}

proptest! {
    #![proptest_config(config(512))]

    /// `integrate_batch_with(kernel, …)` equals `integrate` lane by lane for
    /// every kernel this machine has, at every length (remainders included).
    #[test]
    fn integrate_batch_equals_integrate_for_every_kernel(
        segs in proptest::collection::vec(segment(), 0..70),
        which in 0usize..4,
    ) {
        let tables = tiny_tables();
        let t = &tables[which];
        let n = segs.len();
        let col = |f: &dyn Fn(&Segment) -> f32| -> Vec<f32> { segs.iter().map(f).collect() };
        let length = col(&|s| s.length);
        let tb = col(&|s| s.tau_back);
        let tf = col(&|s| s.tau_front);
        let cb: Vec<Vec<f32>> = (0..3).map(|c| col(&|s| s.color_back[c])).collect();
        let cf: Vec<Vec<f32>> = (0..3).map(|c| col(&|s| s.color_front[c])).collect();
        let batch = SegmentBatch {
            length: &length,
            tau_back: &tb,
            tau_front: &tf,
            color_back: [&cb[0], &cb[1], &cb[2]],
            color_front: [&cf[0], &cf[1], &cf[2]],
        };
        for kernel in Kernel::available() {
            let (mut c0, mut c1, mut c2, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let mut out = LightBatch { color: [&mut c0, &mut c1, &mut c2], transmittance: &mut z };
            t.integrate_batch_with(kernel, &batch, &mut out).unwrap();
            for (k, s) in segs.iter().enumerate() {
                let one = t.integrate(s);
                let got = [c0[k], c1[k], c2[k]];
                let same = |x: f32, y: f32| (x.is_nan() && y.is_nan()) || (x - y).abs() <= 1e-6 * (1.0 + x.abs());
                prop_assert!(same(z[k], one.transmittance), "{kernel} lane {k}: {s:?}: ζ {} vs {}", z[k], one.transmittance);
                for c in 0..3 {
                    prop_assert!(same(got[c], one.color[c]), "{kernel} lane {k}: {s:?}: {got:?} vs {:?}", one.color);
                }
            }
        }
    }

    /// Splitting a segment at any interior point (τ and C interpolated
    /// linearly there) and compositing the halves front to back gives the
    /// whole segment's light, within the table's error: Eq. 1.5 is exact for
    /// linear profiles, so this checks the formula, the argument order (back
    /// first) and the compositing together.
    #[test]
    fn splitting_a_segment_composites_to_the_whole(
        length in (-3.0f32..1.5).prop_map(|e| 10f32.powf(e)),
        tau_back in prop_oneof![Just(0.0f32), (-3.0f32..1.5).prop_map(|e| 10f32.powf(e))],
        tau_front in prop_oneof![Just(0.0f32), (-3.0f32..1.5).prop_map(|e| 10f32.powf(e))],
        color_back in proptest::array::uniform3(0.0f32..1.0),
        color_front in proptest::array::uniform3(0.0f32..1.0),
        f in 0.01f32..0.99,
    ) {
        let t = PsiTable::embedded();
        let whole = Segment { length, tau_back, tau_front, color_back, color_front };
        let lerp = |a: f32, b: f32| a + (b - a) * f;
        let mid_tau = lerp(tau_back, tau_front);
        let mid_color: [f32; 3] = std::array::from_fn(|c| lerp(color_back[c], color_front[c]));
        // Split at s = f·D from the back; the front part is nearer the eye.
        let back = Segment { length: length * f, tau_back, tau_front: mid_tau, color_back, color_front: mid_color };
        let front = Segment { length: length * (1.0 - f), tau_back: mid_tau, tau_front, color_back: mid_color, color_front };
        let parts = composite_front_to_back([t.integrate(&front), t.integrate(&back)], 0.0);
        let one = t.integrate(&whole);
        // ζ: products of exps in f32; colors: three lookups, each within
        // TABLE_ERROR of Ψ, weighted by colors ≤ 1, plus f32 rounding.
        prop_assert!((parts.transmittance - one.transmittance).abs() <= 2e-6 * (1.0 + one.transmittance),
            "{whole:?} at {f}: ζ {} vs {}", parts.transmittance, one.transmittance);
        for c in 0..3 {
            prop_assert!((parts.color[c] - one.color[c]).abs() <= 6.0 * TABLE_ERROR + 2e-6,
                "{whole:?} at {f}: {:?} vs {:?}", parts.color, one.color);
        }
    }
}
