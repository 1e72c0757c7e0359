#!/usr/bin/env python3
"""Figures of fuzzing runs, as docs/reliability.md quotes them.

    python3 fuzz/campaign_stats.py fuzz/logs/vtu.log ...        # libFuzzer logs
    python3 fuzz/campaign_stats.py fuzz/afl/out/vtu ...         # AFL++ output dirs

For each run: time, executions, coverage at the start (after the corpus is
loaded) and at the end, the coverage gained in the last half and in the
last quarter of the run's time (as a share of the final coverage), and when
the last new coverage came (as a share of the run's time), then crashes
(and hangs, for AFL++).
libFuzzer's coverage is `cov` (edges of its inline 8-bit counters), AFL++'s
`edges_found` of its map; the two are not comparable with each other.
libFuzzer logs carry no clock: a line's time is its execution count over
its average rate (`exec/s`), which libFuzzer prints on every line.
"""

import os
import re
import sys


def summarize(points, end_time):
    """(start, end, last-half share, last-quarter share, last-new share)."""
    start, end = points[0][1], points[-1][1]

    def gain_since(frac):
        t0 = end_time * frac
        before = [c for t, c in points if t <= t0]
        at = before[-1] if before else start
        return (end - at) / end if end else 0.0

    last_new = max((t for (t, c), (_, p) in zip(points[1:], points) if c > p), default=0.0)
    return (
        start,
        end,
        gain_since(0.5),
        gain_since(0.75),
        last_new / end_time if end_time else 0.0,
    )


def libfuzzer(path):
    points, execs, secs, crashes = [], 0, None, 0
    line_re = re.compile(r"^#(\d+)\s+(\w+)\s+cov: (\d+) .*?exec/s: (\d+)")
    loaded = None
    for line in open(path, errors="replace"):
        m = line_re.match(line)
        if m:
            n, kind, cov, rate = int(m[1]), m[2], int(m[3]), int(m[4])
            t = n / rate if rate else 0.0
            if kind == "INITED" and loaded is None:
                loaded = (t, cov)
            points.append((t, cov))
            execs = max(execs, n)
        m = re.match(r"stat::number_of_executed_units: (\d+)", line)
        if m:
            execs = int(m[1])
        m = re.match(r"Done (\d+) runs in (\d+) second", line)
        if m:
            execs, secs = int(m[1]), int(m[2])
        if "==ERROR" in line or "deadly signal" in line or "Test unit written" in line:
            crashes += 1
    if loaded:
        points = [loaded] + [p for p in points if p[0] >= loaded[0]]
    if not points:
        return None
    secs = secs or points[-1][0]
    return secs, execs, points, f"{crashes} crash reports"


def afl(path):
    stats = {}
    with open(os.path.join(path, "default", "fuzzer_stats")) as f:
        for line in f:
            k, _, v = line.partition(":")
            stats[k.strip()] = v.strip()
    points = []
    with open(os.path.join(path, "default", "plot_data")) as f:
        header = [h.strip().lstrip("# ") for h in f.readline().split(",")]
        ti, ei = header.index("relative_time"), header.index("edges_found")
        for line in f:
            cols = line.split(",")
            points.append((float(cols[ti]), int(cols[ei])))
    secs = int(stats["run_time"])
    if not points:  # no plot line written yet
        points = [(0.0, int(stats["edges_found"]))]
    extra = (
        f"{stats['saved_crashes']} crashes, {stats['saved_hangs']} hangs, "
        f"stability {stats['stability']}, corpus {stats['corpus_count']}"
    )
    return secs, int(stats["execs_done"]), points, extra


def main():
    for path in sys.argv[1:]:
        got = afl(path) if os.path.isdir(path) else libfuzzer(path)
        if got is None:
            print(f"{path}: no coverage lines")
            continue
        secs, execs, points, extra = got
        secs = max(secs, points[-1][0])  # AFL++'s plot clock runs a little ahead
        start, end, half, quarter, last = summarize(points, secs)
        print(
            f"{path}: {secs / 60:.0f} min, {execs:,} executions, "
            f"coverage {start:,} -> {end:,}, last half {half:.2%}, "
            f"last quarter {quarter:.2%}, last new at {last:.0%}; {extra}"
        )


if __name__ == "__main__":
    main()
