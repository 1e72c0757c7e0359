//! Shared helpers of the cross-crate tests: the reference data sets.

use std::path::PathBuf;

/// One reference point: Ψ(a, b) to at least 25 significant digits.
#[derive(Debug, Clone, Copy)]
pub struct Reference {
    /// τ_bD (an f32 value, stored exactly).
    pub tau_back_d: f64,
    /// τ_fD (an f32 value, stored exactly).
    pub tau_front_d: f64,
    /// Ψ.
    pub psi: f64,
}

/// Path of a file under `tests/data/`.
pub fn data_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

/// Read a reference CSV (`tau_back_d,tau_front_d,psi` with a header line).
pub fn read_reference(name: &str) -> Vec<Reference> {
    let path = data_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|s| s.trim().parse().unwrap_or_else(|e| panic!("{l:?}: {e}")))
                .collect();
            assert_eq!(v.len(), 3, "{l:?}");
            Reference {
                tau_back_d: v[0],
                tau_front_d: v[1],
                psi: v[2],
            }
        })
        .collect()
}

/// The shared reference (60-digit closed form, 4,001 points) and our own
/// sweep (50-digit quadrature, 3,000 points at the method switches).
pub fn all_references() -> Vec<(&'static str, Reference)> {
    let mut out = Vec::new();
    for name in ["psi-reference.csv", "psi-sweep.csv"] {
        out.extend(read_reference(name).into_iter().map(|r| (name, r)));
    }
    out
}
