#!/usr/bin/env python3
"""Ψ tables written by OpenEXR in every layout its writer offers that
psi-lookup reads (session 8), for the differential check of psi-lookup's
OpenEXR reader against OpenEXR's:

    pip install OpenEXR==3.5.3 numpy
    python3 fuzz/exr_variants.py OUT_DIR
    python3 fuzz/exr_differential.py --dump target/release/examples/table_json OUT_DIR

Entries are random in [0, 1] (the same on every run); sizes from 2×2 to
64×64, odd and even; HALF and FLOAT; scanline (increasing and decreasing y)
and one-level tiled (tiles 1×1, 7×3, 16×16, 64×64; increasing, decreasing
and random y); data windows at the origin and moved off it; every lossless
compression (none, RLE, ZIPS, ZIP, PIZ, and PXR24 for HALF, B44 and B44A
for FLOAT, which leave FLOAT uncompressed). Mip- and rip-maps are not
written: OpenEXR's Python binding writes their largest level only.
"""
import os
import sys

import numpy as np
import OpenEXR

SIZES = [(2, 2), (7, 5), (32, 32), (33, 17), (3, 64)]
COMMON = ["NO", "RLE", "ZIPS", "ZIP", "PIZ"]
LOSSLESS = {"half": COMMON + ["PXR24"], "float": COMMON + ["B44", "B44A"]}
TILES = [(1, 1), (7, 3), (16, 16), (64, 64)]


def header(compression, origin, size, storage, line_order, tile=None):
    (x0, y0), (w, h) = origin, size
    hdr = {
        "compression": getattr(OpenEXR, f"{compression}_COMPRESSION"),
        "type": storage,
        "lineOrder": line_order,
        "dataWindow": (np.array([x0, y0], np.int32), np.array([x0 + w - 1, y0 + h - 1], np.int32)),
        "psi.format": 1,
        "psi.mapping.back": "power:0.25,scale=2",
        "psi.mapping.front": "power:0.5,scale=3",
        "psi.tolerance": np.array([1e-13]),
        "psi.maxErrorEstimate": np.array([3.5e-14]),
        "psi.generator": "exr_variants.py",
    }
    if tile is not None:
        t = OpenEXR.TileDescription()
        t.xSize, t.ySize = tile
        t.mode = OpenEXR.ONE_LEVEL
        t.roundingMode = OpenEXR.ROUND_DOWN
        hdr["tiles"] = t
    return hdr


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(8)
    n = 0
    for w, h in SIZES:
        pixels = rng.random((h, w), dtype=np.float32)
        for precision in ("half", "float"):
            px = pixels.astype(np.float16) if precision == "half" else pixels
            layouts = [
                (OpenEXR.scanlineimage, order, None)
                for order in (OpenEXR.INCREASING_Y, OpenEXR.DECREASING_Y)
            ] + [
                (OpenEXR.tiledimage, order, tile)
                for tile in TILES
                for order in (OpenEXR.INCREASING_Y, OpenEXR.DECREASING_Y, OpenEXR.RANDOM_Y)
            ]
            for storage, order, tile in layouts:
                for origin in ((0, 0), (-3, 5)):
                    for compression in LOSSLESS[precision]:
                        kind = "scan" if tile is None else f"tile{tile[0]}x{tile[1]}"
                        name = (
                            f"{w}x{h}-{precision}-{kind}-{order.name.lower()}-"
                            f"at{origin[0]}_{origin[1]}-{compression.lower()}.exr"
                        )
                        hdr = header(compression, origin, (w, h), storage, order, tile)
                        OpenEXR.File(hdr, {"Y": px}).write(os.path.join(out, name))
                        n += 1
    print(f"{n} files in {out}")


if __name__ == "__main__":
    main()
