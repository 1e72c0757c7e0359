#!/usr/bin/env python3
"""Differential test of psi-render's mesh readers against VTK's own.

For every file psi-render accepts (as `examples/mesh_json` prints it), read
the same file with VTK (`vtkXMLUnstructuredGridReader` or
`vtkUnstructuredGridReader`, in a worker process, so that a VTK crash is
counted rather than fatal) and compare the meshes: point coordinates,
tetrahedra (VTK must see only type-10 cells, with the same point indices)
and the point-data scalar, all exactly. Prints one line per accepted file:

    SAME      path
    DIFF      path  what differs
    VTKFAIL   path  VTK's first error line [how what VTK read anyway compares]
    VTKCRASH  path  the worker's exit status
    VTKSLOW   path  VTK took longer than --timeout seconds (killed)
    KEYERROR  path  VTK's first error line
    COMPRESSOR path VTK's first error line

and a count of each at the end. KEYERROR is VTK reporting only errors about
an array's `InformationKey` metadata (a malformed `L2_NORM_RANGE`, which
psi-render does not read) and reading the same mesh all the same: VTK's
reader ignores the failure (`vtkXMLReader::CreateArray`), and so does
psi-render. COMPRESSOR is VTK reporting only that it cannot create the
file's `compressor` ("Error creating vtkZLibDataCmpressor", a fuzzed name;
with InformationKey errors or without)
and reading the same mesh: in a file whose arrays are ASCII, where the
compressor is not used (psi-render refuses an unknown compressor where an
array is binary or appended; session 16). A DIFF is psi-render reading a mesh other than the one VTK
reads: a silent wrong answer, unless VTK's reading is the wrong one.
VTKFAIL is psi-render accepting what VTK refuses.

`--refused` (session 11) asks the reverse of every file psi-render refuses:
a line

    VTKREADS  path  psi-render's message

for each that VTK reads without an error as a mesh of tetrahedra (type 10
only, every index a point's) with a one-component point array of the
scalar's name, one value a point. Such a refusal is psi-render being stricter than VTK: by design
where vtkio would read the file another way (the message says so), a fault
where the message is wrong (finding 48: every polyhedral `.vtu` got
vtkio's false "Cells data arrays must contain three DataArrays"). A line

    VTKSLOW   path  psi-render's message

is a refused file VTK spent more than --timeout seconds on (and was killed).

    cargo build --release -p psi-render --example mesh_json
    pip install vtk
    python3 fuzz/vtk_differential.py --dump target/release/examples/mesh_json \\
        [--legacy] FILE_OR_DIR...

`--legacy` reads every file as legacy `.vtk` (corpus files have no
extension); otherwise names ending in `.vtk` are legacy, the rest VTK XML.
"""

import argparse
import sys

import oracle


def answer(req):
    """VTK's reading of one file."""
    before = len(WINDOW.GetOutput())  # the log keeps earlier files'
    reader = (
        vtk.vtkUnstructuredGridReader()
        if req["legacy"]
        else vtk.vtkXMLUnstructuredGridReader()
    )
    reader.SetFileName(req["path"])
    if req["legacy"]:
        # VTK's legacy reader keeps only the first SCALARS section unless
        # asked for all; psi-render reads the scalar by name, wherever it is.
        reader.ReadAllScalarsOn()
    reader.Update()
    log = WINDOW.GetOutput()[before:]
    if isinstance(log, bytes):  # the log of a file whose text is not UTF-8
        log = log.decode("utf-8", "replace")
    # VTK logs "ERROR: In FILE, line N" and the message on the next line.
    lines = log.splitlines()
    errors = [" ".join(lines[i : i + 2]) for i, l in enumerate(lines) if l.startswith("ERROR")]
    grid = reader.GetOutput()
    res = {"errors": errors[:3]}
    if grid is not None:
        pts = grid.GetPoints()
        res["points"] = (
            [c for i in range(pts.GetNumberOfPoints()) for c in pts.GetPoint(i)]
            if pts is not None
            else []
        )
        types, tets, sizes = [], [], set()
        for c in range(grid.GetNumberOfCells()):
            types.append(grid.GetCellType(c))
            ids = grid.GetCell(c).GetPointIds()
            tets.extend(ids.GetId(k) for k in range(ids.GetNumberOfIds()))
            sizes.add(ids.GetNumberOfIds())
        res["types"] = sorted(set(types))
        res["sizes"] = sorted(sizes)
        res["tets"] = tets
        arr = grid.GetPointData().GetArray(req["scalar"])
        res["scalars"] = (
            None
            if arr is None
            else [arr.GetComponent(i, 0) for i in range(arr.GetNumberOfTuples())]
        )
        res["components"] = None if arr is None else arr.GetNumberOfComponents()
    return res


def compare(ours, theirs):
    """What differs between psi-render's mesh and VTK's, or None."""
    if theirs.get("types") != [10]:
        return f"VTK cell types {theirs.get('types')}"
    for key in ("points", "tets"):
        a, b = ours[key], theirs[key]
        if len(a) != len(b):
            return f"{key}: {len(a) // (3 if key == 'points' else 4)} vs VTK's " \
                f"{len(b) // (3 if key == 'points' else 4)}"
        bad = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
        if bad:
            i = bad[0]
            return f"{key}: {len(bad)} numbers differ, first [{i}] {a[i]} vs {b[i]}"
    s = theirs.get("scalars")
    if s is None:
        return "VTK has no such point array"
    if theirs.get("components") != 1:
        return f"VTK's array has {theirs.get('components')} components"
    if len(s) != len(ours["scalars"]):
        return f"scalars: {len(ours['scalars'])} vs VTK's {len(s)}"
    bad = [i for i, (x, y) in enumerate(zip(ours["scalars"], s)) if x != y]
    if bad:
        i = bad[0]
        return f"scalars: {len(bad)} differ, first [{i}] {ours['scalars'][i]} vs {s[i]}"
    return None


def main():
    if sys.argv[1:] == ["--worker"]:
        global vtk, WINDOW
        import vtk

        WINDOW = vtk.vtkStringOutputWindow()
        vtk.vtkOutputWindow.SetInstance(WINDOW)
        oracle.serve(answer)
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dump", required=True, help="psi-render's mesh_json example")
    ap.add_argument("--legacy", action="store_true")
    ap.add_argument("--scalar", default="density")
    ap.add_argument("--refused", action="store_true", help="also ask VTK of the files psi-render refuses")
    oracle.add_timeout(ap, "VTK")
    ap.add_argument("paths", nargs="+")
    args = ap.parse_args()
    files = oracle.files(args.paths)
    counts = {"SAME": 0, "KEYERROR": 0, "COMPRESSOR": 0, "DIFF": 0, "VTKFAIL": 0, "VTKCRASH": 0, "VTKSLOW": 0}
    refused = vtk_reads = vtk_slow = 0
    reader = oracle.Worker(__file__, args.timeout)
    cmd = [args.dump, "--scalar", args.scalar] + (["--legacy"] if args.legacy else [])
    for ours in oracle.ours(cmd, files):
        path = ours["path"]
        legacy = args.legacy or path.lower().endswith(".vtk")
        if not ours["ok"]:
            refused += 1
            if args.refused:
                theirs, code = reader.ask({"path": path, "legacy": legacy, "scalar": args.scalar})
                if code == oracle.TIMEOUT:
                    vtk_slow += 1
                    print(f"VTKSLOW   {path}  {ours['error'][:300]}", flush=True)
                elif reads_a_mesh(theirs):
                    vtk_reads += 1
                    print(f"VTKREADS  {path}  {ours['error'][:300]}", flush=True)
            continue
        theirs, code = reader.ask({"path": path, "legacy": legacy, "scalar": args.scalar})
        if code == oracle.TIMEOUT:
            kind, what = "VTKSLOW", f"more than {args.timeout:g} s"
        elif theirs is None:
            kind, what = "VTKCRASH", f"exit status {code}"
        elif theirs["errors"]:
            # What VTK read despite the error, compared all the same.
            differs = compare(ours, theirs) if "points" in theirs else "no output"
            key = lambda e: "InformationKey" in e or "vtkInformation" in e
            creating = lambda e: "Error creating " in e
            metadata = all(key(e) for e in theirs["errors"])
            # (Both kinds in one file, session 20, count as COMPRESSOR.)
            compressor = all(creating(e) or key(e) for e in theirs["errors"])
            kind = "VTKFAIL"
            if metadata and not differs:
                kind = "KEYERROR"
            elif compressor and not differs:
                kind = "COMPRESSOR"
            what = theirs["errors"][0].strip()[:200] + (
                f"  [what VTK read: {differs}]" if differs else "  [what VTK read: the same]"
            )
        else:
            what = compare(ours, theirs)
            kind = "DIFF" if what else "SAME"
        oracle.tally(counts, kind, path, what)
    oracle.summary(counts, f"{len(files)} files", refused, "psi-render")
    if args.refused:
        print(
            f"{vtk_reads} of the {refused} refused files VTK reads as a mesh of tetrahedra;"
            f" on {vtk_slow} VTK took longer than {args.timeout:g} s"
        )


def reads_a_mesh(theirs):
    """VTK read, without an error, tetrahedra with the scalar, one a point."""
    return (
        theirs is not None
        and not theirs["errors"]
        and theirs.get("types") == [10]
        # (VTK reads a type-10 cell of any number of points: session 20,
        # fuzzed offsets gave 5 cells of none, another a cell of 5.)
        and theirs.get("sizes") == [4]
        and theirs.get("components") == 1
        and theirs.get("scalars") is not None
        and 3 * len(theirs["scalars"]) == len(theirs.get("points", []))
        # (VTK does not check a cell's point indices when it reads.)
        and all(0 <= i < len(theirs["scalars"]) for i in theirs.get("tets", []))
    )


if __name__ == "__main__":
    main()
