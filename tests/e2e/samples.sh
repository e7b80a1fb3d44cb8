#!/usr/bin/env bash
# Runs every samples/*.sh with the vdbmesh binary and a fresh output directory; each must
# succeed and leave non-empty mesh files. Usage: samples.sh VDBMESH SOURCE_DIR
set -u
VDBMESH=$1
SRC=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
failures=0
for script in "$SRC"/samples/*.sh; do
    name=$(basename "$script" .sh)
    out="$T/$name"
    if ! bash "$script" "$VDBMESH" "$out" >"$T/$name.log" 2>&1; then
        echo "FAIL: $name: $(tail -n 5 "$T/$name.log")"
        failures=$((failures + 1))
        continue
    fi
    meshes=$(find "$out" -type f \( -name '*.vtu' -o -name '*.msh' -o -name '*.inp' -o -name '*.obj' \) -size +0 | wc -l)
    if [ "$meshes" -eq 0 ]; then
        echo "FAIL: $name wrote no mesh file"
        failures=$((failures + 1))
    else
        echo "ok: $name ($meshes mesh files)"
    fi
done
[ "$failures" -eq 0 ] || { echo "$failures sample(s) failed"; exit 1; }
