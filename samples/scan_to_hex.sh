#!/usr/bin/env bash
# A CT-like scan to a hex mesh. The script first makes the scan: a raw 8-bit volume of 48^3
# samples (0.5 mm spacing) holding two overlapping blobs brighter than the background, with a
# little deterministic noise, as a scanner would give. The material is the bright side
# (inside=above) of iso=100. The pipeline is also stored as a config file for replay.
# Usage: scan_to_hex.sh VDBMESH OUTDIR
set -euo pipefail
VDBMESH=${1:?usage: $0 VDBMESH OUTDIR}
OUT=${2:?usage: $0 VDBMESH OUTDIR}
mkdir -p "$OUT"

python3 - "$OUT/scan.raw" <<'PY'
import math, random, sys
n = 48
rng = random.Random(7)  # fixed seed: the same scan every run
blobs = [((18.0, 22.0, 24.0), 9.0), ((30.0, 26.0, 24.0), 7.0)]
data = bytearray(n * n * n)
i = 0
for z in range(n):          # x varies fastest, then y, then z
    for y in range(n):
        for x in range(n):
            v = 20.0
            for (cx, cy, cz), r in blobs:
                d = math.sqrt((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2)
                v = max(v, 20.0 + 180.0 / (1.0 + math.exp((d - r) / 1.2)))  # soft edge
            data[i] = max(0, min(255, int(round(v + rng.uniform(-6.0, 6.0)))))
            i += 1
open(sys.argv[1], "wb").write(data)
PY

"$VDBMESH" -read "$OUT/scan.raw" dims=48,48,48 type=uint8 spacing=0.5 iso=100 inside=above \
           -hex level=0 -quality -write "$OUT/scan_hex.vtu" "$OUT/scan_hex.inp" "$OUT/scan_pipeline.txt"
echo "wrote $OUT/scan_hex.vtu $OUT/scan_hex.inp (replay with: $VDBMESH -config $OUT/scan_pipeline.txt)"
