"""Boundary geometry and interior point sets for the 3-refinement "edge" hex template search.

The cube is [0,3]^3 in units of a third; the refined edge is y = z = 0. The forced boundary:
  faces z=0 and y=0: the 2D "two adjacent corners" template (7 quads, refined edge at v = 0),
  faces x=0 and x=3: the 2D 1-corner template at (y,z) = (0,0) (3 quads),
  faces y=3 and z=3: one quad each.
That gives 24 boundary points (8 corners + 16 new) and 22 quads.

Subcommands (output goes to stdout):
  geom                write the geometry file read by template_search (checked first, see check())
  all N SCALE         all N-point subsets of the lattice {1..3*SCALE-1}^3 (units 1/SCALE of a
                      third), one per orbit of the boundary's symmetry group
  sym N SCALE         the N-point sets invariant under the whole group
  known               our 4-point template's interior points, in sixths (SCALE 2)
Point set lines: "k x1 y1 z1 ... xk yk zk".
"""
import itertools
import sys

import numpy as np

CORNERS = [(0, 0, 0), (3, 0, 0), (3, 3, 0), (0, 3, 0), (0, 0, 3), (3, 0, 3), (3, 3, 3), (0, 3, 3)]


def two_adjacent_corner_quads():
    """2D template refining the side v = 0 of [0,3]^2 (two adjacent refined corners), (u, v)."""
    return [[(0, 0), (1, 0), (1, 1), (0, 1)], [(1, 0), (2, 0), (2, 1), (1, 1)],
            [(2, 0), (3, 0), (3, 1), (2, 1)], [(0, 1), (1, 1), (1, 2), (0, 3)],
            [(1, 1), (2, 1), (2, 2), (1, 2)], [(2, 1), (3, 1), (3, 3), (2, 2)],
            [(1, 2), (2, 2), (3, 3), (0, 3)]]


def one_corner_quads():
    """2D template refining the corner (0,0) of [0,3]^2."""
    return [[(0, 0), (1, 0), (1, 1), (0, 1)], [(1, 0), (3, 0), (3, 3), (1, 1)],
            [(0, 1), (1, 1), (3, 3), (0, 3)]]


def whole_face():
    return [[(0, 0), (3, 0), (3, 3), (0, 3)]]


def build():
    """Return (points, quads): corners first, then the other boundary points sorted."""
    faces = [(lambda u, v: (u, v, 0), two_adjacent_corner_quads()),   # z=0, (x, y)
             (lambda u, v: (u, 0, v), two_adjacent_corner_quads()),   # y=0, (x, z)
             (lambda u, v: (0, u, v), one_corner_quads()),            # x=0, (y, z)
             (lambda u, v: (3, u, v), one_corner_quads()),            # x=3, (y, z)
             (lambda u, v: (u, 3, v), whole_face()),                  # y=3
             (lambda u, v: (u, v, 3), whole_face())]                  # z=3
    quads3d = [[to3d(u, v) for (u, v) in q] for to3d, qs in faces for q in qs]
    others = sorted({p for q in quads3d for p in q} - set(CORNERS))
    points = CORNERS + others
    index = {p: i for i, p in enumerate(points)}
    return points, [[index[p] for p in q] for q in quads3d]


def symmetries(m):
    """Symmetries of the boundary on the lattice {0..m}^3: mirror x, swap y<->z, both."""
    return [lambda p: p, lambda p: (m - p[0], p[1], p[2]),
            lambda p: (p[0], p[2], p[1]), lambda p: (m - p[0], p[2], p[1])]


def check(points, quads):
    """Sanity checks; abort on failure. Each cube face must be tiled (area 9) by planar convex
    quads lying on it, and the boundary must be invariant under symmetries(3)."""
    assert len(points) == 24 and len(quads) == 22, (len(points), len(quads))
    area = {}
    for q in quads:
        P = np.array([points[i] for i in q], dtype=float)
        on = [(a, P[0, a]) for a in range(3) if np.all(P[:, a] == P[0, a]) and P[0, a] in (0, 3)]
        assert len(on) == 1, q
        a, _ = on[0]
        uv = np.delete(P, a, axis=1)
        cross = [np.cross(uv[(k + 1) % 4] - uv[k], uv[(k + 2) % 4] - uv[(k + 1) % 4]) for k in range(4)]
        assert all(c > 0 for c in cross) or all(c < 0 for c in cross), q   # strictly convex
        x, y = uv[:, 0], uv[:, 1]   # shoelace area
        area[on[0]] = area.get(on[0], 0) + abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2
    assert len(area) == 6 and all(abs(v - 9) < 1e-12 for v in area.values()), area
    canon = {frozenset(points[i] for i in q) for q in quads}
    for g in symmetries(3):
        assert {frozenset(g(p) for p in s) for s in canon} == canon


def point_sets(mode, n, scale):
    m = 3 * scale
    vals = range(1, m)
    pts = [(x, y, z) for x in vals for y in vals for z in vals]
    group = symmetries(m)
    out = []
    if mode == 'all':
        seen = set()
        for c in itertools.combinations(pts, n):
            key = min(tuple(sorted(g(p) for p in c)) for g in group)
            if key not in seen:
                seen.add(key)
                out.append(key)
    else:  # unions of whole orbits with n points in total
        orbits = sorted({tuple(sorted({g(p) for g in group})) for p in pts})

        def rec(i, cur):
            if len(cur) == n:
                out.append(tuple(sorted(cur)))
                return
            for j in range(i, len(orbits)):
                if len(cur) + len(orbits[j]) <= n:
                    rec(j + 1, cur + list(orbits[j]))
        rec(0, [])
    return out


def main():
    cmd = sys.argv[1]
    if cmd == 'geom':
        points, quads = build()
        check(points, quads)
        print(len(points), len(quads), 3)
        for p in points:
            print('%d %d %d' % p)
        for q in quads:
            print('%d %d %d %d' % tuple(q))
        return
    if cmd == 'known':
        sets = [((2, 2, 2), (4, 2, 2), (2, 4, 4), (4, 4, 4))]   # thirds (1,1,1),(2,1,1),(1,2,2),(2,2,2)
    else:
        sets = point_sets(cmd, int(sys.argv[2]), int(sys.argv[3]))
    for s in sets:
        print(len(s), ' '.join('%d %d %d' % p for p in s))
    print('%s: %d point sets' % (cmd, len(sets)), file=sys.stderr)


if __name__ == '__main__':
    main()
