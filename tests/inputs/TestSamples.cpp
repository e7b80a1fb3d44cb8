/// @file TestSamples.cpp
/// @brief The built-in shapes: exact distances in the band, a complete band, signs deep
/// inside and far outside, the zero crossing where the surface is, and the enclosed volume.
#include "vdbmesh/core/Error.h"
#include "vdbmesh/inputs/Samples.h"

#include <openvdb/tools/Interpolation.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace vdbmesh;

namespace {

/// Interior volume from the level set: each voxel counts by the fraction of it below zero,
/// estimated as clamp(1/2 - phi/dx, 0, 1), so a surface through voxel centres (a box face at
/// a multiple of the voxel size) counts half, not all or nothing. Deep tiles count whole.
double interiorVolume(const openvdb::FloatGrid& grid)
{
    const double dx = grid.voxelSize().x();
    double count = 0;
    for (auto it = grid.tree().cbeginValueAll(); it; ++it)
        count += double(it.getVoxelCount()) * std::clamp(0.5 - double(*it) / dx, 0.0, 1.0);
    return count * dx * dx * dx;
}

class SampleTest : public ::testing::TestWithParam<std::string> {};

} // namespace

TEST_P(SampleTest, LevelSetMetadata)
{
    const Sample s = makeSample(GetParam());
    const Volume& v = s.volume;
    ASSERT_TRUE(v.grid);
    EXPECT_EQ(v.grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(v.iso, 0.0);
    EXPECT_EQ(v.inside, Inside::Below);
    EXPECT_EQ(v.source, "sample:" + GetParam());
    EXPECT_NEAR(v.grid->voxelSize().x(), 0.05, 1e-12);
    EXPECT_TRUE(v.grid->hasUniformVoxels());
    EXPECT_NEAR(v.grid->background(), 3.0 * 0.05, 1e-7);
    // world = index * voxel, no offset
    const auto w = v.grid->indexToWorld(openvdb::Coord(3, -2, 7));
    EXPECT_NEAR(w.x(), 0.15, 1e-12);
    EXPECT_NEAR(w.y(), -0.10, 1e-12);
    EXPECT_NEAR(w.z(), 0.35, 1e-12);
}

TEST_P(SampleTest, BandValuesAreTheExactDistance)
{
    const SampleParams params;
    const Sample s = makeSample(GetParam(), params);
    const auto& grid = *s.volume.grid;
    const double band = params.halfWidth * params.voxel;
    size_t active = 0;
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        ASSERT_TRUE(it.isVoxelValue()) << "active tile in a narrow band";
        const double exact = s.distance(grid.indexToWorld(it.getCoord()));
        ASSERT_NEAR(double(*it), exact, 1e-5) << "at " << it.getCoord();
        ASSERT_LT(std::abs(exact), band);
        ++active;
    }
    EXPECT_GT(active, 1000u);

    // The band is complete: every voxel near enough to the surface is active.
    openvdb::CoordBBox b = grid.evalActiveVoxelBoundingBox();
    b.expand(2);
    auto acc = grid.getConstAccessor();
    for (int i = b.min().x(); i <= b.max().x(); ++i)
        for (int j = b.min().y(); j <= b.max().y(); ++j)
            for (int k = b.min().z(); k <= b.max().z(); ++k) {
                const openvdb::Coord c(i, j, k);
                const double d = s.distance(grid.indexToWorld(c));
                if (std::abs(d) < 0.99 * band) {
                    ASSERT_TRUE(acc.isValueOn(c)) << c;
                }
                // Outside the band the sign must still be right (flood fill).
                if (std::abs(d) > 1.01 * band) {
                    ASSERT_EQ(acc.getValue(c) < 0, d < 0) << c;
                }
            }
}

TEST_P(SampleTest, InteriorVolumeMatchesExact)
{
    SampleParams params;
    params.voxel = 0.025;
    const Sample s = makeSample(GetParam(), params);
    // The fractional count is second-order accurate for smooth surfaces and exact for planes
    // through voxel centres; 0.2% is far below what a wrong-sign region or a band misplaced
    // by a fraction of a voxel would cost (~ area * voxel / 2, about 4% here).
    EXPECT_NEAR(interiorVolume(*s.volume.grid), s.exactVolume, 0.002 * s.exactVolume);
}

INSTANTIATE_TEST_SUITE_P(All, SampleTest, ::testing::ValuesIn(sampleNames()));

TEST(Samples, SignsDeepInsideAndFarOutside)
{
    auto value = [](const Sample& s, const Vec3& p) {
        const auto& g = *s.volume.grid;
        return g.tree().getValue(g.transform().worldToIndexCellCentered(p));
    };
    const Sample sphere = makeSample("sphere");
    EXPECT_LT(value(sphere, Vec3(0, 0, 0)), 0);
    EXPECT_GT(value(sphere, Vec3(3, 3, 3)), 0);
    const Sample torus = makeSample("torus");
    EXPECT_LT(value(torus, Vec3(1.0, 0, 0)), 0);  // middle of the tube
    EXPECT_GT(value(torus, Vec3(0, 0, 0)), 0);    // the hole
    const Sample box = makeSample("box");
    EXPECT_LT(value(box, Vec3(0, 0, 0)), 0);
    EXPECT_GT(value(box, Vec3(0.85, 0.65, 0.45)), 0);
    const Sample bubble = makeSample("bubble");
    EXPECT_LT(value(bubble, Vec3(0, 0, 0)), 0); // the neck, inside both balls
    EXPECT_LT(value(bubble, Vec3(-0.6, 0, 0)), 0);
    EXPECT_GT(value(bubble, Vec3(0, 0.9, 0)), 0); // just outside the crease ring (0.8)
}

TEST(Samples, ZeroCrossingIsOnTheSurface)
{
    const Sample s = makeSample("sphere");
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(
        *s.volume.grid);
    std::mt19937 rng(7);
    std::normal_distribution<double> n(0, 1);
    for (int t = 0; t < 50; ++t) {
        Vec3 dir(n(rng), n(rng), n(rng));
        dir.normalize();
        // Bisection on the trilinear interpolant between r=0.9 and r=1.1.
        double lo = 0.9, hi = 1.1;
        ASSERT_LT(sampler.wsSample(dir * lo), 0);
        ASSERT_GT(sampler.wsSample(dir * hi), 0);
        for (int i = 0; i < 40; ++i) {
            const double mid = 0.5 * (lo + hi);
            (sampler.wsSample(dir * mid) < 0 ? lo : hi) = mid;
        }
        // Trilinear interpolation of a sphere's distance is exact to O(voxel^2 / r).
        EXPECT_NEAR(lo, 1.0, 0.05 * 0.05);
    }
}

TEST(Samples, BoxHasSharpEdgesAndExactDistance)
{
    const Sample s = makeSample("box");
    const Vec3 h(0.8, 0.6, 0.4);
    EXPECT_NEAR(s.distance(Vec3(0.9, 0.7, 0.0)), 0.1 * std::sqrt(2.0), 1e-12); // edge region
    EXPECT_NEAR(s.distance(Vec3(0.9, 0.7, 0.5)), 0.1 * std::sqrt(3.0), 1e-12); // corner
    EXPECT_NEAR(s.distance(Vec3(0.0, 0.0, 0.0)), -0.4, 1e-12);
    EXPECT_NEAR(s.distance(Vec3(0.7, 0.0, 0.3)), -0.1, 1e-12);
    EXPECT_NEAR(s.exactVolume, 8 * h.x() * h.y() * h.z(), 1e-12);
}

/// The bubble's interior distance is the subtle one (the crease): compare it with a brute
/// force minimum over dense samples of the true boundary.
TEST(Samples, BubbleDistanceMatchesBruteForce)
{
    SampleParams p;
    const Sample s = makeSample("bubble", p);
    const double r = p.radius, d = p.separation;
    std::vector<Vec3> boundary;
    const int n = 120000;
    const double golden = M_PI * (3 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1 - 2 * (i + 0.5) / n, rho = std::sqrt(1 - z * z);
        const Vec3 u(z, rho * std::cos(golden * i), rho * std::sin(golden * i));
        const Vec3 a = Vec3(-0.5 * d, 0, 0) + u * r, b = Vec3(0.5 * d, 0, 0) + u * r;
        if ((a - Vec3(0.5 * d, 0, 0)).length() >= r) boundary.push_back(a);
        if ((b - Vec3(-0.5 * d, 0, 0)).length() >= r) boundary.push_back(b);
    }
    const double ringRadius = std::sqrt(r * r - 0.25 * d * d);
    for (int i = 0; i < 20000; ++i) {
        const double t = 2 * M_PI * i / 20000;
        boundary.emplace_back(0, ringRadius * std::cos(t), ringRadius * std::sin(t));
    }
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> ux(-1.7, 1.7), uy(-1.1, 1.1);
    int inside = 0;
    for (int t = 0; t < 300; ++t) {
        // Half of the points near the neck, where the crease decides the distance.
        const Vec3 q = t % 2 ? Vec3(ux(rng), uy(rng), uy(rng))
                             : Vec3(0.3 * ux(rng), uy(rng), uy(rng));
        double best = 1e9;
        for (const auto& b : boundary) best = std::min(best, (b - q).length());
        const double exact = s.distance(q);
        const bool in = (q - Vec3(-0.5 * d, 0, 0)).length() < r ||
                        (q - Vec3(0.5 * d, 0, 0)).length() < r;
        inside += in;
        // Sample spacing ~0.01 on the spheres bounds the brute-force excess.
        EXPECT_NEAR(std::abs(exact), best, 0.006) << q;
        EXPECT_EQ(exact < 0, in) << q;
    }
    EXPECT_GT(inside, 50);
    const double lens = M_PI * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12;
    EXPECT_NEAR(s.exactVolume, 2 * 4.0 / 3.0 * M_PI * r * r * r - lens, 1e-12);
}

TEST(Samples, CenterMovesTheShape)
{
    SampleParams p;
    p.center = Vec3(0.5, -1.0, 2.0);
    const Sample s = makeSample("sphere", p);
    const auto& g = *s.volume.grid;
    EXPECT_LT(g.tree().getValue(g.transform().worldToIndexCellCentered(p.center)), 0);
    EXPECT_GT(g.tree().getValue(g.transform().worldToIndexCellCentered(Vec3(0.0))), 0);
    EXPECT_NEAR(s.distance(p.center), -1.0, 1e-12);
}

TEST(Samples, BadRequestsAreUsageErrors)
{
    EXPECT_THROW(makeSample("cube"), UsageError);
    SampleParams p;
    p.voxel = 0;
    EXPECT_THROW(makeSample("sphere", p), UsageError);
    p = {};
    p.minor = 1.5;
    EXPECT_THROW(makeSample("torus", p), UsageError);
    p = {};
    p.separation = 2.5;
    EXPECT_THROW(makeSample("bubble", p), UsageError);
    p = {};
    p.voxel = 1e-5; // billions of band voxels: refused before allocating them
    EXPECT_THROW(makeSample("sphere", p), UsageError);
}
