//! The checks behind every fuzz target. The same file is compiled into the
//! stable test `tests/tests/fuzz_corpus.rs`, which replays `fuzz/corpus/*`
//! and `fuzz/regressions/*` through it on every CI run.
pub mod checks;
/// The structure-aware custom mutator of the `*_mutants` targets.
pub mod mutate;
