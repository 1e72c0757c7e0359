use std::time::Instant;
fn main() {
    // accuracy vs sweep file, then timing over a 1024² grid against exact
    let text = std::fs::read_to_string("tests/data/psi-sweep.csv").unwrap();
    let mut worst = (0.0f64, 0.0, 0.0);
    let mut ev = 0usize;
    let mut n = 0;
    for line in text.lines().skip(1).chain(
        std::fs::read_to_string("tests/data/psi-reference.csv")
            .unwrap()
            .lines()
            .skip(1)
            .collect::<Vec<_>>()
            .into_iter(),
    ) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        let q = psi_bake::quadrature::psi(v[0], v[1], 1e-13);
        ev += q.evaluations;
        n += 1;
        let e = (q.value - v[2]).abs();
        if e > worst.0 {
            worst = (e, v[0], v[1]);
        }
    }
    println!(
        "quad worst abs {:e} at {} {}; mean evals {}",
        worst.0,
        worst.1,
        worst.2,
        ev as f64 / n as f64
    );
    let mb: psi_lookup::AxisMapping = "power:0.25".parse().unwrap();
    let mf: psi_lookup::AxisMapping = "power:0.5".parse().unwrap();
    let n = 1024;
    let t0 = Instant::now();
    let mut s = 0.0;
    let mut ev = 0;
    for j in 0..n {
        for i in 0..n {
            let q = psi_bake::quadrature::psi(mb.node_depth(i, n), mf.node_depth(j, n), 1e-13);
            s += q.value;
            ev += q.evaluations;
        }
    }
    let tq = t0.elapsed();
    let t0 = Instant::now();
    let mut s2 = 0.0;
    for j in 0..n {
        for i in 0..n {
            s2 += psi_lookup::exact::psi(mb.node_depth(i, n), mf.node_depth(j, n));
        }
    }
    let te = t0.elapsed();
    println!(
        "quad {:?} exact {:?} ratio {:.2} mean evals {} ({s} {s2})",
        tq,
        te,
        tq.as_secs_f64() / te.as_secs_f64(),
        ev as f64 / (n * n) as f64
    );
}
