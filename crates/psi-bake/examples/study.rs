// Mapping study: exact fill (agrees with quadrature to ~1e-14), then verify.
use psi_bake::bake::{fill_exact, BakeConfig};
use psi_lookup::{Precision, PsiTable, TableMeta};
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mb, mf, n, prec) = (
        &args[0],
        &args[1],
        args[2].parse::<usize>().unwrap(),
        args[3].parse::<Precision>().unwrap(),
    );
    let k = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(5);
    let cfg = BakeConfig {
        width: n,
        height: n,
        mapping_back: mb.parse().unwrap(),
        mapping_front: mf.parse().unwrap(),
        precision: prec,
        tolerance: 1e-13,
    };
    let values = fill_exact(&cfg);
    let meta = TableMeta {
        width: n,
        height: n,
        mapping_back: cfg.mapping_back,
        mapping_front: cfg.mapping_front,
        precision: prec,
        tolerance: 0.0,
        max_error_estimate: 0.0,
        generator: String::new(),
    };
    let t = PsiTable::new(meta, values).unwrap();
    let r = psi_bake::verify::verify(&t, k);
    println!(
        "| `{mb}` | `{mf}` | {n}² | {prec} | {:.2e} | {:.2e} | ({:.3e}, {:.3e}) |",
        r.lookup.max, r.lookup.rms, r.lookup.worst_back, r.lookup.worst_front
    );
}
