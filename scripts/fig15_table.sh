#!/usr/bin/env bash
# The paper's Fig. 15 for our shapes: vertices, elements, best / average / worst of each
# metric (Verdict convention) and the inverted count, before (as contoured) and after
# `-smooth` (buffer layer, untangling, optimization), as Markdown rows.
# Usage: scripts/fig15_table.sh [path/to/vdbmesh]   (default build/cmd/vdbmesh)
# Shapes: scripts/quality_rows.sh (shared with quality_table.sh).
set -u
here="$(cd "$(dirname "$0")/.." && pwd)"
tool="${1:-$here/build/cmd/vdbmesh}"
source "$here/scripts/quality_rows.sh"
echo "| shape | mesh | vertices | hexes | Jacobian best / average / worst | scaled Jacobian | condition number | Oddy | inverted |"
echo "|---|---|---|---|---|---|---|---|---|"
row() {
    local name="$1"; shift
    local out
    out=$("$tool" "$@" -quality convention=verdict -smooth -quality convention=verdict 2>&1) ||
        { echo "| $name | failed: $(echo "$out" | tail -1) |"; return; }
    echo "$out" | awk -v name="$name" '
        function triple(b, a, w) { return b " / " a " / " w }
        /^quality \(hex/ { gsub(",", ""); n++; hexes[n] = $3; vertices[n] = $5 }
        /^jacobian/ { jac[n] = triple($2, $3, $4) }
        /^scaled_jacobian/ { sj[n] = triple($2, $3, $4) }
        /^condition/ { cond[n] = triple($2, $3, $4) }
        /^oddy/ { oddy[n] = triple($2, $3, $4) }
        /^inverted:/ { inv[n] = $2 }
        END {
            for (i = 1; i <= n; ++i)
                printf "| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", i == 1 ? name : "", i == 1 ? "contoured" : "smoothed",
                       vertices[i], hexes[i], jac[i], sj[i], cond[i], oddy[i], inv[i]
        }'
}
quality_rows
exit 0
