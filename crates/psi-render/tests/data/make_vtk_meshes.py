#!/usr/bin/env python3
"""Write tetrahedral meshes with VTK itself (pip install vtk==9.7.2).

    python3 make_vtk_meshes.py small DIR   # the small test files committed here
    python3 make_vtk_meshes.py bench OUT.vtu [N]   # the Delaunay cube benchmark
    python3 make_vtk_meshes.py time MESH.vtu SIZE [OUT.png]  # time VTK's own renderer on it

Every mesh is vtkDelaunay3D of random points in the unit cube (its eight
corners included, so the hull is the cube), with the point scalar
"density" = a smooth function of position.
"""
import math
import sys
import time

import vtk


def delaunay_cube(n, seed):
    rng = vtk.vtkMinimalStandardRandomSequence()
    rng.SetSeed(seed)
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    for c in range(8):
        pts.InsertNextPoint(c & 1, (c >> 1) & 1, (c >> 2) & 1)
    for _ in range(n - 8):
        p = []
        for _ in range(3):
            p.append(rng.GetValue())
            rng.Next()
        pts.InsertNextPoint(*p)
    poly = vtk.vtkPolyData()
    poly.SetPoints(pts)
    d = vtk.vtkDelaunay3D()
    d.SetInputData(poly)
    d.Update()
    grid = d.GetOutput()
    dens = vtk.vtkDoubleArray()
    dens.SetName("density")
    for i in range(grid.GetNumberOfPoints()):
        x, y, z = grid.GetPoint(i)
        r2 = (x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2
        dens.InsertNextValue(math.exp(-4.0 * r2) * (0.75 + 0.25 * math.sin(9.0 * x) * math.cos(7.0 * y)))
    grid.GetPointData().AddArray(dens)
    grid.GetPointData().SetActiveScalars("density")
    return grid


def write_xml(grid, path, mode, compress, header64=True, lz4=False, block_size=None):
    w = vtk.vtkXMLUnstructuredGridWriter()
    if block_size is not None:
        w.SetBlockSize(block_size)
    w.SetInputData(grid)
    w.SetFileName(path)
    if mode == "ascii":
        w.SetDataModeToAscii()
    elif mode == "binary":
        w.SetDataModeToBinary()
    elif mode == "appended-raw":
        w.SetDataModeToAppended()
        w.EncodeAppendedDataOff()
    elif mode == "appended-base64":
        w.SetDataModeToAppended()
        w.EncodeAppendedDataOn()
    if compress and lz4:
        w.SetCompressorTypeToLZ4()
    elif compress:
        w.SetCompressorTypeToZLib()
    else:
        w.SetCompressorTypeToNone()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    assert w.Write() == 1, path


def write_legacy(grid, path, binary):
    w = vtk.vtkUnstructuredGridWriter()
    w.SetInputData(grid)
    w.SetFileName(path)
    if binary:
        w.SetFileTypeToBinary()
    else:
        w.SetFileTypeToASCII()
    assert w.Write() == 1, path


def small(out):
    g = delaunay_cube(40, 7)
    print("small mesh:", g.GetNumberOfPoints(), "points,", g.GetNumberOfCells(), "cells")
    write_xml(g, f"{out}/vtk-ascii.vtu", "ascii", False)
    write_xml(g, f"{out}/vtk-binary.vtu", "binary", False)
    write_xml(g, f"{out}/vtk-binary-zlib.vtu", "binary", True, header64=False)
    write_xml(g, f"{out}/vtk-appended-raw.vtu", "appended-raw", False)
    write_xml(g, f"{out}/vtk-appended-raw-zlib.vtu", "appended-raw", True)
    write_xml(g, f"{out}/vtk-appended-base64.vtu", "appended-base64", False, header64=False)
    write_legacy(g, f"{out}/vtk-legacy-ascii.vtk", False)
    write_legacy(g, f"{out}/vtk-legacy-binary.vtk", True)
    # A hexahedral grid, which psi-render refuses.
    img = vtk.vtkImageData()
    img.SetDimensions(3, 3, 3)
    a = vtk.vtkDoubleArray()
    a.SetName("density")
    for i in range(27):
        a.InsertNextValue(i / 26.0)
    img.GetPointData().AddArray(a)
    conv = vtk.vtkAppendFilter()
    conv.SetInputData(img)
    conv.Update()
    write_xml(conv.GetOutput(), f"{out}/vtk-hexahedra.vtu", "ascii", False)
    # Grids without cells (4 points, and none at all), which psi-render
    # refuses as such, whatever the encoding.
    for name, n in (("vtk-no-cells", 4), ("vtk-empty", 0)):
        e = vtk.vtkUnstructuredGrid()
        pts = vtk.vtkPoints()
        dens = vtk.vtkDoubleArray()
        dens.SetName("density")
        for i in range(n):
            pts.InsertNextPoint(i, 0, 0)
            dens.InsertNextValue(i)
        e.SetPoints(pts)
        e.GetPointData().AddArray(dens)
        write_xml(e, f"{out}/{name}-ascii.vtu", "ascii", False)
        write_xml(e, f"{out}/{name}-binary-zlib.vtu", "binary", True, header64=False)
        write_xml(e, f"{out}/{name}-appended-raw.vtu", "appended-raw", False)
        write_legacy(e, f"{out}/{name}.vtk", False)
    # A tetrahedron and a polyhedron (a tetrahedron given by its faces),
    # which VTK 9.7 writes with four more Cells arrays (face_connectivity,
    # face_offsets, polyhedron_to_faces, polyhedron_offsets): psi-render
    # refuses the polyhedron by its type (session 11).
    p = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    for x in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]:
        pts.InsertNextPoint(*x)
    p.SetPoints(pts)
    p.InsertNextCell(vtk.VTK_TETRA, 4, [0, 1, 2, 3])
    faces = vtk.vtkCellArray()
    for f in [(1, 2, 3), (1, 2, 4), (1, 3, 4), (2, 3, 4)]:
        faces.InsertNextCell(3, f)
    p.InsertNextCell(vtk.VTK_POLYHEDRON, 4, [1, 2, 3, 4], faces)
    dens = vtk.vtkDoubleArray()
    dens.SetName("density")
    for i in range(5):
        dens.InsertNextValue(i / 4.0)
    p.GetPointData().AddArray(dens)
    write_xml(p, f"{out}/vtk-polyhedron-ascii.vtu", "ascii", False)
    write_xml(p, f"{out}/vtk-polyhedron-binary-zlib.vtu", "binary", True)
    write_xml(p, f"{out}/vtk-polyhedron-appended-raw.vtu", "appended-raw", False)
    write_legacy(p, f"{out}/vtk-polyhedron.vtk", False)
    more_values(out)
    integer_points(out)
    far_points(out)


# vtkPoints data types and the word VTK's legacy writer gives each.
POINT_TYPES = [(vtk.VTK_CHAR, "char"), (vtk.VTK_SIGNED_CHAR, "signed_char"),
               (vtk.VTK_UNSIGNED_CHAR, "unsigned_char"), (vtk.VTK_SHORT, "short"),
               (vtk.VTK_UNSIGNED_SHORT, "unsigned_short"), (vtk.VTK_INT, "int"),
               (vtk.VTK_UNSIGNED_INT, "unsigned_int"), (vtk.VTK_LONG, "long"),
               (vtk.VTK_UNSIGNED_LONG, "unsigned_long"), (vtk.VTK_ID_TYPE, "vtkIdType"),
               (vtk.VTK_LONG_LONG, "vtktypeint64"), (vtk.VTK_UNSIGNED_LONG_LONG, "vtktypeuint64")]


def two_tetrahedra(points_type, points):
    """Tetrahedra (0, 1, 2, 3) and (1, 2, 3, 4) on five points of the given
    VTK type, with a float point scalar "density" 0, 0.25, ... 1."""
    g = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    pts.SetDataType(points_type)
    for x in points:
        pts.InsertNextPoint(*x)
    g.SetPoints(pts)
    g.InsertNextCell(vtk.VTK_TETRA, 4, [0, 1, 2, 3])
    g.InsertNextCell(vtk.VTK_TETRA, 4, [1, 2, 3, 4])
    dens = vtk.vtkFloatArray()
    dens.SetName("density")
    for i in range(5):
        dens.InsertNextValue(i / 4.0)
    g.GetPointData().AddArray(dens)
    return g


def integer_points(out):
    """Two tetrahedra with points of each integer type VTK's legacy writer
    writes with its type (`POINTS 5 unsigned_char`), as ASCII 5.1 and
    binary 4.2 files. vtkio 0.7 reads points only as float or double; VTK
    reads these (session 28, finding 104). Signed types get a negative
    coordinate."""
    for t, word in POINT_TYPES:
        signed = word in ("char", "signed_char", "short", "int", "long", "vtkIdType",
                          "vtktypeint64")
        low = -100 if signed else 0
        g = two_tetrahedra(t, [(low, 0, 0), (120, 0, 0), (0, 120, 0), (0, 0, 120), (120, 120, 120)])
        for binary in (False, True):
            w = vtk.vtkUnstructuredGridWriter()
            w.SetInputData(g)
            w.SetFileName(f"{out}/vtk-points-{word}-{'binary-4.2' if binary else 'ascii-5.1'}.vtk")
            if binary:
                w.SetFileTypeToBinary()
                w.SetFileVersion(42)
            assert w.Write() == 1


def far_points(out):
    """Two tetrahedra with double points 1e-300 and 1e300 across, as a
    binary 4.2 .vtk and a binary .vtu. VTK reads them; psi-render took the
    cells for flat (their volumes under- and overflowed) until session 29,
    and now reads them and refuses to render them by their size."""
    for scale in ("1e-300", "1e300"):
        unit = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]
        g = two_tetrahedra(vtk.VTK_DOUBLE, [[c * float(scale) for c in x] for x in unit])
        w = vtk.vtkUnstructuredGridWriter()
        w.SetInputData(g)
        w.SetFileName(f"{out}/vtk-points-{scale}-binary-4.2.vtk")
        w.SetFileTypeToBinary()
        w.SetFileVersion(42)
        assert w.Write() == 1
        write_xml(g, f"{out}/vtk-points-{scale}-binary.vtu", "binary", False)


def more_values(out):
    """Two tetrahedra whose arrays hold more values than their piece
    declares: written with a sixth point (or a third cell) and then
    declared with five points (or two cells), in nine encodings. VTK 9.7.2
    reads the values the piece wants and ignores the rest; so must
    psi-render (session 12, finding 52). vtk-more-plain.vtu is the mesh
    without the extra point or cell."""

    def grid(extra_point, extra_cell):
        pts = vtk.vtkPoints()
        pts.SetDataTypeToFloat()
        xs = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]
        if extra_point:
            xs.append((5, 5, 5))
        for x in xs:
            pts.InsertNextPoint(*x)
        g = vtk.vtkUnstructuredGrid()
        g.SetPoints(pts)
        cells = [(0, 1, 2, 3), (1, 2, 3, 4)]
        if extra_cell:
            cells.append((0, 1, 2, 4))
        for c in cells:
            g.InsertNextCell(vtk.VTK_TETRA, 4, c)
        dens, pres, qual = vtk.vtkFloatArray(), vtk.vtkFloatArray(), vtk.vtkFloatArray()
        dens.SetName("density")
        pres.SetName("pressure")
        qual.SetName("quality")
        for i in range(len(xs)):
            dens.InsertNextValue(0.1 * (i + 1))
            pres.InsertNextValue(2.0 * i)
        for i in range(len(cells)):
            qual.InsertNextValue(0.5 + i)
        g.GetPointData().AddArray(dens)
        g.GetPointData().AddArray(pres)
        g.GetCellData().AddArray(qual)
        return g

    write_xml(grid(False, False), f"{out}/vtk-more-plain.vtu", "ascii", False)
    encodings = [
        ("ascii", "ascii", False, True, False),
        ("binary", "binary", False, True, False),
        ("binary-zlib", "binary", True, False, False),
        ("binary-lz4", "binary", True, True, True),
        ("appended-raw", "appended-raw", False, False, False),
        ("appended-base64-h32", "appended-base64", False, False, False),
        ("appended-base64-h64", "appended-base64", False, True, False),
        ("appended-raw-zlib", "appended-raw", True, True, False),
        ("appended-base64-lz4", "appended-base64", True, False, True),
    ]
    for name, mode, compress, header64, lz4 in encodings:
        for what, g, declared in (
            ("points", grid(True, False), (b'NumberOfPoints="6"', b'NumberOfPoints="5"')),
            ("cells", grid(False, True), (b'NumberOfCells="3"', b'NumberOfCells="2"')),
        ):
            path = f"{out}/vtk-more-{what}-{name}.vtu"
            write_xml(g, path, mode, compress, header64, lz4)
            with open(path, "rb") as f:
                text = f.read()
            assert text.count(declared[0]) == 1, path
            with open(path, "wb") as f:
                f.write(text.replace(*declared))
    corrupt_blocks(out, grid(True, False))


def corrupt_blocks(out, grid):
    """The six-point mesh declared with five, zlib-compressed in blocks of
    8 bytes (its Points array in 9 blocks, 7.5 of them read), with one byte
    of a Points block changed: block 9, which VTK 9.7.2 never decompresses
    (it reads the file), or block 8, which holds read bytes (it refuses
    the file). Inline with 32-bit headers and appended base64 with 64-bit
    ones. Session 13: psi-render refused both, saying VTK does too."""
    import base64
    import re
    import struct

    for name, mode, header64 in (("binary", "binary", False), ("appended", "appended-base64", True)):
        plain = f"{out}/vtk-blocks-more-points-{name}.vtu"
        write_xml(grid, plain, mode, True, header64, block_size=8)
        with open(plain, "rb") as f:
            text = f.read().replace(b'NumberOfPoints="6"', b'NumberOfPoints="5"')
        with open(plain, "wb") as f:
            f.write(text)
        width, code = (8, "Q") if header64 else (4, "I")
        start = re.search(rb'<DataArray[^>]*Name="Points"[^>]*>', text)
        if mode == "binary":
            at = start.end() + len(text[start.end():]) - len(text[start.end():].lstrip())
        else:
            offset = int(re.search(rb'offset="(\d+)"', start.group(0)).group(1))
            at = text.index(b"<AppendedData encoding=\"base64\">")
            at = text.index(b"_", at) + 1 + offset
        nb = struct.unpack("<" + code, base64.b64decode(text[at:at + 12])[:width])[0]
        header_chars = (width * (3 + nb) + 2) // 3 * 4
        header = base64.b64decode(text[at:at + header_chars])
        sizes = struct.unpack(f"<{nb}{code}", header[3 * width:])
        assert nb == 9, sizes
        data_chars = (sum(sizes) + 2) // 3 * 4
        data = bytearray(base64.b64decode(text[at + header_chars:at + header_chars + data_chars]))
        for block, kind in ((8, "unread"), (7, "read")):
            bad = bytearray(data)
            bad[sum(sizes[:block]) + sizes[block] // 2] ^= 0x55
            new = text[:at + header_chars] + base64.b64encode(bytes(bad)) + text[at + header_chars + data_chars:]
            with open(f"{out}/vtk-blocks-more-points-{name}-corrupt-{kind}.vtu", "wb") as f:
                f.write(new)


def bench(path, n):
    g = delaunay_cube(n, 1)
    print(path, g.GetNumberOfPoints(), "points,", g.GetNumberOfCells(), "tetrahedra")
    write_xml(g, path, "appended-raw", True)


def time_vtk(path, size, frames=5, png=None):
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    grid = r.GetOutput()
    grid.GetPointData().SetActiveScalars("density")
    color = vtk.vtkColorTransferFunction()
    opac = vtk.vtkPiecewiseFunction()
    for s, rgb, a in [(0.0, (0, 0, 0), 0.0), (0.35, (0.1, 0.3, 1.0), 1.0), (0.6, (1.0, 0.6, 0.1), 3.0), (0.8, (1, 1, 0.9), 6.0)]:
        color.AddRGBPoint(s, *rgb)
        opac.AddPoint(s, a)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opac)
    prop.SetScalarOpacityUnitDistance(1.0)
    mapper = vtk.vtkUnstructuredGridVolumeRayCastMapper()
    mapper.SetInputData(grid)
    mapper.SetRayIntegrator(vtk.vtkUnstructuredGridPartialPreIntegration())
    mapper.SetNumberOfThreads(2)
    vol = vtk.vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(vol)
    cam = ren.GetActiveCamera()
    cam.SetPosition(2.2, 1.9, 2.6)
    cam.SetFocalPoint(0.5, 0.5, 0.5)
    cam.SetViewUp(0, 0, 1)
    cam.SetViewAngle(30)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(size, size)
    win.Render()
    times = []
    for _ in range(frames):
        cam.Azimuth(0.01)
        t = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t)
    if png:
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(win)
        grab.Update()
        w = vtk.vtkPNGWriter()
        w.SetFileName(png)
        w.SetInputConnection(grab.GetOutputPort())
        w.Write()
    print(f"VTK {vtk.vtkVersion.GetVTKVersion()} vtkUnstructuredGridVolumeRayCastMapper + PartialPreIntegration, "
          f"{grid.GetNumberOfCells()} tets, {size}x{size}, 2 threads: best {min(times):.3f} s, median {sorted(times)[len(times)//2]:.3f} s per frame")


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "small":
        small(sys.argv[2])
    elif cmd == "bench":
        bench(sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 2720)
    elif cmd == "time":
        time_vtk(sys.argv[2], int(sys.argv[3]), png=sys.argv[4] if len(sys.argv) > 4 else None)
    elif cmd == "count":
        for n in range(int(sys.argv[2]), int(sys.argv[3])):
            print(n, delaunay_cube(n, 1).GetNumberOfCells(), flush=True)
