//! Criterion benches of the bake: a 1024² grid by quadrature against the
//! same grid filled with the closed form `psi_lookup::exact::psi`, on the
//! same cores (rayon, all threads), and single entries in each regime.
//!
//! The bar: the quadrature bake takes at most 3× the closed-form
//! fill. `PSI_BENCH_QUICK=1` shortens the run.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use psi_bake::bake::{bake, fill_exact, BakeConfig, DEFAULT_MAPPING_BACK, DEFAULT_MAPPING_FRONT};
use psi_bake::quadrature;
use psi_lookup::Precision;

fn config(n: usize) -> BakeConfig {
    BakeConfig {
        width: n,
        height: n,
        mapping_back: DEFAULT_MAPPING_BACK
            .parse()
            .unwrap_or_else(|e| panic!("{e}")),
        mapping_front: DEFAULT_MAPPING_FRONT
            .parse()
            .unwrap_or_else(|e| panic!("{e}")),
        precision: Precision::F32,
        tolerance: psi_bake::bake::DEFAULT_TOLERANCE,
    }
}

fn quick() -> bool {
    std::env::var_os("PSI_BENCH_QUICK").is_some()
}

fn grid(c: &mut Criterion) {
    let cfg = config(1024);
    let mut g = c.benchmark_group("grid_1024");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(if quick() { 300 } else { 1000 }));
    g.measurement_time(Duration::from_secs(if quick() { 3 } else { 10 }));
    g.throughput(Throughput::Elements(1024 * 1024));
    g.bench_function("quadrature_bake", |b| {
        b.iter(|| bake(black_box(&cfg), &|| {}, &AtomicBool::new(false)).map(|(t, _)| t.width()))
    });
    g.bench_function("closed_form_fill", |b| {
        b.iter(|| fill_exact(black_box(&cfg)).len())
    });
    g.finish();
}

fn entries(c: &mut Criterion) {
    let mut g = c.benchmark_group("entry");
    g.warm_up_time(Duration::from_millis(if quick() { 200 } else { 500 }));
    g.measurement_time(Duration::from_secs(if quick() { 1 } else { 2 }));
    for (name, a, b) in [
        ("thin", 0.3, 0.2),
        ("thick_back", 1e6, 0.4),
        ("thick_front", 0.05, 1e6),
        ("both_huge", 1e12, 3e11),
    ] {
        g.bench_function(format!("quadrature/{name}"), |bench| {
            bench.iter(|| quadrature::psi(black_box(a), black_box(b), 1e-13).value)
        });
        g.bench_function(format!("exact/{name}"), |bench| {
            bench.iter(|| psi_lookup::exact::psi(black_box(a), black_box(b)))
        });
    }
    g.finish();
}

criterion_group!(benches, grid, entries);
criterion_main!(benches);
