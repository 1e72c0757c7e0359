#!/usr/bin/env python3
"""Summarise an lcov file from fuzz/coverage.sh.

    python3 fuzz/coverage_report.py coverage/all.lcov
    python3 fuzz/coverage_report.py coverage/all.lcov --since OLD.lcov

Prints lines run / instrumented per crate (registry crates by name, ours by
path), then, for our own code that reads untrusted input, every range of
never-run lines with the text of its first line. With --since, prints
instead the lines run now that were not run in OLD.lcov (an earlier corpus),
per crate, and lists them for our own code.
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


def key_of(path):
    """(crate key, path relative to the repository for our files, is ours)."""
    crate = re.search(r"index\.crates\.io-[0-9a-f]+/([^/]+)/", path)
    rel = path.split("/fuzz/../")[-1]
    rel = re.sub(r"^.*?/(crates/|fuzz/src/)", r"\1", rel)
    return (crate.group(1) if crate else rel.rsplit("/src/", 1)[0]), rel, not crate


def since(new_path, old_path):
    old = {path: {l for l, c in hits.items() if c} for path, hits in records(old_path)}
    gained = collections.Counter()
    listing = []
    for path, hits in records(new_path):
        key, rel, ours = key_of(path)
        now = {l for l, c in hits.items() if c} - old.get(path, set())
        gained[key] += len(now)
        if ours and now:
            src = open(path).read().split("\n")
            listing += [f"  {rel}:{l}: {src[l - 1].strip()[:90]}" for l in sorted(now)]
    print(f"lines run now and not in {old_path}, per crate")
    for key in sorted(gained, key=lambda k: -gained[k]):
        if gained[key]:
            print(f"  {key:36s} {gained[key]:6d}")
    print(f"\nof our code: {len(listing)} lines")
    print("\n".join(listing))


def main():
    if len(sys.argv) == 4 and sys.argv[2] == "--since":
        return since(sys.argv[1], sys.argv[3])
    total, run = collections.Counter(), collections.Counter()
    ours = {}
    for path, hits in records(sys.argv[1]):
        key, rel, is_ours = key_of(path)
        total[key] += len(hits)
        run[key] += sum(1 for c in hits.values() if c)
        if is_ours and rel.startswith(READERS):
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
