#!/usr/bin/env bash
# deal.II as a client: GridIn reads vdbmesh's .msh and .inp of the same meshes identically, with
# the boundary ids of the .msh's physical groups (tag + 1), and an ASCII .vtk; it solves a patch
# test on each (dealii_client.cpp): a smoothed interior mesh, an exterior mesh with two
# boundaries (the isosurface, id 1, and the outer sphere, id 2), an interval mesh (its two
# isosurfaces) and an adaptive mesh straight from refinement.
set -euo pipefail
VDBMESH=$1
CLIENT=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
# mesh NAME ARGS...: writes $T/NAME.msh, $T/NAME.inp and $T/NAME.vtk (ASCII: deal.II reads no
# binary legacy VTK)
mesh() {
  local name=$1
  shift
  "$VDBMESH" "$@" -write "$T/$name.msh" "$T/$name.inp" "$T/$name.vtk" ascii=1 >"$T/log.txt" 2>&1 ||
    { cat "$T/log.txt"; exit 1; }
}
mesh interior -sphere voxel=0.1 -hex -smooth
"$CLIENT" 1 "$T/interior.msh" "$T/interior.inp"
# A .vtk holds no boundary ids.
"$CLIENT" 0 "$T/interior.vtk"
mesh exterior -sphere voxel=0.1 -hex region=exterior sphere=2.5 -smooth
"$CLIENT" 1,2 "$T/exterior.msh" "$T/exterior.inp"
mesh interval -sphere voxel=0.1 -hex region=interval iso=-0.15 iso2=0.15 -smooth
"$CLIENT" 1,2 "$T/interval.msh" "$T/interval.inp"
mesh adaptive -torus -hex level=1 err=roi roi=box:0,0,-1,2,2,1
grep -q "refined 1 pass" "$T/log.txt" || { echo "the adaptive mesh was not refined:"; cat "$T/log.txt"; exit 1; }
"$CLIENT" 1 "$T/adaptive.msh" "$T/adaptive.inp"
