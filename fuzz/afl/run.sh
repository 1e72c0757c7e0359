#!/bin/bash
# AFL++ (through afl.rs) over the same checks as the libFuzzer targets, one
# target after another at the lowest priority:
#   fuzz/afl/run.sh vtu:3000 vtk:1800 ...   (seconds per target)
# Needs `cargo install cargo-afl` (which builds AFL++ on first use). Starts
# from the committed corpus fuzz/corpus/<target> with the target's
# dictionary; AFL's state goes to fuzz/afl/out/<target>/ (queue, crashes,
# hangs, plot_data, fuzzer_stats). `-c 0`: CmpLog (input-to-state
# comparisons, for magic numbers and header fields) from the same binary,
# which cargo afl builds with CmpLog instrumentation. New queue entries
# reach the libFuzzer corpus by
#   <libfuzzer-binary> -merge=1 fuzz/corpus/<t> fuzz/afl/out/<t>/default/queue
# AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES: containers pipe core dumps elsewhere.
# cargo afl builds with debug assertions and overflow checks, as cargo fuzz
# -a does; PSI_AFL_WRAPPING=1 builds without them (target/wrapping/), so
# arithmetic wraps as in the release builds users run.
set -u
cd "$(dirname "$0")"
BIN=target/release/psi-afl
if [ -n "${PSI_AFL_WRAPPING:-}" ]; then
  export RUSTFLAGS="-C debug-assertions=off -C overflow-checks=off"
  nice -n 19 cargo afl build --release --target-dir target/wrapping || exit 1
  BIN=target/wrapping/release/psi-afl
else
  nice -n 19 cargo afl build --release || exit 1
fi
export AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_UI=1
mkdir -p out
for spec in "$@"; do
  t=${spec%%:*}; secs=${spec##*:}
  dict=()
  [ -f "../dict/$t.dict" ] && dict=(-x "../dict/$t.dict")
  echo "start $t $(date +%s)" >> out/times.log
  nice -n 19 cargo afl fuzz -c 0 -V "$secs" -i "../corpus/$t" -o "out/$t" ${dict[@]+"${dict[@]}"} \
    -t 10000 -m none -- "$BIN" "$t" > "out/$t.log" 2>&1
  echo "end $t $(date +%s) rc=$?" >> out/times.log
done
