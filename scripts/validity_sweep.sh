#!/usr/bin/env bash
# Adaptive meshes over shapes, levels, criteria and regions, without smoothing: prints every
# case with an inverted element (our -quality, worst-corner convention) and a count at the end.
# Usage: scripts/validity_sweep.sh [path/to/vdbmesh]   (default build/cmd/vdbmesh)
# Inputs: the reference surfaces of tests/data/surfaces, analytic shapes, and the gmsh-doc CAD
# part and volpack MRI scan where the tests have unpacked them into the build tree.
set -u
here="$(cd "$(dirname "$0")/.." && pwd)"
tool="${1:-$here/build/cmd/vdbmesh}"
surfaces="$here/tests/data/surfaces"
test_data="$(dirname "$(dirname "$tool")")/test_data"
cad="$test_data/component8.stl"
mri=/usr/share/doc/libvolpack1-dev/examples/brainsmall.den
[ -f "$mri" ] || mri="$(find "$test_data" -name brainsmall.den 2>/dev/null | head -1)"
total=0
bad=0
check() {
    local out rc inverted
    out=$("$tool" "$@" -quality 2>&1)
    rc=$?
    inverted=$(echo "$out" | awk '/^inverted:/ { print $2 }')
    total=$((total + 1))
    if [ "$rc" != 0 ] || [ "$inverted" != 0 ]; then
        bad=$((bad + 1))
        echo "inverted ${inverted:-?} (exit $rc): $*"
    fi
}
inputs=("-read $surfaces/bunny.obj dim=80" "-read $surfaces/kitten.obj dim=80"
        "-read $surfaces/bone.obj dim=80" "-torus voxel=0.02" "-box voxel=0.02" "-bubble voxel=0.03")
[ -f "$cad" ] && inputs+=("-read $cad dim=80")
scan=""
[ -n "$mri" ] && scan="-read $mri dims=128,128,84 offset=62 type=uint8 iso=60" && inputs+=("$scan")
for input in "${inputs[@]}"; do
    for kind in quad hex; do
        for level in 1 2 3; do
            check $input -$kind level=$level err=feature eps=0.1 depth=3
            check $input -$kind level=$level err=feature eps=0.3 depth=2
        done
    done
done
for level in 1 2 3; do
    check -read "$surfaces/bunny.obj" dim=64 -hex level=$level region=exterior err=feature eps=0.2 depth=2
    check -read "$surfaces/kitten.obj" dim=64 -quad level=$level err=feature eps=0.1 depth=3 -smooth
    [ -f "$cad" ] && check -read "$cad" dim=64 -hex level=$level region=interval iso=-1 iso2=1 err=feature eps=0.2 depth=2
    if [ -n "$scan" ]; then
        check $scan -hex level=$level region=exterior err=feature eps=0.2 depth=2
        check $scan -hex level=$level region=interval iso2=110 err=feature eps=0.2 depth=2
        check $scan -hex level=$level err=roi roi=sphere:70,60,40,25 depth=3
        check $scan -quad level=$level err=roi roi=sphere:70,60,40,25 depth=3
        check $scan -quad level=$level err=feature eps=0.2 depth=2 -smooth
    fi
done
if [ -n "$mri" ]; then
    for iso in 40 100 150; do
        for kind in quad hex; do
            check -read "$mri" dims=128,128,84 offset=62 type=uint8 iso=$iso -$kind level=2 err=feature eps=0.2 depth=2
        done
    done
fi
echo "$bad of $total meshes with an inverted element"
[ "$bad" = 0 ]
