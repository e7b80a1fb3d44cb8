/// @file QualityTestUtil.h
/// @brief Element generators shared by the quality tests: boxes, sheared boxes, randomly
/// distorted hexes and quads (fixed seeds), and small meshes built from them.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <openvdb/math/Mat3.h>

#include <array>
#include <cmath>
#include <random>

namespace vdbmesh::testing {

/// The canonical box [0,a]x[0,b]x[0,c] (VTK node order).
inline std::array<Vec3, 8> boxHex(double a = 1, double b = 1, double c = 1)
{
    return {{Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a, b, 0), Vec3(0, b, 0),
             Vec3(0, 0, c), Vec3(a, 0, c), Vec3(a, b, c), Vec3(0, b, c)}};
}

/// A parallelepiped with unit edges along x, (cos t, sin t, 0) and z: every corner has
/// Jacobian and scaled Jacobian sin t.
inline std::array<Vec3, 8> shearedHex(double t)
{
    const Vec3 u(1, 0, 0), v(std::cos(t), std::sin(t), 0), w(0, 0, 1);
    return {{Vec3(0.0), u, u + v, v, w, u + w, u + v + w, v + w}};
}

/// A random rotation (uniform quaternion), so tests do not only see axis-aligned elements.
inline openvdb::math::Mat3<double> randomRotation(std::mt19937& rng)
{
    std::normal_distribution<double> g(0.0, 1.0);
    double q[4];
    double n = 0;
    for (double& c : q) { c = g(rng); n += c * c; }
    n = std::sqrt(n);
    const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    return openvdb::math::Mat3<double>(
        1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
        2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
        2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y));
}

/// A box with random edge lengths, each node moved by up to @a noise, rotated and moved.
inline std::array<Vec3, 8> randomHex(std::mt19937& rng, double noise)
{
    std::uniform_real_distribution<double> size(0.5, 2.0), jitter(-noise, noise), shift(-10, 10);
    auto x = boxHex(size(rng), size(rng), size(rng));
    const auto r = randomRotation(rng);
    const Vec3 t(shift(rng), shift(rng), shift(rng));
    for (auto& p : x) p = r * (p + Vec3(jitter(rng), jitter(rng), jitter(rng))) + t;
    return x;
}

/// A unit square with random edge scale, nodes moved in-plane by up to @a noise and out of
/// plane by up to @a warp, rotated and moved.
inline std::array<Vec3, 4> randomQuad(std::mt19937& rng, double noise, double warp)
{
    std::uniform_real_distribution<double> size(0.5, 2.0), jitter(-noise, noise),
        lift(-warp, warp), shift(-10, 10);
    const double a = size(rng), b = size(rng);
    std::array<Vec3, 4> x{{Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a, b, 0), Vec3(0, b, 0)}};
    const auto r = randomRotation(rng);
    const Vec3 t(shift(rng), shift(rng), shift(rng));
    for (auto& p : x) p = r * (p + Vec3(jitter(rng), jitter(rng), lift(rng))) + t;
    return x;
}

/// A hex mesh of separate (unshared) elements, one per given hex.
template <typename Range>
HexMesh meshOfHexes(const Range& hexes)
{
    HexMesh mesh;
    for (const auto& x : hexes) {
        Hex h;
        for (int k = 0; k < 8; ++k) {
            h[k] = Index(mesh.points.size());
            mesh.points.push_back(x[k]);
        }
        mesh.hexes.push_back(h);
    }
    return mesh;
}

/// A structured n x n x n grid of unit hexes whose interior points are jittered by up to
/// @a noise (a shared-vertex mesh like the ones the mesher makes).
inline HexMesh jitteredGrid(int n, double noise, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-noise, noise);
    HexMesh mesh;
    auto id = [n](int i, int j, int k) { return Index((k * (n + 1) + j) * (n + 1) + i); };
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) {
                const bool inner = i > 0 && j > 0 && k > 0 && i < n && j < n && k < n;
                Vec3 p(i, j, k);
                if (inner) p += Vec3(jitter(rng), jitter(rng), jitter(rng));
                mesh.points.push_back(p);
            }
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                mesh.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                                      id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1),
                                      id(i, j + 1, k + 1)});
    return mesh;
}

} // namespace vdbmesh::testing
