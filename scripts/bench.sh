#!/usr/bin/env bash
# Benchmarks (not part of the tests): install, build, then time contouring against OpenVDB's
# tools::volumeToMesh on the same grids in the same process (level-set spheres and a level set
# made from the bunny mesh by meshToLevelSet), with 1 and all threads, print the per-stage times
# and peak memory of the largest runs, smoothing with 1 and all threads, the 1 M-hex pipeline and
# the paper's Fig. 17 table.
#   bash scripts/bench.sh          # radii 100 and 200, the bunny, r=1000 quad surface, Fig. 17 table
#   bash scripts/bench.sh quick    # radii 100 and 200 and the bunny only
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --build build --target bench_contour profile_contour fig17_table vdbmesh_cli -j"$(nproc)"
echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo), $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)"
build/tests/perf/bench_contour 100 200 tests/data/surfaces/bunny.obj@400
[ "${1:-}" = quick ] && exit 0
echo
# Each method once in a fresh process where it runs first (the first method of a process pays for
# growing the heap), so the two cold runs compare; then alternating warm runs in one process.
echo "== quad surface of a radius-1000 sphere (2000^3 bounding box): cold, ours then volumeToMesh first =="
build/tests/perf/profile_contour quad 0 1000 1 "$(nproc)" ours
build/tests/perf/profile_contour quad 0 1000 1 "$(nproc)" volumeToMesh | sed -n 1p
echo "== the same, warm: 4 runs in one process, the first method alternating =="
build/tests/perf/profile_contour quad 0 1000 4 "$(nproc)" | sed -n 1,6p
echo
echo "== interior hexes of a radius-400 sphere at level 1 =="
build/tests/perf/profile_contour hex 1 400 1
echo
# The sphere's feature error stays under eps once its boundary vertices reach the surface, so the
# adaptive runs refine a region of interest (a sphere of radius 0.6 around (0.7, 0, 0)).
echo "== adaptive interior hexes of a radius-1000 sphere (level=auto, err=roi, written as .vtu) =="
out=$(mktemp -d)
build/cmd/vdbmesh -verbose -sphere voxel=0.001 radius=1 -hex err=roi roi=sphere:0.7,0,0,0.6 -write "$out/r1000.vtu"
rm -rf "$out"
echo
echo "== smoothing an adaptive sphere (voxel 0.006, region refined: 331,134 hexes before the buffer layer), 1 thread, then all =="
for cpus in 0 "0-$(( $(nproc) - 1 ))"; do
    taskset -c "$cpus" build/cmd/vdbmesh -verbose -sphere voxel=0.006 -hex err=roi roi=sphere:0.7,0,0,0.6 -smooth 2>&1 |
        grep -E 'smooth: (inverted|[0-9.]+ s)' | sed "s/^/cpus $cpus: /"
done
echo
# Issue 6's pipeline target: 1 M smoothed hexes in under 20 s (contour, refine, buffer layer,
# smooth, measure), the wall time of the whole command.
# The default smoothing (zone=10) is the run the target is measured on: without the worst zone
# (zone=0) the mesh stays under the quality target (worst scaled Jacobian about 0.55 < 0.6).
for zone in 10 0; do
    echo "== the whole pipeline to 1.1 M smoothed hexes (ROI sphere, voxel 0.002), all threads, -smooth zone=$zone =="
    start=$(date +%s.%N)
    build/cmd/vdbmesh -verbose -sphere voxel=0.002 -hex err=roi roi=sphere:0.7,0,0,0.6 -smooth zone=$zone \
        -quality convention=verdict 2>&1 |
        grep -E 'smooth: (stage times|[0-9.]+ s)|^quality|^scaled_jacobian|peak'
    echo "wall: $(echo "$(date +%s.%N) - $start" | bc) s"
    echo
done
echo "== Fig. 17 table =="
build/tests/perf/fig17_table
