#!/usr/bin/env python3
"""Differential test of psi-lookup's `.psit` reader against the numpy reader
docs/table-format.md documents (its code block is extracted and run as it
is), on every `.psit` file given: both must accept the same files and read
the same entries, bit for bit. Prints the files they disagree on and the
counts (SAME, BOTHREFUSE, DIFF, DOCREFUSES, RUSTREFUSES). `--fixed DIR`
adds the inputs of the `psit_fixed` fuzz target, repaired as that target
repairs them (`fuzz/src/checks.rs`: dimensions and payload length, magic,
version and header size, both CRCs, as byte 0 says), so that fuzzed files
reach the checks behind the checksums.

    cargo build --release -p psi-lookup --example table_json
    python3 fuzz/psit_differential.py --dump target/release/examples/table_json \\
        [--fixed fuzz/corpus/psit_fixed] FILE_OR_DIR...
"""

import argparse
import os
import re
import struct
import tempfile
import zlib

import numpy as np

import oracle

MAGIC = b"\x89PSI\r\n\x1a\n"


def doc_reader():
    """`read_psit` from the documented numpy reader."""
    doc = os.path.join(os.path.dirname(__file__), "..", "docs", "table-format.md")
    text = open(doc, encoding="utf-8").read()
    code = re.search(r"## Reading `\.psit` with numpy.*?```python\n(.*?)```", text, re.S)
    names = {"__name__": "table_format_doc"}
    exec(code.group(1), names)  # the documented code, run as documented
    return names["read_psit"]


def repaired(data):
    """A `psit_fixed` input as the target repairs it before reading it."""
    if not data:
        return None
    mode, b = data[0], bytearray(data[1:])
    b.extend(bytes(max(0, 128 - len(b))))
    if mode & 1:
        w, h = 2 + b[16] % 15, 2 + b[20] % 15
        bits = 32 if b[24] & 1 == 0 else 16
        struct.pack_into("<3I", b, 16, w, h, bits)
        payload = w * h * bits // 8
        struct.pack_into("<Q", b, 88, payload)
        b = b[: 128 + payload] + bytes(max(0, 128 + payload - len(b)))
    if mode & 2:
        b[:8] = MAGIC
        struct.pack_into("<2I", b, 8, 1, 128)
    if mode & 4:
        struct.pack_into("<I", b, 28, zlib.crc32(bytes(b[128:])))
        struct.pack_into("<I", b, 124, zlib.crc32(bytes(b[:124])))
    return bytes(b)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dump", required=True, help="psi-lookup's table_json example")
    ap.add_argument("--fixed", action="append", default=[], help="psit_fixed inputs")
    ap.add_argument("paths", nargs="*")
    args = ap.parse_args()
    read_psit = doc_reader()
    scratch = tempfile.TemporaryDirectory()
    paths = list(args.paths)
    for k, path in enumerate(oracle.files(args.fixed)):
        with open(path, "rb") as f:
            fixed = repaired(f.read())
        if fixed is not None:
            paths.append(os.path.join(scratch.name, f"fixed-{k}"))
            with open(paths[-1], "wb") as f:
                f.write(fixed)
    files = []
    for path in oracle.files(paths):
        with open(path, "rb") as f:
            if f.read(8) == MAGIC:
                files.append(path)
    counts = {"SAME": 0, "BOTHREFUSE": 0, "DIFF": 0, "DOCREFUSES": 0, "RUSTREFUSES": 0}
    for ours in oracle.ours([args.dump], files, batch=50):
        try:
            psi, meta = read_psit(ours["path"])
            theirs = psi.astype(np.float32).view(np.uint32).reshape(-1).tolist()
            error = None
        except Exception as e:  # the documented reader raises ValueError
            theirs, error = None, f"{type(e).__name__}: {e}"
        if ours["ok"] and error is None:
            same = ours["bits"] == theirs and (ours["width"], ours["height"]) == (
                meta["width"],
                meta["height"],
            )
            kind = "SAME" if same else "DIFF"
        elif ours["ok"]:
            kind = "DOCREFUSES"
        elif error is None:
            kind = "RUSTREFUSES"
        else:
            kind = "BOTHREFUSE"
        counts[kind] += 1
        if kind not in ("SAME", "BOTHREFUSE"):
            print(f"{kind:11} {ours['path']}  {error or ours.get('error')}", flush=True)
    print(f"{len(files)} .psit files: " + ", ".join(f"{v} {k}" for k, v in counts.items()))


if __name__ == "__main__":
    main()
