/// @file ElementGeometry.h
/// @brief Corner tables of the canonical hex and quad, and the cheap validity tests the meshing
/// stages use while they move vertices (the full metrics live in vdbmesh/quality).
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <algorithm>
#include <array>
#include <limits>

namespace vdbmesh {

/// For each hex corner, its three edge neighbours in right-handed order, so that the corner's
/// Jacobian det[x_a - x, x_b - x, x_c - x] is positive for a positively oriented hex.
constexpr std::array<std::array<int, 3>, 8> kHexCornerNeighbours{{
    {1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7}, {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}}};

/// The 12 edges of the canonical hex.
constexpr std::array<std::array<int, 2>, 12> kHexEdges{{
    {0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};

inline double tripleProduct(const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)); }

/// Smallest scaled corner Jacobian (edge vectors normalized) of a hex; <= 0 means inverted.
template <typename PointAt>
double hexMinScaledCornerJacobian(const Hex& hex, PointAt&& pointAt)
{
    double worst = std::numeric_limits<double>::max();
    for (int c = 0; c < 8; ++c) {
        const Vec3 x = pointAt(hex[c]);
        Vec3 e[3];
        double lengths = 1.0;
        for (int k = 0; k < 3; ++k) {
            e[k] = pointAt(hex[kHexCornerNeighbours[c][k]]) - x;
            lengths *= e[k].length();
        }
        const double det = tripleProduct(e[0], e[1], e[2]);
        worst = std::min(worst, lengths > 0 ? det / lengths : -1.0);
    }
    return worst;
}

/// Scaled Jacobian at the hex centre (Verdict's principal axes): a hex can have positive corners
/// and still fold inside, which its centre shows.
template <typename PointAt>
double hexCenterScaledJacobian(const Hex& h, PointAt&& p)
{
    const Vec3 a = (p(h[1]) + p(h[2]) + p(h[5]) + p(h[6])) - (p(h[0]) + p(h[3]) + p(h[4]) + p(h[7]));
    const Vec3 b = (p(h[2]) + p(h[3]) + p(h[6]) + p(h[7])) - (p(h[0]) + p(h[1]) + p(h[4]) + p(h[5]));
    const Vec3 c = (p(h[4]) + p(h[5]) + p(h[6]) + p(h[7])) - (p(h[0]) + p(h[1]) + p(h[2]) + p(h[3]));
    const double lengths = a.length() * b.length() * c.length();
    return lengths > 0 ? tripleProduct(a, b, c) / lengths : -1.0;
}

/// Smallest scaled corner area of a quad, signed by the direction @a normal; <= 0 means inverted.
template <typename PointAt>
double quadMinScaledCornerArea(const Quad& quad, const Vec3& normal, PointAt&& pointAt)
{
    double worst = std::numeric_limits<double>::max();
    for (int c = 0; c < 4; ++c) {
        const Vec3 x = pointAt(quad[c]);
        const Vec3 a = pointAt(quad[(c + 1) % 4]) - x;
        const Vec3 b = pointAt(quad[(c + 3) % 4]) - x;
        const double lengths = a.length() * b.length();
        worst = std::min(worst, lengths > 0 ? a.cross(b).dot(normal) / lengths : -1.0);
    }
    return worst;
}

} // namespace vdbmesh
