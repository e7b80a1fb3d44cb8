#!/usr/bin/env bash
# Quality after smoothing, one line per shape: the README's quality table (Verdict convention).
# Usage: scripts/quality_table.sh [path/to/vdbmesh]   (default build/cmd/vdbmesh)
# Shapes: the reference surfaces of tests/data/surfaces, analytic shapes (uniform and
# adaptive), the gmsh-doc CAD part and the volpack MRI scan where those files exist.
set -u
here="$(cd "$(dirname "$0")/.." && pwd)"
tool="${1:-$here/build/cmd/vdbmesh}"
surfaces="$here/tests/data/surfaces"
test_data="$(dirname "$(dirname "$tool")")/test_data" # what the tests unpack into the build tree
cad="${CAD_STL:-$test_data/component8.stl}"
mri=/usr/share/doc/libvolpack1-dev/examples/brainsmall.den
# Without the package installed, the tests' copy.
[ -f "$mri" ] || mri="$(find "$test_data" -name brainsmall.den 2>/dev/null | head -1)"
printf '%-16s %9s %8s %8s %9s %7s %8s %9s %9s %9s\n' shape hexes minSJ meanSJ maxCond '>0.5' inverted seconds meanDist maxDist
row() {
    local name="$1"; shift
    local out start end
    start=$(date +%s.%N)
    out=$("$tool" "$@" -smooth -quality convention=verdict 2>&1) || { echo "$name: failed: $(echo "$out" | tail -1)"; return; }
    end=$(date +%s.%N)
    echo "$out" | awk -v name="$name" -v secs="$(echo "$end - $start" | bc)" '
        /^quality \(hex/ { gsub(",", ""); hexes = $3 }
        /^scaled_jacobian/ { mean = $3; worst = $4 }
        /^condition/ { cond = $4 }
        /^inverted:/ { inv = $2; above = $10 }
        /^boundary distance/ { gsub(",", ""); dmean = $8; dmax = $10 }
        END { printf "%-16s %9s %8.3f %8.3f %9.2f %7s %8s %9.1f %9.4f %9.3f\n", name, hexes, worst, mean, cond, above, inv, secs, dmean, dmax }'
}
for s in bone bunny kitten; do
    [ -f "$surfaces/$s.obj" ] && row "$s" -read "$surfaces/$s.obj" dim=48 -hex
done
row sphere -sphere voxel=0.05 -hex level=0
row torus -torus voxel=0.05 -hex level=0
row bubble -bubble voxel=0.05 -hex level=0
row box -box voxel=0.05 -hex level=0
# Adaptive meshes (template transitions): a region of interest on the sphere (its feature error
# stays under eps=0.4 once every boundary vertex reaches the surface, so it refines nowhere), and
# the torus's feature error at eps=0.2.
row sphere-roi -sphere voxel=0.012 -hex err=roi roi=sphere:0.7,0,0,0.5
row torus-feature -torus voxel=0.012 -hex err=feature eps=0.2
[ -f "$cad" ] && row cad-component8 -read "$cad" dim=64 -hex
[ -f "$mri" ] && row mri-level1 -read "$mri" dims=128,128,84 offset=62 type=uint8 iso=60 -hex level=1
# The scan at the level the topology test picks (level 0: level 1 would change it), as a user
# running `-hex -smooth` gets it.
[ -f "$mri" ] && row mri-auto -read "$mri" dims=128,128,84 offset=62 type=uint8 iso=60 -hex
# The scan adaptive: level 2 refined where its feature error exceeds 0.3 voxel.
[ -f "$mri" ] && row mri-adaptive -read "$mri" dims=128,128,84 offset=62 type=uint8 iso=60 -hex level=2 err=feature eps=0.3
exit 0
