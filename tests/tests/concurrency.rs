//! `PsiTable` is `Send + Sync`; `PsiTable::embedded()` decodes its table
//! exactly once, however many threads ask for it at the same moment, and
//! every thread gets the same table; lookups from many threads agree.

use std::sync::{Arc, Barrier};

use psi_lookup::{Kernel, PsiTable};

fn send_sync<T: Send + Sync>() {}

#[test]
fn table_types_are_send_and_sync() {
    send_sync::<PsiTable>();
    send_sync::<&'static PsiTable>();
    send_sync::<psi_lookup::TableMeta>();
    send_sync::<psi_lookup::Kernel>();
    send_sync::<psi_lookup::TableError>();
}

#[test]
fn embedded_initializes_once_under_contention() {
    const THREADS: usize = 64;
    let barrier = Arc::new(Barrier::new(THREADS));
    let handles: Vec<_> = (0..THREADS)
        .map(|k| {
            let barrier = Arc::clone(&barrier);
            std::thread::spawn(move || {
                barrier.wait();
                let t = PsiTable::embedded();
                let kernel = Kernel::active();
                let x = k as f32 * 0.37;
                (t as *const PsiTable as usize, kernel, t.psi(x, 1.0))
            })
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let first = results[0].0;
    for (k, (addr, kernel, psi)) in results.iter().enumerate() {
        // One table: every thread sees the same address, so it was built once.
        assert_eq!(*addr, first, "thread {k} got another table");
        assert_eq!(*kernel, results[0].1);
        let again = PsiTable::embedded().psi(k as f32 * 0.37, 1.0);
        assert_eq!(psi.to_bits(), again.to_bits());
    }
    assert_eq!(PsiTable::embedded() as *const PsiTable as usize, first);
}

#[test]
fn shared_table_gives_the_same_answers_on_every_thread() {
    let table = Arc::new(PsiTable::embedded().clone());
    let a: Vec<f32> = (0..4096).map(|i| i as f32 * 0.01).collect();
    let b: Vec<f32> = (0..4096).map(|i| (4096 - i) as f32 * 0.003).collect();
    let mut want = vec![0.0; a.len()];
    table.psi_batch(&a, &b, &mut want);
    let (a, b, want) = (Arc::new(a), Arc::new(b), Arc::new(want));
    let handles: Vec<_> = (0..8)
        .map(|_| {
            let (table, a, b, want) = (table.clone(), a.clone(), b.clone(), want.clone());
            std::thread::spawn(move || {
                let mut out = vec![0.0; a.len()];
                for _ in 0..20 {
                    table.psi_batch(&a, &b, &mut out);
                    assert_eq!(&out, &*want);
                }
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
}
