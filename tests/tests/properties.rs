//! Known values, limits and shape of Ψ in the shipped tables and the closed form.

use psi_lookup::{exact, zeta, PsiTable};

fn shipped() -> Vec<PsiTable> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tables");
    [
        "default-512.psit",
        "default-512.exr",
        "moreland-512.psit",
        "moreland-512.exr",
    ]
    .iter()
    .map(|f| PsiTable::load(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}")))
    .collect()
}

#[test]
fn known_values() {
    assert_eq!(exact::psi(0.0, 0.0), 1.0);
    for x in [1e-6f64, 0.01, 0.5, 2.0, 30.0, 1e4] {
        let want = -(-x).exp_m1() / x;
        assert!(
            (exact::psi(x, x) - want).abs() < 1e-14 * want.max(1e-300) + 1e-16,
            "x={x}"
        );
    }
    // Thick back face: Ψ ≈ √(π/(2τ_bD)); thick front face: Ψ ≈ 1/(τ_fD).
    let a = 1e10f64;
    assert!((exact::psi(a, 0.0) / (std::f64::consts::PI / (2.0 * a)).sqrt() - 1.0).abs() < 1e-9);
    assert!((exact::psi(0.0, a) * a - 1.0).abs() < 1e-9);
    let t = PsiTable::embedded();
    assert_eq!(t.psi(0.0, 0.0), 1.0);
    assert_eq!(t.psi(f32::INFINITY, 0.0), 0.0);
    assert_eq!(t.psi(0.0, f32::INFINITY), 0.0);
    assert_eq!(t.psi(f32::MAX, f32::MAX), 0.0);
    assert!(t.psi(f32::NAN, 1.0).is_nan());
    assert_eq!(t.psi(-10.0, -0.0), 1.0);
    assert_eq!(zeta(f32::INFINITY, 1.0), 0.0);
    assert!(zeta(f32::NAN, 1.0).is_nan());
}

#[test]
fn stored_nodes_are_monotone_and_between_zeta_and_one() {
    for table in shipped() {
        let m = table.meta().clone();
        let (w, h) = (m.width, m.height);
        for j in 0..h {
            let b = m.mapping_front.node_depth(j, h);
            for i in 0..w {
                let a = m.mapping_back.node_depth(i, w);
                let v = table.node(i, j).unwrap_or(f32::NAN);
                let z = (-(0.5 * a + 0.5 * b)).exp() as f32;
                // ζ ≤ Ψ ≤ 1, allowing the f32 rounding of both.
                assert!(
                    v <= 1.0 && v >= z - 6e-8,
                    "{}: node ({i},{j}) Ψ={v} ζ={z}",
                    m.generator
                );
                if i + 1 < w {
                    assert!(
                        table.node(i + 1, j).unwrap_or(f32::NAN) <= v,
                        "not non-increasing in τ_bD at ({i},{j})"
                    );
                }
                if j + 1 < h {
                    assert!(
                        table.node(i, j + 1).unwrap_or(f32::NAN) <= v,
                        "not non-increasing in τ_fD at ({i},{j})"
                    );
                }
            }
        }
        assert_eq!(table.node(0, 0), Some(1.0));
        assert_eq!(table.node(w - 1, 0), Some(0.0));
        assert_eq!(table.node(0, h - 1), Some(0.0));
    }
}

#[test]
fn exr_and_psit_tables_hold_the_same_values() {
    let t = shipped();
    assert_eq!(t[0].values(), t[1].values());
    assert_eq!(t[0].meta(), t[1].meta());
    assert_eq!(t[2].values(), t[3].values());
    assert_eq!(t[0].values(), PsiTable::embedded().values());
}
