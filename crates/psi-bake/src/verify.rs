//! Checking a table against the closed form `psi_lookup::exact::psi`.
//!
//! Two measurements: the stored nodes themselves (how well the bake did),
//! and bilinear lookup at `k × k` points inside every cell, at cell
//! fractions (p + ½)/k in γ (how well the table serves a renderer). Lookup
//! points are rounded to f32 first and the exact value is taken at the
//! rounded point, so the figure is the table's error, not the input's.

use psi_lookup::{exact, PsiTable};
use rayon::prelude::*;

/// Error statistics over a set of points.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Largest |table − exact|.
    pub max: f64,
    /// Root mean square of |table − exact|.
    pub rms: f64,
    /// Points measured.
    pub count: u64,
    /// τ_bD of the worst point.
    pub worst_back: f64,
    /// τ_fD of the worst point.
    pub worst_front: f64,
}

/// The result of [`verify`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// Stored values at the nodes.
    pub nodes: ErrorStats,
    /// Bilinear lookup between the nodes.
    pub lookup: ErrorStats,
    /// Points per cell and axis.
    pub samples_per_axis: usize,
}

#[derive(Default, Clone, Copy)]
struct Acc {
    max: f64,
    sum_sq: f64,
    count: u64,
    worst: (f64, f64),
}

impl Acc {
    fn add(&mut self, err: f64, a: f64, b: f64) {
        // NaN counts as the worst possible error.
        let err = if err.is_nan() { f64::INFINITY } else { err };
        if err > self.max {
            self.max = err;
            self.worst = (a, b);
        }
        self.sum_sq += err * err;
        self.count += 1;
    }

    fn merge(mut self, other: Acc) -> Acc {
        if other.max > self.max {
            self.max = other.max;
            self.worst = other.worst;
        }
        self.sum_sq += other.sum_sq;
        self.count += other.count;
        self
    }

    fn stats(&self) -> ErrorStats {
        ErrorStats {
            max: self.max,
            rms: if self.count == 0 {
                0.0
            } else {
                (self.sum_sq / self.count as f64).sqrt()
            },
            count: self.count,
            worst_back: self.worst.0,
            worst_front: self.worst.1,
        }
    }
}

/// Measure a table's nodes and its lookup at `samples_per_axis`² points a
/// cell (at least 1).
#[must_use]
pub fn verify(table: &PsiTable, samples_per_axis: usize) -> Report {
    let k = samples_per_axis.max(1);
    let meta = table.meta();
    let (w, h) = (meta.width, meta.height);
    let (mb, mf) = (meta.mapping_back, meta.mapping_front);
    let back: Vec<f64> = (0..w).map(|i| mb.node_depth(i, w)).collect();
    let front: Vec<f64> = (0..h).map(|j| mf.node_depth(j, h)).collect();
    // Sample depths per axis: for cell i, fraction (p + ½)/k, rounded to f32.
    let sample = |m: &psi_lookup::AxisMapping, n: usize| -> Vec<f32> {
        (0..n - 1)
            .flat_map(|i| {
                (0..k).map(move |p| {
                    let g = (i as f64 + (p as f64 + 0.5) / k as f64) / (n - 1) as f64;
                    m.depth_at(g) as f32
                })
            })
            .collect()
    };
    let sb = sample(&mb, w);
    let sf = sample(&mf, h);

    let (nodes, lookup) = (0..h)
        .into_par_iter()
        .map(|j| {
            let mut nodes = Acc::default();
            for (i, &a) in back.iter().enumerate() {
                let stored = f64::from(table.values()[j * w + i]);
                nodes.add((stored - exact::psi(a, front[j])).abs(), a, front[j]);
            }
            let mut lookup = Acc::default();
            if j + 1 < h {
                for &b in &sf[j * k..(j + 1) * k] {
                    for &a in &sb {
                        let got = f64::from(table.psi(a, b));
                        let want = exact::psi(f64::from(a), f64::from(b));
                        lookup.add((got - want).abs(), f64::from(a), f64::from(b));
                    }
                }
            }
            (nodes, lookup)
        })
        .collect::<Vec<_>>()
        .into_iter()
        .fold((Acc::default(), Acc::default()), |(n0, l0), (n1, l1)| {
            (n0.merge(n1), l0.merge(l1))
        });
    Report {
        nodes: nodes.stats(),
        lookup: lookup.stats(),
        samples_per_axis: k,
    }
}

/// The lookup error at the centre of every cell, row-major, (width − 1) ×
/// (height − 1): the map `psi-bake plot` draws.
#[must_use]
pub fn cell_center_errors(table: &PsiTable) -> Vec<f64> {
    let meta = table.meta();
    let (w, h) = (meta.width, meta.height);
    let (mb, mf) = (meta.mapping_back, meta.mapping_front);
    let centers = |m: &psi_lookup::AxisMapping, n: usize| -> Vec<f32> {
        (0..n - 1)
            .map(|i| m.depth_at((i as f64 + 0.5) / (n - 1) as f64) as f32)
            .collect()
    };
    let cb = centers(&mb, w);
    let cf = centers(&mf, h);
    let mut out = vec![0f64; (w - 1) * (h - 1)];
    out.par_chunks_mut(w - 1).enumerate().for_each(|(j, row)| {
        let b = cf[j];
        for (i, o) in row.iter_mut().enumerate() {
            let a = cb[i];
            let got = f64::from(table.psi(a, b));
            *o = (got - exact::psi(f64::from(a), f64::from(b))).abs();
        }
    });
    out
}
