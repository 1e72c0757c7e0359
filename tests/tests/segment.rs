//! The segment formula (Moreland's Eq. 1.5) through the embedded table, held
//! to direct quadrature of the volume rendering integral, and compositing.

use bilby::{AdaptiveIntegrator, GKPair};
use psi_lookup::{composite_front_to_back, PsiTable, RayAccumulator, Segment, SegmentLight};

/// Light leaving the front face (s = D) of a segment with τ and C linear from
/// the back (s = 0) to the front, emission density τ·C, by adaptive
/// quadrature in f64: I = ∫₀ᴰ τ(s)C(s) exp(−∫ₛᴰ τ) ds, and ζ = exp(−∫₀ᴰ τ).
fn direct(seg: &Segment) -> ([f64; 3], f64) {
    let d = f64::from(seg.length);
    let (tb, tf) = (f64::from(seg.tau_back), f64::from(seg.tau_front));
    let tau = |s: f64| tb + (tf - tb) * s / d;
    let depth_to_front = |s: f64| tb * (d - s) + (tf - tb) * (d * d - s * s) / (2.0 * d);
    let q = AdaptiveIntegrator::default()
        .with_pair(GKPair::G10K21)
        .with_abs_tol(1e-11)
        .with_rel_tol(1e-12)
        .with_max_evals(200_000);
    let mut color = [0.0; 3];
    for (c, out) in color.iter_mut().enumerate() {
        let (cb, cf) = (f64::from(seg.color_back[c]), f64::from(seg.color_front[c]));
        let f = |s: f64| tau(s) * (cb + (cf - cb) * s / d) * (-depth_to_front(s)).exp();
        // Break points near the front, where a thick segment's light comes from.
        let breaks: Vec<f64> = [1e-4, 1e-3, 1e-2, 1e-1]
            .iter()
            .map(|x| d * (1.0 - x))
            .collect();
        *out = q.integrate_with_breaks(0.0, d, &breaks, f).unwrap().value;
    }
    (color, (-0.5 * (tb + tf) * d).exp())
}

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

#[test]
fn segment_colors_match_direct_quadrature_within_1e_5() {
    let table = PsiTable::embedded();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut worst = 0.0f64;
    for k in 0..2000 {
        let seg = Segment {
            length: 0.01 + rng.unit() * 2.0,
            tau_back: 10f32.powf(rng.unit() * 7.0 - 4.0) * if k % 7 == 0 { 0.0 } else { 1.0 },
            tau_front: 10f32.powf(rng.unit() * 7.0 - 4.0) * if k % 11 == 0 { 0.0 } else { 1.0 },
            color_back: [rng.unit(), rng.unit(), rng.unit()],
            color_front: [rng.unit(), rng.unit(), rng.unit()],
        };
        let light = table.integrate(&seg);
        let (color, zeta) = direct(&seg);
        assert!(
            (f64::from(light.transmittance) - zeta).abs() < 1e-6,
            "{seg:?}"
        );
        for c in 0..3 {
            let err = (f64::from(light.color[c]) - color[c]).abs();
            worst = worst.max(err);
            assert!(
                err <= 1e-5,
                "{seg:?}: channel {c}: {} vs {} (err {err:e})",
                light.color[c],
                color[c]
            );
        }
    }
    eprintln!("worst segment color error {worst:e}");
}

#[test]
fn special_segments_have_defined_light() {
    let t = PsiTable::embedded();
    let seg = |length, tau_back, tau_front| Segment {
        length,
        tau_back,
        tau_front,
        color_back: [1.0, 0.5, 0.25],
        color_front: [0.25, 0.5, 1.0],
    };
    // Empty and negative segments emit nothing and let everything through.
    for s in [
        seg(0.0, 5.0, 5.0),
        seg(1.0, 0.0, 0.0),
        seg(-1.0, 3.0, 3.0),
        seg(1.0, -10.0, -10.0),
    ] {
        assert_eq!(t.integrate(&s), SegmentLight::CLEAR, "{s:?}");
    }
    // Opaque: nothing through, front color emitted.
    let l = t.integrate(&seg(1.0, f32::INFINITY, f32::INFINITY));
    assert_eq!(l.transmittance, 0.0);
    assert_eq!(l.color, [0.25, 0.5, 1.0]);
    let l = t.integrate(&seg(f32::MAX, 1e30, 1e30));
    assert_eq!(l.transmittance, 0.0);
    assert_eq!(l.color, [0.25, 0.5, 1.0]);
    // NaN in, NaN out.
    let l = t.integrate(&seg(1.0, f32::NAN, 1.0));
    assert!(l.transmittance.is_nan() && l.color.iter().all(|c| c.is_nan()));
    // Weights never negative: colors stay within the convex hull of C_b, C_f.
    for x in [1e-7f32, 1e-3, 0.3, 3.0, 30.0, 3e3, 3e7] {
        for y in [0.0f32, 1e-7, 1e-3, 0.3, 3.0, 30.0, 3e3, 3e7] {
            let l = t.integrate(&seg(1.0, x, y));
            for c in 0..3 {
                assert!(l.color[c] >= 0.0 && l.color[c] <= 1.0, "{x},{y}: {l:?}");
            }
        }
    }
}

#[test]
fn splitting_a_segment_and_compositing_gives_the_whole() {
    let t = PsiTable::embedded();
    let whole = Segment {
        length: 1.5,
        tau_back: 2.0,
        tau_front: 0.4,
        color_back: [1.0, 0.2, 0.1],
        color_front: [0.1, 0.3, 1.0],
    };
    // Split at s = f·D from the back: the front part is nearer the eye.
    for f in [0.1f32, 0.37, 0.5, 0.9] {
        let lerp = |a: f32, b: f32| a + (b - a) * f;
        let mid_tau = lerp(whole.tau_back, whole.tau_front);
        let mid_color: [f32; 3] =
            std::array::from_fn(|c| lerp(whole.color_back[c], whole.color_front[c]));
        let back = Segment {
            length: whole.length * f,
            tau_back: whole.tau_back,
            tau_front: mid_tau,
            color_back: whole.color_back,
            color_front: mid_color,
        };
        let front = Segment {
            length: whole.length * (1.0 - f),
            tau_back: mid_tau,
            tau_front: whole.tau_front,
            color_back: mid_color,
            color_front: whole.color_front,
        };
        let parts = composite_front_to_back([t.integrate(&front), t.integrate(&back)], 0.0);
        let one = t.integrate(&whole);
        assert!((parts.transmittance - one.transmittance).abs() < 1e-6);
        for c in 0..3 {
            assert!(
                (parts.color[c] - one.color[c]).abs() < 2e-5,
                "f={f} c={c}: {parts:?} vs {one:?}"
            );
        }
    }
}

#[test]
fn early_termination() {
    let mut ray = RayAccumulator::new();
    let opaque = SegmentLight {
        color: [0.5; 3],
        transmittance: 1e-3,
    };
    ray.add(&opaque);
    assert!(!ray.is_opaque(1e-4));
    ray.add(&opaque);
    assert!(ray.is_opaque(1e-4));
    let l = composite_front_to_back(std::iter::repeat_n(opaque, 1000), 1e-4);
    assert!(
        (l.color[0] - (0.5 + 0.5e-3)).abs() < 1e-6,
        "stopped after two: {l:?}"
    );
}
