//! Bake with psi-bake's library, write both formats, load with psi-lookup,
//! and look up: the path a user's table takes.

use std::sync::atomic::AtomicBool;

use psi_bake::bake::{bake, BakeConfig};
use psi_lookup::{exact, Precision, PsiTable};

fn config(n: usize, precision: Precision) -> BakeConfig {
    BakeConfig {
        width: n,
        height: n / 2 + 1,
        mapping_back: "power:0.25,scale=2".parse().unwrap(),
        mapping_front: "power:0.5,scale=3".parse().unwrap(),
        precision,
        tolerance: 1e-13,
    }
}

#[test]
fn bake_save_load_lookup() {
    let dir = tempfile::tempdir().unwrap();
    for precision in [Precision::F32, Precision::F16] {
        let (table, stats) = bake(&config(64, precision), &|| {}, &AtomicBool::new(false)).unwrap();
        assert!(stats.max_error_estimate <= 2e-13, "{stats:?}");
        for ext in ["psit", "exr"] {
            let path = dir.path().join(format!("t-{precision}.{ext}"));
            table.save(&path).unwrap();
            let loaded = PsiTable::load(&path).unwrap();
            assert_eq!(loaded.meta(), table.meta());
            assert_eq!(loaded.values(), table.values());
            // Nodes are exact; between them the coarse grid errs, but boundedly.
            let m = loaded.meta().clone();
            for (i, j) in [(0, 0), (5, 3), (20, 10), (62, 31)] {
                let a = m.mapping_back.node_depth(i, m.width);
                let b = m.mapping_front.node_depth(j, m.height);
                let want = exact::psi(a, b);
                let tol = if precision == Precision::F16 {
                    5e-4
                } else {
                    1e-7
                };
                assert!((f64::from(loaded.node(i, j).unwrap()) - want).abs() < tol);
            }
            let report = psi_bake::verify::verify(&loaded, 3);
            let bound = if precision == Precision::F16 {
                2e-3
            } else {
                1e-3
            };
            assert!(report.lookup.max < bound, "{report:?}");
            assert!(report.lookup.max > 0.0);
        }
    }
}

#[test]
fn bake_is_the_same_at_any_thread_count() {
    let cfg = config(48, Precision::F32);
    let run = |threads| {
        let pool = rayon_pool(threads);
        pool.install(|| bake(&cfg, &|| {}, &AtomicBool::new(false)).unwrap().0)
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(
        psi_lookup::format::psit::encode(&one),
        psi_lookup::format::psit::encode(&two)
    );
}

fn rayon_pool(threads: usize) -> psi_bake::ThreadPool {
    psi_bake::thread_pool(threads).unwrap()
}

#[test]
fn cancelled_bake_stops() {
    let cancel = AtomicBool::new(true);
    assert!(matches!(
        bake(&config(64, Precision::F32), &|| {}, &cancel),
        Err(psi_bake::BakeError::Interrupted)
    ));
}
