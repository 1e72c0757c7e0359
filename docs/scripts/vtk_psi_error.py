"""Measure VTK's partial pre-integration Psi against high-precision values.

    pip install vtk
    python3 docs/scripts/vtk_psi_error.py tests/data/psi-reference.csv tests/data/psi-sweep.csv

Prints the max |Psi_VTK - Psi| over the given reference files, where it lies,
and probes inputs that VTK does not define (negative, huge). VTK's Psi takes
the *front* optical depth first: vtkUnstructuredGridPartialPreIntegration::Psi(taufD, taubD).
Huge inputs are probed in a subprocess because they may crash it.
"""
import subprocess, sys

from vtkmodules.vtkRenderingVolume import vtkUnstructuredGridPartialPreIntegration as P

def main(files):
    P.BuildPsiTable()
    worst = (0.0, None)
    n = 0
    skipped = 0
    for f in files:
        for line in open(f).read().splitlines()[1:]:
            a, b, psi = map(float, line.split(","))
            if max(a, b) >= 1e7:       # VTK reads outside its table there (see the probe below)
                skipped += 1
                continue
            got = P.Psi(b, a)          # front first
            err = abs(got - psi)
            n += 1
            if err > worst[0]:
                worst = (err, (a, b, got, psi))
    print(f"VTK {P.__name__}: max |Psi_VTK - Psi| = {worst[0]:.3e} over {n} points; "
          f"worst at tau_b D = {worst[1][0]:.6g}, tau_f D = {worst[1][1]:.6g} (VTK {worst[1][2]:.6g}, exact {worst[1][3]:.6g}); "
          f"{skipped} points with tau D >= 1e7 skipped")
    for front, back in [(0.0, -10.0), (-10.0, 0.0), (0.0, 1e6), (0.0, 3e7), (3e7, 0.0), (0.0, 1e9)]:
        code = ("from vtkmodules.vtkRenderingVolume import vtkUnstructuredGridPartialPreIntegration as P;"
                f"P.BuildPsiTable(); print(P.Psi({front!r}, {back!r}))")
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        print(f"VTK Psi(tau_b D = {back:g}, tau_f D = {front:g}): exit {r.returncode}, output {r.stdout.strip() or '-'}")

if __name__ == "__main__":
    main(sys.argv[1:])
