/// @file JacobianBound.cpp
/// @brief hexJacobianBound (JacobianBound.h): Bernstein coefficients of a hex's Jacobian
/// determinant and their subdivision.

#include "vdbmesh/quality/JacobianBound.h"

#include "vdbmesh/core/ElementGeometry.h"

#include <algorithm>
#include <limits>
#include <vector>

namespace vdbmesh {

namespace {

using Coefficients = std::array<double, 27>;

/// The derivative of the trilinear map along one axis is bilinear in the two others: the
/// four edge vectors along that axis, at (0,0), (1,0), (0,1), (1,1) of the other two axes in
/// their order (u before v before w).
struct EdgeVectors {
    Vec3 e00, e10, e01, e11;
    Vec3 at(double s, double t) const
    {
        return e00 * ((1 - s) * (1 - t)) + e10 * (s * (1 - t)) + e01 * ((1 - s) * t) + e11 * (s * t);
    }
};

struct Tangents {
    EdgeVectors u, v, w; ///< x_u(v, w), x_v(u, w), x_w(u, v)
};

/// The mean length of the four edge vectors.
double meanLength(const EdgeVectors& e)
{
    return 0.25 * (e.e00.length() + e.e10.length() + e.e01.length() + e.e11.length());
}

Tangents tangentsOf(const std::array<Vec3, 8>& x)
{
    return {{x[1] - x[0], x[2] - x[3], x[5] - x[4], x[6] - x[7]},
            {x[3] - x[0], x[2] - x[1], x[7] - x[4], x[6] - x[5]},
            {x[4] - x[0], x[5] - x[1], x[7] - x[3], x[6] - x[2]}};
}

double jacobianAt(const Tangents& t, double u, double v, double w)
{
    return tripleProduct(t.u.at(v, w), t.v.at(u, w), t.w.at(u, v));
}

constexpr int index(int i, int j, int k) { return 9 * i + 3 * j + k; }

/// Splits the quadratic lines of @a b along one axis (index stride @a stride) at 1/2 into
/// @a low and @a high (de Casteljau).
void splitAxis(const Coefficients& b, int stride, Coefficients& low, Coefficients& high)
{
    for (int n = 0; n < 27; ++n) {
        if ((n / stride) % 3 != 0) continue; // the first point of each line along the axis
        const double b0 = b[n], b1 = b[n + stride], b2 = b[n + 2 * stride];
        const double mid = 0.25 * (b0 + 2 * b1 + b2);
        low[n] = b0;
        low[n + stride] = 0.5 * (b0 + b1);
        low[n + 2 * stride] = mid;
        high[n] = mid;
        high[n + stride] = 0.5 * (b1 + b2);
        high[n + 2 * stride] = b2;
    }
}

/// Splits @a b in 8: along u, then each half along v, then each quarter along w; eighths[e]
/// has bit 2 of e the u half, bit 1 the v half, bit 0 the w half.
void splitInEight(const Coefficients& b, Coefficients (&eighths)[8])
{
    Coefficients halves[2], quarters[4];
    splitAxis(b, 9, halves[0], halves[1]);
    for (int a = 0; a < 2; ++a) splitAxis(halves[a], 3, quarters[2 * a], quarters[2 * a + 1]);
    for (int q = 0; q < 4; ++q) splitAxis(quarters[q], 1, eighths[2 * q], eighths[2 * q + 1]);
}

double leastAfterSplits(const Coefficients& b, int depth)
{
    if (depth == 0) return *std::min_element(b.begin(), b.end());
    Coefficients eighths[8];
    splitInEight(b, eighths);
    double least = std::numeric_limits<double>::max();
    for (const Coefficients& e : eighths) least = std::min(least, leastAfterSplits(e, depth - 1));
    return least;
}

struct Piece {
    Coefficients b;
    Vec3 origin; ///< its corner 0 in the unit cube
    double size; ///< its side
    int depth;
};

} // namespace

double hexJacobianAt(const std::array<Vec3, 8>& x, const Vec3& uvw)
{
    return jacobianAt(tangentsOf(x), uvw.x(), uvw.y(), uvw.z());
}

Coefficients hexJacobianCoefficients(const std::array<Vec3, 8>& x)
{
    const Tangents t = tangentsOf(x);
    // Each tangent at the 3x3 lattice of the two axes it varies along (9 bilinear evaluations
    // per tangent, not one per lattice point).
    Vec3 du[3][3], dv[3][3], dw[3][3];
    for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) {
            du[a][c] = t.u.at(0.5 * a, 0.5 * c); // (v, w)
            dv[a][c] = t.v.at(0.5 * a, 0.5 * c); // (u, w)
            dw[a][c] = t.w.at(0.5 * a, 0.5 * c); // (u, v)
        }
    Coefficients b;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) b[index(i, j, k)] = tripleProduct(du[j][k], dv[i][k], dw[i][j]);
    // Values to coefficients, one axis at a time: the end coefficients are the end values.
    for (int stride : {9, 3, 1})
        for (int n = 0; n < 27; ++n) {
            if ((n / stride) % 3 != 0) continue;
            b[n + stride] = 2 * b[n + stride] - 0.5 * (b[n] + b[n + 2 * stride]);
        }
    return b;
}

double hexJacobianLowerBound(const std::array<Vec3, 8>& x, int depth)
{
    return leastAfterSplits(hexJacobianCoefficients(x), depth);
}

double hexScaledJacobianLowerBound(const std::array<Vec3, 8>& x, int depth)
{
    const Tangents t = tangentsOf(x);
    const double lengths = meanLength(t.u) * meanLength(t.v) * meanLength(t.w);
    return lengths > 0 ? leastAfterSplits(hexJacobianCoefficients(x), depth) / lengths : -1.0;
}

HexJacobianBound hexJacobianBound(const std::array<Vec3, 8>& x, int maxDepth)
{
    HexJacobianBound r;
    const Coefficients b = hexJacobianCoefficients(x);
    const double least = *std::min_element(b.begin(), b.end());
    if (least > 0) { // nearly every element of a mesh: no subdivision, no allocation
        r.lower = least;
        r.sampled = b[0];
        for (int c = 1; c < 8; ++c) {
            const int i = (c & 1) ? 2 : 0, j = (c & 2) ? 2 : 0, k = (c & 4) ? 2 : 0;
            if (b[index(i, j, k)] < r.sampled) {
                r.sampled = b[index(i, j, k)];
                r.at = Vec3(i, j, k) * 0.5;
            }
        }
        return r;
    }
    r.lower = std::numeric_limits<double>::max();
    r.sampled = std::numeric_limits<double>::max();
    std::vector<Piece> stack;
    stack.push_back({b, Vec3(0.0), 1.0, 0});
    bool undecided = false;
    while (!stack.empty()) {
        const Piece piece = stack.back();
        stack.pop_back();
        // The corner coefficients are values of det J: the lowest is a sample.
        for (int c = 0; c < 8; ++c) {
            const int i = (c & 1) ? 2 : 0, j = (c & 2) ? 2 : 0, k = (c & 4) ? 2 : 0;
            const double value = piece.b[index(i, j, k)];
            if (value < r.sampled) {
                r.sampled = value;
                r.at = piece.origin + Vec3(i, j, k) * (0.5 * piece.size);
            }
        }
        const double least = *std::min_element(piece.b.begin(), piece.b.end());
        if (least > 0) {
            r.lower = std::min(r.lower, least);
            continue;
        }
        if (r.sampled <= 0) {
            r.lower = std::min(r.lower, least);
            r.validity = HexValidity::Negative;
            return r;
        }
        if (piece.depth == maxDepth) {
            r.lower = std::min(r.lower, least);
            undecided = true;
            continue;
        }
        Coefficients eighths[8];
        splitInEight(piece.b, eighths);
        const double half = 0.5 * piece.size;
        for (int e = 0; e < 8; ++e) {
            const Vec3 offset((e >> 2) & 1, (e >> 1) & 1, e & 1);
            stack.push_back({eighths[e], piece.origin + offset * half, half, piece.depth + 1});
        }
    }
    r.validity = undecided ? HexValidity::Undecided : HexValidity::Positive;
    return r;
}

} // namespace vdbmesh
