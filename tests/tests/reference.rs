//! exact::psi, the quadrature and the embedded table against high-precision
//! reference values.

use psi_bake::quadrature;
use psi_lookup::{exact, PsiTable};
use psi_tests::all_references;

#[test]
fn reference_files_are_complete() {
    let refs = all_references();
    assert_eq!(
        refs.iter()
            .filter(|(n, _)| *n == "psi-reference.csv")
            .count(),
        4001
    );
    assert_eq!(
        refs.iter().filter(|(n, _)| *n == "psi-sweep.csv").count(),
        3000
    );
}

#[test]
fn exact_psi_relative_error_below_1e_12() {
    let mut worst = (0.0f64, 0.0, 0.0);
    for (_, r) in all_references() {
        let got = exact::psi(r.tau_back_d, r.tau_front_d);
        let rel = ((got - r.psi) / r.psi).abs();
        if rel > worst.0 {
            worst = (rel, r.tau_back_d, r.tau_front_d);
        }
    }
    eprintln!(
        "exact::psi: worst relative error {:e} at Ψ({}, {})",
        worst.0, worst.1, worst.2
    );
    assert!(
        worst.0 <= 1e-12,
        "worst relative error {:e} at Ψ({}, {})",
        worst.0,
        worst.1,
        worst.2
    );
}

#[test]
fn quadrature_meets_its_target_and_its_estimate_is_honest() {
    let tol = psi_bake::bake::DEFAULT_TOLERANCE;
    let (mut worst, mut evaluations, mut n) = (0.0f64, 0usize, 0usize);
    for (name, r) in all_references() {
        let q = quadrature::psi(r.tau_back_d, r.tau_front_d, tol);
        let err = (q.value - r.psi).abs();
        worst = worst.max(err);
        evaluations += q.evaluations;
        n += 1;
        assert!(
            q.converged,
            "{name}: Ψ({}, {}) did not converge: {q:?}",
            r.tau_back_d, r.tau_front_d
        );
        assert!(
            err <= 2.0 * tol,
            "{name}: Ψ({}, {}) = {} vs {} (err {err:e}, estimate {:e})",
            r.tau_back_d,
            r.tau_front_d,
            q.value,
            r.psi,
            q.error
        );
        assert!(
            // The estimate bounds the true error (up to f64 rounding of Ψ ≤ 1).
            err <= q.error.max(4.0 * f64::EPSILON),
            "{name}: estimate {:e} below true error {err:e} at ({}, {})",
            q.error,
            r.tau_back_d,
            r.tau_front_d
        );
    }
    eprintln!(
        "quadrature: worst absolute error {worst:e}, {:.1} evaluations a point",
        evaluations as f64 / n as f64
    );
}

#[test]
fn embedded_table_lookup_within_3e_6() {
    let table = PsiTable::embedded();
    let mut worst = (0.0f64, 0.0, 0.0);
    for (_, r) in all_references() {
        let got = f64::from(table.psi(r.tau_back_d as f32, r.tau_front_d as f32));
        // The reference points are f32 values, so the input is exact.
        let err = (got - r.psi).abs();
        if err > worst.0 {
            worst = (err, r.tau_back_d, r.tau_front_d);
        }
    }
    eprintln!(
        "embedded table: worst lookup error {:e} at Ψ({}, {})",
        worst.0, worst.1, worst.2
    );
    assert!(
        worst.0 <= 3e-6,
        "worst lookup error {:e} at Ψ({}, {})",
        worst.0,
        worst.1,
        worst.2
    );
}
