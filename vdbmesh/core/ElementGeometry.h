/// @file ElementGeometry.h
/// @brief Corner tables of the canonical hex and quad, and the cheap validity tests the meshing
/// stages use while they move vertices (the full metrics live in vdbmesh/quality).
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace vdbmesh {

/// For each hex corner, its three edge neighbours in right-handed order, so that the corner's
/// Jacobian det[x_a - x, x_b - x, x_c - x] is positive for a positively oriented hex.
constexpr std::array<std::array<int, 3>, 8> kHexCornerNeighbours{{
    {1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7}, {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}}};

/// The 12 edges of the canonical hex.
constexpr std::array<std::array<int, 2>, 12> kHexEdges{{
    {0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};
/// The 4 edges of a quad.
constexpr std::array<std::array<int, 2>, 4> kQuadEdges{{{0, 1}, {1, 2}, {2, 3}, {3, 0}}};

/// Smallest scaled corner Jacobian an element may have and count as valid, in contouring and
/// refinement alike.
constexpr double kMinValidCorner = 1e-3;

inline double tripleProduct(const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)); }

namespace detail {

/// scaledJacobianFails(...) from the value itself; rare, so kept out of line (the test below
/// inlines into its loops).
template <int n>
[[gnu::noinline]] bool scaledJacobianFailsExactly(double det, const double (&squared)[n], double threshold)
{
    double lengths = 1.0;
    for (int k = 0; k < n; ++k) lengths *= std::sqrt(squared[k]);
    const double value = lengths > 0 ? det / lengths : -1.0;
    return value <= threshold;
}

/// Whether a scaled Jacobian det / (|e_1| ... |e_n|), with edge vectors of squared lengths
/// @a squared[0..n), in that order (the lengths multiplied left to right, as the metrics above
/// do), is <= @a threshold; a NaN value fails nothing, as std::min skips it there.
template <int n>
inline bool scaledJacobianFails(double det, const double (&squared)[n], double threshold)
{
    // det <= 0: the value is det / lengths <= 0 or -1, under a positive threshold.
    if (det <= 0) return true;
    // Compared squared, without the square roots and the division: the value is det / lengths
    // within a few rounding errors, so outside a 1e-9 relative band around the threshold the
    // squared comparison decides as the exact value would (normal-range magnitudes only).
    double p = squared[0];
    for (int k = 1; k < n; ++k) p *= squared[k];
    const double dd = det * det;
    if ((p > 1e-200) & (p < 1e200) & (dd > 1e-200) & (dd < 1e200)) {
        const double bound = p * (threshold * threshold);
        if (dd > bound * (1 + 1e-9)) return false;
        if (dd < bound * (1 - 1e-9)) return true;
    }
    return scaledJacobianFailsExactly(det, squared, threshold);
}

} // namespace detail

/// Per hex corner and centre axis (hexCentreAxes): whether the corner is on the axis's far face,
/// where it counts +1 (else -1).
constexpr std::array<std::array<bool, 3>, 8> kOnFarFace = [] {
    std::array<std::array<bool, 3>, 8> far{};
    for (int c = 0; c < 8; ++c)
        far[c] = {c == 1 || c == 2 || c == 5 || c == 6, c == 2 || c == 3 || c == 6 || c == 7, c >= 4};
    return far;
}();

/// The centre principal axes of a hex (Verdict's "efg" vectors), each 4x the mean edge vector
/// in its direction, from its eight points @a x (anything indexable by corner).
template <typename Points>
std::array<Vec3, 3> hexCentreAxes(const Points& x)
{
    return {{(x[1] + x[2] + x[5] + x[6]) - (x[0] + x[3] + x[4] + x[7]),
             (x[2] + x[3] + x[6] + x[7]) - (x[0] + x[1] + x[4] + x[5]),
             (x[4] + x[5] + x[6] + x[7]) - (x[0] + x[1] + x[2] + x[3])}};
}

/// Edge vectors of hex corner @a i in kHexCornerNeighbours order.
template <typename Points>
std::array<Vec3, 3> hexCornerEdges(const Points& x, int i)
{
    const auto& n = kHexCornerNeighbours[i];
    return {{x[n[0]] - x[i], x[n[1]] - x[i], x[n[2]] - x[i]}};
}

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
    const Vec3 x[8] = {p(h[0]), p(h[1]), p(h[2]), p(h[3]), p(h[4]), p(h[5]), p(h[6]), p(h[7])};
    const auto axes = hexCentreAxes(x);
    const double lengths = axes[0].length() * axes[1].length() * axes[2].length();
    return lengths > 0 ? tripleProduct(axes[0], axes[1], axes[2]) / lengths : -1.0;
}

/// hexMinScaledCornerJacobian(hex) > threshold && hexCenterScaledJacobian(hex) > threshold,
/// for a positive @a threshold, with the same outcome but mostly without square roots or
/// divisions: the validity test of hex contouring and refinement, run on every boundary hex.
template <typename PointAt>
bool hexCornersAndCentreAbove(const Hex& hex, PointAt&& pointAt, double threshold)
{
    const Vec3 x[8] = {pointAt(hex[0]), pointAt(hex[1]), pointAt(hex[2]), pointAt(hex[3]),
                       pointAt(hex[4]), pointAt(hex[5]), pointAt(hex[6]), pointAt(hex[7])};
    for (int c = 0; c < 8; ++c) {
        Vec3 e[3];
        double squared[3];
        for (int k = 0; k < 3; ++k) {
            e[k] = x[kHexCornerNeighbours[c][k]] - x[c];
            squared[k] = e[k].lengthSqr();
        }
        if (detail::scaledJacobianFails(tripleProduct(e[0], e[1], e[2]), squared, threshold)) return false;
    }
    const auto axes = hexCentreAxes(x);
    const double squared[3] = {axes[0].lengthSqr(), axes[1].lengthSqr(), axes[2].lengthSqr()};
    return !detail::scaledJacobianFails(tripleProduct(axes[0], axes[1], axes[2]), squared, threshold);
}

/// A quad's own unit normal: the normalized cross product of its diagonals (the normal Verdict
/// signs quad corners by); zero for a quad whose diagonals are parallel.
template <typename PointAt>
Vec3 quadOwnNormal(const Quad& quad, PointAt&& pointAt)
{
    const Vec3 n = (pointAt(quad[2]) - pointAt(quad[0])).cross(pointAt(quad[3]) - pointAt(quad[1]));
    const double length = n.length();
    return length > 0 ? n / length : Vec3(0.0);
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

/// quadMinScaledCornerArea(quad, normal, pointAt) > threshold, for a positive @a threshold,
/// with the same outcome in every case but mostly without square roots or divisions: the
/// validity test of the contouring stage, run on every boundary quad several times.
/// With @a ownNormalToo, the corners must also pass against the quad's own unit normal (the
/// normalized cross product of its diagonals, the normal Verdict signs quad corners by): a quad
/// can be positive against a given direction and still fold in its own plane. (That part
/// decides as quadMinScaledCornerArea against quadOwnNormal would, except within rounding of
/// the threshold: the unit normal's length is folded into the corner's lengths.)
template <typename PointAt>
bool quadCornersAbove(const Quad& quad, const Vec3& normal, PointAt&& pointAt, double threshold,
                      bool ownNormalToo = false)
{
    const Vec3 p[4] = {pointAt(quad[0]), pointAt(quad[1]), pointAt(quad[2]), pointAt(quad[3])};
    // Corner c's vectors are edge c and minus edge c - 1. Rounding is symmetric, so x - y is
    // exactly -(y - x) and a x (-e) exactly e x a: every value below has the bits of its
    // counterpart in quadMinScaledCornerArea, from four edges instead of eight vectors. The
    // edges are kept by coordinate and the four corners worked out before any test (Vec3's
    // own cross and dot, spelled out in their order of operations), which the compiler keeps
    // in registers and pairs: this test runs on every boundary quad at least once.
    double ex[4], ey[4], ez[4], squared[4], cx[4], cy[4], cz[4];
    for (int c = 0; c < 4; ++c) {
        const Vec3& a = p[c];
        const Vec3& b = p[(c + 1) % 4];
        ex[c] = b.x() - a.x();
        ey[c] = b.y() - a.y();
        ez[c] = b.z() - a.z();
        squared[c] = ex[c] * ex[c] + ey[c] * ey[c] + ez[c] * ez[c];
    }
    for (int c = 0; c < 4; ++c) {
        const int before = (c + 3) % 4;
        cx[c] = ey[before] * ez[c] - ez[before] * ey[c];
        cy[c] = ez[before] * ex[c] - ex[before] * ez[c];
        cz[c] = ex[before] * ey[c] - ey[before] * ex[c];
    }
    const auto passes = [&](const Vec3& n) {
        for (int c = 0; c < 4; ++c) {
            const double q = cx[c] * n.x() + cy[c] * n.y() + cz[c] * n.z();
            const double pair[2] = {squared[c], squared[(c + 3) % 4]};
            if (detail::scaledJacobianFails(q, pair, threshold)) return false;
        }
        return true;
    };
    if (!passes(normal)) return false;
    if (!ownNormalToo) return true;
    // Against the own normal N unnormalized: the corner's value is (e x f).N / (|e| |f| |N|),
    // the three lengths a scaled Jacobian's (so no square root, no division). Corners positive
    // against the given normal make N point its way (their sum is twice it), so N = 0 means a
    // degenerate quad, which fails here.
    const Vec3 own = (p[2] - p[0]).cross(p[3] - p[1]);
    const double ownSquared = own.lengthSqr();
    for (int c = 0; c < 4; ++c) {
        const double q = cx[c] * own.x() + cy[c] * own.y() + cz[c] * own.z();
        const double lengths[3] = {squared[c], squared[(c + 3) % 4], ownSquared};
        if (detail::scaledJacobianFails(q, lengths, threshold)) return false;
    }
    return true;
}

} // namespace vdbmesh
