#!/usr/bin/env python3
"""Structure-aware mutants of VTK-written meshes, for the differential check
against VTK (session 8): where the byte-level fuzzers change bytes, these
change the file's structure and leave the rest byte for byte, so that most
mutants still parse and reach the checks behind the syntax.

    python3 fuzz/vtk_variants.py VARIANTS      # or any VTK-written meshes
    python3 fuzz/vtk_mutants.py [--salt S] OUT_DIR N VARIANTS...
    python3 fuzz/vtk_differential.py --dump target/release/examples/mesh_json OUT_DIR

For every `.vtu` and `.vtk`
given, N mutants, each with one to three edits (the same on every run;
another `--salt` gives others):

- `.vtu`: an attribute deleted, duplicated, or given another value (a
  number moved by ±1, doubled, 0, −1, 2³¹; a type, format, byte order,
  header type, compressor or encoding replaced by another valid one); a
  `DataArray` or `Array` deleted, duplicated, moved to another element, or
  renamed to the other element; a word of an ASCII array deleted,
  duplicated or changed; in a binary array's decoded bytes, a header number
  (byte count, or block count, block size, last block size or a block's
  compressed size) moved as a number is, or a data byte changed, deleted or
  added; the same header numbers of appended arrays, raw or base64, and a
  byte of raw compressed blocks (session 9). Raw appended files get only
  these edits.
- `.vtk`: a count or number of components moved by ±1 or doubled, a type
  replaced by another, a keyword (`POINT_DATA`, `SCALARS`, `LOOKUP_TABLE`,
  `FIELD`, …) replaced by another, a header line deleted or duplicated; an
  ASCII value deleted, duplicated or changed.
"""
import base64
import os
import random
import re

import oracle

TYPES_XML = ["Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
             "Float32", "Float64", "String", "Bit"]
ENUMS = {
    "type": TYPES_XML,
    "format": ["ascii", "binary", "appended"],
    "byte_order": ["LittleEndian", "BigEndian"],
    "header_type": ["UInt32", "UInt64"],
    "compressor": ["vtkZLibDataCompressor", "vtkLZ4DataCompressor", "vtkLZMADataCompressor"],
    "encoding": ["base64", "raw"],
}
TYPES_LEGACY = ["bit", "unsigned_char", "char", "signed_char", "short", "unsigned_short", "int",
                "unsigned_int", "long", "unsigned_long", "vtktypeint64", "vtktypeuint64",
                "float", "double", "vtkIdType", "string"]
KEYWORDS = ["POINT_DATA", "CELL_DATA", "SCALARS", "LOOKUP_TABLE", "VECTORS", "NORMALS",
            "TENSORS", "FIELD", "COLOR_SCALARS", "METADATA", "CELLS", "CELL_TYPES", "POINTS",
            "OFFSETS", "CONNECTIVITY", "TEXTURE_COORDINATES"]
NUMBER = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")


def other_number(rng, text):
    """Another number near `text` (bytes)."""
    try:
        v = int(text)
    except ValueError:
        v = float(text)
    choice = rng.choice(["+1", "-1", "x2", "0", "-1v", "big"])
    v = {"+1": v + 1, "-1": v - 1, "x2": v * 2, "0": 0, "-1v": -1, "big": 2**31}[choice]
    return str(v).encode()


def edit_word(rng, b, words):
    """One of the number `words` (matches in `b`) deleted, doubled or changed."""
    w = rng.choice(words)
    action = rng.choice(["delete", "duplicate", "change"])
    new = {"delete": b"", "duplicate": w.group(0) + b" " + w.group(0),
           "change": other_number(rng, w.group(0))}[action]
    return b[: w.start()] + new + b[w.end():]


def mutate_binary(rng, b):
    """A binary array's decoded header or data edited, re-encoded in place."""
    texts = [m for m in re.finditer(rb'format="binary"[^>]*>\s*([A-Za-z0-9+/=]+)\s*<', b)]
    if not texts:
        return b
    t = rng.choice(texts)
    text = t.group(1)
    hb, order = header_layout(b)
    compressed = b"compressor=" in b[:400]
    try:
        if compressed:
            first = base64.b64decode(text[: 4 * -(-hb // 3)] + b"==")[:hb]
            nb = int.from_bytes(first, order)
            if nb > 1 << 16:
                return b
            chars = 4 * -(-(3 + nb) * hb // 3)
            head, rest = bytearray(base64.b64decode(text[:chars])), text[chars:]
            i = rng.randrange(3 + nb)
            v = int.from_bytes(head[i * hb:(i + 1) * hb], order)
            v = int(other_number(rng, str(v).encode())) % (1 << (8 * hb))
            head[i * hb:(i + 1) * hb] = v.to_bytes(hb, order)
            return b[: t.start(1)] + base64.b64encode(bytes(head)) + rest + b[t.end(1):]
        data = bytearray(base64.b64decode(text))
    except (ValueError, base64.binascii.Error):
        return b
    if len(data) < hb:
        return b
    action = rng.choice(["header", "header", "byte", "delete", "add"])
    if action == "header":
        v = int(other_number(rng, str(int.from_bytes(data[:hb], order)).encode()))
        data[:hb] = (v % (1 << (8 * hb))).to_bytes(hb, order)
    elif len(data) > hb:
        k = rng.randrange(hb, len(data))
        if action == "byte":
            data[k] = rng.choice([0, 1, 0xFF, data[k] ^ 0x80])
        elif action == "delete":
            del data[k]
        else:
            data.insert(k, rng.choice([0, 48]))
    return b[: t.start(1)] + base64.b64encode(bytes(data)) + b[t.end(1):]


def header_layout(b):
    """The header numbers' width and byte order, from the root element."""
    root = b[:400]
    return (8 if b'header_type="UInt64"' in root else 4,
            "big" if b'byte_order="BigEndian"' in root else "little")


def mutate_appended(rng, b):
    """An appended array's header number (its byte count; or with a
    compressor its block count, block size, last block size or a block's
    compressed size) moved as a number is, in raw or base64 appended data,
    or with a compressor a byte of its compressed blocks changed."""
    start = b.find(b"<AppendedData")
    if start < 0:
        return b
    blob = b.index(b"_", b.index(b">", start)) + 1
    offsets = sorted({int(m.group(1)) for m in re.finditer(rb'offset="(\d+)"', b[:start])})
    if not offsets:
        return b
    hb, order = header_layout(b)
    compressed = b"compressor=" in b[:400]
    raw = b'encoding="raw"' in b[start:start + 200]
    k = rng.randrange(len(offsets))
    at = blob + offsets[k]
    end = blob + offsets[k + 1] if k + 1 < len(offsets) else b.find(b"</AppendedData>", at)
    if end <= at:
        return b
    segment = b[at:end].strip() if not raw else b[at:end]
    try:
        data = bytearray(segment if raw else base64.b64decode(segment[: 4 * (len(segment) // 4)]))
    except (ValueError, base64.binascii.Error):
        return b
    if compressed and not raw:
        return b  # header and blocks are encoded apart: left to mutate_binary's kind
    numbers = 3 + int.from_bytes(data[:hb], order) if compressed else 1
    if len(data) < hb * min(numbers, 1 << 16):
        return b
    if compressed and rng.random() < 0.3 and len(data) > numbers * hb:
        i = rng.randrange(numbers * hb, len(data))
        data[i] ^= rng.choice([1, 0x80, 0xFF])
    else:
        i = rng.randrange(min(numbers, 1 << 16))
        v = int.from_bytes(data[i * hb:(i + 1) * hb], order)
        v = int(other_number(rng, str(v).encode())) % (1 << (8 * hb))
        data[i * hb:(i + 1) * hb] = v.to_bytes(hb, order)
    new = bytes(data) if raw else base64.b64encode(bytes(data))
    if not raw and len(new) != len(segment[: 4 * (len(segment) // 4)]):
        return b
    return b[:at] + (new if raw else new + segment[len(new):]) + b[at + len(segment):]


def mutate_vtu(rng, b):
    if b'encoding="raw"' in b:
        return mutate_appended(rng, b)
    kind = rng.choice(["attr", "attr", "array", "word", "binary", "appended"])
    if kind == "binary":
        return mutate_binary(rng, b)
    if kind == "appended":
        return mutate_appended(rng, b)
    if kind == "attr":
        attrs = [m for m in re.finditer(rb'\s([A-Za-z_]+)="([^"]*)"', b)]
        if not attrs:
            return b
        m = rng.choice(attrs)
        name, value = m.group(1).decode(), m.group(2)
        action = rng.choice(["delete", "duplicate", "value", "value"])
        if action == "delete":
            return b[: m.start()] + b[m.end():]
        if action == "duplicate":
            return b[: m.end()] + m.group(0) + b[m.end():]
        if name in ENUMS:
            new = rng.choice([v for v in ENUMS[name] if v.encode() != value] or [value.decode()])
            new = new.encode() if isinstance(new, str) else new
        elif NUMBER.fullmatch(value):
            new = other_number(rng, value)
        else:
            new = value + b"x"
        return b[: m.start(2)] + new + b[m.end(2):]
    if kind == "array":
        arrays = [m for m in re.finditer(rb"<(DataArray|Array)\b.*?</\1>", b, re.S)]
        if not arrays:
            return b
        m = rng.choice(arrays)
        action = rng.choice(["delete", "duplicate", "move", "rename"])
        if action == "rename":
            old, new = (b"DataArray", b"Array") if m.group(1) == b"DataArray" else (b"Array", b"DataArray")
            renamed = b"<" + new + m.group(0)[1 + len(old): -len(old) - 1] + new + b">"
            return b[: m.start()] + renamed + b[m.end():]
        if action == "delete":
            return b[: m.start()] + b[m.end():]
        if action == "duplicate":
            return b[: m.end()] + m.group(0) + b[m.end():]
        holders = [h for h in re.finditer(rb"<(PointData|CellData|Points|Cells)\b[^>]*>", b)]
        if not holders:
            return b
        h = rng.choice(holders)
        rest = b[: m.start()] + b[m.end():]
        at = h.end() if h.end() <= m.start() else h.end() - (m.end() - m.start())
        return rest[:at] + m.group(0) + rest[at:]
    texts = [m for m in re.finditer(rb'format="ascii"[^>]*>([^<]*)<', b)]
    if not texts:
        return b
    t = rng.choice(texts)
    words = [w for w in NUMBER.finditer(b, t.start(1), t.end(1))]
    if not words:
        return b
    return edit_word(rng, b, words)


def mutate_vtk(rng, b):
    binary = b.split(b"\n", 3)[2].strip().upper() == b"BINARY"
    # Header lines: lines that start with a keyword or a field array's name.
    lines = [m for m in re.finditer(rb"(?m)^[A-Za-z_][A-Za-z0-9_%()/]*( [^\n]*)?$", b)
             if m.start() > 0 and b[m.start() - 1:m.start()] == b"\n"]
    kind = rng.choice(["count", "type", "keyword", "line"] + ([] if binary else ["value"]))
    if kind != "value" and lines:
        m = rng.choice(lines)
        line = m.group(0)
        if kind == "line":
            action = rng.choice(["delete", "duplicate"])
            new = b"" if action == "delete" else line + b"\n" + line
            return b[: m.start()] + new + b[m.end():]
        words = line.split(b" ")
        if kind == "count":
            idx = [i for i, w in enumerate(words) if w.isdigit()]
            if not idx:
                return b
            i = rng.choice(idx)
            words[i] = other_number(rng, words[i]).replace(b"-", b"")
        elif kind == "type":
            idx = [i for i, w in enumerate(words) if w.decode(errors="replace") in TYPES_LEGACY]
            if not idx:
                return b
            words[rng.choice(idx)] = rng.choice(TYPES_LEGACY).encode()
        else:
            if words[0].decode(errors="replace") not in KEYWORDS:
                return b
            words[0] = rng.choice(KEYWORDS).encode()
        return b[: m.start()] + b" ".join(words) + b[m.end():]
    values = [m for m in NUMBER.finditer(b) if m.start() > 0]
    if not values:
        return b
    return edit_word(rng, b, values)


def main():
    salt, out, n, seeds = oracle.mutant_args(__doc__)
    written = 0
    for seed in seeds:
        legacy = seed.endswith(".vtk")
        data = open(seed, "rb").read()
        if not legacy and not seed.endswith(".vtu"):
            continue
        rng = random.Random(f"{salt}{os.path.basename(seed)}")
        for k in range(n):
            b = data
            for _ in range(rng.randint(1, 3)):
                b = mutate_vtk(rng, b) if legacy else mutate_vtu(rng, b)
            if b == data:
                continue
            ext = ".vtk" if legacy else ".vtu"
            name = f"{os.path.basename(seed)[:-4]}-m{k}{ext}"
            with open(os.path.join(out, name), "wb") as f:
                f.write(b)
            written += 1
    print(f"{written} mutants of {len(seeds)} files in {out}")


if __name__ == "__main__":
    main()
