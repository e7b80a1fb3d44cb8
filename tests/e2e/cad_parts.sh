#!/usr/bin/env bash
# CAD parts the project was not tuned on: STL files of Open CASCADE's example data (Debian's
# occt-misc, fetched with apt-get download). The closed ones are meshed, smoothed and checked
# against the CAD target (0 inverted, 0 folded inside, worst scaled Jacobian >= 0.3, Verdict),
# read by Gmsh with positive Jacobians, and one is solved on by CalculiX (patch test); an open
# one is refused with a one-line error that names the file, and no output file is left; closed
# by the repair that error suggests, it meets the target too, as does another read with close=.
set -euo pipefail
VDBMESH=$1
SRC=$2
PY=/usr/bin/python3
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
# The package is kept beside the other downloaded test data (tests/support/DebianData.cpp).
data="$(cd "$(dirname "$VDBMESH")/.." && pwd)/test_data/occt-misc"
stl="$data/usr/share/opencascade/data/stl"
if [ ! -d "$stl" ]; then
  mkdir -p "$data"
  (cd "$data" && flock "$data/.lock" sh -c 'ls occt-misc_*.deb >/dev/null 2>&1 || apt-get download occt-misc; dpkg-deb -x occt-misc_*.deb .') \
    >"$T/fetch.txt" 2>&1 || { echo "could not fetch occt-misc:"; cat "$T/fetch.txt"; exit 1; }
fi
source "$SRC/tests/e2e/lib/gmsh_reads.sh"
# check_cad_target PART: $T/PART/log.txt reports 0 inverted, 0 folded, worst scaled Jacobian >= 0.3.
check_cad_target() {
  local log="$T/$1/log.txt" worst inverted folded
  worst=$(awk '/^scaled_jacobian/ {print $4}' "$log")
  inverted=$(awk '/^inverted:/ {print $2}' "$log")
  folded=$(awk '/^folded inside/ {print $NF}' "$log")
  echo "$1: worst scaled Jacobian $worst, $inverted inverted, $folded folded inside"
  [ "$inverted" = 0 ] && [ "$folded" = 0 ] || { echo "$1: inverted or folded hexes"; cat "$log"; exit 1; }
  "$PY" -c "import sys; sys.exit(0 if float('$worst') >= 0.3 else 1)" \
    || { echo "$1: worst scaled Jacobian $worst under the CAD target 0.3"; exit 1; }
}
for part in propeller sh1 sh2; do
  mkdir -p "$T/$part"
  "$VDBMESH" -read "$stl/$part.stl" dim=48 -hex -smooth -quality convention=verdict \
    -write "$T/$part/mesh.inp" "$T/$part/mesh.msh" >"$T/$part/log.txt" 2>&1 || { cat "$T/$part/log.txt"; exit 1; }
  check_cad_target "$part"
  gmsh_reads "$T/$part" mesh.msh
done
"$PY" "$SRC/tests/e2e/patch_test.py" "$T/sh1"
# bearing.stl has 134 edges not shared by exactly two faces.
if "$VDBMESH" -read "$stl/bearing.stl" dim=48 -hex -write "$T/bearing.vtu" >"$T/bearing.txt" 2>&1; then
  echo "bearing.stl (open) was meshed"; exit 1
fi
[ "$(wc -l <"$T/bearing.txt")" = 1 ] && grep -q "bearing.stl: not closed: 134 boundary or non-manifold edges" "$T/bearing.txt" \
  || { echo "unexpected error for bearing.stl:"; cat "$T/bearing.txt"; exit 1; }
[ ! -e "$T/bearing.vtu" ] || { echo "bearing.vtu was written"; exit 1; }
echo "bearing.stl: $(cat "$T/bearing.txt")"
# The repair the error suggests: admesh closes its holes (its two parts then cross each other),
# and the union of what it encloses meets the CAD target.
admesh --nearby --fill-holes --write-binary-stl="$T/closed.stl" "$stl/bearing.stl" >"$T/admesh.txt" 2>&1 \
  || { cat "$T/admesh.txt"; exit 1; }
mkdir -p "$T/bearing"
"$VDBMESH" -read "$T/closed.stl" dim=48 selfintersect=union -hex -smooth -quality convention=verdict \
  -write "$T/bearing/mesh.msh" >"$T/bearing/log.txt" 2>&1 || { cat "$T/bearing/log.txt"; exit 1; }
check_cad_target bearing
gmsh_reads "$T/bearing" mesh.msh
# video_part.stl is open too (244 such edges); close=1.5 bridges its gaps.
mkdir -p "$T/video_part"
"$VDBMESH" -read "$stl/video_part.stl" dim=48 close=1.5 -hex -smooth -quality convention=verdict \
  -write "$T/video_part/mesh.msh" >"$T/video_part/log.txt" 2>&1 || { cat "$T/video_part/log.txt"; exit 1; }
grep -q "video_part.stl: closed by 1.5 voxels (244 open" "$T/video_part/log.txt" \
  || { echo "no closing note:"; cat "$T/video_part/log.txt"; exit 1; }
check_cad_target video_part
gmsh_reads "$T/video_part" mesh.msh
