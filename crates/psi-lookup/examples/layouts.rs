//! The array-layout study of docs/performance.md: `integrate_batch` (the
//! active kernel), the VTK-style loop and the streaming pass on the same
//! segments in four layouts of their 13 arrays.
//!
//! ```sh
//! cargo run --release -p psi-lookup --example layouts            # 4,096 segments
//! cargo run --release -p psi-lookup --example layouts -- 8388608
//! ```
//!
//! Each figure is the best and the median of 15 timed runs of about 5 ms
//! (M segments/s): on a shared or noisy machine the best run is the one
//! least disturbed, and the gap between the two shows the disturbance.

#[path = "../benches/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Instant;

use common::{stream, vtk_style, Data, Layout};
use psi_lookup::{Kernel, PsiTable};

/// (best, median) of 15 runs of `reps` calls, in M segments/s.
fn rate(n: usize, reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..15)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..reps {
                f();
            }
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    let m = (n * reps) as f64 / 1e6;
    (m / t[0], m / t[7])
}

fn main() {
    let n: usize = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 4096,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("usage: layouts [segments]");
            std::process::exit(2);
        }
    };
    let table = PsiTable::embedded();
    let moreland = match PsiTable::from_bytes(include_bytes!("../../../tables/moreland-512.psit")) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("moreland table: {e}");
            std::process::exit(1);
        }
    };
    let kernel = Kernel::active();
    // About 5 ms of the kernel a run.
    let reps = (3_000_000 / n).max(1);
    println!("{n} segments, kernel {kernel}; best / median of 15 runs, M segments/s");
    println!(
        "{:<11} {:>15} {:>15} {:>13} {:>9} {:>9}",
        "layout",
        kernel.name(),
        "stream",
        "vtk_style",
        "×vtk",
        "×stream"
    );
    for layout in [
        Layout::Vecs,
        Layout::Aligned,
        Layout::Misaligned,
        Layout::Congruent,
    ] {
        let mut data = Data::new(n, layout);
        let k = rate(n, reps, || {
            data.run(|s, o| {
                if let Err(e) = table.integrate_batch_with(kernel, black_box(s), o) {
                    panic!("{e}")
                }
            })
        });
        let s = rate(n, reps, || data.run(|s, o| stream(black_box(s), o)));
        let v = rate(n, reps.div_ceil(5), || {
            data.run(|s, o| vtk_style(moreland.values(), 512, black_box(s), o))
        });
        println!(
            "{:<11} {:>7.0} / {:<5.0} {:>7.0} / {:<5.0} {:>6.1} / {:<4.1} {:>9.2} {:>9.2}",
            format!("{layout:?}"),
            k.0,
            k.1,
            s.0,
            s.1,
            v.0,
            v.1,
            k.0 / v.0,
            k.0 / s.0
        );
    }
}
