// The contouring's fast quad validity test must decide as the plain scaled corner area does,
// against a given direction and, when asked, against the quad's own normal too.
#include "vdbmesh/core/ElementGeometry.h"

#include <gtest/gtest.h>

#include <random>

using namespace vdbmesh;

TEST(ElementGeometry, QuadCornersAboveDecidesAsTheScaledCornerArea)
{
    std::mt19937 random(7);
    std::uniform_real_distribution<double> jitter(-0.6, 0.6);
    const Quad quad{0, 1, 2, 3};
    const Vec3 up(0, 0, 1);
    size_t foldedInOwnPlane = 0, positiveBoth = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        // A unit square in z = 0, corners jittered in all three directions: some quads stay
        // convex, some fold against +z, some fold only in their own (tilted) plane.
        std::array<Vec3, 4> x{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
        for (Vec3& p : x) p += Vec3(jitter(random), jitter(random), 2 * jitter(random));
        const auto at = [&](Index i) { return x[i]; };
        for (double threshold : {1e-3, 0.2}) {
            const bool given = quadMinScaledCornerArea(quad, up, at) > threshold;
            EXPECT_EQ(quadCornersAbove(quad, up, at, threshold), given);
            const Vec3 own = (x[2] - x[0]).cross(x[3] - x[1]);
            const bool ownToo = given && quadMinScaledCornerArea(quad, own.unitSafe(), at) > threshold;
            EXPECT_EQ(quadCornersAbove(quad, up, at, threshold, true), ownToo);
            foldedInOwnPlane += given && !ownToo;
            positiveBoth += ownToo;
        }
    }
    // The jitter reaches all three outcomes, so each comparison above was exercised.
    EXPECT_GT(foldedInOwnPlane, 100u);
    EXPECT_GT(positiveBoth, 1000u);
}

TEST(ElementGeometry, HexCornersAndCentreAboveDecidesAsTheScaledJacobians)
{
    std::mt19937 random(11);
    std::uniform_real_distribution<double> jitter(-0.45, 0.45);
    const Hex hex{0, 1, 2, 3, 4, 5, 6, 7};
    const std::array<Vec3, 8> cube{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0),
                                   Vec3(0, 0, 1), Vec3(1, 0, 1), Vec3(1, 1, 1), Vec3(0, 1, 1)};
    size_t above = 0, below = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        std::array<Vec3, 8> x = cube;
        for (Vec3& p : x) p += Vec3(jitter(random), jitter(random), jitter(random));
        if (trial % 100 == 0) x[6] = x[0]; // folded: a corner on the opposite one
        const auto at = [&](Index i) { return x[i]; };
        for (double threshold : {1e-3, 0.3}) {
            const bool exact = hexMinScaledCornerJacobian(hex, at) > threshold &&
                               hexCenterScaledJacobian(hex, at) > threshold;
            EXPECT_EQ(hexCornersAndCentreAbove(hex, at, threshold), exact) << "trial " << trial;
            (exact ? above : below) += 1;
        }
    }
    EXPECT_GT(above, 1000u);
    EXPECT_GT(below, 1000u);
}
