/// @file test_metrics.cpp
/// @brief Corner and element metrics: ideal elements, known shears, inversion, invariances,
/// and the corner formulas against a direct matrix computation (Eigen).

#include "QualityTestUtil.h"

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/quality/Quality.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>

using namespace vdbmesh;
using namespace vdbmesh::testing;

namespace {

constexpr int J = int(Metric::Jacobian), SJ = int(Metric::ScaledJacobian), K = int(Metric::Condition),
              O = int(Metric::Oddy);

/// The corner metrics straight from the definitions in METHOD.md section 5, with explicit
/// matrices: kappa = |J|_F |J^-1|_F / m, Oddy = (|J^T J|_F^2 - |J|_F^4 / m) / det^(4/m).
MetricValues referenceHexCorner(const Vec3& a, const Vec3& b, const Vec3& c)
{
    Eigen::Matrix3d m;
    m << a.x(), b.x(), c.x(), a.y(), b.y(), c.y(), a.z(), b.z(), c.z();
    const double det = m.determinant();
    const double f = m.norm();
    return {det, det / (a.length() * b.length() * c.length()), f * m.inverse().norm() / 3.0,
            ((m.transpose() * m).squaredNorm() - std::pow(f, 4) / 3.0) / std::pow(det, 4.0 / 3.0)};
}

MetricValues referenceQuadCorner(const Vec3& a, const Vec3& b, const Vec3& unitNormal)
{
    // Express the corner in an orthonormal frame of the plane orthogonal to the normal,
    // then use the 2x2 definitions.
    Vec3 t1 = a - unitNormal * unitNormal.dot(a);
    t1.normalize();
    const Vec3 t2 = unitNormal.cross(t1);
    Eigen::Matrix2d m;
    m << t1.dot(a), t1.dot(b), t2.dot(a), t2.dot(b);
    const double det = m.determinant();
    const double f = m.norm();
    return {det, det / (a.length() * b.length()), f * m.inverse().norm() / 2.0,
            ((m.transpose() * m).squaredNorm() - std::pow(f, 4) / 2.0) / (det * det)};
}

void expectNear(const MetricValues& got, const MetricValues& want, double tol)
{
    for (int k = 0; k < kMetricCount; ++k)
        EXPECT_NEAR(got[k], want[k], tol * std::max(1.0, std::abs(want[k]))) << metricName(Metric(k));
}

} // namespace

TEST(Metrics, Names)
{
    EXPECT_STREQ(metricName(Metric::Jacobian), "jacobian");
    EXPECT_STREQ(metricName(Metric::ScaledJacobian), "scaled_jacobian");
    EXPECT_STREQ(metricName(Metric::Condition), "condition");
    EXPECT_STREQ(metricName(Metric::Oddy), "oddy");
}

TEST(Metrics, UnitCubeIsIdealInBothConventions)
{
    for (Convention c : {Convention::WorstCorner, Convention::Verdict}) {
        const MetricValues m = hexMetrics(boxHex(), c);
        EXPECT_DOUBLE_EQ(m[J], 1.0);
        EXPECT_DOUBLE_EQ(m[SJ], 1.0);
        EXPECT_DOUBLE_EQ(m[K], 1.0);
        EXPECT_NEAR(m[O], 0.0, 1e-12);
    }
}

TEST(Metrics, ScaledCubeChangesOnlyTheJacobian)
{
    // Edge 2.5: Jacobian scales with volume, the shape metrics do not change.
    auto x = boxHex(2.5, 2.5, 2.5);
    for (Convention c : {Convention::WorstCorner, Convention::Verdict}) {
        const MetricValues m = hexMetrics(x, c);
        EXPECT_DOUBLE_EQ(m[J], 2.5 * 2.5 * 2.5);
        EXPECT_DOUBLE_EQ(m[SJ], 1.0);
        EXPECT_NEAR(m[K], 1.0, 1e-12);
        EXPECT_NEAR(m[O], 0.0, 1e-12);
    }
}

TEST(Metrics, BoxConditionAndOddyHaveClosedForms)
{
    // A 1 x 1 x 2 box: every corner J = diag(1,1,2).
    // kappa = sqrt(6) * sqrt(2.25) / 3; Oddy = (1+1+16 - 36/3) / 2^(4/3).
    const MetricValues m = hexMetrics(boxHex(1, 1, 2));
    EXPECT_NEAR(m[J], 2.0, 1e-14);
    EXPECT_NEAR(m[SJ], 1.0, 1e-14);
    EXPECT_NEAR(m[K], std::sqrt(6.0) * 1.5 / 3.0, 1e-14);
    EXPECT_NEAR(m[O], 6.0 / std::pow(2.0, 4.0 / 3.0), 1e-12);
}

TEST(Metrics, ShearedHexScaledJacobianIsSineOfAngle)
{
    for (double deg : {90.0, 60.0, 30.0, 10.0}) {
        const double t = deg * M_PI / 180.0;
        const MetricValues m = hexMetrics(shearedHex(t));
        EXPECT_NEAR(m[SJ], std::sin(t), 1e-12) << deg;
        EXPECT_NEAR(m[J], std::sin(t), 1e-12) << deg;
        EXPECT_GE(m[K], 1.0 - 1e-12);
    }
}

TEST(Metrics, HexCornerFormulasMatchMatrixDefinitions)
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int tested = 0;
    while (tested < 200) {
        const Vec3 a(1 + u(rng), u(rng), u(rng)), b(u(rng), 1 + u(rng), u(rng)), c(u(rng), u(rng), 1 + u(rng));
        if (tripleProduct(a, b, c) < 0.05) continue; // well away from inversion
        expectNear(hexCornerMetrics(a, b, c), referenceHexCorner(a, b, c), 1e-10);
        ++tested;
    }
}

TEST(Metrics, QuadCornerFormulasMatchMatrixDefinitions)
{
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int tested = 0;
    while (tested < 200) {
        const auto r = randomRotation(rng);
        const Vec3 a = r * Vec3(1 + u(rng), 0.5 * u(rng), 0), b = r * Vec3(0.5 * u(rng), 1 + u(rng), 0);
        const Vec3 n = r * Vec3(0, 0, 1);
        if (a.cross(b).dot(n) < 0.05) continue;
        // The normal need not be unit length.
        expectNear(quadCornerMetrics(a, b, 3.0 * n), referenceQuadCorner(a, b, n), 1e-10);
        ++tested;
    }
}

TEST(Metrics, InvertedCornerIsFlaggedAndUndefined)
{
    // Node 6 pulled through the element, past the centre towards node 0.
    auto x = boxHex();
    x[6] = Vec3(0.3, 0.3, 0.3);
    const MetricValues m = hexMetrics(x);
    EXPECT_LE(m[J], 0.0);
    EXPECT_LT(m[SJ], 0.0);
    EXPECT_FALSE(metricDefined(m[K]));
    EXPECT_FALSE(metricDefined(m[O]));
    EXPECT_EQ(m[K], kMetricUndefined);

    // A mirrored hex (top and bottom swapped) is inverted at every corner: scaled Jacobian -1.
    const auto c = boxHex();
    const std::array<Vec3, 8> mirrored{{c[4], c[5], c[6], c[7], c[0], c[1], c[2], c[3]}};
    for (Convention conv : {Convention::WorstCorner, Convention::Verdict}) {
        const MetricValues v = hexMetrics(mirrored, conv);
        EXPECT_DOUBLE_EQ(v[SJ], -1.0);
        EXPECT_DOUBLE_EQ(v[J], -1.0);
        EXPECT_EQ(v[K], kMetricUndefined);
    }

    // Every corner of the canonical order is right-handed: det > 0 on the unit cube.
    for (int i = 0; i < 8; ++i) {
        const auto& nb = kHexCornerNeighbours[i];
        EXPECT_GT(hexCornerMetrics(c[nb[0]] - c[i], c[nb[1]] - c[i], c[nb[2]] - c[i])[J], 0.0) << i;
    }
}

TEST(Metrics, MetricsAreInvariantUnderRotationAndTranslation)
{
    std::mt19937 rng(3);
    for (int n = 0; n < 20; ++n) {
        const auto x = randomHex(rng, 0.2);
        const auto r = randomRotation(rng);
        std::array<Vec3, 8> y;
        for (int k = 0; k < 8; ++k) y[k] = r * x[k] + Vec3(5, -3, 2);
        for (Convention c : {Convention::WorstCorner, Convention::Verdict})
            expectNear(hexMetrics(y, c), hexMetrics(x, c), 1e-9);
    }
}

TEST(Metrics, VerdictHexAddsTheCentreToTheCorners)
{
    // Verdict's Jacobian and scaled Jacobian are the min over corners and centre, its
    // condition the max over the corners only: so they relate to the worst-corner values so.
    std::mt19937 rng(5);
    for (int n = 0; n < 50; ++n) {
        const auto x = randomHex(rng, 0.3);
        const MetricValues w = hexMetrics(x, Convention::WorstCorner);
        const MetricValues v = hexMetrics(x, Convention::Verdict);
        EXPECT_LE(v[J], w[J]); // the same corner determinants, plus the centre
        EXPECT_LE(v[SJ], w[SJ] + 1e-12);
        if (w[J] > 0) {
            EXPECT_NEAR(v[K], w[K], 1e-12 * w[K]);
        }
        EXPECT_GE(v[O], w[O] - 1e-12 * std::max(1.0, w[O]));
    }
}

TEST(Metrics, UnitSquareAndShapes)
{
    const std::array<Vec3, 4> square{{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)}};
    for (Convention c : {Convention::WorstCorner, Convention::Verdict}) {
        const MetricValues m = quadMetrics(square, c);
        EXPECT_DOUBLE_EQ(m[J], 1.0);
        EXPECT_DOUBLE_EQ(m[SJ], 1.0);
        EXPECT_DOUBLE_EQ(m[K], 1.0);
        EXPECT_NEAR(m[O], 0.0, 1e-14);
    }
    // A 2 x 1 rectangle: kappa = (4 + 1) / (2 * 2), Oddy = (4 - 1)^2 / 2 / 4.
    const std::array<Vec3, 4> rect{{Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(2, 1, 0), Vec3(0, 1, 0)}};
    const MetricValues m = quadMetrics(rect);
    EXPECT_DOUBLE_EQ(m[J], 2.0);
    EXPECT_DOUBLE_EQ(m[K], 1.25);
    EXPECT_DOUBLE_EQ(m[O], 9.0 / 8.0);

    // A dart (non-convex): the reflex corner has negative area, so the quad is inverted.
    const std::array<Vec3, 4> dart{{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.2, 0.2, 0), Vec3(0, 1, 0)}};
    const MetricValues d = quadMetrics(dart);
    EXPECT_LT(d[J], 0.0);
    EXPECT_EQ(d[K], kMetricUndefined);
    // Verdict's Oddy stays finite there (it uses the unsigned Gram determinant).
    EXPECT_TRUE(metricDefined(quadMetrics(dart, Convention::Verdict)[O]));
}

TEST(Metrics, QuadWithGivenNormalDetectsFlip)
{
    const std::array<Vec3, 4> square{{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)}};
    EXPECT_DOUBLE_EQ(quadMetrics(square, Vec3(0, 0, 1))[SJ], 1.0);
    EXPECT_DOUBLE_EQ(quadMetrics(square, Vec3(0, 0, -1))[SJ], -1.0);
    EXPECT_EQ(quadMetrics(square, Vec3(0, 0, -1))[K], kMetricUndefined);
    // Its own normal cannot see a flip: a clockwise square is still perfect.
    const std::array<Vec3, 4> cw{{square[0], square[3], square[2], square[1]}};
    EXPECT_DOUBLE_EQ(quadMetrics(cw)[SJ], 1.0);
}

TEST(Metrics, DegenerateElementsGiveFiniteFlags)
{
    // A hex with a zero-length edge: Jacobian 0 (inverted by definition), condition undefined.
    auto x = boxHex();
    x[1] = x[0];
    const MetricValues w = hexMetrics(x);
    EXPECT_EQ(w[J], 0.0);
    EXPECT_EQ(w[K], kMetricUndefined);
    // Verdict reports VERDICT_DBL_MAX for the scaled Jacobian of such a hex.
    EXPECT_EQ(hexMetrics(x, Convention::Verdict)[SJ], kMetricUndefined);

    // A fully collapsed quad (all nodes equal): nothing is NaN.
    const std::array<Vec3, 4> point{{Vec3(1.0), Vec3(1.0), Vec3(1.0), Vec3(1.0)}};
    for (Convention c : {Convention::WorstCorner, Convention::Verdict})
        for (double v : quadMetrics(point, c)) EXPECT_FALSE(std::isnan(v));
}
