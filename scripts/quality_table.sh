#!/usr/bin/env bash
# Quality after smoothing, one line per shape: the README's quality table (Verdict convention;
# folded: hexes valid at Verdict's points that fold inside, by the whole-element bound).
# Usage: scripts/quality_table.sh [path/to/vdbmesh]   (default build/cmd/vdbmesh)
# Shapes: scripts/quality_rows.sh (shared with fig15_table.sh).
set -u
here="$(cd "$(dirname "$0")/.." && pwd)"
tool="${1:-$here/build/cmd/vdbmesh}"
source "$here/scripts/quality_rows.sh"
printf '%-16s %9s %8s %8s %9s %7s %8s %6s %9s %9s %9s\n' shape hexes minSJ meanSJ maxCond '>0.5' inverted folded seconds meanDist maxDist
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
        /^folded inside/ { folded = $NF }
        /^boundary distance/ { gsub(",", ""); dmean = $8; dmax = $10 }
        END { printf "%-16s %9s %8.3f %8.3f %9.2f %7s %8s %6s %9.1f %9.4f %9.3f\n", name, hexes, worst, mean, cond, above, inv, folded, secs, dmean, dmax }'
}
quality_rows
exit 0
