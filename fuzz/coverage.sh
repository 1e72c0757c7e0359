#!/bin/bash
# Source (line) coverage of what the committed corpora and regression cases
# reach: `fuzz/coverage.sh [TARGET...]` (default: every target). Builds each
# target with -C instrument-coverage (cargo fuzz coverage), replays
# fuzz/corpus/<t>/ and fuzz/regressions/<t>/ once, merges the profiles and
# prints lines run per crate, then every never-run line range of our own
# reader code. Needs a nightly toolchain with llvm-tools
# (`rustup component add llvm-tools --toolchain nightly`): stable has no
# llvm-cov that reads its profiles. Output: fuzz/coverage/report.txt,
# fuzz/coverage/all.lcov. CORPUS_ROOT=DIR and REGRESSIONS_ROOT=DIR replay
# DIR/<t>/ instead of corpus/<t>/ and regressions/<t>/ (earlier ones, to
# compare with coverage_report.py --since). See docs/reliability.md,
# "Session 5".
set -eu
cd "$(dirname "$0")"
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(exr kernels psit_fixed psit_header table_bytes tf vtk vtu)
TARGET_DIR=${CARGO_TARGET_DIR:-target}
TOOLS="$(rustc +nightly --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin"
OBJECTS=()
PROFILES=()
for t in "${TARGETS[@]}"; do
  dirs=("${CORPUS_ROOT:-corpus}/$t")
  regressions="${REGRESSIONS_ROOT:-regressions}/$t"
  [ -d "$regressions" ] && dirs+=("$regressions")
  nice -n 5 cargo +nightly fuzz coverage "$t" "${dirs[@]}" --target-dir "$TARGET_DIR" >/dev/null 2>&1
  OBJECTS+=(-object "$TARGET_DIR/x86_64-unknown-linux-gnu/release/$t")
  PROFILES+=("coverage/$t/coverage.profdata")
done
"$TOOLS/llvm-profdata" merge -sparse "${PROFILES[@]}" -o coverage/all.profdata
"$TOOLS/llvm-cov" export "${OBJECTS[@]}" -instr-profile=coverage/all.profdata -format=lcov \
  --ignore-filename-regex='(rustc|/library/)' > coverage/all.lcov
python3 coverage_report.py coverage/all.lcov | tee coverage/report.txt
