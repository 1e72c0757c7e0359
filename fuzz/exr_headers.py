#!/usr/bin/env python3
"""OpenEXR files whose headers give, leave out or retype the attributes
that say what a part is (`name`, `type`, `chunkCount`), for
exr_differential.py --refused to put to psi-lookup and OpenEXR.

Each variant edits one attribute of a seed OpenEXR wrote (fuzz/corpus/exr,
from fuzz/make_seeds.py): a one-part multi-part file, scanline or tiled,
and a single-part scanline file. The header is rewritten and the offset
table's entries moved by as many bytes as it grew or shrank, so the
chunks are found where the table says and only the attribute differs.

    python3 fuzz/exr_headers.py OUT_DIR
    python3 fuzz/exr_differential.py --refused --dump target/release/examples/table_json OUT_DIR

Session 17 ran it: OpenEXR 3.5.3 refused a part of a multi-part file
without `name` or `type`, which psi-lookup read (now refused), and read
without `chunkCount`, as psi-lookup does. A single-part file's `type`
OpenEXR ignores; psi-lookup (the `exr` crate) refuses one that disagrees
with the file, by design.
"""

import os
import struct
import sys

CORPUS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "exr")


def attributes(data):
    """The first header's attributes as (name, type, start, end) and where
    its closing 0 byte is."""
    out, at = [], 8
    while data[at] != 0:
        name_end = data.index(0, at)
        kind_end = data.index(0, name_end + 1)
        (size,) = struct.unpack_from("<i", data, kind_end + 1)
        end = kind_end + 5 + size
        out.append((data[at:name_end], data[name_end + 1 : kind_end], at, end))
        at = end
    return out, at


def attribute(name, kind, value):
    return name + b"\0" + kind + b"\0" + struct.pack("<i", len(value)) + value


def edited(data, edits, extra=b""):
    """The file `data` with each attribute of `edits` (name: None to leave
    it out, or (type, value)) replaced, added or left out, and the bytes
    `extra` (attributes) added at the header's end."""
    multi = data[5] & 0x10 != 0
    attrs, end = attributes(data)
    table_at = end + (2 if multi else 1)
    # OpenEXR writes the chunks in order after the table: its first entry
    # says how long the table is.
    (first,) = struct.unpack_from("<Q", data, table_at)
    count = (first - table_at) // 8
    body = b""
    for name, kind, start, stop in attrs:
        if name not in edits:
            body += data[start:stop]
        elif edits[name] is not None:
            body += attribute(name, *edits[name])
    given = {a[0] for a in attrs}
    for name, edit in edits.items():
        if name not in given and edit is not None:
            body += attribute(name, *edit)
    body += extra
    head = data[:8] + body + data[end:table_at]
    moved = len(head) - table_at
    offsets = struct.unpack_from(f"<{count}Q", data, table_at)
    table = struct.pack(f"<{count}Q", *(o + moved for o in offsets))
    return head + table + data[table_at + 8 * count :]


def text(s):
    return (b"string", s.encode())


def integer(v):
    return (b"int", struct.pack("<i", v))


VARIANTS = {
    "multipart": {
        "no-name": {b"name": None},
        "no-type": {b"type": None},
        "no-chunkCount": {b"chunkCount": None},
        "no-name-type": {b"name": None, b"type": None},
        "name-empty": {b"name": text("")},
        "name-int": {b"name": integer(3)},
        "type-int": {b"type": integer(3)},
        "type-tiledimage": {b"type": text("tiledimage")},
        "type-scanlineimage": {b"type": text("scanlineimage")},
        "type-deepscanline": {b"type": text("deepscanline")},
        "type-unknown": {b"type": text("foo")},
        "chunkCount-more": {b"chunkCount": integer(5)},
        "chunkCount-fewer": {b"chunkCount": integer(1)},
    },
    "single": {
        "type-tiledimage": {b"type": text("tiledimage")},
        "type-scanlineimage": {b"type": text("scanlineimage")},
        "type-deepscanline": {b"type": text("deepscanline")},
        "type-unknown": {b"type": text("foo")},
        "name": {b"name": text("a")},
        "chunkCount": {b"chunkCount": integer(2)},
        "chunkCount-more": {b"chunkCount": integer(5)},
    },
}

SEEDS = {
    "multipart": [
        "seed-one-part-multipart-32-half-zip.exr",
        "seed-one-part-multipart-tile-32-half-piz.exr",
    ],
    "single": ["seed-scan-32-half-zip.exr"],
}


TYPES = [b"int", b"float", b"double", b"string", b"box2i", b"box2f", b"v2i", b"v2f", b"chlist",
         b"compression", b"lineOrder", b"tiledesc", b"foo"]

EVERY_SEEDS = [
    "seed-scan-32-half-zip.exr",
    "seed-scan-32-float-rle.exr",
    "seed-tile-32-float-one-zip.exr",
    "seed-one-part-multipart-tile-32-half-piz.exr",
]


def every_edit(data):
    """(edit, file) for every edit of one attribute of `data`'s header:
    left out, given twice, retyped (each other type, the value kept), each
    byte of its value set to 0, 0xff and itself plus 1, a string value
    made empty, 300 bytes long or given a 0 byte, and its size field one
    more and one less (the table not moved: the file is then read from
    the wrong places). Session 23's probe of every header attribute."""
    attrs, _ = attributes(data)
    for name, kind, start, stop in attrs:
        tag = name.decode()
        value_at = start + len(name) + len(kind) + 6
        value = data[value_at:stop]
        yield f"{tag}-del", edited(data, {name: None})
        yield f"{tag}-twice", edited(data, {}, extra=data[start:stop])
        for t in TYPES:
            if t != kind:
                yield f"{tag}-as-{t.decode()}", edited(data, {name: (t, value)})
        for i in range(len(value)):
            for k, b in enumerate((0, 0xFF, (value[i] + 1) & 0xFF)):
                if b != value[i]:
                    v = value[:i] + bytes([b]) + value[i + 1 :]
                    yield f"{tag}-b{i}-{k}", edited(data, {name: (kind, v)})
        if kind == b"string":
            for k, v in enumerate((b"", b"x" * 300, value[:1] + b"\0" + value[1:])):
                yield f"{tag}-s{k}", edited(data, {name: (kind, v)})
        size_at = value_at - 4
        (size,) = struct.unpack_from("<i", data, size_at)
        for k, n in enumerate((size + 1, size - 1, -1, 0x7FFFFFFF)):
            yield f"{tag}-size{k}", data[:size_at] + struct.pack("<i", n) + data[size_at + 4 :]


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--every":
        out = sys.argv[2]
        os.makedirs(out, exist_ok=True)
        written = 0
        for seed in EVERY_SEEDS:
            with open(os.path.join(CORPUS, seed), "rb") as f:
                data = f.read()
            stem = seed.removeprefix("seed-").removesuffix(".exr")
            for edit, bytes_ in every_edit(data):
                with open(os.path.join(out, f"every-{stem}-{edit}.exr"), "wb") as f:
                    f.write(bytes_)
                written += 1
        print(f"{written} files in {out}")
        return
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    written = 0
    for kind, seeds in SEEDS.items():
        for seed in seeds:
            with open(os.path.join(CORPUS, seed), "rb") as f:
                data = f.read()
            stem = seed.removeprefix("seed-").removesuffix(".exr")
            for variant, edits in VARIANTS[kind].items():
                with open(os.path.join(out, f"hdr-{stem}-{variant}.exr"), "wb") as f:
                    f.write(edited(data, edits))
                written += 1
    print(f"{written} files in {out}")


if __name__ == "__main__":
    main()
