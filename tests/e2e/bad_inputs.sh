#!/usr/bin/env bash
# Bad input files, one case (or more) per class of the robustness issue: raw sizes against
# the file length, overflowing sizes, vector / bool / empty / non-finite grids, isovalues
# outside the data, open or self-intersecting triangle meshes, truncated or corrupted .vdb,
# .nii, .nii.gz, .nrrd and .mha files, and the memory budget. Every case must exit 2 with one line
# "vdbmesh: error: FILE: problem" naming the file and the problem, and write nothing (an
# output file that existed before the run is left as it was).
# The bad files are generated here, with /usr/bin/python3 (numpy, nibabel, pyopenvdb).
# Usage: bad_inputs.sh VDBMESH SOURCE_DIR
set -u
VDBMESH=$1
PY=/usr/bin/python3
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
failures=0
cases=0
OUT=$T/out.obj

# bad FILE PATTERN ARGS...: vdbmesh ARGS -quad -write $OUT must exit 2 with one error line
# that names FILE and contains PATTERN (fixed string), and leave no $OUT behind.
bad() {
    local file=$1 pattern=$2
    shift 2
    cases=$((cases + 1))
    rm -f "$OUT"
    timeout 60 "$VDBMESH" "$@" >"$T/stdout" 2>"$T/stderr"
    local rc=$?
    local line
    line=$(tail -n 1 "$T/stderr")
    if [ "$rc" -ne 2 ]; then
        echo "FAIL: vdbmesh $*: exit $rc, expected 2; stderr: $(head -c 600 "$T/stderr")"
        failures=$((failures + 1))
    elif [ "$(grep -c '^vdbmesh: error: ' "$T/stderr")" -ne 1 ] || [ "$(wc -l <"$T/stderr")" -ne 1 ]; then
        echo "FAIL: vdbmesh $*: expected exactly one 'vdbmesh: error:' line, got: $(head -c 600 "$T/stderr")"
        failures=$((failures + 1))
    elif ! grep -qF -- "$file" <<<"$line"; then
        echo "FAIL: vdbmesh $*: the message does not name '$file': $line"
        failures=$((failures + 1))
    elif ! grep -qF -- "$pattern" <<<"$line"; then
        echo "FAIL: vdbmesh $*: the message lacks '$pattern': $line"
        failures=$((failures + 1))
    fi
    if [ -e "$OUT" ]; then
        echo "FAIL: vdbmesh $*: $OUT was written"
        failures=$((failures + 1))
    fi
}

# badread FILE PATTERN [READ OPTIONS...]: -read FILE OPTIONS -quad -write $OUT fails.
badread() {
    local file=$1 pattern=$2
    shift 2
    bad "$file" "$pattern" -read "$file" "$@" -quad -write "$OUT"
}

"$PY" - "$T" <<'EOF' || { echo "FAIL: cannot generate the bad files"; exit 1; }
import sys, os, gzip, zlib, struct
import numpy as np
import nibabel as nib
T = sys.argv[1]
def path(name): return os.path.join(T, name)
def write(name, data):
    with open(path(name), 'wb') as f: f.write(data)

# ---- raw
write('u8_1000.raw', bytes(1000))                   # 1000 samples of uint8
f = np.ones((10, 10, 10), np.float32); f[2, 3, 4] = np.nan; f[5, 5, 5] = np.inf; f[9, 9, 9] = np.nan
write('nan.raw', f.tobytes())                      # z-major: x fastest in the file
write('const.raw', bytes([7]) * 1000)
ramp = (np.arange(1000) % 200).astype(np.uint8)
write('ramp.raw', ramp.tobytes())

# ---- NIfTI: a ball of 100 in a 0 background
ball = np.zeros((24, 24, 24), np.float32)
z, y, x = np.mgrid[:24, :24, :24]
ball[(x - 12) ** 2 + (y - 12) ** 2 + (z - 12) ** 2 < 64] = 100
nib.save(nib.Nifti1Image(ball, np.eye(4)), path('ball.nii'))
nib.save(nib.Nifti1Image(ball, np.eye(4)), path('ball.nii.gz'))
raw = open(path('ball.nii'), 'rb').read()
write('short.nii', raw[:len(raw) // 2])            # uncompressed, data cut in half
noisy = np.random.default_rng(1).random((24, 24, 24)).astype(np.float32)
nib.save(nib.Nifti1Image(noisy, np.eye(4)), path('noisy.nii.gz'))
gz = open(path('noisy.nii.gz'), 'rb').read()
write('truncated_gzip.nii.gz', gz[:len(gz) * 2 // 3])   # the gzip stream stops early
corrupt = bytearray(gz); corrupt[len(gz) // 2:len(gz) // 2 + 64] = b'\xff' * 64
write('corrupt_gzip.nii.gz', bytes(corrupt))
# A complete gzip stream of a header that claims more samples than the data hold: ITK would
# zero-fill the missing part.
write('claims_more.nii.gz', gzip.compress(open(path('ball.nii'), 'rb').read()[:352 + 4000]))
hdr = nib.Nifti1Header(); hdr.set_data_shape((30000, 30000, 30000)); hdr.set_data_dtype(np.int16)
write('huge_header.nii.gz', gzip.compress(hdr.binaryblock + b'\0' * 4 + bytes(1000)))
nib.save(nib.Nifti1Image(np.zeros((8, 8, 8, 3), np.float32), np.eye(4)), path('time4d.nii'))
vec = nib.Nifti1Image(np.zeros((8, 8, 8, 1, 3), np.float32), np.eye(4))
vec.header.set_intent('vector')
nib.save(vec, path('vector.nii'))
bad = ball.copy(); bad[3, 4, 5] = np.nan; bad[6, 7, 8] = np.nan
nib.save(nib.Nifti1Image(bad, np.eye(4)), path('nan.nii.gz'))
write('garbage.nii', os.urandom(2000))

# ---- NRRD
data = ball.tobytes(order='F')
head = b"NRRD0004\ntype: float\ndimension: 3\nsizes: 24 24 24\nencoding: raw\nendian: little\n\n"
write('truncated.nrrd', head + data[:len(data) // 3])
write('huge.nrrd', head.replace(b"24 24 24", b"100000 100000 100000") + data)
gzdata = gzip.compress(noisy.tobytes(order='F'))
write('truncated_gzip.nrrd', head.replace(b'raw', b'gzip') + gzdata[:len(gzdata) // 2])
bad = bytearray(gzdata); bad[40:80] = b'\x00' * 40
write('corrupt_gzip.nrrd', head.replace(b'raw', b'gzip') + bytes(bad))
write('nosizes.nrrd', b"NRRD0004\ntype: float\ndimension: 3\nencoding: raw\n\n" + data)
write('negative.nrrd', head.replace(b"24 24 24", b"24 -24 24") + data)
write('detached.nhdr', head.replace(b"endian: little\n", b"endian: little\ndata file: missing.raw\n")[:-1])

# ---- MetaImage
mh = b"ObjectType = Image\nNDims = 3\nDimSize = 24 24 24\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n"
write('truncated.mha', mh + data[:1000])
bad = ball.copy(); bad[1, 2, 3] = np.inf
write('inf.mha', mh + bad.tobytes(order='C'))
write('rgb.mha', mh.replace(b"MET_FLOAT", b"MET_UCHAR\nElementNumberOfChannels = 3") + bytes(24 * 24 * 24 * 3))

# ---- triangle meshes
V = [(0,0,0),(1,0,0),(1,1,0),(0,1,0),(0,0,1),(1,0,1),(1,1,1),(0,1,1)]
Q = [(0,3,2,1),(4,5,6,7),(0,1,5,4),(1,2,6,5),(2,3,7,6),(3,0,4,7)]
def obj(faces, verts=V):
    return ("".join("v %r %r %r\n" % v for v in verts) +
            "".join("f " + " ".join(str(i + 1) for i in f) + "\n" for f in faces)).encode()
write('open_box.obj', obj(Q[1:]))                  # a cube without its bottom
write('fin.obj', obj(Q + [(0, 1, 6)]))              # an extra face on edge 0-1: non-manifold
write('inf_vertex.obj', obj(Q, V[:7] + [(0, 1e39, 1)]))   # beyond float range
write('bad_index.obj', obj(Q[:5] + [(3, 0, 4, 70)]))
write('no_faces.obj', obj([]))
tris = []
for q in Q: tris += [(q[0], q[1], q[2]), (q[0], q[2], q[3])]
stl = b"\0" * 80 + struct.pack('<I', len(tris)) + b"".join(
    struct.pack('<3f', 0, 0, 0) + b"".join(struct.pack('<3f', *V[i]) for i in t) + b"\0\0" for t in tris)
write('truncated.stl', stl[:len(stl) - 30])
ply = (b"ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
       b"property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n" +
       b"".join(struct.pack('<3f', *v) for v in V) + b"".join(struct.pack('<B4i', 4, *q) for q in Q))
write('truncated.ply', ply[:len(ply) - 10])
write('huge_list.ply', ply.replace(struct.pack('<B4i', 4, *Q[0]), struct.pack('<B4i', 255, *Q[0])))
write('huge_count.off', b"OFF\n8 1000000000000 0\n" + b"".join(b"%d %d %d\n" % v for v in V))
# Two interpenetrating closed cubes: closed and manifold, but self-intersecting.
W = [(x + 0.5, y + 0.5, z + 0.5) for (x, y, z) in V]
write('two_cubes.obj', obj(Q + [tuple(i + 8 for i in q) for q in Q], V + W))
# A cube whose top is a fan around a centre pushed below the bottom face: closed, but the
# fan pierces the bottom (face 0).
fan = [(4, 5, 8), (5, 6, 8), (6, 7, 8), (7, 4, 8)]
write('folded.off', b"OFF\n9 9 0\n" + b"".join(b"%r %r %r\n" % v for v in V + [(0.5, 0.5, -0.5)]) +
      b"".join(b"%d %s\n" % (len(f), b" ".join(b"%d" % i for i in f)) for f in [Q[0]] + Q[2:] + fan))

# ---- .vdb (pyopenvdb, Debian python3-openvdb)
try:
    import pyopenvdb as vdb
except ImportError:
    sys.exit(0)
sphere = vdb.createLevelSetSphere(radius=1.0, voxelSize=0.1)
sphere.name = 'sphere'
vdb.write(path('sphere.vdb'), grids=[sphere])
v = vdb.Vec3SGrid(); v.name = 'velocity'; v.fill((0, 0, 0), (7, 7, 7), (1, 0, 0))
vdb.write(path('vector.vdb'), grids=[v])
b = vdb.BoolGrid(); b.name = 'mask'; b.fill((0, 0, 0), (7, 7, 7), True)
vdb.write(path('mask.vdb'), grids=[b])
vdb.write(path('vector_and_sphere.vdb'), grids=[v, sphere])
e = vdb.FloatGrid(); e.name = 'empty'
vdb.write(path('empty.vdb'), grids=[e])
n = vdb.createLevelSetSphere(radius=1.0, voxelSize=0.1); n.name = 'holes'
acc = n.getAccessor()
acc.setValueOn((10, 0, 0), float('nan')); acc.setValueOn((0, 10, 0), float('nan'))
vdb.write(path('nan.vdb'), grids=[n])
whole = open(path('sphere.vdb'), 'rb').read()
write('truncated.vdb', whole[:len(whole) // 2])
write('not_vdb.vdb', b"this is not a VDB file\n" * 10)
write('bad_magic.vdb', b'\0' * 8 + whole[8:])
write('empty_file.vdb', b'')
EOF

# ---- raw samples: sizes against the file, overflow, non-finite values, isovalues
badread "$T/u8_1000.raw" "has 1000 bytes but dims=10,10,11 type=uint8 offset=0 needs exactly 1100" dims=10,10,11
badread "$T/u8_1000.raw" "needs exactly 2000" dims=10,10,10 type=uint16
badread "$T/u8_1000.raw" "needs exactly 1000000000000000" dims=100000,100000,100000
badread "$T/u8_1000.raw" "overflows a 64-bit size" dims=1073741824,1073741824,1073741824 type=float64
badread "$T/u8_1000.raw" "has 1000 bytes but dims=10,10,10 type=uint8 offset=8 needs exactly 1008" dims=10,10,10 offset=8
badread "$T/nan.raw" "3 samples are NaN or infinite, the first at x=4 y=3 z=2" dims=10,10,10 type=float32
badread "$T/const.raw" "iso=7 is outside the range of the data, [7, 7]" dims=10,10,10 iso=7
badread "$T/ramp.raw" "iso=300 is outside the range of the data, [0, 199]" dims=10,10,10 iso=300
bad "$T/ramp.raw" "-quad: iso=-1 is outside the range of the data, [0, 199]" \
    -read "$T/ramp.raw" dims=10,10,10 iso=50 -quad iso=-1 -write "$OUT"
bad "$T/ramp.raw" "no isovalue for this scan (give iso=VALUE" -read "$T/ramp.raw" dims=10,10,10 -quad -write "$OUT"

# ---- .vdb grids of the wrong kind, empty or non-finite, damaged files
if [ -e "$T/sphere.vdb" ]; then
    badread "$T/vector.vdb" "has no float or double grid (available: [0] 'velocity' (vec3s)"
    badread "$T/mask.vdb" "has no float or double grid (available: [0] 'mask' (bool)"
    badread "$T/vector_and_sphere.vdb" "grid [0] 'velocity' holds vec3s values, not a scalar float field" grid=velocity
    badread "$T/empty.vdb" "grid 'empty' is empty: no active voxels"
    badread "$T/nan.vdb" "grid 'holes' has 2 NaN or infinite voxel values, the first at index"
    badread "$T/sphere.vdb" "iso=5 is outside the range of the data" iso=5
    badread "$T/truncated.vdb" "the .vdb data is truncated"
    badread "$T/not_vdb.vdb" "cannot read it as a .vdb file"
    badread "$T/bad_magic.vdb" "cannot read it as a .vdb file"
    badread "$T/empty_file.vdb" "is empty (0 bytes): not a .vdb file"
else
    echo "SKIP: .vdb cases (no pyopenvdb: apt-get install python3-openvdb)"
fi

# ---- triangle meshes
badread "$T/open_box.obj" "not closed: 4 boundary or non-manifold edges"
badread "$T/fin.obj" "not closed: 3 boundary or non-manifold edges"
badread "$T/inf_vertex.obj" "a vertex has a NaN or infinite coordinate"
badread "$T/bad_index.obj" "face 5 uses vertex 70 but there are only 8 vertices"
badread "$T/no_faces.obj" "has no faces"
badread "$T/truncated.stl" "is neither a binary STL"
badread "$T/truncated.ply" "PLY body ends early"
badread "$T/huge_list.ply" "PLY body ends early"
badread "$T/huge_count.off" "face 0 is missing"
badread "$T/two_cubes.obj" "self-intersecting: faces "
badread "$T/folded.off" "self-intersecting: faces 0 and 5 (0-based, in file order) cross near ("
badread "$T/folded.off" "or read it with selfintersect=union" selfintersect=reject

# ---- NIfTI
badread "$T/short.nii" "bytes but its NIfTI-1 header (24x24x24 samples of 4 bytes) needs 55648 (the file is truncated)"
badread "$T/truncated_gzip.nii.gz" "compressed data end early: the gzip stream is truncated"
badread "$T/corrupt_gzip.nii.gz" "compressed data are corrupt"
badread "$T/claims_more.nii.gz" "decompresses to 4352 bytes but its NIfTI-1 header (24x24x24 samples of 4 bytes) needs 55648"
badread "$T/huge_header.nii.gz" "needs 54000000000352"
badread "$T/time4d.nii" "is a 4D image (8x8x8x3)"
badread "$T/vector.nii" "holds 3 components per voxel"
badread "$T/nan.nii.gz" "2 samples are NaN or infinite"
badread "$T/garbage.nii" "is not a NIfTI file"

# ---- NRRD
badread "$T/truncated.nrrd" "but its NRRD header (24x24x24 samples of 4 bytes) needs"
badread "$T/huge.nrrd" "(100000x100000x100000 samples of 4 bytes) needs 4000000000000"
badread "$T/truncated_gzip.nrrd" "compressed data end early"
badread "$T/corrupt_gzip.nrrd" "compressed data are corrupt"
badread "$T/nosizes.nrrd" "NRRD header gives dimension 3 but 0 sizes"
badread "$T/negative.nrrd" "has a size of -24"
badread "$T/detached.nhdr" "missing.raw' does not exist"

# ---- MetaImage
badread "$T/truncated.mha" "but its MetaImage header (24x24x24 samples of 4 bytes) needs"
badread "$T/inf.mha" "1 sample is NaN or infinite, the first at x=3 y=2 z=1"
badread "$T/rgb.mha" "holds 3 components per voxel"

# ---- memory budget: a 50 GiB raw volume (a sparse file: no disk used) stops at once
if truncate -s 50G "$T/big.raw" 2>/dev/null; then
    start=$(date +%s)
    badread "$T/big.raw" "a grid of dims=4096,4096,3200 needs about" dims=4096,4096,3200 memory=8G
    badread "$T/big.raw" "over the memory budget" dims=4096,4096,3200
    [ $(($(date +%s) - start)) -le 10 ] || { echo "FAIL: the 50 GiB raw volume took more than 10 s to refuse"; failures=$((failures + 1)); }
    rm -f "$T/big.raw"
fi
# A normal run with a small budget fails cleanly, before anything is written.
bad "sample:sphere" "the hex mesh (-hex) needs about" -sphere voxel=0.05 -hex level=0 memory=1M -write "$T/out.vtu"
[ -e "$T/out.vtu" ] && { echo "FAIL: out.vtu written despite the budget"; failures=$((failures + 1)); }
# The budget is checked at the level the run meshes: level=auto's choice (level 3 here) fits
# in 8 MiB, where the finest level (1 GiB) does not.
bad "sample:sphere" "the hex mesh (-hex) needs about" -sphere voxel=0.01 -hex level=0 memory=8M -write "$T/out.vtu"
if ! "$VDBMESH" -sphere voxel=0.01 -hex memory=8M -write "$T/auto.vtu" 2>"$T/stderr" || [ ! -s "$T/auto.vtu" ]; then
    echo "FAIL: level=auto within memory=8M: $(cat "$T/stderr")"; failures=$((failures + 1))
fi
bad "$T/ball.nii" "reading its 13824 samples needs about" -read "$T/ball.nii" memory=10K -quad -write "$OUT"
bad "-read: memory=lots" "expected a size in GiB" -read "$T/ball.nii" memory=lots -quad -write "$OUT"
# ... and the same run within the default budget succeeds.
if ! "$VDBMESH" -read "$T/ball.nii.gz" iso=50 -hex -write "$T/ball.vtu" 2>"$T/stderr" || [ ! -s "$T/ball.vtu" ]; then
    echo "FAIL: the good NIfTI ball does not mesh: $(cat "$T/stderr")"; failures=$((failures + 1))
fi

# ---- a failed run leaves an existing output as it was
echo "precious" >"$OUT.keep"
cp "$OUT.keep" "$T/existing.obj"
cases=$((cases + 1))
"$VDBMESH" -read "$T/truncated_gzip.nii.gz" -quad -write "$T/existing.obj" 2>/dev/null
[ $? -eq 2 ] && cmp -s "$OUT.keep" "$T/existing.obj" ||
    { echo "FAIL: a failed run changed the existing output file"; failures=$((failures + 1)); }
cases=$((cases + 1))
"$VDBMESH" -sphere voxel=0.1 -quad -write "$T/existing.obj" -read "$T/open_box.obj" -quad -write "$T/other.obj" 2>/dev/null
rc=$?
[ $rc -eq 2 ] && [ ! -e "$T/other.obj" ] && [ ! -e "$T/existing.obj" ] ||
    { echo "FAIL: a run failing after a write left files behind (rc $rc)"; failures=$((failures + 1)); }

# ---- self-intersecting closed meshes (refused above) are accepted with selfintersect=union:
# the level set encloses their union (meshToLevelSet signs voxels by flood fill from outside,
# so overlaps fill in).
cases=$((cases + 1))
if "$VDBMESH" -read "$T/two_cubes.obj" voxel=0.05 selfintersect=union -print -quad -write "$T/union.obj" >"$T/stdout" 2>"$T/stderr"; then
    # The union of the two unit cubes offset by (0.5,0.5,0.5) spans [0, 1.5] on each axis.
    "$PY" - "$T/union.obj" <<'EOF' || { echo "FAIL: two_cubes.obj: the surface is not the union's"; failures=$((failures + 1)); }
import sys
pts = [list(map(float, l.split()[1:4])) for l in open(sys.argv[1]) if l.startswith('v ')]
lo = [min(p[a] for p in pts) for a in range(3)]; hi = [max(p[a] for p in pts) for a in range(3)]
ok = all(abs(l) < 0.06 for l in lo) and all(abs(h - 1.5) < 0.06 for h in hi)
sys.exit(0 if ok else 1)
EOF
else
    echo "FAIL: two_cubes.obj: $(cat "$T/stderr")"; failures=$((failures + 1))
fi

if [ "$failures" -ne 0 ]; then
    echo "$failures of $cases check(s) failed"
    exit 1
fi
echo "bad_inputs: all $cases cases passed"
