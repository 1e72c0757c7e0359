//! Filling a grid with Ψ: every node by quadrature, rows in parallel.
//!
//! Reproducibility: each entry depends only on its own node depths and the
//! quadrature, which evaluates the same operations in the same order on any
//! thread and in any lane of the lane engine (a row is one
//! [`quadrature::psi_batch`] call; which entries share a vector changes no
//! entry's operations); the largest error estimate is a maximum, which does not depend on
//! the order rows finish in. So the bytes are the same at any thread count.
//! Across machines: the integrands use our own `ln`/`exp`
//! ([`crate::simd`]), whose AVX-512 and scalar forms give the same bits, so
//! the quadrature does not depend on the CPU or the platform's libm. What
//! still does is the node depths (`f64::ln_1p`/`exp_m1` in
//! `psi_lookup::mapping`) and the integration limits (`ln`, `exp_m1`); on
//! x86-64 Linux with glibc these agree across CPUs. `PSI_BAKE_SCALAR=1`
//! forces the scalar integrands and the one-at-a-time driver (bit-identical,
//! 15× slower); `cargo xtask
//! verify-tables` checks the shipped tables byte for byte.

use std::sync::atomic::{AtomicBool, Ordering};

use psi_lookup::{AxisMapping, Precision, PsiTable, TableMeta};
use rayon::prelude::*;

use crate::quadrature;
use crate::BakeError;

/// What to bake.
#[derive(Debug, Clone, PartialEq)]
pub struct BakeConfig {
    /// Columns (back axis nodes), 2..=MAX_SIDE.
    pub width: usize,
    /// Rows (front axis nodes).
    pub height: usize,
    /// Back axis mapping.
    pub mapping_back: AxisMapping,
    /// Front axis mapping.
    pub mapping_front: AxisMapping,
    /// Stored precision.
    pub precision: Precision,
    /// Absolute error target of every entry.
    pub tolerance: f64,
}

impl BakeConfig {
    /// The depths of the nodes of the back axis and of the front axis
    /// (`psi_lookup::mapping`; the last node is +∞).
    #[must_use]
    pub fn node_depths(&self) -> (Vec<f64>, Vec<f64>) {
        let axis = |m: &AxisMapping, n: usize| (0..n).map(|i| m.node_depth(i, n)).collect();
        (
            axis(&self.mapping_back, self.width),
            axis(&self.mapping_front, self.height),
        )
    }
}

/// The default error target of each entry.
pub const DEFAULT_TOLERANCE: f64 = 1e-13;
/// The default back-axis mapping (see docs/accuracy.md for the study).
pub const DEFAULT_MAPPING_BACK: &str = "power:0.25,scale=2";
/// The default front-axis mapping.
pub const DEFAULT_MAPPING_FRONT: &str = "power:0.5,scale=3";

/// The generator string stored in tables.
#[must_use]
pub fn generator() -> String {
    format!("psi-bake {}", env!("CARGO_PKG_VERSION"))
}

/// Bake a table. `progress` is called once per finished row (from any
/// thread); `cancel` is polled per row and stops the bake with
/// [`BakeError::Interrupted`].
pub fn bake(
    config: &BakeConfig,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<(PsiTable, BakeStats), BakeError> {
    let (w, h) = (config.width, config.height);
    let (back, front) = config.node_depths();
    let mut values = vec![0f32; w * h];
    let rows: Vec<Result<RowStats, BakeError>> = values
        .par_chunks_mut(w)
        .enumerate()
        .map(|(j, row)| {
            if cancel.load(Ordering::Relaxed) {
                return Err(BakeError::Interrupted);
            }
            let mut stats = RowStats::default();
            let points: Vec<(f64, f64)> = back.iter().map(|&a| (a, front[j])).collect();
            let estimates = quadrature::psi_batch(&points, config.tolerance);
            for (i, out) in row.iter_mut().enumerate() {
                let q = estimates[i];
                if !q.converged {
                    return Err(BakeError::NotConverged {
                        tau_back_d: back[i],
                        tau_front_d: front[j],
                        error: q.error,
                    });
                }
                stats.max_error = stats.max_error.max(q.error);
                stats.evaluations += q.evaluations as u64;
                *out = config.precision.round(q.value.clamp(0.0, 1.0) as f32);
            }
            progress();
            Ok(stats)
        })
        .collect();
    let mut total = BakeStats::default();
    for r in rows {
        let r = r?;
        total.max_error_estimate = total.max_error_estimate.max(r.max_error);
        total.evaluations += r.evaluations;
    }
    let meta = TableMeta {
        width: w,
        height: h,
        mapping_back: config.mapping_back,
        mapping_front: config.mapping_front,
        precision: config.precision,
        tolerance: config.tolerance,
        max_error_estimate: total.max_error_estimate,
        generator: generator(),
    };
    let table = PsiTable::new(meta, values)?;
    Ok((table, total))
}

#[derive(Debug, Default, Clone, Copy)]
struct RowStats {
    max_error: f64,
    evaluations: u64,
}

/// What a bake did.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct BakeStats {
    /// The largest quadrature error estimate over all entries.
    pub max_error_estimate: f64,
    /// Integrand evaluations over all entries.
    pub evaluations: u64,
}

/// Fill a grid with the closed form `psi_lookup::exact::psi` instead of
/// quadrature: the yardstick the bake's speed is measured against, and a
/// fast way to study mappings (the two agree to ~1e-14).
#[must_use]
pub fn fill_exact(config: &BakeConfig) -> Vec<f32> {
    let (w, h) = (config.width, config.height);
    let (back, front) = config.node_depths();
    let mut values = vec![0f32; w * h];
    values.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
        for (i, out) in row.iter_mut().enumerate() {
            let v = psi_lookup::exact::psi(back[i], front[j]);
            *out = config.precision.round(v.clamp(0.0, 1.0) as f32);
        }
    });
    values
}
