#!/usr/bin/env python3
"""Inputs of every size: how the readers' and the renderer's time and memory
grow with one structure of a file repeated n times (session 10).

    python3 fuzz/scale.py [--max-seconds S] [--max-bytes B] [--only SUBSTR] BIN_DIR OUT_DIR
    python3 fuzz/scale.py --report OUT_DIR

BIN_DIR holds release builds of `psi-render` and `psi-bake`. For each
grower below (a file with one structure repeated n times: arrays, pieces,
attributes, sections, keys, chunks, nesting, digits, cells stacked along the
view) the script writes the file for n = 4^k, runs the command a user would
run on it (`psi-render render --size 1`, `psi-render render --size 64`, or
`psi-bake info`) in its own process, and reads the wall time and the peak
resident memory of that process (`os.wait4`). It stops a grower once a run
takes `--max-seconds` or its file would pass `--max-bytes`.

For each grower it prints the largest size, the verdict (accepted or the
error), and the growth exponents of time and memory against the file's
bytes (`exponent`: the log-log slope of t − t₀ and rss − rss₀ over the
last three sizes, t₀ and rss₀ the smallest file's). A reader linear in its
input has exponent 1; `summary` says what is flagged. OUT_DIR keeps the
smallest files and `scale.jsonl`, one line per run; `--report` prints the
summary again from it.

The faults this looks for are those of scale: a check, a parser or a
renderer whose time or memory grows faster than the file, which the
fuzzers' kilobyte inputs cannot show (the three quadratic paths of session
9, finding 35 and 36, were found by reading the code).
"""
import argparse
import base64
import json
import math
import os
import struct
import subprocess
import sys
import time
import zlib

# --------------------------------------------------------------- .vtu (XML)

TET_POINTS = "0 0 0 1 0 0 0 1 0 0 0 1"


def vtu(piece_body, *, pieces=1, grid_extra="", file_extra="", head="", attrs=""):
    """An UnstructuredGrid file; `piece_body` is the inside of each Piece
    (without Points/Cells when it starts with '!')."""
    piece = piece_body if piece_body.startswith("!") else f"""
   <Piece NumberOfPoints="4" NumberOfCells="1">
    <PointData>{piece_body}
     <DataArray type="Float32" Name="density" format="ascii">0.1 0.2 0.3 0.4</DataArray>
    </PointData>
    <Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">{TET_POINTS}</DataArray></Points>
    <Cells>
     <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
     <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
     <DataArray type="UInt8" Name="types" format="ascii">10</DataArray>
    </Cells>
   </Piece>"""
    piece = piece.lstrip("!")
    return (
        f"""<?xml version="1.0"?>{head}
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64"{attrs}>
 <UnstructuredGrid>{grid_extra}{piece * pieces}
 </UnstructuredGrid>{file_extra}
</VTKFile>
"""
    ).encode()


def soup(n, stacked=False):
    """n disjoint tetrahedra: side by side in rows of 1,024, or (stacked)
    one behind the other along z, each covering the same square as seen
    from +z."""
    pts, conn, dens = [], [], []
    for i in range(n):
        if stacked:
            z = i * 2.0 / n
            h = 1.0 / n
            quad = [(0, 0, z), (1, 0, z), (0, 1, z), (0.3, 0.3, z + h)]
        else:
            x, y = 2 * (i % 1024), 2 * (i // 1024)
            quad = [(x, y, 0), (x + 1, y, 0), (x, y + 1, 0), (x, y, 1)]
        for p in quad:
            pts.append(p)
            dens.append(0.25 + 0.5 * ((len(dens) * 7919) % 101) / 100.0)
        conn.append(tuple(range(4 * i, 4 * i + 4)))
    return pts, conn, dens


def vtu_mesh(pts, conn, dens, fmt="ascii"):
    """A one-piece .vtu of these points, tetrahedra and point densities, in
    ascii or appended raw binary."""
    n, c = len(pts), len(conn)
    flat = [x for p in pts for x in p]
    ids = [i for t in conn for i in t]
    offs = [4 * (k + 1) for k in range(c)]
    if fmt == "ascii":

        def arr(t, name, comps, values, fmt_=" {!r}"):
            body = "".join(fmt_.format(v) for v in values)
            nm = f' Name="{name}"' if name else ""
            return f'<DataArray type="{t}"{nm} NumberOfComponents="{comps}" format="ascii">{body}</DataArray>\n'

        return (
            f"""<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
<UnstructuredGrid><Piece NumberOfPoints="{n}" NumberOfCells="{c}">
<PointData>{arr("Float32", "density", 1, dens)}</PointData>
<Points>{arr("Float32", "", 3, flat)}</Points>
<Cells>{arr("Int64", "connectivity", 1, ids, " {}")}{arr("Int64", "offsets", 1, offs, " {}")}{arr("UInt8", "types", 1, [10] * c, " {}")}</Cells>
</Piece></UnstructuredGrid></VTKFile>
"""
        ).encode()
    blobs = [
        struct.pack(f"<{len(dens)}f", *dens),
        struct.pack(f"<{len(flat)}f", *flat),
        struct.pack(f"<{len(ids)}q", *ids),
        struct.pack(f"<{len(offs)}q", *offs),
        bytes([10] * c),
    ]
    at, heads = 0, []
    for b in blobs:
        heads.append(at)
        at += 8 + len(b)
    data = b"".join(struct.pack("<Q", len(b)) + b for b in blobs)

    def arr(t, name, comps, k):
        nm = f' Name="{name}"' if name else ""
        return f'<DataArray type="{t}"{nm} NumberOfComponents="{comps}" format="appended" offset="{heads[k]}"/>\n'

    head = f"""<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
<UnstructuredGrid><Piece NumberOfPoints="{n}" NumberOfCells="{c}">
<PointData>{arr("Float32", "density", 1, 0)}</PointData>
<Points>{arr("Float32", "", 3, 1)}</Points>
<Cells>{arr("Int64", "connectivity", 1, 2)}{arr("Int64", "offsets", 1, 3)}{arr("UInt8", "types", 1, 4)}</Cells>
</Piece></UnstructuredGrid>
<AppendedData encoding="raw">_"""
    return head.encode() + data + b"\n</AppendedData></VTKFile>\n"


def vtu_zlib_blocks(n):
    """A field array of n Float32 values compressed in 4-byte blocks: n
    zlib blocks."""
    raw = [struct.pack("<f", 0.5 * i) for i in range(n)]
    comp = [zlib.compress(r) for r in raw]
    header = struct.pack("<QQQ", n, 4, 4) + b"".join(struct.pack("<Q", len(c)) for c in comp)
    text = base64.b64encode(header).decode() + base64.b64encode(b"".join(comp)).decode()
    arr = f'<FieldData><DataArray type="Float32" Name="f" NumberOfTuples="{n}" format="binary">{text}</DataArray></FieldData>'
    return vtu("", grid_extra=arr, attrs=' compressor="vtkZLibDataCompressor"')


def vtu_zlib_point_arrays(n):
    """n point arrays of four Float32 each, inline, zlib-compressed in one
    block."""
    raw = struct.pack("<4f", 0.1, 0.2, 0.3, 0.4)
    comp = zlib.compress(raw)
    header = struct.pack("<QQQQ", 1, len(raw), len(raw), len(comp))
    text = base64.b64encode(header).decode() + base64.b64encode(comp).decode()
    arrays = "".join(
        f'<DataArray type="Float32" Name="z{i}" format="binary">{text}</DataArray>' for i in range(n)
    )
    return vtu(arrays, attrs=' compressor="vtkZLibDataCompressor"')


def vtu_appended_arrays(n):
    """n field arrays of one Float32 each, in raw appended data."""
    arrays = [
        f'<DataArray type="Float32" Name="f{i}" NumberOfTuples="1" format="appended" offset="{12 * i}"/>'
        for i in range(n)
    ]
    data = b"".join(struct.pack("<Qf", 4, float(i)) for i in range(n))
    doc = vtu("", grid_extra="<FieldData>" + "".join(arrays) + "</FieldData>")
    return doc.replace(b"</VTKFile>\n", b'<AppendedData encoding="raw">_' + data + b"</AppendedData></VTKFile>\n")


EMPTY_PIECE = """
   <Piece NumberOfPoints="0" NumberOfCells="0"><PointData><DataArray type="Float32" Name="density" format="ascii"></DataArray></PointData>
    <Points><DataArray type="Float32" NumberOfComponents="3" format="ascii"></DataArray></Points>
    <Cells><DataArray type="Int32" Name="connectivity" format="ascii"></DataArray><DataArray type="Int32" Name="offsets" format="ascii"></DataArray><DataArray type="UInt8" Name="types" format="ascii"></DataArray></Cells>
   </Piece>"""


def nested(n):
    return vtu("", grid_extra="<Foo>" * n + "</Foo>" * n)


VTU = {
    "vtu-cells": lambda n: vtu_mesh(*soup(n)),
    "vtu-cells-appended": lambda n: vtu_mesh(*soup(n), fmt="appended"),
    "vtu-point-arrays": lambda n: vtu(
        "".join(f'<DataArray type="Float32" Name="a{i}" format="ascii">1 2 3 4</DataArray>' for i in range(n))
    ),
    # Copies of one name (VTK skips all but the first; blanked before
    # vtkio reads, session 14), and arrays VTK ignores in Cells.
    "vtu-point-array-copies": lambda n: vtu(
        "".join('<DataArray type="Float32" Name="a" format="ascii">1 2 3 4</DataArray>' for i in range(n))
    ),
    "vtu-foreign-cells-arrays": lambda n: vtu("").replace(
        b"<Cells>", b"<Cells>" + b'<DataArray type="Int32" Name="x" format="ascii">1</DataArray>' * n
    ),
    "vtu-field-arrays": lambda n: vtu(
        "",
        grid_extra="<FieldData>"
        + "".join(f'<DataArray type="Float32" Name="f{i}" NumberOfTuples="1" format="ascii">1</DataArray>' for i in range(n))
        + "</FieldData>",
    ),
    "vtu-string-values": lambda n: vtu(
        "",
        grid_extra=f'<FieldData><DataArray type="String" Name="s" NumberOfTuples="{n}" format="ascii">'
        + " 97 0" * n
        + "</DataArray></FieldData>",
    ),
    "vtu-pieces": lambda n: vtu(
        "",
        pieces=n,
    ),
    # Session 13: the cut (session 12) asks each connectivity that holds
    # more than 4 a cell for its piece's last offset, and the block check
    # asks each compressed array for the values VTK reads of it.
    "vtu-pieces-long-connectivity": lambda n: vtu("", pieces=n).replace(
        b'format="ascii">0 1 2 3</DataArray>', b'format="ascii">0 1 2 3 0</DataArray>'
    ),
    "vtu-zlib-point-arrays": vtu_zlib_point_arrays,
    "vtu-empty-pieces": lambda n: vtu(
        "!" + EMPTY_PIECE * n + vtu("").split(b"<UnstructuredGrid>")[1].split(b"</UnstructuredGrid>")[0].decode()
    ),
    # VTK's layout: the values, then the keys (vtkio reads an array's first
    # text only, VTK its text before the first key: keys first, both refuse
    # the array; session 10's grower put them first and measured that
    # refusal).
    "vtu-info-keys": lambda n: vtu(
        '<DataArray type="Float32" Name="k" format="ascii">1 2 3 4'
        + '<InformationKey name="L2_NORM_RANGE" location="vtkDataArray" length="2"><Value index="0">1</Value><Value index="1">4</Value></InformationKey>' * n
        + "</DataArray>"
    ),
    "vtu-nesting": nested,
    "vtu-siblings": lambda n: vtu("", grid_extra="<Foo/>" * n),
    "vtu-comments": lambda n: vtu("", grid_extra="<!-- c -->" * n),
    "vtu-attribute-value": lambda n: vtu(
        f'<DataArray type="Float32" Name="{"a" * n}" format="ascii">1 2 3 4</DataArray>'
    ),
    "vtu-element-name": lambda n: vtu("", grid_extra=f'<{"F" * n}/>'),
    "vtu-attributes": lambda n: vtu("", grid_extra="<Foo " + " ".join(f'a{i}="1"' for i in range(n)) + "/>"),
    "vtu-whitespace": lambda n: vtu(
        '<DataArray type="Float32" Name="w" format="ascii">1' + " " * n + "2 3 4</DataArray>"
    ),
    "vtu-digits": lambda n: vtu(
        '<DataArray type="Float32" Name="w" format="ascii">0.' + "1" * n + " 2 3 4</DataArray>"
    ),
    "vtu-leading-zeros": lambda n: vtu(
        '<DataArray type="Float32" Name="w" format="ascii">' + "0" * n + "1 2 3 4</DataArray>"
    ),
    "vtu-char-refs": lambda n: vtu(
        '<DataArray type="Float32" Name="' + "&#97;" * n + '" format="ascii">1 2 3 4</DataArray>'
    ),
    "vtu-cdata": lambda n: vtu(
        '<DataArray type="Float32" Name="w" format="ascii">' + "<![CDATA[ ]]>" * n + "1 2 3 4</DataArray>"
    ),
    "vtu-components": lambda n: vtu(
        f'<DataArray type="Float32" Name="w" NumberOfComponents="{n}" format="ascii">' + " 1" * (4 * n) + "</DataArray>"
    ),
    "vtu-zlib-blocks": vtu_zlib_blocks,
    "vtu-appended-arrays": vtu_appended_arrays,
    "vtu-entity-laughs": lambda n: vtu(
        "",
        head="<!DOCTYPE VTKFile [<!ENTITY a0 \"ha\">"
        + "".join(f'<!ENTITY a{i} "&a{i-1};&a{i-1};">' for i in range(1, n))
        + "]>",
        grid_extra=f"<Foo x=\"&a{n-1};\"/>",
    ),
}

# ------------------------------------------------------------ legacy .vtk


def legacy(extra_point_data="", *, cells=None, header_extra="", field=""):
    if cells is None:
        pts, conn, dens = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)], [(0, 1, 2, 3)], [0.1, 0.2, 0.3, 0.4]
    else:
        pts, conn, dens = cells
    n, c = len(pts), len(conn)
    out = ["# vtk DataFile Version 4.2\nscale\nASCII\nDATASET UNSTRUCTURED_GRID\n", header_extra, field]
    out.append(f"POINTS {n} float\n" + "\n".join(f"{x!r} {y!r} {z!r}" for x, y, z in pts) + "\n")
    out.append(f"CELLS {c} {5 * c}\n" + "\n".join("4 " + " ".join(map(str, t)) for t in conn) + "\n")
    out.append(f"CELL_TYPES {c}\n" + "10\n" * c)
    out.append(f"POINT_DATA {n}\n" + extra_point_data)
    out.append("SCALARS density float 1\nLOOKUP_TABLE default\n" + " ".join(f"{d:g}" for d in dens) + "\n")
    return "".join(out).encode()


VTK = {
    "vtk-cells": lambda n: legacy(cells=soup(n)),
    "vtk-cells-binary": lambda n: legacy_binary_from(soup(n)),
    "vtk-field-arrays": lambda n: legacy(field=f"FIELD FieldData {n}\n" + "".join(f"f{i} 1 1 float\n1\n" for i in range(n))),
    "vtk-point-field-arrays": lambda n: legacy(f"FIELD f {n}\n" + "".join(f"f{i} 1 4 float\n1 2 3 4\n" for i in range(n))),
    "vtk-scalars": lambda n: legacy("".join(f"SCALARS s{i} float 1\nLOOKUP_TABLE default\n1 2 3 4\n" for i in range(n))),
    "vtk-lookup-tables": lambda n: legacy("".join(f"LOOKUP_TABLE t{i} 1\n0 0 0 1\n" for i in range(n))),
    "vtk-info-keys": lambda n: legacy(
        "SCALARS k float 1\nLOOKUP_TABLE default\n1 2 3 4\nMETADATA\nINFORMATION "
        + str(n)
        + "\n"
        + "".join(f"NAME K{i} LOCATION vtkDataArray\nDATA 1\n" for i in range(n))
        + "\n"
    ),
    "vtk-global-ids": lambda n: legacy("".join(f"GLOBAL_IDS g{i} int\n1 2 3 4\n" for i in range(n))),
    "vtk-blank-lines": lambda n: legacy("\n" * n),
    "vtk-whitespace": lambda n: legacy("SCALARS w float 1\nLOOKUP_TABLE default\n1" + " " * n + "2 3 4\n"),
    "vtk-digits": lambda n: legacy("SCALARS w float 1\nLOOKUP_TABLE default\n0." + "1" * n + " 2 3 4\n"),
    "vtk-name-length": lambda n: legacy(f"SCALARS {'w' * n} float 1\nLOOKUP_TABLE default\n1 2 3 4\n"),
    "vtk-components": lambda n: legacy(f"FIELD f 1\nw {n} 4 float\n" + " 1" * (4 * n) + "\n"),
}

# ------------------------------------------------------------------- EXR


def exr_attr(name, typ, value):
    return name.encode() + b"\0" + typ.encode() + b"\0" + struct.pack("<i", len(value)) + value


def table_attributes(width, height, compression=b"\0", channels=None):
    """A Ψ table's header attributes (one FLOAT channel by default)."""
    if channels is None:
        channels = b"Y\0" + struct.pack("<iBBBBii", 2, 0, 0, 0, 0, 1, 1) + b"\0"
    box = struct.pack("<iiii", 0, 0, width - 1, height - 1)
    return [
        exr_attr("channels", "chlist", channels),
        exr_attr("compression", "compression", compression),
        exr_attr("dataWindow", "box2i", box),
        exr_attr("displayWindow", "box2i", box),
        exr_attr("lineOrder", "lineOrder", b"\0"),
        exr_attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)),
        exr_attr("psi.format", "int", struct.pack("<i", 1)),
        exr_attr("psi.mapping.back", "string", b"power:0.25,scale=2"),
        exr_attr("psi.mapping.front", "string", b"power:0.5,scale=3"),
        exr_attr("psi.maxErrorEstimate", "double", struct.pack("<d", 1e-3)),
        exr_attr("psi.tolerance", "double", struct.pack("<d", 1e-13)),
        exr_attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0)),
        exr_attr("screenWindowWidth", "float", struct.pack("<f", 1.0)),
    ]


def exr_file(side, extra=b"", tile=None, channels=None, levels=0):
    """A side x side FLOAT table, uncompressed, scanline (one line per
    chunk) or tiled (`levels`: 0 one level, 1 mipmap, 2 ripmap, rounded
    down); `extra` attributes go into the header."""
    attrs = table_attributes(side, side, channels=channels)
    version = 2
    if tile:
        attrs.append(exr_attr("tiles", "tiledesc", struct.pack("<IIB", tile, tile, levels)))
        version |= 0x200
    head = struct.pack("<ii", 20000630, version) + b"".join(attrs) + extra + b"\0"
    value = lambda x, y: struct.pack("<f", 1.0 / (1.0 + x + y))
    chunks = []
    if tile:
        count = side.bit_length() if levels else 1  # floor(log2 side) + 1
        if levels == 2:
            level_list = [(lx, ly) for ly in range(count) for lx in range(count)]
        else:
            level_list = [(l, l) for l in range(count)]
        for lx, ly in level_list:
            w, h = max(side >> lx, 1), max(side >> ly, 1)
            for ty in range(-(-h // tile)):
                for tx in range(-(-w // tile)):
                    tw, th = min(tile, w - tx * tile), min(tile, h - ty * tile)
                    px = b"".join(value(tx * tile + i, ty * tile + j) for j in range(th) for i in range(tw))
                    chunks.append(struct.pack("<iiiii", tx, ty, lx, ly, len(px)) + px)
    else:
        for y in range(side):
            px = struct.pack(f"<{side}f", *(1.0 / (1.0 + x + y) for x in range(side)))
            chunks.append(struct.pack("<ii", y, len(px)) + px)
    at = len(head) + 8 * len(chunks)
    table = []
    for c in chunks:
        table.append(struct.pack("<Q", at))
        at += len(c)
    return head + b"".join(table) + b"".join(chunks)


def exr_channels(n):
    ch = b"".join(f"C{i:07d}".encode() + b"\0" + struct.pack("<iBBBBii", 2, 0, 0, 0, 0, 1, 1) for i in range(n)) + b"\0"
    return exr_file(4, channels=ch)


def exr_parts(n):
    """A multi-part file of n one-line scanline parts: refused (one part
    only), after its headers are walked."""
    box = struct.pack("<iiii", 0, 0, 1, 0)
    heads = []
    for i in range(n):
        attrs = [
            exr_attr("channels", "chlist", b"Y\0" + struct.pack("<iBBBBii", 2, 0, 0, 0, 0, 1, 1) + b"\0"),
            exr_attr("compression", "compression", b"\0"),
            exr_attr("dataWindow", "box2i", box),
            exr_attr("displayWindow", "box2i", box),
            exr_attr("lineOrder", "lineOrder", b"\0"),
            exr_attr("name", "string", f"p{i}".encode()),
            exr_attr("pixelAspectRatio", "float", struct.pack("<f", 1.0)),
            exr_attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0)),
            exr_attr("screenWindowWidth", "float", struct.pack("<f", 1.0)),
            exr_attr("type", "string", b"scanlineimage"),
        ]
        heads.append(b"".join(attrs) + b"\0")
    head = struct.pack("<ii", 20000630, 2 | 0x1000) + b"".join(heads) + b"\0"
    at = len(head) + 8 * n
    chunks = [struct.pack("<iii", i, 0, 8) + struct.pack("<ff", 1.0, 0.5) for i in range(n)]
    offsets, pos = [], at
    for c in chunks:
        offsets.append(struct.pack("<Q", pos))
        pos += len(c)
    return head + b"".join(offsets) + b"".join(chunks)


EXR = {
    "exr-attributes": lambda n: exr_file(4, b"".join(exr_attr(f"a{i}", "string", b"x") for i in range(n))),
    "exr-attribute-value": lambda n: exr_file(4, exr_attr("comments", "string", b"x" * n)),
    "exr-string-vector": lambda n: exr_file(4, exr_attr("multiView", "stringvector", (struct.pack("<i", 1) + b"v") * n)),
    "exr-custom-type": lambda n: exr_file(4, exr_attr("blob", "mytype", b"\0" * n)),
    "exr-scanline-chunks": lambda n: exr_file(min(n, 8192)),
    "exr-tiles": lambda n: exr_file(max(2, int(math.isqrt(n))), tile=1),
    "exr-channels": exr_channels,
    "exr-mipmap-tiles": lambda n: exr_file(max(2, math.isqrt(n)), tile=1, levels=1),
    "exr-ripmap-tiles": lambda n: exr_file(max(2, math.isqrt(n // 4)), tile=1, levels=2),
    "exr-parts": exr_parts,
}

# ---------------------------------------------------------- transfer function


def tf_points(n):
    pts = [{"scalar": i / max(n, 1), "color": [1, 0.5, 0], "attenuation": 1.0} for i in range(n)]
    return json.dumps({"points": pts}).encode()


TF = {
    "tf-points": tf_points,
    "tf-digits": lambda n: b'{"points": [{"scalar": 0.' + b"1" * n + b', "color": [1,1,1], "attenuation": 1}, {"scalar": 1, "color": [1,1,1], "attenuation": 1}]}',
    "tf-exponent-digits": lambda n: b'{"points": [{"scalar": 1e-' + b"0" * n + b'1, "color": [1,1,1], "attenuation": 1}, {"scalar": 1, "color": [1,1,1], "attenuation": 1}]}',
    "tf-nesting": lambda n: b'{"points": ' + b"[" * n + b"]" * n + b"}",
    "tf-whitespace": lambda n: b'{"points": [' + b" " * n + b'{"scalar": 0, "color": [1,1,1], "attenuation": 1}, {"scalar": 1, "color": [1,1,1], "attenuation": 1}]}',
    "tf-string": lambda n: b'{"' + b"p" * n + b'": []}',
}

# ---------------------------------------------------------------- rendering

def fan(n):
    """n tetrahedra around the z axis, each sharing the edge (0, 0, ±1) and
    a face with the next: a vertex pair of valence n, and rays across the
    disc crossing up to n/2 cells."""
    ring = [(math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n), 0.0) for k in range(n)]
    pts = [(0.0, 0.0, 1.0), (0.0, 0.0, -1.0)] + ring
    conn = [(0, 1, 2 + k, 2 + (k + 1) % n) for k in range(n)]
    dens = [0.5, 0.5] + [0.25 + 0.5 * (k % 2) for k in range(n)]
    return pts, conn, dens


def around_eye(n):
    """n disjoint tetrahedra, each reaching behind the eye's plane z = 10
    (so no tile can hold it: every ray tests it), off to the sides of the
    view."""
    pts, conn, dens = [], [], []
    for i in range(n):
        a = 2 * math.pi * i / n
        x, y = 50 * math.cos(a), 50 * math.sin(a)
        for p in [(x, y, 9), (x + 1, y, 9), (x, y + 1, 9), (x, y, 11)]:
            pts.append(p)
            dens.append(0.5)
        conn.append(tuple(range(4 * i, 4 * i + 4)))
    pts += [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0.3, 0.3, 1)]
    dens += [0.2, 0.4, 0.6, 0.8]
    conn.append(tuple(range(4 * n, 4 * n + 4)))
    return pts, conn, dens


RENDER = {
    "render-stacked": lambda n: legacy_binary_from(soup(n, stacked=True)),
    "render-rows": lambda n: legacy_binary_from(soup(n)),
    "render-fan": lambda n: legacy_binary_from(fan(max(n, 3))),
    "render-around-eye": lambda n: legacy_binary_from(around_eye(n)),
}


def legacy_binary_from(cells):
    pts, conn, dens = cells
    c = len(conn)
    b = [b"# vtk DataFile Version 4.2\nscale\nBINARY\nDATASET UNSTRUCTURED_GRID\n"]
    b.append(f"POINTS {len(pts)} float\n".encode() + struct.pack(f">{3 * len(pts)}f", *[x for p in pts for x in p]) + b"\n")
    b.append(f"CELLS {c} {5 * c}\n".encode() + struct.pack(f">{5 * c}i", *[x for t in conn for x in (4, *t)]) + b"\n")
    b.append(f"CELL_TYPES {c}\n".encode() + struct.pack(f">{c}i", *([10] * c)) + b"\n")
    b.append(f"POINT_DATA {len(pts)}\nSCALARS density float 1\nLOOKUP_TABLE default\n".encode() + struct.pack(f">{len(dens)}f", *dens) + b"\n")
    return b"".join(b)


# ------------------------------------- session 11: the structures not yet grown


def vtu_polyhedron(n):
    """One polyhedron (VTK type 42) of n triangular faces, in `faces` and
    `faceoffsets`: refused as not a tetrahedron once its arrays are read."""
    faces = " ".join(["{}".format(n)] + ["3 0 1 2"] * n)
    cells = (
        '<DataArray type="Int64" Name="connectivity" format="ascii">0 1 2 3</DataArray>'
        '<DataArray type="Int64" Name="offsets" format="ascii">4</DataArray>'
        '<DataArray type="UInt8" Name="types" format="ascii">42</DataArray>'
        f'<DataArray type="Int64" Name="faces" format="ascii">{faces}</DataArray>'
        f'<DataArray type="Int64" Name="faceoffsets" format="ascii">{4 * n + 1}</DataArray>'
    )
    doc = vtu("").decode()
    start, end = doc.index("<Cells>") + len("<Cells>"), doc.index("</Cells>")
    return (doc[:start] + cells + doc[end:]).encode()


def with_ghosts(n):
    """n disjoint tetrahedra with a `vtkGhostType` array on cells and on
    points (VTK's ghost marks, which psi-render does not use)."""
    doc = vtu_mesh(*soup(n)).decode()
    cell = '<CellData><DataArray type="UInt8" Name="vtkGhostType" format="ascii">' + " 0" * n + "</DataArray></CellData>\n"
    point = '<DataArray type="UInt8" Name="vtkGhostType" format="ascii">' + " 0" * (4 * n) + "</DataArray>\n"
    doc = doc.replace("<Points>", cell + "<Points>", 1).replace("<PointData>", "<PointData>" + point, 1)
    return doc.encode()


def legacy_v5(cells, binary=False):
    """A version 5.1 legacy file: cells as OFFSETS and CONNECTIVITY."""
    pts, conn, dens = cells
    n, c = len(pts), len(conn)
    offs = [4 * k for k in range(c + 1)]
    ids = [i for t in conn for i in t]
    flat = [x for p in pts for x in p]
    head = f"# vtk DataFile Version 5.1\nscale\n{'BINARY' if binary else 'ASCII'}\nDATASET UNSTRUCTURED_GRID\n"
    if binary:
        return b"".join([
            head.encode(),
            f"POINTS {n} float\n".encode() + struct.pack(f">{3 * n}f", *flat) + b"\n",
            f"CELLS {c + 1} {4 * c}\nOFFSETS vtktypeint64\n".encode() + struct.pack(f">{c + 1}q", *offs) + b"\n",
            b"CONNECTIVITY vtktypeint64\n" + struct.pack(f">{4 * c}q", *ids) + b"\n",
            f"CELL_TYPES {c}\n".encode() + struct.pack(f">{c}i", *([10] * c)) + b"\n",
            f"POINT_DATA {n}\nSCALARS density float 1\nLOOKUP_TABLE default\n".encode() + struct.pack(f">{n}f", *dens) + b"\n",
        ])
    return "".join([
        head,
        f"POINTS {n} float\n" + " ".join(map(repr, flat)) + "\n",
        f"CELLS {c + 1} {4 * c}\nOFFSETS vtktypeint64\n" + " ".join(map(str, offs)) + "\n",
        "CONNECTIVITY vtktypeint64\n" + " ".join(map(str, ids)) + "\n",
        f"CELL_TYPES {c}\n" + "10\n" * c,
        f"POINT_DATA {n}\nSCALARS density float 1\nLOOKUP_TABLE default\n" + " ".join(f"{d:g}" for d in dens) + "\n",
    ]).encode()


def exr_written(n, compression, constant=False):
    """A side x side FLOAT table (side = √n, at most 4,096) written by
    OpenEXR with this compression; entries random in [0, 1), or all 0.5
    (`constant`: the largest ratio of pixels to bytes, a decompression
    bomb bounded by the table's limits). Needs the OpenEXR Python binding
    (as `exr_variants.py`)."""
    import tempfile

    import numpy as np
    import OpenEXR

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from exr_variants import header

    side = min(max(2, math.isqrt(n)), 4096)
    px = np.full((side, side), 0.5, np.float32) if constant else np.random.default_rng(11).random((side, side), np.float32)
    hdr = header(compression, (0, 0), (side, side), OpenEXR.scanlineimage, OpenEXR.INCREASING_Y)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "t.exr")
        OpenEXR.File(hdr, {"Y": px}).write(path)
        with open(path, "rb") as f:
            return f.read()


def packed_bits(fields):
    """(value, bits) pairs, most significant bit first, as PIZ packs them."""
    acc, n, out = 0, 0, bytearray()
    for v, k in fields:
        acc, n = (acc << k) | v, n + k
        while n >= 8:
            n -= 8
            out.append((acc >> n) & 0xFF)
        acc &= (1 << n) - 1
    if n:
        out.append((acc << (8 - n)) & 0xFF)
    return bytes(out)


def exr_piz_search(n):
    """A 1024-wide FLOAT PIZ table of max(1, n/1024) chunks of 32 lines (n =
    2^20 would pass the 2^24 entries), each a Huffman code of 65,536
    symbols at 30 bits (all under the 14-bit prefix 0) and the run symbol
    at 15, and data that decode in full: the last-but-one
    long code and a run of 6, over and over. The exr crate's decoder
    compares each of these codes with up to 65,537 others (finding 49)."""
    width, chunks = 1024, max(1, n // 1024)
    words = width * 32 * 2
    table = packed_bits([(30, 6)] * 65536 + [(15, 6)])
    runs, rest = divmod(words, 7)
    # Canonical codes (OpenEXR's hufCanonicalCodeTable): the 30-bit ones
    # are 0…65,535, the run symbol's is the 15-bit 2.
    fields = [(65535, 30), (2, 15), (6, 8)] * runs + [(65535, 30)] * rest
    data = packed_bits(fields)
    huffman = struct.pack("<IIIII", 0, 65536, len(table), sum(k for _, k in fields), 0) + table + data
    payload = struct.pack("<HHB", 0, 0, 0) + struct.pack("<i", len(huffman)) + huffman
    assert len(payload) < width * 32 * 4
    attrs = table_attributes(width, 32 * chunks, compression=b"\4")
    head = struct.pack("<ii", 20000630, 2) + b"".join(attrs) + b"\0"
    first, size = len(head) + 8 * chunks, 8 + len(payload)
    table_bytes = b"".join(struct.pack("<Q", first + c * size) for c in range(chunks))
    return head + table_bytes + b"".join(struct.pack("<ii", 32 * c, len(payload)) + payload for c in range(chunks))


NEW_VTU = {
    "vtu-polyhedron-faces": vtu_polyhedron,
    "vtu-ghost-arrays": with_ghosts,
    # A key VTK does not know (it warns and reads the array) of n values.
    "vtu-info-key-values": lambda n: vtu(
        '<DataArray type="Float32" Name="k" format="ascii">1 2 3 4'
        + f'<InformationKey name="MY_KEY" location="vtkDataArray" length="{n}">'
        + "".join(f'<Value index="{i}">{i}</Value>' for i in range(n))
        + "</InformationKey></DataArray>"
    ),
}
NEW_VTK = {
    "vtk-cells-v5": lambda n: legacy_v5(soup(n)),
    "vtk-cells-v5-binary": lambda n: legacy_v5(soup(n), binary=True),
    "vtk-info-key-values": lambda n: legacy(
        "SCALARS k float 1\nLOOKUP_TABLE default\n1 2 3 4\nMETADATA\nINFORMATION 1\n"
        + f"NAME COMPONENT_RANGE LOCATION vtkDataArray\nDATA {n}"
        + " 0.5" * n
        + "\n\n"
    ),
    "vtk-info-string-vector": lambda n: legacy(
        "SCALARS k float 1\nLOOKUP_TABLE default\n1 2 3 4\nMETADATA\nINFORMATION 1\n"
        + f"NAME NAMES LOCATION vtkMine\nDATA {n}\n"
        + "name\n" * n
        + "\n"
    ),
}
NEW_EXR = {
    "exr-zip-random": lambda n: exr_written(n, "ZIP"),
    "exr-piz-random": lambda n: exr_written(n, "PIZ"),
    "exr-rle-random": lambda n: exr_written(n, "RLE"),
    "exr-zip-constant": lambda n: exr_written(n, "ZIP", constant=True),
    "exr-piz-constant": lambda n: exr_written(n, "PIZ", constant=True),
    "exr-rle-constant": lambda n: exr_written(n, "RLE", constant=True),
    "exr-piz-search": exr_piz_search,
}


# ----------------------------------------- the mutants' edits, at scale


def edit(data, old, new):
    """`data` with the first `old` replaced by `new` (which must be there:
    a grower whose edit misses would measure the unedited file)."""
    if isinstance(old, str):
        old, new = old.encode(), new.encode()
    assert old in data, old
    return data.replace(old, new, 1)


def cut(data, fraction=0.6):
    return data[: int(len(data) * fraction)]


def appended_block_size(n, size):
    """The appended .vtu of n cells with its first block's byte count set
    to `size`."""
    data = vtu_mesh(*soup(n), fmt="appended")
    at = data.index(b'encoding="raw">_') + len(b'encoding="raw">_')
    return data[:at] + struct.pack("<Q", size) + data[at + 8 :]


def exr_side(n):
    return min(max(2, math.isqrt(n)), 4096)


def exr_chunk_size(n):
    """An uncompressed scanline table whose last line claims 2³¹ − 1 bytes."""
    side = exr_side(n)
    data = exr_file(side)
    last = len(data) - (8 + 4 * side)
    return data[:last] + struct.pack("<ii", side - 1, 2**31 - 1) + data[last + 8 :]


def exr_offset(n):
    """An uncompressed scanline table whose first offset points past the end."""
    data = exr_file(exr_side(n))
    head_end = len(data) - exr_side(n) * (8 + 8 + 4 * exr_side(n))
    return data[:head_end] + struct.pack("<Q", 2**62) + data[head_end + 8 :]


EDITS = {
    "edit-vtu-points-claim": (lambda n: edit(vtu_mesh(*soup(n), fmt="appended"), f'NumberOfPoints="{4 * n}"', 'NumberOfPoints="1099511627776"'), ".vtu"),
    "edit-vtu-cells-claim": (lambda n: edit(vtu_mesh(*soup(n), fmt="appended"), f'NumberOfCells="{n}"', f'NumberOfCells="{16 * n}"'), ".vtu"),
    "edit-vtu-block-size": (lambda n: appended_block_size(n, 2**62), ".vtu"),
    "edit-vtu-block-size-short": (lambda n: appended_block_size(n, 4 * (4 * n) - 4), ".vtu"),
    "edit-vtu-truncated": (lambda n: cut(vtu_mesh(*soup(n), fmt="appended")), ".vtu"),
    "edit-vtu-ascii-truncated": (lambda n: cut(vtu_mesh(*soup(n))), ".vtu"),
    "edit-vtk-points-claim": (lambda n: edit(legacy_binary_from(soup(n)), f"POINTS {4 * n} float", f"POINTS {64 * n} float"), ".vtk"),
    "edit-vtk-cells-claim": (lambda n: edit(legacy_binary_from(soup(n)), f"CELLS {n} {5 * n}", f"CELLS {n} {50 * n}"), ".vtk"),
    "edit-vtk-v5-offsets-claim": (lambda n: edit(legacy_v5(soup(n), binary=True), f"CELLS {n + 1} {4 * n}", f"CELLS {16 * n + 1} {4 * n}"), ".vtk"),
    "edit-vtk-truncated": (lambda n: cut(legacy_binary_from(soup(n))), ".vtk"),
    "edit-vtk-ascii-truncated": (lambda n: cut(legacy(cells=soup(n))), ".vtk"),
    "edit-exr-window": (lambda n: edit(exr_file(exr_side(n)), struct.pack("<iiii", 0, 0, exr_side(n) - 1, exr_side(n) - 1), struct.pack("<iiii", 0, 0, 4095, 4095)), ".exr"),
    "edit-exr-chunk-size": (exr_chunk_size, ".exr"),
    "edit-exr-offset": (exr_offset, ".exr"),
    "edit-exr-truncated": (lambda n: cut(exr_file(exr_side(n))), ".exr"),
    "edit-exr-zip-truncated": (lambda n: cut(exr_written(n, "ZIP")), ".exr"),
    "edit-exr-piz-truncated": (lambda n: cut(exr_written(n, "PIZ")), ".exr"),
}

VTU.update(NEW_VTU)
VTK.update(NEW_VTK)
EXR.update(NEW_EXR)


# ---------------------------------------------------------------- harness


def measured(cmd, timeout):
    """Wall seconds, peak resident bytes, exit code and the last line of
    stderr of `cmd`. The peak is GNU time's (`/usr/bin/time -f %M`): the
    command runs as the child of a small process, so the figure is its own
    (a child forked from this script would count the script's memory,
    which holds the file it wrote, until it execs)."""
    start = time.monotonic()
    p = subprocess.Popen(["/usr/bin/time", "-f", "\nmaxrss %M", *cmd], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        subprocess.run(["pkill", "-9", "-f", cmd[-1]], check=False)
        _, err = p.communicate()
    wall = time.monotonic() - start
    lines = err.decode("utf-8", "replace").strip().splitlines()
    rss = 0
    if lines and lines[-1].startswith("maxrss "):
        rss = int(lines.pop().split()[1]) * 1024
    lines = [l for l in lines if l and not l.startswith("Command ")]
    return wall, rss, p.returncode, (lines[-1] if lines else "")


def exponent(rows, key, floor):
    """The growth exponent of `key` above the smallest file's, against the
    file's bytes: the least-squares slope in log-log over the last three
    sizes whose excess is above `floor` (NaN with fewer than two)."""
    base = rows[0][key]
    pts = [(math.log(r["bytes"]), math.log(r[key] - base)) for r in rows if r[key] - base > floor][-3:]
    if len(pts) < 2:
        return float("nan")
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sum((x - mx) ** 2 for x, _ in pts)


def summary(rows):
    """One grower's line, and its flags: a time exponent above 1.3 where the
    last run took over 0.25 s, a memory exponent above 1.3 where the extra
    memory passed 64 MiB, more than 40 bytes of extra memory per byte of
    file, an exit other than 0, 1 or 2 (a crash, or killed at the time
    limit)."""
    first, last = rows[0], rows[-1]
    texp = exponent(rows, "seconds", 0.02)
    mexp = exponent(rows, "rss", 8 << 20)
    extra = last["rss"] - first["rss"]
    flags = []
    if texp > 1.3 and last["seconds"] > 0.25:
        flags.append("TIME")
    if mexp > 1.3 and extra > 64 << 20:
        flags.append("MEMORY")
    if extra > 40 * last["bytes"] and extra > 64 << 20:
        flags.append("RSS/BYTE")
    if last["exit"] not in (0, 1, 2):
        flags.append(f"EXIT{last['exit']}")
    verdict = "ok" if last["exit"] == 0 else last["stderr"][:70]
    line = (
        f"{last['grower']:24} n={last['n']:>8} {last['bytes'] / 1e6:8.2f} MB {last['seconds']:7.2f} s "
        f"{last['rss'] / 2**20:7.0f} MiB  t^{texp:4.2f} m^{mexp:4.2f} {' '.join(flags):10} {verdict}"
    )
    return line, flags


def report(out_dir):
    """Print every grower's summary line from OUT_DIR/scale.jsonl (the last
    run of each)."""
    runs = {}
    with open(os.path.join(out_dir, "scale.jsonl")) as f:
        for l in f:
            r = json.loads(l)
            if r["n"] == 1:
                runs[r["grower"]] = []
            runs.setdefault(r["grower"], []).append(r)
    for rows in runs.values():
        print(summary(rows)[0])


def main():
    if sys.argv[1:2] == ["--report"] and len(sys.argv) == 3:
        return report(sys.argv[2])
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bin_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--max-seconds", type=float, default=4.0)
    ap.add_argument("--max-bytes", type=float, default=256e6)
    ap.add_argument("--max-n", type=int, default=4**10)
    ap.add_argument("--only", default="", help="run the growers whose name holds this")
    ap.add_argument("--start", default="", help="begin at this grower")
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    render = os.path.join(args.bin_dir, "psi-render")
    bake = os.path.join(args.bin_dir, "psi-bake")
    png = os.path.join(args.out_dir, "out.png")
    small = os.path.join(args.out_dir, "small.vtk")
    with open(small, "wb") as f:
        f.write(legacy())
    commands = {}
    for name in VTU:
        commands[name] = (VTU[name], ".vtu", lambda p: [render, "render", "--size", "1", "--threads", "1", "--scalar", "density", "-o", png, p])
    for name in VTK:
        commands[name] = (VTK[name], ".vtk", lambda p: [render, "render", "--size", "1", "--threads", "1", "--scalar", "density", "-o", png, p])
    for name in EXR:
        commands[name] = (EXR[name], ".exr", lambda p: [bake, "info", p])
    for name in TF:
        commands[name] = (TF[name], ".json", lambda p: [render, "render", "--size", "1", "--threads", "1", "--scalar", "density", "--tf", p, "-o", png, small])
    for name, (make, ext) in EDITS.items():
        if ext == ".exr":
            commands[name] = (make, ext, lambda p: [bake, "info", p])
        else:
            commands[name] = (make, ext, lambda p: [render, "render", "--size", "1", "--threads", "1", "--scalar", "density", "-o", png, p])
    for name in RENDER:
        view = ["--camera-position", "0.3,0.3,10", "--focal-point", "0.3,0.3,0"]
        if name == "render-fan":
            view = ["--camera-position", "10,0.1,0.1", "--focal-point", "0,0.1,0.1", "--view-up", "0,0,1"]
        commands[name] = (
            RENDER[name],
            ".vtk",
            lambda p, view=view: [render, "render", "--size", "64", "--threads", "1", "--scalar", "density", *view, "-o", png, p],
        )
    log = open(os.path.join(args.out_dir, "scale.jsonl"), "a")
    flagged = []
    started = not args.start
    for name, (make, ext, cmd) in commands.items():
        started = started or name == args.start
        if not started or (args.only and args.only not in name):
            continue
        rows = []
        n = 1
        while n <= args.max_n:
            data = make(n)
            if len(data) > args.max_bytes:
                break
            path = os.path.join(args.out_dir, f"{name}-{n}{ext}")
            with open(path, "wb") as f:
                f.write(data)
            wall, rss, code, err = measured(cmd(path), 10 * args.max_seconds)
            row = {"grower": name, "n": n, "bytes": len(data), "seconds": round(wall, 4), "rss": rss, "exit": code, "stderr": err[:160]}
            log.write(json.dumps(row) + "\n")
            log.flush()
            rows.append(row)
            if n > 1:
                os.remove(path)
            if wall > args.max_seconds:
                break
            n *= 4
        line, flags = summary(rows)
        print(line, flush=True)
        if flags:
            flagged.append(name)
    print(f"{len(flagged)} flagged: {' '.join(flagged)}")


if __name__ == "__main__":
    sys.exit(main())
