#!/usr/bin/env python3
"""Seeds that make the fuzzers' third-party decoders do real work (session 5).

    python3 fuzz/make_seeds.py PSI_BAKE OUT_DIR

Writes OUT_DIR/exr/* and OUT_DIR/vtk/*, OUT_DIR/vtu/*, each written by the
reference implementation of its format: OpenEXR 3.5.3 (pip install
OpenEXR==3.5.3 numpy) and VTK 9.7.2 (pip install vtk==9.7.2).

Why: source coverage of the committed corpora (docs/reliability.md,
"Source coverage") showed that the `exr` crate's PIZ wavelet, DWA and B44
decoders barely ran. The first seeds were 8x8 tables, and OpenEXR stores a
block uncompressed whenever compressing it would not make it smaller, which
for 256 bytes is always. The same replay showed that no seed had reached the
readers' refusals of other data-set types, of cell-data scalars, of field
arrays and of parallel (.pvtu) files. The EXR seeds here are 32x32 and
64x64 Ψ tables from `psi-bake bake`: smooth enough that every compression
really compresses them, and small enough for libFuzzer's default length
limit. They come scanline and tiled (one level, mipmaps, ripmaps), HALF and
FLOAT, with header variants (line orders, a moved data window, a long
attribute name, two parts, one part of a multi-part file), a UINT-channel
variant and a deep one. The VTK
seeds are a five-tetrahedron cube in every layout VTK's writers offer
(header and id types, byte order, compressors, appended data, legacy 4.2
and 5.1; since session 7 also compressed in 32-byte blocks, which most of
its arrays fill exactly), beside the data sets psi-render refuses, the cube near f32's
limits, a two-piece file and legacy files with the data set's own field
data.

The output is the same bytes on every run; fuzz/corpus/<target>/seed-* are
these files (the EXR ones in both `exr` and `table_bytes`), as written when
each was added: the EXR seeds of session 5 differ from today's output in
psi.maxErrorEstimate only (the baker's error estimate has changed since;
the entries are the same), the one-part multi-part ones are of session 15.
"""
import copy
import os
import struct
import subprocess
import sys
import tempfile
from xml.etree import ElementTree

import numpy as np
import OpenEXR
import vtk

COMPRESSIONS = {
    "zip": OpenEXR.ZIP_COMPRESSION,
    "zips": OpenEXR.ZIPS_COMPRESSION,
    "rle": OpenEXR.RLE_COMPRESSION,
    "piz": OpenEXR.PIZ_COMPRESSION,
    "pxr24": OpenEXR.PXR24_COMPRESSION,
    "b44": OpenEXR.B44_COMPRESSION,
    "b44a": OpenEXR.B44A_COMPRESSION,
    "dwaa": OpenEXR.DWAA_COMPRESSION,
    "dwab": OpenEXR.DWAB_COMPRESSION,
    # Not supported by the `exr` crate: its refusal is a path too.
    "zstd": OpenEXR.ZSTD_COMPRESSION,
}


def baked(psi_bake, size, tmp):
    """The entries and psi.* attributes of a size x size table from psi-bake."""
    path = os.path.join(tmp, f"t{size}.exr")
    subprocess.run(
        [psi_bake, "bake", "--size", str(size), "--threads", "1", "-o", path],
        check=True,
        capture_output=True,
    )
    f = OpenEXR.File(path)
    header = {k: v for k, v in f.header().items() if k.startswith("psi.")}
    return f.channels()["Y"].pixels, header


def write_exr(path, pixels, psi_header, compression, storage=None, tiles=None):
    header = dict(psi_header)
    header["compression"] = compression
    if storage is not None:
        header["type"] = storage
    if tiles is not None:
        header["tiles"] = tiles
    OpenEXR.File(header, {"Y": pixels}).write(path)


def first_part_only(data):
    """A multi-part OpenEXR file cut down to its first part, still marked
    multi-part: OpenEXR's writer makes a multi-part file of two parts or
    more, and a one-part one is a layout readers must also take (its
    headers end with an empty one; each chunk's leader names part 0)."""

    def header_end(at):
        while data[at] != 0:
            name_end = data.index(0, at)
            kind_end = data.index(0, name_end + 1)
            (size,) = struct.unpack_from("<i", data, kind_end + 1)
            at = kind_end + 5 + size
        return at + 1

    def chunk_count(start, end):
        at = data.index(b"chunkCount\0int\0", start, end)
        return struct.unpack_from("<i", data, at + 19)[0]

    first_end = header_end(8)
    ends = [first_end]
    while data[ends[-1]] != 0:
        ends.append(header_end(ends[-1]))
    tables = ends[-1] + 1
    count = chunk_count(8, first_end)
    offsets = struct.unpack_from(f"<{count}Q", data, tables)
    head = data[:first_end] + b"\0"
    first_chunk = len(head) + 8 * count
    out = bytearray(head + bytes(8 * count))
    chunks = bytearray()
    placed = {}
    kind = data.index(b"type\0string\0", 8, first_end) + 16
    # Leader: part, y (or tile x, y, level x, level y), byte count.
    fields = 6 if data[kind : kind + 9] == b"tiledimag" else 3
    for offset in sorted(offsets):
        placed[offset] = first_chunk + len(chunks)
        (size,) = struct.unpack_from("<i", data, offset + 4 * (fields - 1))
        chunks += data[offset : offset + 4 * fields + size]
    struct.pack_into(f"<{count}Q", out, len(head), *(placed[o] for o in offsets))
    return bytes(out + chunks)


def exr_seeds(psi_bake, out):
    os.makedirs(out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        tables = {n: baked(psi_bake, n, tmp) for n in (32, 64)}
    written = []
    for size, (pixels, psi) in tables.items():
        for prec, dtype in (("half", np.float16), ("float", np.float32)):
            if size == 64 and prec == "float":
                continue  # 16 KiB raw: past the length limit even compressed
            px = pixels.astype(dtype)
            for name, comp in COMPRESSIONS.items():
                path = os.path.join(out, f"scan-{size}-{prec}-{name}.exr")
                write_exr(path, px, psi, comp)
                written.append(path)
            for levels in ("ONE_LEVEL", "MIPMAP_LEVELS", "RIPMAP_LEVELS"):
                if size == 64 and levels != "ONE_LEVEL":
                    continue
                for name in ("zip", "piz", "dwaa"):
                    tiles = OpenEXR.TileDescription()
                    tiles.xSize = tiles.ySize = 16
                    tiles.mode = getattr(OpenEXR, levels)
                    tiles.roundingMode = OpenEXR.ROUND_DOWN
                    path = os.path.join(
                        out, f"tile-{size}-{prec}-{levels.split('_')[0].lower()}-{name}.exr"
                    )
                    write_exr(path, px, psi, COMPRESSIONS[name], OpenEXR.tiledimage, tiles)
                    written.append(path)
    pixels, psi = tables[32]
    px = pixels.astype(np.float16)
    # Header variants: line orders, a data window away from the origin, an
    # attribute name over 31 bytes (the long-names flag), two parts.
    variants = {
        "decreasing-y": {"lineOrder": OpenEXR.DECREASING_Y},
        "window-5-7": {
            "dataWindow": (np.array([5, 7], dtype=np.int32), np.array([36, 38], dtype=np.int32)),
            "displayWindow": (np.array([0, 0], dtype=np.int32), np.array([40, 40], dtype=np.int32)),
        },
        "long-name": {"psi.an.attribute.name.longer.than.31.bytes": "x"},
    }
    for name, extra in variants.items():
        header = dict(psi)
        header["compression"] = OpenEXR.ZIP_COMPRESSION
        header.update(extra)
        path = os.path.join(out, f"scan-32-half-zip-{name}.exr")
        OpenEXR.File(header, {"Y": px}).write(path)
        written.append(path)
    header = dict(psi)
    header["compression"] = OpenEXR.PIZ_COMPRESSION
    header["type"] = OpenEXR.tiledimage
    tiles = OpenEXR.TileDescription()
    tiles.xSize = tiles.ySize = 16
    tiles.mode = OpenEXR.ONE_LEVEL
    tiles.roundingMode = OpenEXR.ROUND_UP
    header["tiles"] = tiles
    header["lineOrder"] = OpenEXR.RANDOM_Y
    path = os.path.join(out, "tile-32-half-one-piz-random-y.exr")
    OpenEXR.File(header, {"Y": px}).write(path)
    written.append(path)
    def two_parts(path, compression, tiles=None):
        parts = []
        for part in ("a", "b"):
            header = dict(psi)
            header["compression"] = compression
            if tiles is not None:
                header["tiles"] = tiles
            parts.append(OpenEXR.Part(header, {"Y": px}, part))
        OpenEXR.File(parts).write(path)
        with open(path, "rb") as src:
            return src.read()

    def write_first_part(name, two):
        path = os.path.join(out, name)
        with open(path, "wb") as dst:
            dst.write(first_part_only(two))
        written.append(path)

    path = os.path.join(out, "two-parts-32-half-zip.exr")
    two = two_parts(path, OpenEXR.ZIP_COMPRESSION)
    written.append(path)
    # One part of a multi-part file, scanline and tiled.
    write_first_part("one-part-multipart-32-half-zip.exr", two)
    tiles = OpenEXR.TileDescription()
    tiles.xSize = tiles.ySize = 16
    tiles.mode = OpenEXR.ONE_LEVEL
    tiles.roundingMode = OpenEXR.ROUND_DOWN
    with tempfile.TemporaryDirectory() as tmp:
        two = two_parts(os.path.join(tmp, "two.exr"), OpenEXR.PIZ_COMPRESSION, tiles)
    write_first_part("one-part-multipart-tile-32-half-piz.exr", two)
    # UINT samples: a layout psi refuses after reading the header.
    path = os.path.join(out, "scan-32-uint-zip.exr")
    write_exr(path, (pixels * 1e6).astype(np.uint32), psi, OpenEXR.ZIP_COMPRESSION)
    written.append(path)
    # Deep data: one sample per pixel.
    path = os.path.join(out, "deep-8-float-zips.exr")
    deep = np.empty((8, 8), dtype=object)
    for j in range(8):
        for i in range(8):
            deep[j, i] = np.array([pixels[j * 4, i * 4]], dtype=np.float32)
    header = dict(psi)
    header["compression"] = OpenEXR.ZIPS_COMPRESSION
    header["type"] = OpenEXR.deepscanline
    OpenEXR.File(header, {"Y": deep}).write(path)
    written.append(path)
    return written


def tet_grid():
    """A unit cube in five tetrahedra, with point scalar "density"."""
    pts = vtk.vtkPoints()
    for c in range(8):
        pts.InsertNextPoint(c & 1, (c >> 1) & 1, (c >> 2) & 1)
    grid = vtk.vtkUnstructuredGrid()
    grid.SetPoints(pts)
    for t in ((0, 1, 2, 4), (1, 2, 3, 7), (1, 4, 5, 7), (2, 4, 6, 7), (1, 2, 4, 7)):
        grid.InsertNextCell(vtk.VTK_TETRA, 4, t)
    return grid


def density(n, name="density"):
    a = vtk.vtkFloatArray()
    a.SetName(name)
    for i in range(n):
        a.InsertNextValue(0.1 * (i + 1))
    return a


def other_data_sets():
    """The data-set types that are not unstructured grids, each with "density"."""
    image = vtk.vtkImageData()
    image.SetDimensions(2, 2, 2)
    image.GetPointData().AddArray(density(8))
    structured = vtk.vtkStructuredGrid()
    structured.SetDimensions(2, 2, 2)
    structured.SetPoints(tet_grid().GetPoints())
    structured.GetPointData().AddArray(density(8))
    rect = vtk.vtkRectilinearGrid()
    rect.SetDimensions(2, 2, 2)
    for axis, setter in zip("xyz", (rect.SetXCoordinates, rect.SetYCoordinates, rect.SetZCoordinates)):
        c = vtk.vtkFloatArray()
        c.SetName(axis)  # unnamed, VTK names it after its address
        c.InsertNextValue(0.0)
        c.InsertNextValue(1.0)
        setter(c)
    rect.GetPointData().AddArray(density(8))
    poly = vtk.vtkPolyData()
    poly.SetPoints(tet_grid().GetPoints())
    tris = vtk.vtkCellArray()
    tris.InsertNextCell(3, (0, 1, 2))
    poly.SetPolys(tris)
    poly.GetPointData().AddArray(density(8))
    return {"image": image, "structured": structured, "rectilinear": rect, "poly": poly}


def with_field_data(strings=False):
    """The cube with "density" and field data of the data set itself: a time
    value, and a two-component array with a component name (METADATA)."""
    grid = tet_grid()
    grid.GetPointData().AddArray(density(8))
    time = vtk.vtkDoubleArray()
    time.SetName("TimeValue")
    time.InsertNextValue(2.5)
    grid.GetFieldData().AddArray(time)
    cycle = vtk.vtkIntArray()
    cycle.SetName("CYCLE")
    cycle.SetNumberOfComponents(2)
    cycle.SetComponentName(0, "first")
    cycle.InsertNextTuple2(3, 4)
    grid.GetFieldData().AddArray(cycle)
    if strings:
        names = vtk.vtkStringArray()
        names.SetName("names")
        names.InsertNextValue("a b")
        grid.GetFieldData().AddArray(names)
    return grid


def extreme_grids():
    """The cube at the ends of f32: near f32::MAX and near the subnormals in
    size, and with scalars of ±3e38 (fuzzing found a panic with one point
    near f32::MAX)."""
    out = {}
    for name, scale, lo, hi in (
        ("huge", 1e38, 0.1, 0.8),
        ("tiny", 1e-37, 0.1, 0.8),
        ("huge-scalars", 1.0, -3e38, 3e38),
    ):
        grid = tet_grid()
        pts = vtk.vtkPoints()
        for k in range(8):
            pts.InsertNextPoint(*[c * scale for c in grid.GetPoint(k)])
        grid.SetPoints(pts)
        a = vtk.vtkFloatArray()
        a.SetName("density")
        for i in range(8):
            a.InsertNextValue(lo + (hi - lo) * i / 7)
        grid.GetPointData().AddArray(a)
        out[name] = grid
    return out


def grid_variants():
    """Unstructured grids that psi-render refuses for their data, not their syntax,
    and four it reads: "two-arrays", "color-scalars", "wide-types" and "spaced-name"."""
    cell_scalar = tet_grid()
    cell_scalar.GetCellData().AddArray(density(5))
    field = tet_grid()  # "density" only as field data of the data set
    field.GetFieldData().AddArray(density(8))
    other_name = tet_grid()
    other_name.GetPointData().AddArray(density(8, "pressure"))
    ok = tet_grid()
    ok.GetPointData().AddArray(density(8))
    ok.GetPointData().AddArray(density(8, "pressure"))
    ok.GetCellData().AddArray(density(5, "quality"))
    # Unsigned-char active scalars, which the legacy writer stores as
    # COLOR_SCALARS: floats c/255 in ASCII, bytes in binary (session 7).
    color = tet_grid()
    bytes_ = vtk.vtkUnsignedCharArray()
    bytes_.SetName("density")
    for i in range(8):
        bytes_.InsertNextValue(30 * i + 7)
    color.GetPointData().SetScalars(bytes_)
    # Legacy types vtkio 0.7 has no name for (session 7): an unsigned short
    # scalar past 32767, with 64-bit and signed-char arrays beside it.
    wide = tet_grid()
    u16 = vtk.vtkUnsignedShortArray()
    u16.SetName("density")
    for i in range(8):
        u16.InsertNextValue(65535 - 5000 * i)
    wide.GetPointData().AddArray(u16)
    for array, name in ((vtk.vtkTypeInt64Array(), "GlobalIds"), (vtk.vtkTypeUInt64Array(), "Keys"),
                        (vtk.vtkSignedCharArray(), "Labels")):
        array.SetName(name)
        for i in range(8):
            array.InsertNextValue(i - 3 if name == "Labels" else 2**40 + i)
        wide.GetPointData().AddArray(array)
    # A name with white space and a slash, which the legacy writer encodes
    # as %XX and VTK's reader decodes (session 8).
    spaced = tet_grid()
    spaced.GetPointData().AddArray(density(8))
    spaced.GetPointData().AddArray(density(8, "pressure (Pa/m2)"))
    return {"cell-scalar": cell_scalar, "field": field, "other-name": other_name, "two-arrays": ok,
            "color-scalars": color, "wide-types": wide, "spaced-name": spaced}


def legacy(path, data, binary):
    w = vtk.vtkDataSetWriter()
    w.SetFileName(path)
    w.SetInputData(data)
    if binary:
        w.SetFileTypeToBinary()
    assert w.Write() == 1, w.GetFileName()


XML_WRITERS = {
    "image": (vtk.vtkXMLImageDataWriter, "vti"),
    "structured": (vtk.vtkXMLStructuredGridWriter, "vts"),
    "rectilinear": (vtk.vtkXMLRectilinearGridWriter, "vtr"),
    "poly": (vtk.vtkXMLPolyDataWriter, "vtp"),
}


def xml(path, writer_class, data, mode):
    w = writer_class()
    w.SetFileName(path)
    w.SetInputData(data)
    if mode == "ascii":
        w.SetDataModeToAscii()
    else:
        w.SetDataModeToBinary()
        w.SetCompressorTypeToZLib() if mode == "zlib" else w.SetCompressorTypeToNone()
    assert w.Write() == 1, w.GetFileName()


def vtk_seeds(out):
    legacy_dir, xml_dir = os.path.join(out, "vtk"), os.path.join(out, "vtu")
    os.makedirs(legacy_dir, exist_ok=True)
    os.makedirs(xml_dir, exist_ok=True)
    written = []
    sets = dict(other_data_sets())
    sets.update(grid_variants())
    sets.update(extreme_grids())
    for strings in (False, True):
        for binary in (False, True):
            name = f"field-data{'-strings' if strings else ''}-{'binary' if binary else 'ascii'}.vtk"
            path = os.path.join(legacy_dir, name)
            legacy(path, with_field_data(strings), binary)
            written.append(path)
    for name, data in sets.items():
        for binary in (False, True):
            path = os.path.join(legacy_dir, f"{name}-{'binary' if binary else 'ascii'}.vtk")
            legacy(path, data, binary)
            written.append(path)
        writer, ext = XML_WRITERS.get(name, (vtk.vtkXMLUnstructuredGridWriter, "vtu"))
        for mode in ("ascii", "binary", "zlib"):
            path = os.path.join(xml_dir, f"{name}-{mode}.{ext}")
            xml(path, writer, data, mode)
            written.append(path)
    # The cube that loads, in the writer's other layouts: header and id
    # types, byte order, the other compressors, appended data raw and
    # base64, legacy 4.2.
    ok = grid_variants()["two-arrays"]
    layouts = {
        "uint64-header-zlib": lambda w: (w.SetHeaderTypeToUInt64(), w.SetCompressorTypeToZLib()),
        "int64-ids-binary": lambda w: (w.SetIdTypeToInt64(), w.SetCompressorTypeToNone()),
        "bigendian-binary": lambda w: (w.SetByteOrderToBigEndian(), w.SetCompressorTypeToNone()),
        "bigendian-zlib": lambda w: (w.SetByteOrderToBigEndian(), w.SetCompressorTypeToZLib()),
        "lz4": lambda w: w.SetCompressorTypeToLZ4(),
        "lzma": lambda w: w.SetCompressorTypeToLZMA(),
        "appended-raw": lambda w: (w.SetDataModeToAppended(), w.SetEncodeAppendedData(False),
                                   w.SetCompressorTypeToNone()),
        "appended-base64-zlib": lambda w: (w.SetDataModeToAppended(), w.SetEncodeAppendedData(True),
                                           w.SetCompressorTypeToZLib()),
        "appended-raw-uint64-zlib": lambda w: (w.SetDataModeToAppended(), w.SetEncodeAppendedData(False),
                                               w.SetHeaderTypeToUInt64(), w.SetCompressorTypeToZLib()),
        # Blocks of 32 bytes (session 7): most of the cube's arrays fill
        # whole blocks, which VTK marks with a last-block size of 0 and
        # vtkio 0.7 read as one block short.
        **{
            f"full-blocks-{name}": (lambda c: lambda w: (w.SetBlockSize(32), *c(w)))(configure)
            for name, configure in {
                "zlib": lambda w: (w.SetCompressorTypeToZLib(),),
                "lz4": lambda w: (w.SetCompressorTypeToLZ4(),),
                "uint64-header-zlib": lambda w: (w.SetHeaderTypeToUInt64(), w.SetCompressorTypeToZLib()),
                "bigendian-lz4": lambda w: (w.SetByteOrderToBigEndian(), w.SetCompressorTypeToLZ4()),
                "appended-raw-zlib": lambda w: (w.SetDataModeToAppended(), w.SetEncodeAppendedData(False),
                                                w.SetCompressorTypeToZLib()),
                "appended-base64-lz4": lambda w: (w.SetDataModeToAppended(), w.SetEncodeAppendedData(True),
                                                  w.SetCompressorTypeToLZ4()),
            }.items()
        },
    }
    for name, configure in layouts.items():
        w = vtk.vtkXMLUnstructuredGridWriter()
        path = os.path.join(xml_dir, f"two-arrays-{name}.vtu")
        w.SetFileName(path)
        w.SetInputData(ok)
        w.SetDataModeToBinary()
        configure(w)
        assert w.Write() == 1, w.GetFileName()
        written.append(path)
    # Two pieces: VTK writes a static grid whole into every piece, so the
    # second piece is made by hand from the ASCII file, the cube moved by
    # +1 in x and its densities +1, to hold the point offset between pieces.
    path = os.path.join(xml_dir, "two-pieces-ascii.vtu")
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(ok)
    w.SetDataModeToAscii()
    assert w.Write() == 1, w.GetFileName()
    tree = ElementTree.parse(path)
    grid = tree.getroot().find("UnstructuredGrid")
    second = copy.deepcopy(grid.find("Piece"))
    points = second.find("Points/DataArray")
    xyz = [float(v) for v in points.text.split()]
    points.text = " ".join(str(v + 1.0 if k % 3 == 0 else v) for k, v in enumerate(xyz))
    for array in second.find("PointData"):
        array.text = " ".join(str(float(v) + 1.0) for v in array.text.split())
    for array in second.find("Points"):
        for attr in ("RangeMin", "RangeMax"):
            array.attrib.pop(attr, None)
    grid.append(second)
    tree.write(path, xml_declaration=True)
    written.append(path)
    for binary in (False, True):
        w = vtk.vtkDataSetWriter()
        path = os.path.join(legacy_dir, f"two-arrays-v42-{'binary' if binary else 'ascii'}.vtk")
        w.SetFileName(path)
        w.SetInputData(ok)
        w.SetFileVersion(42)
        if binary:
            w.SetFileTypeToBinary()
        assert w.Write() == 1, w.GetFileName()
        written.append(path)
    # A parallel file and its piece: the reader refuses the .pvtu's reference.
    with tempfile.TemporaryDirectory() as tmp:
        w = vtk.vtkXMLPUnstructuredGridWriter()
        w.SetFileName(os.path.join(tmp, "parallel.pvtu"))
        w.SetInputData(ok)
        w.SetNumberOfPieces(1)
        w.SetDataModeToAscii()
        assert w.Write() == 1, w.GetFileName()
        with open(os.path.join(tmp, "parallel.pvtu"), "rb") as src:
            data = src.read()
        path = os.path.join(xml_dir, "parallel.pvtu")
        with open(path, "wb") as dst:
            dst.write(data)
        written.append(path)
    return written


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    psi_bake, out = sys.argv[1], sys.argv[2]
    written = exr_seeds(psi_bake, os.path.join(out, "exr")) + vtk_seeds(out)
    for path in written:
        print(f"{os.path.getsize(path):7d}  {os.path.relpath(path, out)}")


if __name__ == "__main__":
    main()
