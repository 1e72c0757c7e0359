#!/bin/bash
# Fuzz the given targets one after another, one process at a time, at the
# lowest priority: `fuzz/run.sh vtu:600 kernels:900 ...` (seconds per target).
# Needs cargo-fuzz (`cargo install cargo-fuzz`); on the stable toolchain,
# RUSTC_BOOTSTRAP=1 lets it pass its -Z flags. New inputs go to
# fuzz/corpus/<target>/, crashes to fuzz/artifacts/<target>/, logs to
# fuzz/logs/<target>.log (libFuzzer runs in-process: with -jobs it would write
# its own fuzz-N.log and overwrite it per target). See docs/reliability.md.
set -u
cd "$(dirname "$0")"
export RUSTC_BOOTSTRAP=1
TARGET_DIR=${CARGO_TARGET_DIR:-target}
nice -n 19 cargo fuzz build -a --target-dir "$TARGET_DIR" || exit 1
BIN="$TARGET_DIR/x86_64-unknown-linux-gnu/release"
mkdir -p logs
for spec in "$@"; do
  t=${spec%%:*}; secs=${spec##*:}
  mkdir -p "artifacts/$t"
  dict=()
  [ -f "dict/$t.dict" ] && dict=("-dict=dict/$t.dict")
  echo "start $t $(date +%s)" >> logs/times.log
  # -timeout=30: at nice 19 beside a build, inputs that take 0.5 s alone
  # were stopped at 10 s (session 31); a hang still stops the run.
  nice -n 19 "$BIN/$t" -max_total_time="$secs" -timeout=30 \
    -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 ${dict[@]+"${dict[@]}"} \
    -artifact_prefix="artifacts/$t/" "corpus/$t" > "logs/$t.log" 2>&1
  echo "end $t $(date +%s) rc=$?" >> logs/times.log
done
