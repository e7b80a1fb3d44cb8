#!/usr/bin/env bash
# A smoothed hex mesh of a real MRI scan (Debian's brainsmall.den, libvolpack1-dev), whose thin
# noisy structures fold hexes between Verdict's 9 points: vdbmesh's whole-element bound reports
# none left, Gmsh, which bounds each hex's Jacobian over the whole element, finds every one
# positive, and CalculiX solves a patch test on it; VTK reads its histogram PNG.
set -euo pipefail
VDBMESH=$1
SRC=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
PY=/usr/bin/python3
source "$SRC/tests/e2e/lib/gmsh_reads.sh"
(cd "$T" && apt-get download libvolpack1-dev >/dev/null 2>&1 && dpkg-deb -x libvolpack1-dev_*.deb pkg) \
  || { echo "could not fetch libvolpack1-dev with apt-get download (needs the package archive)"; exit 1; }
SCAN=$(find "$T/pkg" -name 'brainsmall.den*' | head -1)
case "$SCAN" in *.gz) gzip -dk "$SCAN"; SCAN=${SCAN%.gz} ;; esac
"$VDBMESH" -read "$SCAN" dims=128,128,84 offset=62 type=uint8 iso=60 -hex level=1 -smooth \
  -quality convention=verdict hist="$T/mri.png" -write "$T/mri.msh" "$T/mesh.inp" >"$T/log.txt" 2>&1 ||
  { cat "$T/log.txt"; exit 1; }
grep -q "^inverted: 0 " "$T/log.txt" || { echo "inverted hexes:"; cat "$T/log.txt"; exit 1; }
grep -q "^folded inside .*: 0$" "$T/log.txt" || { echo "hexes fold inside:"; cat "$T/log.txt"; exit 1; }
gmsh_reads "$T" mri.msh
# Its quality histograms as a PNG, read by VTK's PNG reader: 1440 x 960 RGB with the bars drawn.
"$PY" - "$T/mri.png" <<'PY' || { echo "VTK does not read the scan's histogram PNG"; exit 1; }
import sys, vtk
from vtk.util.numpy_support import vtk_to_numpy
r = vtk.vtkPNGReader(); r.SetFileName(sys.argv[1]); r.Update(); img = r.GetOutput()
p = vtk_to_numpy(img.GetPointData().GetScalars())
bar = ((p[:, 0] == 0x3b) & (p[:, 1] == 0x6e) & (p[:, 2] == 0xa5)).sum()
print("mri.png", img.GetDimensions(), p.shape, "bar pixels", bar)
sys.exit(0 if img.GetDimensions()[:2] == (1440, 960) and p.shape[1] == 3 and bar > 10000 else 1)
PY
"$PY" "$SRC/tests/e2e/patch_test.py" "$T"
