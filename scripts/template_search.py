#!/usr/bin/env python3
"""Where should the points inside a hex refinement template go? Searches the positions of the
corner, edge and face templates' interior points (vdbmesh/refine/Templates.cpp, in sixths of
the unit cube) for the largest worst scaled Jacobian of their hexes (Verdict: 8 corners and the
centre), with the templates' own symmetries kept, and evaluates the rounded positions the
templates use. Not part of the tests; needs python3-numpy and python3-scipy.
    python3 scripts/template_search.py
"""
import numpy as np
from scipy.optimize import minimize

CORNERS = [(0, 1, 3, 4), (1, 2, 0, 5), (2, 3, 1, 6), (3, 0, 2, 7), (4, 7, 5, 0), (5, 4, 6, 1), (6, 5, 7, 2), (7, 6, 4, 3)]


def scaled_jacobian(p):
    p = np.asarray(p, float)
    worst = []
    for o, a, b, c in CORNERS:
        e = [p[i] - p[o] for i in (a, b, c)]
        e = [x / np.linalg.norm(x) for x in e]
        worst.append(np.dot(e[0], np.cross(e[1], e[2])))
    axes = [(p[1] - p[0]) + (p[2] - p[3]) + (p[5] - p[4]) + (p[6] - p[7]),
            (p[3] - p[0]) + (p[2] - p[1]) + (p[7] - p[4]) + (p[6] - p[5]),
            (p[4] - p[0]) + (p[5] - p[1]) + (p[6] - p[2]) + (p[7] - p[3])]
    e = [x / np.linalg.norm(x) for x in axes]
    worst.append(np.dot(e[0], np.cross(e[1], e[2])))
    return min(worst)


def condition(p):
    p = np.asarray(p, float)
    worst = 0.0
    for o, a, b, c in CORNERS:
        j = np.array([p[a] - p[o], p[b] - p[o], p[c] - p[o]]).T
        if np.linalg.det(j) <= 1e-12:
            return 1e9
        worst = max(worst, np.linalg.norm(j) * np.linalg.norm(np.linalg.inv(j)) / 3)
    return worst


def box(x0, y0, z0, x1, y1, z1):
    return [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0), (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]


def positive(h):
    p = np.asarray(h, float)
    if np.dot(p[1] - p[0], np.cross(p[3] - p[0], p[4] - p[0])) < 0:
        h = [h[0], h[3], h[2], h[1], h[4], h[7], h[6], h[5]]
    return h


EDGE_2D = [[(0, 2), (2, 2), (2, 4), (0, 6)], [(2, 2), (4, 2), (4, 4), (2, 4)],
           [(4, 2), (6, 2), (6, 6), (4, 4)], [(2, 4), (4, 4), (6, 6), (0, 6)]]


def corner_template():
    hexes = [box(0, 0, 0, 2, 2, 2)]
    h = [(2, 0, 0), (6, 0, 0), (6, 6, 0), (2, 2, 0), (2, 0, 2), (6, 0, 6), (6, 6, 6), (2, 2, 2)]
    for _ in range(3):
        hexes.append(positive(h))
        h = [(q[2], q[0], q[1]) for q in h]
    return hexes


def edge_template():
    hexes = [box(0, 0, 0, 2, 2, 2), box(2, 0, 0, 4, 2, 2), box(4, 0, 0, 6, 2, 2)]
    wedge = [positive([(x, y, 0) for x, y in q] + [(x, y, y) for x, y in q]) for q in EDGE_2D]
    return hexes + wedge + [positive([(x, z, y) for x, y, z in h]) for h in wedge]


def face_template():
    hexes = [box(2 * i, 2 * j, 0, 2 * i + 2, 2 * j + 2, 2) for j in range(3) for i in range(3)]
    middle = [[(0, 2), (2, 2), (2, 3), (0, 4)], [(2, 2), (4, 2), (4, 3), (2, 3)],
              [(4, 2), (6, 2), (6, 4), (4, 3)], [(2, 3), (4, 3), (6, 4), (0, 4)]]
    hexes += [positive([(2, y, z) for y, z in q] + [(4, y, z) for y, z in q]) for q in middle]
    hexes.append(positive([(2, 0, 4), (4, 0, 4), (4, 6, 4), (2, 6, 4), (0, 0, 6), (6, 0, 6), (6, 6, 6), (0, 6, 6)]))
    side = [[(0, 0, 2), (2, 0, 2), (2, 2, 2), (0, 2, 2), (0, 0, 6), (2, 0, 4), (2, 2, 3), (0, 2, 4)],
            [(0, 2, 2), (2, 2, 2), (2, 4, 2), (0, 4, 2), (0, 2, 4), (2, 2, 3), (2, 4, 3), (0, 4, 4)],
            [(0, 4, 2), (2, 4, 2), (2, 6, 2), (0, 6, 2), (0, 4, 4), (2, 4, 3), (2, 6, 4), (0, 6, 6)],
            [(0, 2, 4), (2, 2, 3), (2, 4, 3), (0, 4, 4), (0, 0, 6), (2, 0, 4), (2, 6, 4), (0, 6, 6)]]
    return hexes + [positive(h) for h in side] + [positive([(6 - x, y, z) for x, y, z in h]) for h in side]


def corner_points(x):
    (a,) = x
    return {(2, 2, 2): (a, a, a)}


def edge_points(x):  # mirror x, and y = z
    a, b, c, d = x
    return {(2, 2, 2): (a, b, b), (4, 2, 2): (6 - a, b, b), (2, 4, 4): (c, d, d), (4, 4, 4): (6 - c, d, d)}


def face_points(x):  # mirror x and mirror y
    u, w, h1, p, q, h2 = x
    return {(2, 2, 2): (3 - u, 3 - w, h1), (4, 2, 2): (3 + u, 3 - w, h1), (2, 4, 2): (3 - u, 3 + w, h1),
            (4, 4, 2): (3 + u, 3 + w, h1), (2, 2, 3): (3 - p, 3 - q, h2), (4, 2, 3): (3 + p, 3 - q, h2),
            (2, 4, 3): (3 - p, 3 + q, h2), (4, 4, 3): (3 + p, 3 + q, h2)}


def measure(hexes, moved):
    placed = [[moved.get(p, p) for p in h] for h in hexes]
    return min(scaled_jacobian(h) for h in placed), max(condition(h) for h in placed)


def search(hexes, points, start, objective):
    def cost(x):
        return -objective(*measure(hexes, points(x)))
    best = None
    for trial in range(8):
        x0 = np.array(start, float) + np.random.RandomState(trial).uniform(-0.4, 0.4, len(start)) * (trial > 0)
        r = minimize(cost, x0, method='Nelder-Mead', options={'maxiter': 40000, 'maxfev': 40000, 'xatol': 1e-7, 'fatol': 1e-9})
        if best is None or r.fun < best.fun:
            best = r
    return best.x


def report(name, hexes, points, start, bound, used):
    sj, k = measure(hexes, points(start))
    print(f"{name}: at the lattice min SJ {sj:.3f}, condition {k:.2f}")
    x = search(hexes, points, start, lambda s, c: min(s, 1.8 / c))
    sj, k = measure(hexes, points(x))
    print(f"  best of min(SJ, 1.8 / condition): min SJ {sj:.3f}, condition {k:.2f} at {np.round(x, 3).tolist()}")
    x = search(hexes, points, start, lambda s, c: s - 10 * max(0.0, c - bound))
    sj, k = measure(hexes, points(x))
    print(f"  best with condition <= {bound}: min SJ {sj:.3f}, condition {k:.2f} at {np.round(x, 3).tolist()}")
    if used is not None:
        sj, k = measure(hexes, points(used))
        print(f"  as Templates.cpp places them (x 10 = sixtieths): min SJ {sj:.3f}, condition {k:.2f}")


report("corner", corner_template(), corner_points, [2], 3.0, None)
report("edge", edge_template(), edge_points, [2, 2, 2, 4], 2.5, [1.4, 2.3, 2.2, 4.3])
report("face", face_template(), face_points, [1, 1, 2, 1, 1, 3], 3.0, [1.2, 1.0, 1.7, 1.3, 1.0, 2.5])
