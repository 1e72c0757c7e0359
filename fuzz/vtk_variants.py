#!/usr/bin/env python3
"""Meshes written by VTK in every layout its writers offer, for the
differential check of psi-render's readers against VTK's (session 7).

    pip install vtk==9.7.2
    python3 fuzz/vtk_variants.py OUT_DIR
    python3 fuzz/vtk_differential.py --dump target/release/examples/mesh_json OUT_DIR

Small tetrahedral meshes (1, 5, 1,024 and 2,045 cells: 1,024 cells fill
whole 32 KiB compression blocks with their connectivity) with a "density"
point array of every numeric type (`char` with values below 0), points in float and double, and other
arrays around it (vectors, normals, tensors, other point and cell arrays,
the data set's field data, string arrays of points, cells and the data
set, the density as the active scalars with and without a lookup table,
global and pedigree ids, texture coordinates, symmetric tensors, edge
flags, bit arrays), each written as `.vtu` (ASCII,
binary, zlib, LZ4, appended raw and base64, raw zlib, UInt64 headers,
big-endian, 64-byte blocks, 32-bit cell ids; some in 2 and 3 pieces) and as legacy `.vtk`
(4.2 and 5.1, ASCII and binary). The same bytes on every run.
"""
import os
import random
import sys

import vtk

INTEGER = {
    vtk.VTK_CHAR,
    vtk.VTK_SIGNED_CHAR,
    vtk.VTK_UNSIGNED_CHAR,
    vtk.VTK_SHORT,
    vtk.VTK_UNSIGNED_SHORT,
    vtk.VTK_INT,
    vtk.VTK_UNSIGNED_INT,
    vtk.VTK_LONG,
    vtk.VTK_UNSIGNED_LONG,
    vtk.VTK_LONG_LONG,
    vtk.VTK_UNSIGNED_LONG_LONG,
    vtk.VTK_ID_TYPE,
}
DTYPES = {
    "f32": vtk.VTK_FLOAT,
    "f64": vtk.VTK_DOUBLE,
    "i8": vtk.VTK_SIGNED_CHAR,
    "u8": vtk.VTK_UNSIGNED_CHAR,
    "i16": vtk.VTK_SHORT,
    "u16": vtk.VTK_UNSIGNED_SHORT,
    "i32": vtk.VTK_INT,
    "u32": vtk.VTK_UNSIGNED_INT,
    "i64": vtk.VTK_LONG_LONG,
    "u64": vtk.VTK_UNSIGNED_LONG_LONG,
    "long": vtk.VTK_LONG,
    "id": vtk.VTK_ID_TYPE,
    "char": vtk.VTK_CHAR,
}
EXTRAS = [
    (),
    ("vectors", "normals", "tensors", "before", "after", "celldata"),
    ("active", "fielddata"),
    ("strings", "active"),
    ("strings", "cellstrings", "fieldstrings", "celldata", "fielddata"),
    ("cellgids", "lut", "gids", "peds", "tcoords", "tensors6", "edgeflags"),
    ("bits",),
]
# Multi-piece `.vtu` files (session 9): these meshes, in 2 and 3 pieces.
PIECES = {"ntets": 5, "dtypes": ("f32", "f64", "i32"), "extras": (1, 2, 3, 4)}
XML_MODES = ["ascii", "binary", "zlib", "lz4", "app-raw", "app-b64", "app-raw-zlib",
             "zlib-u64", "zlib-be", "zlib-blk64", "binary-ids32", "app-b64-ids32", "lz4-ids32"]


def array(rng, dtype, name, comps, n):
    a = vtk.vtkDataArray.CreateDataArray(dtype)
    a.SetName(name)
    a.SetNumberOfComponents(comps)
    for _ in range(n * comps):
        # `char` values below 0 too: VTK's legacy writer writes them
        # unsigned, -100 as 156 (finding 105, session 28).
        # (Python's vtkCharArray.InsertNextValue takes a one-character string.)
        if dtype == vtk.VTK_CHAR:
            a.InsertNextTuple1(rng.randint(-100, 100))
        else:
            a.InsertNextValue(rng.randint(0, 100) if dtype in INTEGER else rng.random())
    return a


def grid(ntets, dtype, points_double, extras):
    rng = random.Random(ntets * 1000 + dtype)
    npts = ntets + 3
    pts = vtk.vtkPoints()
    if points_double:
        pts.SetDataTypeToDouble()
    for _ in range(npts):
        pts.InsertNextPoint(rng.random(), rng.random(), rng.random())
    g = vtk.vtkUnstructuredGrid()
    g.SetPoints(pts)
    for i in range(ntets):
        g.InsertNextCell(vtk.VTK_TETRA, 4, (i, i + 1, i + 2, i + 3))
    pd = g.GetPointData()
    if "vectors" in extras:
        pd.SetVectors(array(rng, vtk.VTK_FLOAT, "velocity", 3, npts))
    if "normals" in extras:
        pd.SetNormals(array(rng, vtk.VTK_FLOAT, "nrm", 3, npts))
    if "tensors" in extras:
        pd.SetTensors(array(rng, vtk.VTK_DOUBLE, "stress", 9, npts))
    if "before" in extras:
        pd.AddArray(array(rng, vtk.VTK_DOUBLE, "pressure", 1, npts))
    density = array(rng, dtype, "density", 1, npts)
    if "active" in extras:
        pd.SetScalars(density)
    else:
        pd.AddArray(density)
    if "lut" in extras:
        lut = vtk.vtkLookupTable()
        lut.SetNumberOfTableValues(4)
        lut.Build()
        density.SetLookupTable(lut)
        pd.SetScalars(density)
    ids = {"gids": (pd, "SetGlobalIds", npts), "peds": (pd, "SetPedigreeIds", npts),
           "cellgids": (g.GetCellData(), "SetGlobalIds", ntets)}
    for kind, (data, setter, n) in ids.items():
        if kind in extras:
            a = vtk.vtkIdTypeArray()
            a.SetName(kind)
            for i in range(n):
                a.InsertNextValue(7 * i)
            getattr(data, setter)(a)
    if "tcoords" in extras:
        pd.SetTCoords(array(rng, vtk.VTK_FLOAT, "uv", 2, npts))
    if "tensors6" in extras:
        pd.SetTensors(array(rng, vtk.VTK_DOUBLE, "sym", 6, npts))
    if "edgeflags" in extras:
        e = vtk.vtkUnsignedCharArray()
        e.SetName("edges")
        for i in range(npts):
            e.InsertNextValue(i % 2)
        pd.SetAttribute(e, vtk.vtkDataSetAttributes.EDGEFLAG)
    if "bits" in extras:
        for data, name, comps, n in ((pd, "flags", 1, npts), (g.GetCellData(), "cflags", 3, ntets)):
            b = vtk.vtkBitArray()
            b.SetName(name)
            b.SetNumberOfComponents(comps)
            for i in range(comps * n):
                b.InsertNextValue(i % 3 == 0)
            data.AddArray(b)
    if "after" in extras:
        pd.AddArray(array(rng, vtk.VTK_FLOAT, "temperature", 2, npts))
    if "celldata" in extras:
        g.GetCellData().AddArray(array(rng, vtk.VTK_FLOAT, "quality", 1, ntets))
    if "fielddata" in extras:
        f = vtk.vtkFieldData()
        f.AddArray(array(rng, vtk.VTK_DOUBLE, "TimeValue", 1, 1))
        g.SetFieldData(f)
    for kind, data, name, n in (("strings", pd, "labels", npts),
                                ("cellstrings", g.GetCellData(), "names", ntets),
                                ("fieldstrings", g.GetFieldData(), "note", 1)):
        if kind in extras:
            s = vtk.vtkStringArray()
            s.SetName(name)
            for i in range(n):
                s.InsertNextValue(f"{name[0]}{i}" * (i % 3 + 1))
            data.AddArray(s)
    return g


def write_xml(g, path, mode, pieces=1):
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(g)
    if pieces > 1:
        w.SetNumberOfPieces(pieces)
        w.SetWritePiece(-1)
    w.SetDataModeToBinary()
    w.SetCompressorTypeToNone()
    if mode == "ascii":
        w.SetDataModeToAscii()
    if "zlib" in mode:
        w.SetCompressorTypeToZLib()
    if mode.startswith("lz4"):
        w.SetCompressorTypeToLZ4()
    if mode.startswith("app"):
        w.SetDataModeToAppended()
        w.SetEncodeAppendedData(mode.startswith("app-b64"))
    if mode.endswith("ids32"):
        w.SetIdTypeToInt32()
    if mode == "zlib-u64":
        w.SetHeaderTypeToUInt64()
    if mode == "zlib-be":
        w.SetByteOrderToBigEndian()
    if mode == "zlib-blk64":
        w.SetBlockSize(64)
    assert w.Write() == 1, path


def write_legacy(g, path, version, binary):
    w = vtk.vtkUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(g)
    w.SetFileVersion(version)
    if binary:
        w.SetFileTypeToBinary()
    assert w.Write() == 1, path


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    n = 0
    for ntets in (1, 5, 1024, 2045):
        for dname, dtype in DTYPES.items():
            for points_double in (False, True):
                for k, extras in enumerate(EXTRAS):
                    # The large meshes only for float scalars and the first
                    # two sets of other arrays: the block boundaries are
                    # what they are for.
                    if ntets >= 1024 and (dname not in ("f32", "f64") or k > 1):
                        continue
                    g = grid(ntets, dtype, points_double, extras)
                    base = f"{ntets}-{dname}-{'pd' if points_double else 'pf'}-x{k}"
                    for mode in XML_MODES:
                        if ntets >= 1024 and mode == "ascii":
                            continue
                        write_xml(g, os.path.join(out, f"{base}-{mode}.vtu"), mode)
                        n += 1
                        if (ntets == PIECES["ntets"] and dname in PIECES["dtypes"]
                                and k in PIECES["extras"]):
                            for pieces in (2, 3):
                                write_xml(g, os.path.join(out, f"{base}-{mode}-p{pieces}.vtu"),
                                          mode, pieces)
                                n += 1
                    for version in (42, 51):
                        for binary in (False, True):
                            kind = "bin" if binary else "asc"
                            write_legacy(g, os.path.join(out, f"{base}-v{version}-{kind}.vtk"),
                                         version, binary)
                            n += 1
    print(f"{n} files in {out}")


if __name__ == "__main__":
    main()
