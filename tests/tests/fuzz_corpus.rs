//! Replays the committed fuzz corpora (`fuzz/corpus/<target>/`) and the
//! regression cases (`fuzz/regressions/<target>/`, every crash, hang and
//! out-of-memory input the fuzzers found) through the same checks the fuzz
//! targets run (`fuzz/src/checks.rs`, compiled in here by path), on the
//! stable toolchain, without fuzzing. A failure names the file.

#[allow(dead_code, clippy::all)]
#[path = "../../fuzz/src/checks.rs"]
mod checks;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz")
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

/// Run one check on every file of `dir`; every input must finish within
/// `limit` (a hang found by fuzzing stays fixed) with no panic, caught or
/// not, but those [`checks::init`] silences.
fn replay(target: &str, check: fn(&[u8]), dir: &Path, limit: Duration) -> usize {
    let all = files(dir);
    for path in &all {
        // A running fuzzer may replace files of its corpus while this runs.
        let data = match std::fs::read(path) {
            Ok(d) => d,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => panic!("{}: {e}", path.display()),
        };
        let start = Instant::now();
        let before = checks::uncontained_panics();
        let result = std::panic::catch_unwind(|| check(&data));
        // A panic a reader caught and returned as an error is a crash too.
        assert!(
            result.is_ok() && checks::uncontained_panics() == before,
            "{target}: {} fails its check (replay with `cargo fuzz run {target} {}`)",
            path.display(),
            path.display()
        );
        let took = start.elapsed();
        assert!(
            took < limit,
            "{target}: {} took {took:?} (limit {limit:?})",
            path.display()
        );
    }
    all.len()
}

#[test]
fn every_corpus_and_regression_input_passes_its_check() {
    checks::init();
    // Debug builds are ~20× slower than the fuzzers' release builds.
    let limit = Duration::from_secs(if cfg!(debug_assertions) { 30 } else { 5 });
    let mut total = 0;
    for (target, check) in checks::TARGETS {
        let corpus = replay(
            target,
            check,
            &fuzz_dir().join("corpus").join(target),
            limit,
        );
        let regressions = replay(
            target,
            check,
            &fuzz_dir().join("regressions").join(target),
            limit,
        );
        assert!(
            corpus > 0,
            "fuzz/corpus/{target} is empty: the corpus must be committed"
        );
        total += corpus + regressions;
    }
    assert!(total > 0);
}

/// The seeds every corpus started from are real files: a baked table of
/// each format and precision loads, and a mesh psi-render generates reads.
#[test]
fn real_files_pass_the_checks() {
    checks::init();
    let tables = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tables");
    for f in ["default-512.psit", "moreland-512.exr"] {
        checks::table_bytes(&std::fs::read(tables.join(f)).unwrap());
    }
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates/psi-render/tests/data");
    checks::vtu(&std::fs::read(data.join("vtk-binary-zlib.vtu")).unwrap());
    checks::vtk(&std::fs::read(data.join("vtk-legacy-binary.vtk")).unwrap());
}
