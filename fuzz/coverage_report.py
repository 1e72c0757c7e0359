#!/usr/bin/env python3
"""Summarise an lcov file from fuzz/coverage.sh.

    python3 fuzz/coverage_report.py coverage/all.lcov

Prints lines run / instrumented per crate (registry crates by name, ours by
path), then, for our own code that reads untrusted input, every range of
never-run lines with the text of its first line.
"""
import collections
import re
import sys

# Our code that files and floats reach; writers, CLIs and benches are not
# fuzzed and are left out of the listing (they are in the per-crate totals).
READERS = (
    "crates/psi-lookup/src/format/",
    "crates/psi-lookup/src/table.rs",
    "crates/psi-lookup/src/mapping.rs",
    "crates/psi-lookup/src/kernels/",
    "crates/psi-lookup/src/batch.rs",
    "crates/psi-render/src/mesh.rs",
    "crates/psi-render/src/tf.rs",
    "crates/psi-render/src/traverse.rs",
    "crates/psi-render/src/integrate.rs",
    "crates/psi-render/src/camera.rs",
)


def records(path):
    for rec in open(path).read().split("end_of_record"):
        m = re.search(r"SF:(.*)", rec)
        if not m:
            continue
        hits = {}
        for line, count in re.findall(r"DA:(\d+),(\d+)", rec):
            hits[int(line)] = max(hits.get(int(line), 0), int(count))
        yield m.group(1), hits


def main():
    total, run = collections.Counter(), collections.Counter()
    ours = {}
    for path, hits in records(sys.argv[1]):
        crate = re.search(r"index\.crates\.io-[0-9a-f]+/([^/]+)/", path)
        rel = path.split("/fuzz/../")[-1]
        rel = re.sub(r"^.*?/(crates/|fuzz/src/)", r"\1", rel)
        key = crate.group(1) if crate else rel.rsplit("/src/", 1)[0]
        total[key] += len(hits)
        run[key] += sum(1 for c in hits.values() if c)
        if not crate and rel.startswith(READERS):
            ours[rel] = (path, hits)
    print("lines run / instrumented, per crate (those with any line run)")
    for key in sorted(total, key=lambda k: -run[k]):
        if run[key]:
            print(f"  {key:36s} {run[key]:6d} / {total[key]:6d}  {100 * run[key] / total[key]:5.1f} %")
    print("\nnever-run lines of our reader code")
    for rel in sorted(ours):
        path, hits = ours[rel]
        src = open(path).read().split("\n")
        missed = sorted(line for line, c in hits.items() if c == 0)
        print(f"== {rel}: {len(missed)} of {len(hits)} lines never run")
        ranges = []
        for line in missed:
            # One range while at most two uninstrumented lines separate them.
            if ranges and line - ranges[-1][1] <= 3 and all(
                hits.get(k, 0) == 0 for k in range(ranges[-1][1], line)
            ):
                ranges[-1][1] = line
            else:
                ranges.append([line, line])
        for a, b in ranges:
            print(f"  {a}-{b}: {src[a - 1].strip()[:100]}")


if __name__ == "__main__":
    main()
