#!/usr/bin/env python3
"""Meshes VTK writes with a density of each numeric type at its extremes,
for the differential check against VTK (session 28):

    pip install vtk==9.7.2
    python3 fuzz/vtk_extremes.py OUT_DIR
    python3 fuzz/vtk_differential.py [--legacy] --refused \\
        --dump target/release/examples/mesh_json OUT_DIR/*.vtk (or *.vtu)

Three tetrahedra; the density's six values are an integer type's least
and largest values, their neighbours, 0 and 1, or a float type's largest
and least finite values, smallest normal and subnormal, -0 and a small
number. Then a float density on points at the ends of double's and
float's ranges (`POINT_SCALES`, session 29). Each is written as legacy 4.2
and 5.1 (ASCII and binary) and as `.vtu` (ASCII, binary, appended): 161
files. `fuzz/vtk_variants.py` writes
integers from 0 to 100 only (and a `char` from -100): VTK writes a
`char`'s -128 as `128` (finding 105), and a double's largest value as
`1.7976931349e+308`, beyond the largest double, which VTK's own reader
then refuses (upstream draft vtk-30).
"""
import os
import sys

import vtk

INTEGERS = {
    "i8": (vtk.VTK_SIGNED_CHAR, -2**7, 2**7 - 1),
    "char": (vtk.VTK_CHAR, -2**7, 2**7 - 1),
    "u8": (vtk.VTK_UNSIGNED_CHAR, 0, 2**8 - 1),
    "i16": (vtk.VTK_SHORT, -2**15, 2**15 - 1),
    "u16": (vtk.VTK_UNSIGNED_SHORT, 0, 2**16 - 1),
    "i32": (vtk.VTK_INT, -2**31, 2**31 - 1),
    "u32": (vtk.VTK_UNSIGNED_INT, 0, 2**32 - 1),
    "i64": (vtk.VTK_LONG_LONG, -2**63, 2**63 - 1),
    "u64": (vtk.VTK_UNSIGNED_LONG_LONG, 0, 2**64 - 1),
    "long": (vtk.VTK_LONG, -2**63, 2**63 - 1),
    "ulong": (vtk.VTK_UNSIGNED_LONG, 0, 2**64 - 1),
    "id": (vtk.VTK_ID_TYPE, -2**63, 2**63 - 1),
}
FLOATS = {
    "f32": (vtk.VTK_FLOAT, [3.4028234663852886e38, -3.4028234663852886e38,
                            1.401298464324817e-45, 1.1754943508222875e-38, -0.0, 1e-30]),
    "f64": (vtk.VTK_DOUBLE, [1.7976931348623157e308, -1.7976931348623157e308, 5e-324,
                             2.2250738585072014e-308, -0.0, 0.1]),
}

POINT_SCALES = [
    ("points-f64-1e-300", vtk.VTK_DOUBLE, 1e-300),
    ("points-f64-1e-200", vtk.VTK_DOUBLE, 1e-200),
    ("points-f64-1e-100", vtk.VTK_DOUBLE, 1e-100),
    ("points-f64-1e100", vtk.VTK_DOUBLE, 1e100),
    ("points-f64-1e200", vtk.VTK_DOUBLE, 1e200),
    ("points-f64-1e300", vtk.VTK_DOUBLE, 1e300),
    ("points-f32-1e-42", vtk.VTK_FLOAT, 1e-42),
    ("points-f32-1e-38", vtk.VTK_FLOAT, 1e-38),
    ("points-f32-1e38", vtk.VTK_FLOAT, 1e38),
]


def grid(density, scale=1.0, points_type=vtk.VTK_FLOAT):
    pts = vtk.vtkPoints()
    pts.SetDataType(points_type)
    for p in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1), (2, 0, 1)]:
        pts.InsertNextPoint(*[c * scale for c in p])
    g = vtk.vtkUnstructuredGrid()
    g.SetPoints(pts)
    for cell in ([0, 1, 2, 3], [1, 2, 3, 4], [1, 3, 4, 5]):
        g.InsertNextCell(vtk.VTK_TETRA, 4, cell)
    density.SetName("density")
    g.GetPointData().AddArray(density)
    return g


def write(g, out, name):
    for binary in (False, True):
        for version in (42, 51):
            w = vtk.vtkUnstructuredGridWriter()
            w.SetInputData(g)
            if version == 42:
                w.SetFileVersion(42)
            if binary:
                w.SetFileTypeToBinary()
            w.SetFileName(os.path.join(out, f"{name}-v{version}-{'bin' if binary else 'asc'}.vtk"))
            assert w.Write() == 1
    for mode in ("Ascii", "Binary", "Appended"):
        w = vtk.vtkXMLUnstructuredGridWriter()
        w.SetInputData(g)
        getattr(w, "SetDataModeTo" + mode)()
        w.SetFileName(os.path.join(out, f"{name}-{mode.lower()}.vtu"))
        assert w.Write() == 1


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    for name, (ty, low, high) in INTEGERS.items():
        a = vtk.vtkDataArray.CreateDataArray(ty)
        a.SetNumberOfTuples(6)
        for i, v in enumerate([low, high, low + 1, high - 1, 0, 1]):
            try:
                a.SetValue(i, v)
            except TypeError:  # vtkCharArray takes a one-character string
                a.SetValue(i, chr(v & 0xFF))
        write(grid(a), out, name)
    for name, (ty, values) in FLOATS.items():
        a = vtk.vtkDataArray.CreateDataArray(ty)
        for v in values:
            a.InsertNextValue(v)
        write(grid(a), out, name)
    # Points at the ends of each type's range (session 29): cells 1e-300 or
    # 1e300 across, which psi-render took for flat (their volume under- or
    # overflowed) until then, and f32's subnormals and largest numbers.
    for name, ty, scale in POINT_SCALES:
        a = vtk.vtkFloatArray()
        for v in [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]:
            a.InsertNextValue(v)
        write(grid(a, scale, ty), out, name)
    print(len(os.listdir(out)), "files in", out)


if __name__ == "__main__":
    main()
