#!/usr/bin/env bash
# A closed triangle mesh (samples/lblock.obj, an L-shaped block) to a hex mesh: vdbmesh turns
# it into a narrow-band level set (voxel=0.05, so 16 voxels through the 0.8 thickness), then
# fills the interior with hexes whose boundary follows the block's sharp edges.
# Usage: mesh_to_hex.sh VDBMESH OUTDIR
set -euo pipefail
VDBMESH=${1:?usage: $0 VDBMESH OUTDIR}
OUT=${2:?usage: $0 VDBMESH OUTDIR}
HERE=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$OUT"

"$VDBMESH" -read "$HERE/lblock.obj" voxel=0.05 -hex level=0 -quality \
           -write "$OUT/lblock_hex.vtu" "$OUT/lblock_hex.msh" "$OUT/lblock_hex.inp"
echo "wrote $OUT/lblock_hex.vtu $OUT/lblock_hex.msh $OUT/lblock_hex.inp"
