#!/usr/bin/env bash
# A level set made by OpenVDB's vdb_tool, streamed into vdbmesh through a pipe: vdb_tool
# writes the grid to standard output (stdout.vdb), vdbmesh reads standard input (stdin.vdb).
# The cube keeps its sharp edges and corners in both the quad surface and the hex mesh.
# Usage: pipe_from_vdb_tool.sh VDBMESH OUTDIR
set -euo pipefail
VDBMESH=${1:?usage: $0 VDBMESH OUTDIR}
OUT=${2:?usage: $0 VDBMESH OUTDIR}
mkdir -p "$OUT"
command -v vdb_tool >/dev/null || { echo "$0: vdb_tool not found (apt-get install libopenvdb-tools)" >&2; exit 2; }

# A unit cube (6 faces) at voxel size 0.05: 20 voxels along each edge.
vdb_tool -platonic faces=6 scale=1 voxel=0.05 -write stdout.vdb 2>/dev/null \
    | "$VDBMESH" -read stdin.vdb -quad -hex -quality -write "$OUT/cube_hex.vtu" "$OUT/cube_hex.msh" \
                 -write geo=1 "$OUT/cube_surface.obj"
echo "wrote $OUT/cube_hex.vtu $OUT/cube_hex.msh $OUT/cube_surface.obj"
