#!/usr/bin/env bash
# Real clients on real vdbmesh output: a smoothed hex mesh of a sphere level set made by
# vdb_tool, and an exterior mesh around it, are read by Gmsh (all Jacobians positive); the first is
# solved on by CalculiX (patch test), and so is an adaptive mesh straight from refinement.
set -euo pipefail
VDBMESH=$1
SRC=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
PY=/usr/bin/python3
vdb_tool -sphere r=1 voxel=0.1 -write "$T/sphere.vdb" >/dev/null
"$VDBMESH" -read "$T/sphere.vdb" -hex -smooth -quality -write "$T/mesh.inp" "$T/mesh.msh" "$T/mesh.vtk" >"$T/log.txt" 2>&1 \
  || { cat "$T/log.txt"; exit 1; }
# CalculiX reads real fields of at most 20 characters.
long=$(awk '/^\*NODE/{f=1;next} /^\*/{f=0} f' "$T/mesh.inp" | tr ',' '\n' | awk '{gsub(/ /,"")} length($0)>20' | head -1)
[ -z "$long" ] || { echo "mesh.inp has a field wider than 20 characters: $long"; exit 1; }
# The air around it too: an exterior mesh up to the default outer sphere, smoothed.
"$VDBMESH" -read "$T/sphere.vdb" -hex region=exterior -smooth -write "$T/exterior.msh" >"$T/log.txt" 2>&1 \
  || { cat "$T/log.txt"; exit 1; }
source "$SRC/tests/e2e/lib/gmsh_reads.sh"
for f in mesh.msh mesh.vtk exterior.msh; do gmsh_reads "$T" "$f"; done
"$PY" "$SRC/tests/e2e/patch_test.py" "$T"
# An adaptive mesh as refinement leaves it (no smoothing): its transition templates solve too.
mkdir -p "$T/adaptive"
"$VDBMESH" -read "$T/sphere.vdb" -hex level=1 err=roi roi=sphere:0.7,0,0,0.5 -write "$T/adaptive/mesh.inp" \
  >"$T/log.txt" 2>&1 || { cat "$T/log.txt"; exit 1; }
grep -q "refined 1 pass" "$T/log.txt" || { echo "the adaptive mesh was not refined:"; cat "$T/log.txt"; exit 1; }
"$PY" "$SRC/tests/e2e/patch_test.py" "$T/adaptive"
# Two refinement passes where the second reaches the first's transitions (their parents are
# refined whole in a rerun): Gmsh reads it with positive Jacobians and CalculiX solves on it.
vdb_tool -sphere r=1 voxel=0.05 -write "$T/fine.vdb" >/dev/null
mkdir -p "$T/twopass"
"$VDBMESH" -read "$T/fine.vdb" -hex level=3 err=roi roi=sphere:0.7,0,0,0.5 depth=2 \
  -write "$T/twopass/mesh.inp" "$T/twopass/mesh.msh" >"$T/log.txt" 2>&1 || { cat "$T/log.txt"; exit 1; }
grep -q "refined 2 pass(es).*run again" "$T/log.txt" || { echo "no rerun in two passes:"; cat "$T/log.txt"; exit 1; }
gmsh_reads "$T/twopass" mesh.msh
"$PY" "$SRC/tests/e2e/patch_test.py" "$T/twopass"
