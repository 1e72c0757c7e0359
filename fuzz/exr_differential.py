#!/usr/bin/env python3
"""Differential test of psi-lookup's OpenEXR table reader against OpenEXR's.

For every file psi-lookup accepts as a table (as `examples/table_json`
prints it), read the same file with OpenEXR (the Python binding of the
reference C++ library, in a worker process, so that a crash is counted
rather than fatal) and compare: one part, the data window's size, the one
channel's samples bit for bit (HALF samples widened to f32, exactly as
psi-lookup does), and the psi.tolerance and psi.maxErrorEstimate values.
Prints one line per accepted file:

    SAME      path
    DIFF      path  what differs
    EXRFAIL   path  OpenEXR's error
    EXRCRASH  path  the worker's exit status
    EXRSLOW   path  OpenEXR took longer than --timeout seconds (killed)

and a count of each at the end. A DIFF is psi-lookup reading a table other
than the one OpenEXR reads: a silent wrong answer, unless OpenEXR's reading
is the wrong one. EXRFAIL is psi-lookup accepting what OpenEXR refuses.

With --refused, OpenEXR is also asked of every file psi-lookup refuses,
and those it reads as a Ψ table are listed with psi-lookup's message:

    EXRREADS  path  psi-lookup's message

(a table: one part, one channel, psi.format 1, both mappings, a finite
tolerance and error estimate >= 0, a lossless compression for the
channel's type, every entry in [0, 1]). Each is a refusal to look at:
by design (a mapping psi-lookup does not parse, a size over its limits),
or a file psi-lookup should read. EXRSLOW is a refused file OpenEXR spent
more than --timeout seconds on.

    cargo build --release -p psi-lookup --example table_json
    pip install OpenEXR==3.5.3 numpy
    python3 fuzz/exr_differential.py [--refused] --dump target/release/examples/table_json FILE_OR_DIR...
"""

import argparse
import math
import struct
import sys

import oracle


def answer(req):
    """OpenEXR's reading of one file."""
    import numpy as np
    import OpenEXR

    try:
        with OpenEXR.File(req["path"]) as f:
            if not f.parts:
                # The binding's File reads no part of a mip- or rip-mapped
                # file; the classic InputFile reads its largest level.
                return classic(req["path"])
            if len(f.parts) != 1:
                return {"error": f"{len(f.parts)} parts"}
            header = f.header()
            channels = f.channels()
            if len(channels) != 1:
                return {"error": f"channels {sorted(channels)}"}
            (pixels,) = [c.pixels for c in channels.values()]
            if pixels is None:
                return {"error": "no pixels"}
            lo, hi = header["dataWindow"]

            def number(key):
                v = header.get(key)
                if v is None:
                    return None
                v = np.asarray(v).reshape(-1)
                return float(v[0]) if v.size and v.dtype.kind == "f" else "not a double"

            return {
                "width": int(hi[0] - lo[0] + 1),
                "height": int(hi[1] - lo[1] + 1),
                "shape": list(pixels.shape),
                "bits": np.ascontiguousarray(pixels, dtype=np.float32)
                .view(np.uint32)
                .reshape(-1)
                .tolist(),
                "tolerance": number("psi.tolerance"),
                "max_error_estimate": number("psi.maxErrorEstimate"),
                "deep": "deep" in str(header.get("type", "")),
                "format": header.get("psi.format"),
                "mappings": [header.get(k) for k in ("psi.mapping.back", "psi.mapping.front")],
                "compression": str(header.get("compression", "")).split(".")[-1],
                "half": "HALF" in str(list(channels.values())[0].type()),
            }
    except Exception as e:  # OpenEXR raises on files it cannot read
        return {"error": f"{type(e).__name__}: {e}"[:200]}


def classic(path):
    """A mip- or rip-mapped file's largest level, read with InputFile (which
    gives no double attributes)."""
    import Imath
    import numpy as np
    import OpenEXR

    f = OpenEXR.InputFile(path)
    header = f.header()
    if len(header["channels"]) != 1:
        return {"error": f"channels {sorted(header['channels'])}"}
    (name,) = header["channels"]
    w = header["dataWindow"]
    width, height = w.max.x - w.min.x + 1, w.max.y - w.min.y + 1
    raw = f.channel(name, Imath.PixelType(Imath.PixelType.FLOAT))
    pixels = np.frombuffer(raw, dtype=np.float32)
    return {
        "width": width,
        "height": height,
        "shape": [height, width] if pixels.size == width * height else [pixels.size],
        "bits": pixels.view(np.uint32).tolist(),
        "tolerance": None,
        "max_error_estimate": None,
    }


# Lossless for every channel type; PXR24 is lossless on HALF, B44 and B44A
# store FLOAT uncompressed (docs/table-format.md).
LOSSLESS = {"NO_COMPRESSION", "RLE_COMPRESSION", "ZIPS_COMPRESSION", "ZIP_COMPRESSION", "PIZ_COMPRESSION"}


def reads_a_table(theirs):
    """OpenEXR read, without an error, what psi-lookup takes for a Ψ table."""
    if theirs is None or "error" in theirs or "format" not in theirs:
        return False
    if theirs["deep"] or theirs["format"] != 1 or theirs["shape"] != [theirs["height"], theirs["width"]]:
        return False
    if not all(isinstance(m, str) for m in theirs["mappings"]):
        return False
    for key in ("tolerance", "max_error_estimate"):
        v = theirs[key]
        if not isinstance(v, float) or not math.isfinite(v) or v < 0:
            return False
    c = theirs["compression"]
    lossless = c in LOSSLESS or (c == "PXR24_COMPRESSION" and theirs["half"]) or (
        c in ("B44_COMPRESSION", "B44A_COMPRESSION") and not theirs["half"]
    )
    entries = struct.unpack(f"<{len(theirs['bits'])}f", struct.pack(f"<{len(theirs['bits'])}I", *theirs["bits"]))
    return lossless and all(0.0 <= e <= 1.0 for e in entries)


def compare(ours, theirs):
    """What differs between psi-lookup's table and OpenEXR's, or None."""
    for key in ("width", "height"):
        if ours[key] != theirs[key]:
            return f"{key}: {ours[key]} vs OpenEXR's {theirs[key]}"
    if theirs["shape"] != [ours["height"], ours["width"]]:
        return f"OpenEXR's pixels have shape {theirs['shape']}"
    a, b = ours["bits"], theirs["bits"]
    bad = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
    if len(a) != len(b) or bad:
        i = bad[0] if bad else min(len(a), len(b))
        return f"entries: {len(bad)} of {len(a)} differ, first [{i}]"
    for key in ("tolerance", "max_error_estimate"):
        if theirs[key] is not None and ours[key] != theirs[key]:
            return f"{key}: {ours[key]} vs OpenEXR's {theirs[key]}"
    # (Session 16: a mapping given twice, which the two read differently.)
    for side, a, b in zip(("back", "front"), ours["mappings"], theirs.get("mappings") or [None, None]):
        if b is not None and mapping(a) != mapping(b):
            return f"psi.mapping.{side}: {a} vs OpenEXR's {b}"
    return None


def mapping(text):
    """(power, scale) of a mapping's text, read as psi-lookup's `AxisMapping`
    parses it (`power:P[,scale=S]`), or the text if it does not parse."""
    try:
        family, rest = text.strip().split(":", 1)
        power, _, scale = rest.partition(",")
        if family != "power" or (scale and not scale.startswith("scale=")):
            return text
        return float(power.strip()), float(scale[6:].strip()) if scale else 1.0
    except (ValueError, AttributeError):
        return text


def main():
    if sys.argv[1:] == ["--worker"]:
        oracle.serve(answer)
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dump", required=True, help="psi-lookup's table_json example")
    ap.add_argument("--refused", action="store_true", help="also ask OpenEXR of the files psi-lookup refuses")
    oracle.add_timeout(ap, "OpenEXR")
    ap.add_argument("paths", nargs="+")
    args = ap.parse_args()
    files = oracle.files(args.paths)
    counts = {"SAME": 0, "DIFF": 0, "EXRFAIL": 0, "EXRCRASH": 0, "EXRSLOW": 0}
    refused = exr_reads = exr_slow = 0
    reader = oracle.Worker(__file__, args.timeout)
    exr = []
    for path in files:
        with open(path, "rb") as f:
            if f.read(4) == b"\x76\x2f\x31\x01":  # the OpenEXR magic number
                exr.append(path)
    for ours in oracle.ours([args.dump], exr, batch=50):
        if not ours["ok"]:
            refused += 1
            if args.refused:
                theirs, code = reader.ask({"path": ours["path"]})
                if code == oracle.TIMEOUT:
                    exr_slow += 1
                    print(f"EXRSLOW   {ours['path']}  {ours['error'][:300]}", flush=True)
                elif reads_a_table(theirs):
                    exr_reads += 1
                    print(f"EXRREADS  {ours['path']}  {ours['error'][:300]}", flush=True)
            continue
        path = ours["path"]
        theirs, code = reader.ask({"path": path})
        if code == oracle.TIMEOUT:
            kind, what = "EXRSLOW", f"more than {args.timeout:g} s"
        elif theirs is None:
            kind, what = "EXRCRASH", f"exit status {code}"
        elif "error" in theirs:
            kind, what = "EXRFAIL", theirs["error"]
        else:
            what = compare(ours, theirs)
            kind = "DIFF" if what else "SAME"
        oracle.tally(counts, kind, path, what)
    oracle.summary(counts, f"{len(files)} files, {len(exr)} OpenEXR", refused, "psi-lookup")
    if args.refused:
        print(
            f"{exr_reads} of the {refused} refused files OpenEXR reads as a Ψ table;"
            f" on {exr_slow} OpenEXR took longer than {args.timeout:g} s"
        )


if __name__ == "__main__":
    main()
