#!/usr/bin/env python3
"""Structure-aware mutants of OpenEXR tables, for the differential check
against OpenEXR (session 8): each mutant changes one to three fields the
file's structure names and leaves every other byte as it is.

    python3 fuzz/exr_variants.py VARIANTS
    python3 fuzz/exr_mutants.py [--salt S] OUT_DIR N VARIANTS...
    python3 fuzz/exr_differential.py --dump target/release/examples/table_json OUT_DIR

The edits (the same on every run): an attribute's value changed (a window
corner ±1, the compression, line order or a channel's pixel type or
sampling replaced, a tile size halved or doubled, a number ±1), an offset
table entry changed (±1, 0, another entry's, past the end), a chunk's
leader changed (its y or tile coordinates, its byte count ±1), a byte of
a chunk's data flipped; an attribute deleted or given twice, a byte of a
string attribute changed, the file cut short or lengthened (session 9).
Another `--salt` gives other mutants.
"""
import os
import random
import struct

import oracle


def header(b):
    """[(name, type, value_start, size)] and where the header ends."""
    out, at = [], 8
    while at < len(b) and b[at] != 0:
        n = b.index(0, at)
        t = b.index(0, n + 1)
        (size,) = struct.unpack_from("<i", b, t + 1)
        out.append((b[at:n].decode("latin1"), b[n + 1 : t].decode("latin1"), t + 5, size))
        at = t + 5 + size
    return out, at + 1


def chunk_count(b, attrs, end):
    """The offset table's length: entries up to the lowest chunk offset
    among them (the first entry's chunk need not be the first chunk: tiles
    in decreasing or random order; session 8 took the first, and so edited
    chunk bytes as offsets)."""
    n, lowest = 0, len(b)
    while end + 8 * (n + 1) <= min(lowest, len(b)):
        (v,) = struct.unpack_from("<Q", b, end + 8 * n)
        lowest = min(lowest, max(v, end))
        n += 1
    return n


def mutate(rng, data):
    b = bytearray(data)
    attrs, end = header(b)
    tiled = any(name == "tiles" for name, *_ in attrs)
    n = chunk_count(b, attrs, end)
    kind = rng.choice(["attr", "attr", "offset", "leader", "leader", "data", "whole", "end"])
    if kind == "whole" and attrs:
        # An attribute deleted or given twice, or a string one's text edited.
        name, typ, at, size = rng.choice(attrs)
        first = at - 4 - len(typ) - 1 - len(name) - 1
        whole = bytes(b[first:at + size])
        action = rng.choice(["delete", "duplicate", "text"])
        if action == "delete":
            return bytes(b[:first] + b[at + size:])
        if action == "duplicate":
            return bytes(b[:at + size] + whole + b[at + size:])
        if typ != "string" or size == 0:
            return bytes(b)
        i = at + rng.randrange(size)
        b[i] = rng.choice([0, ord("x"), ord(" "), b[i] ^ 0x20])
        return bytes(b)
    if kind == "end":
        # The file cut short past its header, or bytes added at its end.
        if rng.random() < 0.5 and len(b) > end + 1:
            return bytes(b[: rng.randrange(end + 1, len(b))])
        return bytes(b) + bytes(rng.choice([0, 0xFF]) for _ in range(rng.choice([1, 8, 64])))
    if kind == "attr" and attrs:
        name, typ, at, size = rng.choice(attrs)
        if typ == "box2i":
            k = rng.randrange(4)
            (v,) = struct.unpack_from("<i", b, at + 4 * k)
            struct.pack_into("<i", b, at + 4 * k, v + rng.choice([-1, 1, 7, -v - 1]))
        elif typ == "compression":
            b[at] = rng.choice([c for c in range(10) if c != b[at]])
        elif typ == "lineOrder":
            b[at] = rng.choice([c for c in range(3) if c != b[at]])
        elif typ == "chlist":
            # name\0, pixel type i32, pLinear u8, 3 reserved, xSampling, ySampling
            p = b.index(0, at) + 1
            field = rng.choice([0, 8, 12])
            (v,) = struct.unpack_from("<i", b, p + field)
            struct.pack_into("<i", b, p + field, v + rng.choice([-1, 1]) if field else (v + 1) % 3)
        elif typ == "tiledesc":
            k = rng.randrange(2)
            (v,) = struct.unpack_from("<I", b, at + 4 * k)
            struct.pack_into("<I", b, at + 4 * k, max(1, rng.choice([v // 2, v * 2, v + 1])))
        elif typ in ("int", "float") and size == 4:
            fmt = "<i" if typ == "int" else "<f"
            (v,) = struct.unpack_from(fmt, b, at)
            struct.pack_into(fmt, b, at, v + rng.choice([-1, 1]))
        elif typ == "double" and size == 8:
            (v,) = struct.unpack_from("<d", b, at)
            struct.pack_into("<d", b, at, rng.choice([-v, v * 2, float("nan")]))
        else:
            return bytes(b)
    elif kind == "offset" and n:
        k = rng.randrange(n)
        (v,) = struct.unpack_from("<Q", b, end + 8 * k)
        (other,) = struct.unpack_from("<Q", b, end + 8 * rng.randrange(n))
        struct.pack_into("<Q", b, end + 8 * k,
                         rng.choice([v + 1, max(0, v - 1), 0, other, len(b) + 8]))
    elif kind == "leader" and n:
        k = rng.randrange(n)
        (at,) = struct.unpack_from("<Q", b, end + 8 * k)
        if at + 8 > len(b):
            return bytes(b)
        fields = 5 if tiled else 2  # tile x, y, level x, level y, size | y, size
        f = rng.randrange(fields)
        (v,) = struct.unpack_from("<i", b, at + 4 * f)
        struct.pack_into("<i", b, at + 4 * f, v + rng.choice([-1, 1]))
    elif kind == "data" and n:
        k = rng.randrange(n)
        (at,) = struct.unpack_from("<Q", b, end + 8 * k)
        start = at + (20 if tiled else 8)
        if start < len(b):
            i = rng.randrange(start, len(b))
            b[i] ^= 1 << rng.randrange(8)
    return bytes(b)


def main():
    salt, out, n, seeds = oracle.mutant_args(__doc__)
    written = 0
    for seed in seeds:
        data = open(seed, "rb").read()
        if data[:4] != b"\x76\x2f\x31\x01":
            continue
        rng = random.Random(salt + os.path.basename(seed))
        for k in range(n):
            b = data
            for _ in range(rng.randint(1, 3)):
                try:
                    b = mutate(rng, b)
                except (ValueError, struct.error, IndexError):
                    break
            if b == data:
                continue
            with open(os.path.join(out, f"{os.path.basename(seed)[:-4]}-m{k}.exr"), "wb") as f:
                f.write(b)
            written += 1
    print(f"{written} mutants of {len(seeds)} files in {out}")


if __name__ == "__main__":
    main()
