//! The memory-bound case on both cores (docs/performance.md): 8 M segments
//! integrated by one thread and by two threads on halves of the batch, each
//! against the stream pass run the same way, on two array layouts.
//!
//! ```sh
//! cargo run --release -p psi-lookup --example threads [-- segments]
//! ```
//!
//! Each figure is the best and the median of 7 runs (M segments/s).

#[path = "../benches/common/mod.rs"]
mod common;

use std::time::Instant;

use common::{stream, Data, Layout};
use psi_lookup::{LightBatch, PsiTable, SegmentBatch};

/// `parts` consecutive pieces of a batch and of its outputs, the cuts on
/// 64-segment boundaries.
fn pieces<'a>(
    s: &SegmentBatch<'a>,
    out: &'a mut LightBatch<'_>,
    parts: usize,
) -> Vec<(SegmentBatch<'a>, LightBatch<'a>)> {
    let n = s.len();
    let [c0, c1, c2] = &mut out.color;
    let mut rest: [&mut [f32]; 4] = [c0, c1, c2, out.transmittance];
    let mut lo = 0;
    (0..parts)
        .map(|p| {
            let hi = if p + 1 == parts {
                n
            } else {
                (n * (p + 1) / parts) & !63
            };
            let [o0, o1, o2, o3] = rest.each_mut().map(|r| {
                let (head, tail) = std::mem::take(r).split_at_mut(hi - lo);
                *r = tail;
                head
            });
            let piece = SegmentBatch {
                length: &s.length[lo..hi],
                tau_back: &s.tau_back[lo..hi],
                tau_front: &s.tau_front[lo..hi],
                color_back: s.color_back.map(|c| &c[lo..hi]),
                color_front: s.color_front.map(|c| &c[lo..hi]),
            };
            lo = hi;
            (
                piece,
                LightBatch {
                    color: [o0, o1, o2],
                    transmittance: o3,
                },
            )
        })
        .collect()
}

fn main() {
    let n: usize = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 8 << 20,
        Some(Ok(n)) if n >= 128 => n,
        Some(_) => {
            eprintln!("usage: threads [segments ≥ 128]");
            std::process::exit(2);
        }
    };
    let table = PsiTable::embedded();
    println!("{n} segments; best / median of 7 runs, M segments/s");
    for layout in [Layout::Vecs, Layout::Aligned] {
        let mut data = Data::new(n, layout);
        let mut line = format!("{layout:?}:");
        for (name, kernel) in [("stream", false), ("avx512", true)] {
            for threads in [1, 2] {
                let mut t: Vec<f64> = (0..7)
                    .map(|_| {
                        let start = Instant::now();
                        data.run(|s, o| {
                            std::thread::scope(|scope| {
                                for (piece, mut light) in pieces(s, o, threads) {
                                    scope.spawn(move || {
                                        if kernel {
                                            table
                                                .integrate_batch(&piece, &mut light)
                                                .unwrap_or_else(|e| panic!("{e}"));
                                        } else {
                                            stream(&piece, &mut light);
                                        }
                                    });
                                }
                            })
                        });
                        start.elapsed().as_secs_f64()
                    })
                    .collect();
                t.sort_by(f64::total_cmp);
                let rate = |t: f64| n as f64 / t / 1e6;
                line += &format!("  {name} ×{threads} {:.0} / {:.0}", rate(t[0]), rate(t[3]));
            }
        }
        println!("{line}");
    }
}
