#!/usr/bin/env bash
# Adaptive refinement through the tool: regions of interest and the feature error refine the
# mesh (more elements, a report line), the result passes -quality with no inverted element, and
# bad refinement options are usage errors (exit 2) that leave no file.
set -euo pipefail
VDBMESH=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$VDBMESH" -sphere voxel=0.1 -hex level=1 -quality -write "$T/u.vtu" >"$T/u.txt" 2>&1 || fail "uniform: $(cat "$T/u.txt")"
"$VDBMESH" -sphere voxel=0.1 -hex level=1 err=roi "roi=sphere:0.5,0,0,0.5;box:-1,-1,0.6,1,1,1" \
  -quality -write "$T/r.vtu" >"$T/r.txt" 2>&1 || fail "roi: $(cat "$T/r.txt")"
grep -q "refined 1 pass(es)" "$T/r.txt" || fail "no refinement report: $(cat "$T/r.txt")"
grep -q "inverted: 0" "$T/r.txt" || fail "inverted elements after roi refinement"
n_u=$(sed -n 's/.*quality (hex, \([0-9]*\) elements.*/\1/p' "$T/u.txt")
n_r=$(sed -n 's/.*quality (hex, \([0-9]*\) elements.*/\1/p' "$T/r.txt")
[ "$n_r" -gt "$n_u" ] || fail "roi refinement did not add elements ($n_u -> $n_r)"
"$VDBMESH" -box voxel=0.05 -quad level=2 err=feature eps=0.2 -quality -write "$T/f.obj" >"$T/f.txt" 2>&1 \
  || fail "feature: $(cat "$T/f.txt")"
grep -q "refined" "$T/f.txt" || fail "feature error refined nothing on a box at level 2"
# A per-element field from an earlier run's .vtu (here its scaled Jacobian) drives refinement.
"$VDBMESH" -sphere voxel=0.1 -hex level=1 err=field field="$T/u.vtu" array=scaled_jacobian threshold=0.999 \
  -quality -write "$T/fd.vtu" >"$T/fd.txt" 2>&1 || fail "field: $(cat "$T/fd.txt")"
grep -q "inverted: 0" "$T/fd.txt" || fail "inverted elements after field refinement"
n_f=$(sed -n 's/.*quality (hex, \([0-9]*\) elements.*/\1/p' "$T/fd.txt")
[ "$n_f" -gt "$n_u" ] || fail "field refinement did not add elements ($n_u -> $n_f)"

set +e
"$VDBMESH" -sphere voxel=0.1 -hex level=2 err=field field="$T/u.vtu" array=scaled_jacobian -write "$T/x.vtu" 2>"$T/e4.txt"; r4=$?
"$VDBMESH" -sphere voxel=0.1 -hex level=1 err=field field="$T/u.vtu" array=no_such -write "$T/x.vtu" 2>"$T/e5.txt"; r5=$?
"$VDBMESH" -sphere voxel=0.1 -hex level=1 err=field field="$T/u.vtu" -write "$T/x.vtu" 2>"$T/e6.txt"; r6=$?
"$VDBMESH" -sphere -hex err=roi -write "$T/x.vtu" 2>"$T/e1.txt"; r1=$?
"$VDBMESH" -sphere -hex err=roi roi=cube:1,2 -write "$T/x.vtu" 2>"$T/e2.txt"; r2=$?
"$VDBMESH" -sphere -hex level=1 eps=0.3 -write "$T/x.vtu" 2>"$T/e3.txt"; r3=$?
set -e
[ $r1 -eq 2 ] && grep -q "err=roi needs roi=" "$T/e1.txt" || fail "err=roi without a region: $r1 $(cat "$T/e1.txt")"
[ $r2 -eq 2 ] && grep -q "expected box:" "$T/e2.txt" || fail "bad roi: $r2 $(cat "$T/e2.txt")"
[ $r3 -eq 2 ] && grep -q "eps= needs err=feature" "$T/e3.txt" || fail "eps without err: $r3 $(cat "$T/e3.txt")"
[ $r4 -eq 2 ] && grep -q "u.vtu" "$T/e4.txt" || fail "field of another mesh: $r4 $(cat "$T/e4.txt")"
[ $r5 -eq 2 ] && grep -q "no_such" "$T/e5.txt" || fail "missing array: $r5 $(cat "$T/e5.txt")"
[ $r6 -eq 2 ] && grep -q "array=NAME" "$T/e6.txt" || fail ".vtu field without array=: $r6 $(cat "$T/e6.txt")"
[ ! -e "$T/x.vtu" ] || fail "an output was left after an error"
echo "cli_adapt: uniform $n_u hexes, roi-refined $n_r hexes, field-refined $n_f hexes"
