//! Criterion benches of every hot path of psi-lookup.
//!
//! - `integrate_batch/<kernel>/<n>`: the batch segment kernel per backend, at
//!   n = 4,096 (cache-resident) and 8M (memory-bound).
//! - `integrate_batch/vtk_style/<n>`: the baseline — a VTK-style scalar
//!   loop: floor (nearest-lower) lookup in a 512² γ = x/(1+x) table and f64
//!   `exp` for ζ, as `vtkUnstructuredGridPartialPreIntegration` does.
//! - `integrate_batch/stream/<n>`: a trivial pass over the same bytes (9
//!   input and 4 output floats a segment), the memory-bandwidth yardstick.
//! - `psi_batch/<kernel>`, `psi/scalar`, `exact/psi`.
//!
//! Set `PSI_BENCH_QUICK=1` for a short run.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use psi_lookup::{exact, Kernel, LightBatch, PsiTable, SegmentBatch};

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Segments as a renderer makes them: lengths up to 0.1, τ log-uniform so
/// that τD spans 1e-4 … 1e3, colors in [0, 1].
struct Data {
    inputs: Vec<Vec<f32>>,
    outputs: Vec<Vec<f32>>,
}

impl Data {
    fn new(n: usize) -> Data {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let mut inputs: Vec<Vec<f32>> = (0..9).map(|_| Vec::with_capacity(n)).collect();
        for _ in 0..n {
            let len = 0.001 + 0.099 * rng.unit();
            inputs[0].push(len);
            for v in &mut inputs[1..3] {
                v.push(10f32.powf(rng.unit() * 7.0 - 3.0) / len * 0.1);
            }
            for v in &mut inputs[3..9] {
                v.push(rng.unit());
            }
        }
        Data {
            inputs,
            outputs: vec![vec![0f32; n]; 4],
        }
    }

    fn run(&mut self, f: impl FnOnce(&SegmentBatch<'_>, &mut LightBatch<'_>)) {
        let i = &self.inputs;
        let batch = SegmentBatch {
            length: &i[0],
            tau_back: &i[1],
            tau_front: &i[2],
            color_back: [&i[3], &i[4], &i[5]],
            color_front: [&i[6], &i[7], &i[8]],
        };
        let [c0, c1, c2, t] = &mut self.outputs[..] else {
            unreachable!()
        };
        let mut out = LightBatch {
            color: [c0, c1, c2],
            transmittance: t,
        };
        f(&batch, &mut out);
    }
}

/// VTK 9.7's approach: γ = x/(1+x), floor lookup in an n² table, f64 exp.
fn vtk_style(table: &[f32], n: usize, s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    let scale = (n - 1) as f32;
    for k in 0..s.len() {
        let a = s.tau_back[k] * s.length[k];
        let b = s.tau_front[k] * s.length[k];
        let gb = a / (1.0 + a);
        let gf = b / (1.0 + b);
        let i = ((gb * scale) as usize).min(n - 1);
        let j = ((gf * scale) as usize).min(n - 1);
        let psi = table[j * n + i];
        let zeta = (-0.5 * (f64::from(a) + f64::from(b))).exp() as f32;
        for c in 0..3 {
            out.color[c][k] = s.color_back[c][k] * (psi - zeta) + s.color_front[c][k] * (1.0 - psi);
        }
        out.transmittance[k] = zeta;
    }
}

/// A trivial pass that reads the 9 inputs and writes 4 outputs: slices
/// re-borrowed at one length so that the compiler drops the bounds checks
/// and vectorises it (AVX-512 with the bench's target features), making it
/// a bandwidth yardstick rather than a loop-overhead one.
fn stream(s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: AVX-512F was just detected.
        return unsafe { stream_avx512(s, out) };
    }
    stream_body(s, out)
}

/// [`stream_body`] compiled for AVX-512, the widest stores this machine has.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn stream_avx512(s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    stream_body(s, out)
}

#[inline(always)]
fn stream_body(s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    let n = s.len();
    let (l, tb, tf) = (&s.length[..n], &s.tau_back[..n], &s.tau_front[..n]);
    let cb = s.color_back.map(|c| &c[..n]);
    let cf = s.color_front.map(|c| &c[..n]);
    let [o0, o1, o2] = &mut out.color;
    let (o0, o1, o2) = (&mut o0[..n], &mut o1[..n], &mut o2[..n]);
    let t = &mut out.transmittance[..n];
    for k in 0..n {
        let x = l[k] + tb[k] + tf[k];
        o0[k] = cb[0][k] + cf[0][k] + x;
        o1[k] = cb[1][k] + cf[1][k] + x;
        o2[k] = cb[2][k] + cf[2][k] + x;
        t[k] = x;
    }
}

fn quick() -> bool {
    std::env::var_os("PSI_BENCH_QUICK").is_some()
}

fn integrate(c: &mut Criterion) {
    let table = PsiTable::embedded();
    let moreland = PsiTable::from_bytes(include_bytes!("../../../tables/moreland-512.psit"))
        .unwrap_or_else(|e| panic!("moreland table: {e}"));
    let mut g = c.benchmark_group("integrate_batch");
    g.warm_up_time(Duration::from_millis(if quick() { 200 } else { 1000 }));
    g.measurement_time(Duration::from_secs(if quick() { 1 } else { 3 }));
    for n in [4096usize, 8 << 20] {
        let mut data = Data::new(n);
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

fn psi(c: &mut Criterion) {
    let table = PsiTable::embedded();
    let n = 4096;
    let data = Data::new(n);
    let (a, b) = (&data.inputs[1], &data.inputs[2]);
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

criterion_group!(benches, integrate, psi);
criterion_main!(benches);
