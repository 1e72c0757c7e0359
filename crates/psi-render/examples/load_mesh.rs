//! Time `mesh::read` on each file: the median of N loads (docs/reliability.md
//! quotes it for the cost of the reader's checks).
//!
//! cargo run --release -p psi-render --example load_mesh -- N FILE...
fn main() {
    let mut args = std::env::args().skip(1);
    let Some(n) = args
        .next()
        .and_then(|n| n.parse::<usize>().ok())
        .filter(|&n| n > 0)
    else {
        eprintln!("usage: load_mesh N FILE...");
        std::process::exit(2);
    };
    for file in args {
        let mut seconds = Vec::with_capacity(n);
        for _ in 0..n {
            let start = std::time::Instant::now();
            match psi_render::mesh::read(std::path::Path::new(&file), "density") {
                Ok(mesh) => drop(std::hint::black_box(mesh)),
                Err(e) => {
                    eprintln!("{e}");
                    std::process::exit(1);
                }
            }
            seconds.push(start.elapsed().as_secs_f64());
        }
        seconds.sort_by(f64::total_cmp);
        let all: Vec<String> = seconds.iter().map(|s| format!("{s:.2}")).collect();
        println!(
            "{file}: median {:.2} s of {n} ({})",
            seconds[n / 2],
            all.join(", ")
        );
    }
}
