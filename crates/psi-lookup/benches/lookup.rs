//! Criterion benches of every hot path of psi-lookup.
//!
//! - `integrate_batch/<kernel>/<n>`: the batch segment kernel per backend, at
//!   n = 4,096 (cache-resident) and 8M (memory-bound).
//! - `integrate_batch/vtk_style/<n>`: the baseline — a VTK-style scalar
//!   loop: floor (nearest-lower) lookup in a 512² γ = x/(1+x) table and f64
//!   `exp` for ζ, as `vtkUnstructuredGridPartialPreIntegration` does.
//! - `integrate_batch/stream/<n>`: a trivial pass over the same bytes (9
//!   input and 4 output floats a segment), the memory-bandwidth yardstick.
//! - `integrate_batch_aligned/…`: the same three on other arrays. In
//!   `integrate_batch` the 13 arrays are separate `Vec`s, placed by the
//!   allocator as a renderer's would be ([`Layout::Vecs`]); in
//!   `integrate_batch_aligned` they are cut from one buffer, 64-byte aligned
//!   and staggered along the 4 KiB cycle ([`Layout::Aligned`]). The
//!   yardstick moves the most between the two (docs/performance.md;
//!   `cargo run --release -p psi-lookup --example layouts` measures two
//!   more layouts).
//! - `integrate_batch_small/<kernel>/32`: one ray's worth of segments a call
//!   (the active kernel, and the VTK-style loop), where per-call costs show.
//! - `psi_batch/<kernel>`, `psi/scalar`, `exact/psi`.
//!
//! Set `PSI_BENCH_QUICK=1` for a short run.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use psi_lookup::{exact, Kernel, PsiTable};

mod common;

use common::{stream, vtk_style, Data, Layout};

fn quick() -> bool {
    std::env::var_os("PSI_BENCH_QUICK").is_some()
}

fn integrate(c: &mut Criterion) {
    integrate_on(c, "integrate_batch", Layout::Vecs);
    integrate_on(c, "integrate_batch_aligned", Layout::Aligned);
}

fn integrate_on(c: &mut Criterion, group: &str, layout: Layout) {
    let table = PsiTable::embedded();
    let moreland = PsiTable::from_bytes(include_bytes!("../../../tables/moreland-512.psit"))
        .unwrap_or_else(|e| panic!("moreland table: {e}"));
    let mut g = c.benchmark_group(group);
    g.warm_up_time(Duration::from_millis(if quick() { 200 } else { 1000 }));
    g.measurement_time(Duration::from_secs(if quick() { 1 } else { 3 }));
    for n in [4096usize, 8 << 20] {
        let mut data = Data::new(n, layout);
        g.throughput(Throughput::Elements(n as u64));
        if n > 4096 {
            g.sample_size(10);
        }
        for kernel in Kernel::available() {
            g.bench_with_input(BenchmarkId::new(kernel.name(), n), &n, |bench, _| {
                bench.iter(|| {
                    data.run(|s, o| {
                        table
                            .integrate_batch_with(kernel, black_box(s), o)
                            .unwrap_or_else(|e| panic!("{e}"))
                    })
                })
            });
        }
        g.bench_with_input(BenchmarkId::new("vtk_style", n), &n, |bench, _| {
            bench.iter(|| data.run(|s, o| vtk_style(moreland.values(), 512, black_box(s), o)))
        });
        g.bench_with_input(BenchmarkId::new("stream", n), &n, |bench, _| {
            bench.iter(|| data.run(|s, o| stream(black_box(s), o)))
        });
    }
    g.finish();
}

/// Batches as a renderer integrating one ray at a time makes them: 32
/// segments a call, where the per-call cost (dispatch, length checks, the
/// scratch) shows.
fn small(c: &mut Criterion) {
    let table = PsiTable::embedded();
    let moreland = PsiTable::from_bytes(include_bytes!("../../../tables/moreland-512.psit"))
        .unwrap_or_else(|e| panic!("moreland table: {e}"));
    let n = 32;
    let mut data = Data::new(n, Layout::Aligned);
    let mut g = c.benchmark_group("integrate_batch_small");
    g.warm_up_time(Duration::from_millis(if quick() { 200 } else { 1000 }));
    g.measurement_time(Duration::from_secs(if quick() { 1 } else { 3 }));
    g.throughput(Throughput::Elements(n as u64));
    data.run(|s, o| {
        let kernel = Kernel::active();
        g.bench_function(BenchmarkId::new(kernel.name(), n), |bench| {
            bench.iter(|| {
                table
                    .integrate_batch(black_box(s), o)
                    .unwrap_or_else(|e| panic!("{e}"))
            })
        });
        g.bench_function(BenchmarkId::new("vtk_style", n), |bench| {
            bench.iter(|| vtk_style(moreland.values(), 512, black_box(s), o))
        });
    });
    g.finish();
}

fn psi(c: &mut Criterion) {
    let table = PsiTable::embedded();
    let n = 4096;
    let data = Data::new(n, Layout::Vecs);
    let (a, b) = (&data.buffers[1], &data.buffers[2]);
    let mut out = vec![0f32; n];
    let mut g = c.benchmark_group("psi_batch");
    g.warm_up_time(Duration::from_millis(if quick() { 200 } else { 1000 }));
    g.measurement_time(Duration::from_secs(if quick() { 1 } else { 3 }));
    g.throughput(Throughput::Elements(n as u64));
    for kernel in Kernel::available() {
        g.bench_function(kernel.name(), |bench| {
            bench.iter(|| table.psi_batch_with(kernel, black_box(a), black_box(b), &mut out))
        });
    }
    g.bench_function("psi_scalar_calls", |bench| {
        bench.iter(|| {
            for k in 0..n {
                out[k] = table.psi(black_box(a[k]), black_box(b[k]));
            }
        })
    });
    g.bench_function("exact_psi_f64", |bench| {
        bench.iter(|| {
            for k in 0..n {
                out[k] = exact::psi(f64::from(black_box(a[k])), f64::from(black_box(b[k]))) as f32;
            }
        })
    });
    g.finish();
}

criterion_group!(benches, integrate, small, psi);
criterion_main!(benches);
