#!/usr/bin/env python3
"""CalculiX patch test on a mesh vdbmesh wrote: a linear displacement field u = A x + b is
prescribed on the boundary nodes (node set ISOSURFACE of the .inp), ccx solves linear
elasticity, and the interior nodes must reproduce the same linear field.
Usage: patch_test.py DIR  (DIR holds mesh.inp; exits non-zero on failure)."""
import os, re, subprocess, sys

d = sys.argv[1]
text = open(os.path.join(d, "mesh.inp")).read()
lines = text.splitlines()
nodes, sets, cur, mode = {}, {}, None, None
for line in lines:
    s = line.strip()
    if s.startswith("**") or not s:
        continue
    if s.startswith("*"):
        key = s.upper()
        mode = None
        if key.startswith("*NODE") and not key.startswith("*NODE PRINT"):
            mode = "node"
        elif key.startswith("*NSET"):
            m = re.search(r"NSET\s*=\s*([^,\s]+)", key)
            cur = m.group(1)
            sets.setdefault(cur, [])
            mode = "nset"
        continue
    if mode == "node":
        f = s.split(",")
        nodes[int(f[0])] = tuple(float(v) for v in f[1:4])
    elif mode == "nset":
        sets[cur] += [int(v) for v in s.split(",") if v.strip()]
boundary = set(sets.get("ISOSURFACE", []))
if not boundary:
    sys.exit("patch test: mesh.inp has no ISOSURFACE node set")
A = ((1e-3, 2e-4, -1e-4), (3e-4, -5e-4, 2e-4), (-2e-4, 1e-4, 4e-4))
b = (1e-3, -2e-3, 5e-4)
def field(x):
    return [sum(A[i][j] * x[j] for j in range(3)) + b[i] for i in range(3)]
with open(os.path.join(d, "job.inp"), "w") as job:
    job.write("*INCLUDE, INPUT=mesh.inp\n*MATERIAL, NAME=STEEL\n*ELASTIC\n210000, 0.3\n")
    job.write("*SOLID SECTION, ELSET=VOLUME, MATERIAL=STEEL\n*STEP\n*STATIC\n*BOUNDARY\n")
    for n in sorted(boundary):
        u = field(nodes[n])
        for k in range(3):
            job.write("%d, %d, %d, %.12e\n" % (n, k + 1, k + 1, u[k]))
    job.write("*NODE PRINT, NSET=NALL\nU\n*END STEP\n")
r = subprocess.run(["ccx", "-i", "job"], cwd=d, capture_output=True, text=True)
if r.returncode != 0 or "ERROR" in r.stdout.upper().replace("ERRORS: 0", ""):
    if "*ERROR" in r.stdout or r.returncode != 0:
        sys.exit("patch test: ccx failed:\n" + r.stdout[-2000:])
dat = open(os.path.join(d, "job.dat")).read().splitlines()
worst, count, scale = 0.0, 0, 0.0
for line in dat:
    f = line.split()
    if len(f) == 4 and f[0].isdigit():
        n = int(f[0])
        if n in boundary:
            continue
        u = [float(v) for v in f[1:]]
        e = field(nodes[n])
        scale = max(scale, max(abs(v) for v in e))
        worst = max(worst, max(abs(u[k] - e[k]) for k in range(3)))
        count += 1
if count == 0:
    sys.exit("patch test: no interior displacement in job.dat")
print("patch test: %d interior nodes, %d boundary nodes, worst error %.3g (relative %.3g)"
      % (count, len(boundary), worst, worst / scale))
sys.exit(0 if worst <= 1e-6 * scale else "patch test: interior nodes do not follow the linear field")
