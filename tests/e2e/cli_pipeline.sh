#!/usr/bin/env bash
# Whole pipelines through the vdbmesh binary: samples to hex meshes with quality, reading a
# level set piped from vdb_tool, loops writing one file per value, config files written by
# -write FILE.txt and replayed by -config. Usage: cli_pipeline.sh VDBMESH SOURCE_DIR
set -euo pipefail
VDBMESH=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

fail() { echo "FAIL: $*"; exit 1; }

# Hex mesh with quality: the table goes to stdout, the metrics into the .vtu.
"$VDBMESH" -sphere voxel=0.1 -hex level=0 -quality -write "$T/out.vtu" >"$T/quality.txt" \
    || fail "sphere -hex -quality -write out.vtu exited $?"
[ -s "$T/out.vtu" ] || fail "out.vtu missing or empty"
grep -q "VTKFile" "$T/out.vtu" || fail "out.vtu is not a VTK XML file"
grep -q "scaled_jacobian" "$T/out.vtu" || fail "out.vtu lacks the scaled_jacobian array from -quality"
[ -s "$T/quality.txt" ] || fail "-quality printed nothing"
# The element it names as the worst is the .vtu cell of the smallest scaled_jacobian, at the centre it gives.
worst=$(sed -n 's/^worst scaled Jacobian: hex \([0-9]*\) .* at (\(.*\))$/\1 \2/p' "$T/quality.txt")
[ -n "$worst" ] || fail "-quality did not name its worst element: $(cat "$T/quality.txt")"
if /usr/bin/python3 -c "import vtk" 2>/dev/null; then
    /usr/bin/python3 - "$T/out.vtu" $worst <<'PY' || fail "-quality's worst element ($worst) is not the .vtu's"
import sys, vtk
r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update(); g = r.GetOutput()
a = g.GetCellData().GetArray("scaled_jacobian")
values = [a.GetValue(i) for i in range(a.GetNumberOfTuples())]
cell = min(range(len(values)), key=lambda i: (values[i], i))
named = int(sys.argv[2])
centre = [float(x.strip(",")) for x in sys.argv[3:6]]
c = g.GetCell(named)
mean = [sum(g.GetPoint(c.GetPointId(k))[d] for k in range(8)) / 8 for d in range(3)]
ok = values[named] == values[cell] and all(abs(m - x) < 1e-3 for m, x in zip(mean, centre))
print("worst element", named, "vtu argmin", cell, "centre", centre, "cell mean", mean)
sys.exit(0 if ok else 1)
PY
fi

# -quality hist=q.png: the histograms as a PNG picture; VTK's PNG reader (a real client) reads
# it as a 1440 x 960 RGB image whose bar colour covers some of it. Another extension is refused.
"$VDBMESH" -sphere voxel=0.1 -hex level=0 -quality hist="$T/q.png" >/dev/null || fail "-quality hist=q.png exited $?"
[ -s "$T/q.png" ] || fail "-quality hist=q.png wrote nothing"
if /usr/bin/python3 -c "import vtk" 2>/dev/null; then
    /usr/bin/python3 - "$T/q.png" <<'PY' || fail "VTK does not read the histogram PNG as expected"
import sys, vtk
from vtk.util.numpy_support import vtk_to_numpy
r = vtk.vtkPNGReader(); r.SetFileName(sys.argv[1]); r.Update(); img = r.GetOutput()
dims = img.GetDimensions()
pixels = vtk_to_numpy(img.GetPointData().GetScalars())
bar = ((pixels[:, 0] == 0x3b) & (pixels[:, 1] == 0x6e) & (pixels[:, 2] == 0xa5)).sum()
print("png", dims, "components", pixels.shape, "bar pixels", bar)
sys.exit(0 if dims[:2] == (1440, 960) and pixels.shape[1] == 3 and bar > 10000 else 1)
PY
fi
if "$VDBMESH" -sphere voxel=0.1 -hex level=0 -quality hist="$T/q.gif" >"$T/gif.txt" 2>&1; then
    fail "-quality hist=q.gif should be refused"
fi
grep -q "\.svg or \.png" "$T/gif.txt" || fail "hist=q.gif: no clear error: $(cat "$T/gif.txt")"
[ ! -e "$T/q.gif" ] || fail "hist=q.gif left a file"

# -quality also says how far the boundary is from the isosurface it was meshed from: within
# 0.05 voxel on average (issue 5's bound), no vertex beyond a voxel. checkDistance FILE WHAT.
checkDistance() {
    local dist mean beyond count
    dist=$(sed -n 's/^boundary distance to its surface (voxels): mean \([0-9.e+-]*\), max .*, \([0-9]*\) of \([0-9]*\) vertices farther than 1$/\1 \2 \3/p' "$1")
    [ -n "$dist" ] || fail "$2: -quality did not report the boundary's distance: $(cat "$1")"
    read -r mean beyond count <<<"$dist"
    awk -v m="$mean" 'BEGIN { exit !(m < 0.05) }' || fail "$2: boundary mean distance $mean voxel, expected under 0.05"
    [ "$beyond" = 0 ] && [ "$count" -gt 1000 ] || fail "$2: boundary distance: $beyond of $count vertices beyond a voxel"
}
# The contoured sphere: every boundary vertex was projected onto it.
checkDistance "$T/quality.txt" "contoured sphere"
# The other domains: the exterior's isosurface and outer sphere as contoured, the interval's
# two isosurfaces (3 voxels apart) after smoothing.
"$VDBMESH" -sphere voxel=0.1 -hex level=0 region=exterior -quality >"$T/exterior.txt" || fail "exterior -quality exited $?"
checkDistance "$T/exterior.txt" "exterior"
"$VDBMESH" -sphere voxel=0.1 -hex level=0 region=interval iso=-0.15 iso2=0.15 -smooth -quality >"$T/interval.txt" ||
    fail "interval -smooth -quality exited $?"
checkDistance "$T/interval.txt" "smoothed interval"

# The default level=auto picks a level for every region and says which.
for region in "region=exterior" "region=interval iso=-0.04 iso2=0.04"; do
    "$VDBMESH" -sphere -hex $region -write "$T/region.vtu" 2>"$T/auto.txt" || fail "-hex $region (level=auto) exited $?: $(cat "$T/auto.txt")"
    grep -q "level=auto: level [0-9]" "$T/auto.txt" || fail "-hex $region did not report its level: $(cat "$T/auto.txt")"
    [ -s "$T/region.vtu" ] || fail "-hex $region wrote no mesh"
done

# A level set streamed from vdb_tool (vdb_tool writes a VDB to standard output as stdout.vdb).
if command -v vdb_tool >/dev/null; then
    vdb_tool -sphere voxel=0.1 radius=1 -write stdout.vdb 2>/dev/null \
        | "$VDBMESH" -read stdin.vdb -quad -write "$T/s.obj" || fail "vdb_tool | vdbmesh -read stdin.vdb failed"
    [ -s "$T/s.obj" ] || fail "s.obj missing"
    # All faces are quads: 4 vertex references per 'f' line.
    awk '$1 == "f" && NF != 5 { bad = 1 } $1 == "f" { n++ } END { exit !(n > 0 && !bad) }' "$T/s.obj" \
        || fail "s.obj has no faces or a face that is not a quad"
    # Two grids of one name (vdb_tool names every sphere "sphere"): chosen by index, and the
    # default read says which it took and how to take the other.
    vdb_tool -sphere voxel=0.05 radius=1 -sphere voxel=0.05 radius=0.5 center=2,0,0 \
        -write "$T/two.vdb" >/dev/null 2>&1 || fail "vdb_tool could not write two spheres"
    meanx() { awk '$1 == "v" { s += $2; n++ } END { if (n) printf "%.1f", s / n }' "$1"; }
    for g in 0 1; do
        "$VDBMESH" -read "$T/two.vdb" grid=$g -quad -write "$T/g$g.obj" 2>"$T/g.txt" \
            || fail "-read two.vdb grid=$g exited $?: $(cat "$T/g.txt")"
    done
    xs="$(meanx "$T/g0.obj") $(meanx "$T/g1.obj")"
    [ "$xs" = "2.0 0.0" ] || [ "$xs" = "0.0 2.0" ] || fail "grid=0 and grid=1 are not the two spheres (centres at x = $xs)"
    "$VDBMESH" -read "$T/two.vdb" -quad -write "$T/g.obj" 2>"$T/g.txt" || fail "-read two.vdb exited $?"
    grep -q "holds 2 float grids; read \[0\] 'sphere' (choose with grid=NAME or grid=INDEX" "$T/g.txt" \
        || fail "no note on the grid read from two.vdb: $(cat "$T/g.txt")"
else
    echo "note: vdb_tool not found, pipe test skipped"
fi

# Loops: one file per radius, named by substitution.
"$VDBMESH" -for r=1,3 -sphere voxel=0.1 radius={\$r} -quad level=0 -write "$T/sphere_{\$r}.obj" -end
[ -s "$T/sphere_1.obj" ] && [ -s "$T/sphere_2.obj" ] || fail "-for loop outputs missing"
[ ! -e "$T/sphere_3.obj" ] || fail "-for end value must be excluded"
n1=$(grep -c '^v ' "$T/sphere_1.obj"); n2=$(grep -c '^v ' "$T/sphere_2.obj")
[ "$n2" -gt "$n1" ] || fail "the radius-2 sphere should have more vertices ($n2) than radius 1 ($n1)"

# -write FILE.txt stores the pipeline; -config replays it to the same output.
"$VDBMESH" -torus voxel=0.08 -quad -write "$T/torus.obj" "$T/pipeline.txt"
grep -q '^-torus voxel=0.08' "$T/pipeline.txt" || fail "pipeline.txt lacks the -torus action"
grep -q 'pipeline.txt' "$T/pipeline.txt" && fail "pipeline.txt must not rewrite itself"
mv "$T/torus.obj" "$T/torus_first.obj"
"$VDBMESH" -config "$T/pipeline.txt" || fail "-config pipeline.txt failed"
cmp -s "$T/torus.obj" "$T/torus_first.obj" || fail "replaying pipeline.txt gave a different torus.obj"

# -print lists the stack; -verbose times every action on stderr.
"$VDBMESH" -verbose -sphere voxel=0.1 -box voxel=0.1 -hex vdb=0 -print >"$T/print.txt" 2>"$T/verbose.txt"
grep -q "vdb=1" "$T/print.txt" || fail "-print does not list two volumes"
grep -q "geo=0" "$T/print.txt" || fail "-print does not list the mesh"
grep -q "^vdbmesh: -hex .*: [0-9.]* s$" "$T/verbose.txt" || fail "-verbose printed no time for -hex"
grep -Eq "^vdbmesh: -hex: stage times: (starting level [0-9.]* s, )?material points [0-9.]* s, .*cell vertices \(QEF\) [0-9.]* s, .*hexes [0-9.]* s" "$T/verbose.txt" || fail "-verbose printed no per-stage times for -hex"
grep -Eq "^vdbmesh: peak resident memory [0-9]+\.[0-9]{2} GiB$" "$T/verbose.txt" || fail "-verbose printed no peak memory"
# ... and the smoother's phases, the buffer layer first.
"$VDBMESH" -verbose -sphere voxel=0.2 -hex level=0 -smooth 2>"$T/smooth.txt" >/dev/null
grep -Eq "^vdbmesh: -smooth: stage times: buffer layer [0-9.]* s, .*untangle [0-9.]* s, .*shape [0-9.]* s, worst-first [0-9.]* s, .* \([0-9]+ optimization passes\)$" "$T/smooth.txt" ||
    fail "-verbose printed no per-phase times for -smooth: $(grep 'stage times' "$T/smooth.txt")"

# An isovalue within a voxel of a level set's narrow-band edge (a 3-voxel band: values stop at
# +-0.3 at voxel 0.1) is warned about, once, without -verbose; one inside the band is not.
"$VDBMESH" -sphere voxel=0.1 -hex region=interval iso=-0.25 iso2=0.1 2>"$T/band.txt" >/dev/null
[ "$(grep -c "WARNING: iso=-0.25 lies within a voxel of the level set's narrow-band edge" "$T/band.txt")" = 1 ] ||
    fail "no single band-edge warning for iso=-0.25: $(cat "$T/band.txt")"
"$VDBMESH" -sphere voxel=0.1 -quad iso=0.15 2>"$T/band.txt" >/dev/null
grep -q WARNING "$T/band.txt" && fail "a band-edge warning for iso=0.15: $(cat "$T/band.txt")"

echo "cli_pipeline: all checks passed"
