/// @file test_jacobian_bound.cpp
/// @brief The whole-element Jacobian bound against dense sampling of det J, on random hexes
/// from good to folded, including ones Verdict's 9 points call valid that fold inside.

#include "QualityTestUtil.h"

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/quality/JacobianBound.h"
#include "vdbmesh/quality/Quality.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace vdbmesh {
namespace {

using testing::boxHex;
using testing::randomHex;

/// The smallest det J on a (n+1)^3 lattice of the unit cube.
double sampledMinimum(const std::array<Vec3, 8>& x, int n)
{
    double least = std::numeric_limits<double>::max();
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j)
            for (int k = 0; k <= n; ++k)
                least = std::min(least, hexJacobianAt(x, Vec3(i, j, k) / double(n)));
    return least;
}

TEST(JacobianBound, CoefficientsReproduceTheDeterminant)
{
    std::mt19937 rng(7);
    for (int trial = 0; trial < 50; ++trial) {
        const auto x = randomHex(rng, 0.4);
        const auto b = hexJacobianCoefficients(x);
        // The tensor Bernstein form evaluated at random points equals det J there.
        std::uniform_real_distribution<double> unit(0, 1);
        for (int s = 0; s < 10; ++s) {
            const double u = unit(rng), v = unit(rng), w = unit(rng);
            const auto basis = [](double t, int i) { return i == 0 ? (1 - t) * (1 - t) : i == 1 ? 2 * t * (1 - t) : t * t; };
            double value = 0;
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j)
                    for (int k = 0; k < 3; ++k) value += b[9 * i + 3 * j + k] * basis(u, i) * basis(v, j) * basis(w, k);
            const double exact = hexJacobianAt(x, Vec3(u, v, w));
            EXPECT_NEAR(value, exact, 1e-12 * (1 + std::abs(exact)));
        }
        // Corner coefficients are the corner Jacobians of the metrics.
        for (int c = 0; c < 8; ++c) {
            const auto e = hexCornerEdges(x, c);
            const int i = kOnFarFace[c][0] ? 2 : 0, j = kOnFarFace[c][1] ? 2 : 0, k = kOnFarFace[c][2] ? 2 : 0;
            EXPECT_NEAR(b[9 * i + 3 * j + k], tripleProduct(e[0], e[1], e[2]), 1e-12);
        }
    }
}

TEST(JacobianBound, BoxIsPositiveWithItsVolumeAsBound)
{
    const auto r = hexJacobianBound(boxHex(1, 2, 3));
    EXPECT_EQ(r.validity, HexValidity::Positive);
    EXPECT_NEAR(r.lower, 6.0, 1e-12);
    EXPECT_NEAR(r.sampled, 6.0, 1e-12);
    EXPECT_NEAR(hexScaledJacobianLowerBound(boxHex(1, 2, 3), 2), 1.0, 1e-12);
}

TEST(JacobianBound, AgreesWithDenseSamplingOnRandomHexes)
{
    std::mt19937 rng(2026);
    int counts[3] = {0, 0, 0};
    int foldedInside = 0; // positive at Verdict's 9 points, negative somewhere inside
    for (int trial = 0; trial < 8000; ++trial) {
        const double noise = trial % 4 == 0 ? 0.1 : trial % 4 == 1 ? 0.3 : trial % 4 == 2 ? 0.45 : 0.6;
        const auto x = randomHex(rng, noise);
        const HexJacobianBound r = hexJacobianBound(x);
        const double dense = sampledMinimum(x, 16);
        ++counts[int(r.validity)];
        // The bound is below every value (once the search ran to the end: a Negative one stops
        // at the first negative value), and the sample is a value at its point.
        if (r.validity != HexValidity::Negative) EXPECT_LE(r.lower, dense + 1e-12) << trial;
        EXPECT_NEAR(r.sampled, hexJacobianAt(x, r.at), 1e-12) << trial;
        if (r.validity == HexValidity::Positive) {
            EXPECT_GT(dense, 0) << trial;
            EXPECT_GT(r.lower, 0) << trial;
        }
        if (r.validity == HexValidity::Negative) EXPECT_LE(r.sampled, 0) << trial;
        // Dense sampling finding a negative value means the hex is not Positive.
        if (dense < 0) EXPECT_NE(r.validity, HexValidity::Positive) << trial;
        const bool verdictValid = hexMetrics(x, Convention::Verdict)[int(Metric::Jacobian)] > 0;
        if (verdictValid && dense < 0) {
            ++foldedInside;
            EXPECT_EQ(r.validity, HexValidity::Negative) << trial;
        }
    }
    // The sample covers all three outcomes' interesting parts: valid, folded, folded inside.
    EXPECT_GT(counts[int(HexValidity::Positive)], 2000);
    EXPECT_GT(counts[int(HexValidity::Negative)], 200);
    EXPECT_GT(foldedInside, 5);
    EXPECT_LT(counts[int(HexValidity::Undecided)], 10);
}

} // namespace
} // namespace vdbmesh
