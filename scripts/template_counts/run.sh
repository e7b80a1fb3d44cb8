#!/bin/bash
# run.sh - build and run the edge-template search end to end, then print a summary.
#   step 0  sanity: our 4-interior-point template is found (exactly 1 mesh, 11 hexes), and the
#           corner-only check admits a fake mesh that the interior det J samples reject
#   step 1  all 3-point sets of the sixths lattice: filter, then exact check of the survivors
#   step 2  symmetric 3-point sets on the sixths and twelfths lattices (exact)   [--no-step2 skips]
# Usage: bash run.sh [--no-step2]      env: JOBS (default 2), OUT (default $TMPDIR/vdbmesh_template_counts)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=${OUT:-${TMPDIR:-/tmp}/vdbmesh_template_counts}
JOBS=${JOBS:-2}
PY=/usr/bin/python3        # needs numpy
BIN=$OUT/template_search
mkdir -p "$OUT"
START=$(date +%s)

g++ -O2 -std=c++17 -o "$BIN" "$HERE/template_search.cpp"
$PY "$HERE/geometry.py" geom > "$OUT/geom.txt"          # also checks the boundary (aborts if wrong)

# run MODE SETS SCALE RESULT [args...]: split SETS into $JOBS parts, run in parallel, concatenate
run() {
  local mode=$1 sets=$2 scale=$3 result=$4; shift 4
  split -n l/"$JOBS" -d "$sets" "$sets.part"
  for p in "$sets".part*; do "$BIN" "$mode" "$OUT/geom.txt" "$p" "$scale" "$@" > "$p.out" 2> "$p.log" & done
  wait
  cat "$sets".part*.out > "$result"
  rm -f "$sets".part??
}
# count_exact RESULT: "sets with_mesh aborted" summed over the parts' SUMMARY lines
# and "open": sets NOT refuted by the fixpoint alone (only those would depend on MAXHEX)
count_exact() {
  awk '/^SUMMARY/{s+=$3; m+=$5; a+=$7}
       /^set/{for (i = 1; i < NF; i++) if ($i == "deadBQ" && $(i + 1) == 0) o++}
       END{print s+0, m+0, a+0, o+0}' "$1"
}
check() { if [ "$1" = "$2" ]; then echo "ok"; else echo "MISMATCH (expected $2)"; FAIL=1; fi; }
FAIL=0
MAXHEX=64   # DFS bound only; the fixpoint that decides every set below uses no hex count

echo "== step 0: sanity"
$PY "$HERE/geometry.py" known > "$OUT/known.txt" 2>/dev/null
"$BIN" exact "$OUT/geom.txt" "$OUT/known.txt" 2 $MAXHEX > "$OUT/known.out"
K_SOLS=$(awk '/^set/{print $NF}' "$OUT/known.out")
K_HEX=$(awk '/^SOL/{print $2; exit}' "$OUT/known.out")
echo "our 4 points (1,1,1),(2,1,1),(1,2,2),(2,2,2)/3: meshes $K_SOLS, hexes $K_HEX  $(check "$K_SOLS/$K_HEX" 1/11)"
echo 0 > "$OUT/none.txt"
F_CORNER=$("$BIN" exact "$OUT/geom.txt" "$OUT/none.txt" 2 11 --corner-only | awk '/^set/{print $NF}')
F_FULL=$("$BIN" exact "$OUT/geom.txt" "$OUT/none.txt" 2 11 | awk '/^set/{print $NF}')
echo "no interior point, 11 hexes: corner dets only -> $F_CORNER mesh; with 5^3 samples -> $F_FULL (so that mesh folds: det J <= 0 inside)  $(check "$F_CORNER/$F_FULL" 1/0)"

echo "== step 1: all 3-point sets, sixths lattice (125 points)"
$PY "$HERE/geometry.py" all 3 2 > "$OUT/all3_s2.txt" 2>/dev/null
N_SETS=$(wc -l < "$OUT/all3_s2.txt")
run filter "$OUT/all3_s2.txt" 2 "$OUT/all3_s2_filtered.txt"
N_SURV=$(wc -l < "$OUT/all3_s2_filtered.txt")
run exact "$OUT/all3_s2_filtered.txt" 2 "$OUT/all3_s2_exact.out" $MAXHEX
read -r E_SETS E_MESH E_ABORT E_OPEN <<< "$(count_exact "$OUT/all3_s2_exact.out")"
echo "point sets (one per symmetry class of C(125,3) = 317750): $N_SETS  $(check "$N_SETS" 81290)"
echo "pass the filter: $N_SURV  $(check "$N_SURV" 182)"
echo "exact check of those: $E_SETS sets, with a mesh $E_MESH, aborted $E_ABORT, not refuted by the fixpoint alone $E_OPEN  $(check "$E_SETS/$E_MESH/$E_ABORT/$E_OPEN" 182/0/0/0)"

if [ "${1:-}" != "--no-step2" ]; then
  echo "== step 2: symmetric 3-point sets (invariant under mirror x and swap y<->z), exact"
  for s in 2 4; do
    $PY "$HERE/geometry.py" sym 3 $s > "$OUT/sym3_s$s.txt" 2>/dev/null
    run exact "$OUT/sym3_s$s.txt" $s "$OUT/sym3_s$s.out" $MAXHEX
    read -r S_SETS S_MESH S_ABORT S_OPEN <<< "$(count_exact "$OUT/sym3_s$s.out")"
    exp=$([ $s = 2 ] && echo 110 || echo 1375)
    echo "lattice 1/$((3 * s)): $S_SETS sets, with a mesh $S_MESH, aborted $S_ABORT, not refuted by the fixpoint alone $S_OPEN  $(check "$S_SETS/$S_MESH/$S_ABORT/$S_OPEN" $exp/0/0/0)"
  done
fi

echo "== summary ($(( $(date +%s) - START )) s wall, $JOBS jobs)"
if [ $FAIL = 0 ] && [ "$E_MESH" = 0 ]; then
  echo "PROVEN (for the rules in README.md): no conforming mesh of valid hexes (det J > 0 at the"
  echo "corners and on a 5x5x5 grid of each hex) with the forced boundary and at most 3 interior"
  echo "points on the sixths lattice, for any number of hexes."
  echo "NOT proven: interior points off the sixths lattice (of finer lattices only the symmetric"
  echo "twelfths sets of step 2 are covered)."
else
  echo "UNEXPECTED RESULT: see $OUT"; exit 1
fi
