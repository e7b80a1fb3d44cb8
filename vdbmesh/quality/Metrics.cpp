/// @file Metrics.cpp
/// @brief Corner and element metrics (Quality.h): the METHOD.md worst-corner definitions and
/// Verdict's definitions, written from Verdict's documented formulas (V_HexMetric.cpp,
/// V_QuadMetric.cpp, V_TriMetric.cpp) and checked number for number against VTK's Verdict by
/// tests/quality.

#include "vdbmesh/quality/Quality.h"

#include "vdbmesh/core/ElementGeometry.h"

#include <algorithm>
#include <cmath>

namespace vdbmesh {

namespace {

/// Verdict's thresholds (VERDICT_DBL_MIN / VERDICT_DBL_MAX): below the first a length or
/// determinant counts as zero, the second is the clamp for every value.
constexpr double kVerdictTiny = 1e-30;

/// Clamps a value into [-kMetricUndefined, kMetricUndefined]; NaN (0/0 on a collapsed corner)
/// becomes undefined.
double clampMetric(double v)
{
    if (std::isnan(v)) return kMetricUndefined;
    return std::max(-kMetricUndefined, std::min(v, kMetricUndefined));
}

/// Condition number of a 3x3 corner with columns a, b, c and determinant det > 0:
/// |J|_F |J^-1|_F / 3, with |J^-1|_F = |adj J|_F / det and the rows of adj J being the
/// pairwise cross products (the form Verdict uses, no explicit inverse).
double hexCondition(const Vec3& a, const Vec3& b, const Vec3& c, double det)
{
    const double normJ2 = a.lengthSqr() + b.lengthSqr() + c.lengthSqr();
    const double normAdj2 = a.cross(b).lengthSqr() + b.cross(c).lengthSqr() + c.cross(a).lengthSqr();
    return std::sqrt(normJ2 * normAdj2) / det / 3.0;
}

/// Oddy of a 3x3 corner with det > 0, from the metric tensor G = J^T J.
double hexOddy(const Vec3& a, const Vec3& b, const Vec3& c, double det)
{
    const double g11 = a.dot(a), g22 = b.dot(b), g33 = c.dot(c);
    const double g12 = a.dot(b), g13 = a.dot(c), g23 = b.dot(c);
    const double normG2 = g11 * g11 + g22 * g22 + g33 * g33 + 2.0 * (g12 * g12 + g13 * g13 + g23 * g23);
    const double normJ2 = g11 + g22 + g33;
    return (normG2 - normJ2 * normJ2 / 3.0) / std::pow(det, 4.0 / 3.0);
}

/// ((g11 - g22)^2 + 4 g12^2) / 2, the numerator of the 2D Oddy: |G|^2 - |J|^4 / 2.
double quadOddyNumerator(const Vec3& a, const Vec3& b)
{
    const double g11 = a.dot(a), g22 = b.dot(b), g12 = a.dot(b);
    return 0.5 * ((g11 - g22) * (g11 - g22) + 4.0 * g12 * g12);
}


/// Verdict's quad centre normal: the normalized cross product of the principal axes, which
/// is the normalized cross product of the diagonals. Zero for a quad with parallel diagonals.
Vec3 quadCentreNormal(const std::array<Vec3, 4>& x)
{
    Vec3 n = (x[2] - x[0]).cross(x[3] - x[1]);
    const double length = n.length();
    return length > 0 ? n / length : Vec3(0.0);
}

MetricValues hexMetricsWorstCorner(const std::array<Vec3, 8>& x)
{
    MetricValues worst{kMetricUndefined, kMetricUndefined, -kMetricUndefined, -kMetricUndefined};
    for (int i = 0; i < 8; ++i) {
        const auto e = hexCornerEdges(x, i);
        const MetricValues m = hexCornerMetrics(e[0], e[1], e[2]);
        worst[0] = std::min(worst[0], m[0]);
        worst[1] = std::min(worst[1], m[1]);
        worst[2] = std::max(worst[2], m[2]);
        worst[3] = std::max(worst[3], m[3]);
    }
    return worst;
}

MetricValues hexMetricsVerdict(const std::array<Vec3, 8>& x)
{
    // The 9 points: the centre (Jacobian scaled by 1/64 because its axes are 4x edges) and
    // the 8 corners.
    std::array<std::array<Vec3, 3>, 9> frames;
    frames[0] = hexCentreAxes(x);
    for (int i = 0; i < 8; ++i) frames[i + 1] = hexCornerEdges(x, i);

    double jacobian = kMetricUndefined, scaled = kMetricUndefined;
    double condition = 0.0, oddy = 0.0;
    bool zeroEdge = false;
    for (int p = 0; p < 9; ++p) {
        const Vec3 &a = frames[p][0], &b = frames[p][1], &c = frames[p][2];
        const double det = tripleProduct(a, b, c);
        jacobian = std::min(jacobian, p == 0 ? det / 64.0 : det);

        const double la = a.lengthSqr(), lb = b.lengthSqr(), lc = c.lengthSqr();
        if (la <= kVerdictTiny || lb <= kVerdictTiny || lc <= kVerdictTiny) zeroEdge = true;
        else scaled = std::min(scaled, det / std::sqrt(la * lb * lc));

        // Oddy at all 9 points, condition only at the corners.
        const double o = det > kVerdictTiny ? hexOddy(a, b, c, det) : kMetricUndefined;
        oddy = std::max(oddy, o);
        if (p > 0) {
            const double k = det > kVerdictTiny ? hexCondition(a, b, c, det) : kMetricUndefined;
            condition = std::max(condition, k);
        }
    }
    // Verdict gives up on a hex with a zero-length edge and reports VERDICT_DBL_MAX.
    if (zeroEdge) scaled = kMetricUndefined;
    return {clampMetric(jacobian), clampMetric(scaled), clampMetric(condition), clampMetric(oddy)};
}

MetricValues quadMetricsWorstCorner(const std::array<Vec3, 4>& x, const Vec3& normal)
{
    MetricValues worst{kMetricUndefined, kMetricUndefined, -kMetricUndefined, -kMetricUndefined};
    for (int i = 0; i < 4; ++i) {
        const MetricValues m = quadCornerMetrics(x[(i + 1) % 4] - x[i], x[(i + 3) % 4] - x[i], normal);
        worst[0] = std::min(worst[0], m[0]);
        worst[1] = std::min(worst[1], m[1]);
        worst[2] = std::max(worst[2], m[2]);
        worst[3] = std::max(worst[3], m[3]);
    }
    return worst;
}

/// Verdict's metrics of the triangle x0 x1 x2, used for a quad whose last two nodes coincide.
void triangleMetricsVerdict(const std::array<Vec3, 4>& x, MetricValues& out)
{
    const Vec3 v1 = x[1] - x[0], v2 = x[2] - x[0], v3 = x[2] - x[1];
    const double areaX2 = v1.cross(v2).length();
    out[0] = clampMetric(areaX2);

    // Scaled Jacobian: 2/sqrt(3) * 2 * area / (largest product of two edge lengths), 1 for
    // an equilateral triangle.
    const double l1 = v1.length(), l2 = v2.length(), l3 = v3.length();
    const double maxProduct = std::max({l1 * l2, l2 * l3, l1 * l3});
    out[1] = maxProduct < kVerdictTiny ? 0.0 : clampMetric(areaX2 * 2.0 / std::sqrt(3.0) / maxProduct);

    // Condition relative to the equilateral triangle.
    out[2] = areaX2 == 0.0 ? kMetricUndefined
                           : clampMetric((v1.dot(v1) + v2.dot(v2) - v1.dot(v2)) / (areaX2 * std::sqrt(3.0)));
}

MetricValues quadMetricsVerdict(const std::array<Vec3, 4>& x)
{
    MetricValues out{};

    // Oddy: every corner, from the Gram determinant g = |e1 x e2|^2 (unsigned).
    double oddy = 0.0;
    for (int i = 0; i < 4; ++i) {
        const Vec3 a = x[(i + 1) % 4] - x[i], b = x[(i + 3) % 4] - x[i];
        const double g = a.lengthSqr() * b.lengthSqr() - a.dot(b) * a.dot(b);
        oddy = std::max(oddy, g < kVerdictTiny ? kMetricUndefined : quadOddyNumerator(a, b) / g);
    }
    out[3] = clampMetric(oddy);

    if (x[3] == x[2]) { // exact comparison, as Verdict: a triangle stored as a quad
        triangleMetricsVerdict(x, out);
        return out;
    }

    const Vec3 n = quadCentreNormal(x);
    std::array<double, 4> area, length;
    for (int i = 0; i < 4; ++i) {
        const Vec3 a = x[(i + 1) % 4] - x[i], b = x[(i + 3) % 4] - x[i];
        area[i] = n.dot(a.cross(b));
        length[i] = a.length(); // edge i -> i+1
    }

    out[0] = clampMetric(std::min({area[0], area[1], area[2], area[3]}));

    if (*std::min_element(length.begin(), length.end()) < kVerdictTiny) {
        out[1] = 0.0;
    } else {
        double scaled = kMetricUndefined;
        for (int i = 0; i < 4; ++i) scaled = std::min(scaled, area[i] / (length[i] * length[(i + 3) % 4]));
        out[1] = clampMetric(scaled);
    }

    double condition = 0.0;
    for (int i = 0; i < 4; ++i) {
        const double sum = length[i] * length[i] + length[(i + 3) % 4] * length[(i + 3) % 4];
        condition = std::max(condition, area[i] < kVerdictTiny ? kMetricUndefined : sum / area[i] / 2.0);
    }
    out[2] = clampMetric(condition);
    return out;
}

} // namespace

const char* metricName(Metric m)
{
    switch (m) {
    case Metric::Jacobian: return "jacobian";
    case Metric::ScaledJacobian: return "scaled_jacobian";
    case Metric::Condition: return "condition";
    case Metric::Oddy: return "oddy";
    }
    return "unknown";
}

MetricValues hexCornerMetrics(const Vec3& e1, const Vec3& e2, const Vec3& e3)
{
    const double det = tripleProduct(e1, e2, e3);
    const double lengths = e1.length() * e2.length() * e3.length();
    const double scaled = lengths > 0 ? det / lengths : 0.0;
    // Undefined (not merely large) where the corner is inverted or flat: there is no
    // meaningful distance to the ideal corner, and optimizers must not trade it off.
    const double condition = det > 0 ? hexCondition(e1, e2, e3, det) : kMetricUndefined;
    const double oddy = det > 0 ? hexOddy(e1, e2, e3, det) : kMetricUndefined;
    return {clampMetric(det), clampMetric(scaled), clampMetric(condition), clampMetric(oddy)};
}

MetricValues quadCornerMetrics(const Vec3& e1, const Vec3& e2, const Vec3& normal)
{
    const double nLength = normal.length();
    const double det = nLength > 0 ? normal.dot(e1.cross(e2)) / nLength : 0.0;
    const double lengths = e1.length() * e2.length();
    const double scaled = lengths > 0 ? det / lengths : 0.0;
    // 2x2: |J^-1|_F = |J|_F / det, so kappa = |J|_F^2 / (2 det).
    const double condition = det > 0 ? (e1.lengthSqr() + e2.lengthSqr()) / (2.0 * det) : kMetricUndefined;
    const double oddy = det > 0 ? quadOddyNumerator(e1, e2) / (det * det) : kMetricUndefined;
    return {clampMetric(det), clampMetric(scaled), clampMetric(condition), clampMetric(oddy)};
}

MetricValues hexMetrics(const std::array<Vec3, 8>& x, Convention c)
{
    return c == Convention::Verdict ? hexMetricsVerdict(x) : hexMetricsWorstCorner(x);
}

MetricValues quadMetrics(const std::array<Vec3, 4>& x, Convention c)
{
    return c == Convention::Verdict ? quadMetricsVerdict(x) : quadMetricsWorstCorner(x, quadCentreNormal(x));
}

MetricValues quadMetrics(const std::array<Vec3, 4>& x, const Vec3& normal)
{
    return quadMetricsWorstCorner(x, normal);
}

} // namespace vdbmesh
