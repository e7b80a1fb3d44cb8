// featureError reads the fine grid leaf block by leaf block and skips tile blocks where the
// gradient is exactly zero. Its result must be bit-identical to the plain algorithm, which reads
// every voxel of the cube (and a one-voxel border) through an accessor: compared here on random,
// non-aligned cubes of 0.5 to 40 voxels over a narrow-band level set, a dense generic grid and a
// grid made only of tiles of different values.
#include "vdbmesh/refine/Adapt.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace vdbmesh;

namespace {

/// The plain algorithm featureError had before reading by blocks (the reference).
double referenceFeatureError(const Volume& volume, double iso, const Vec3& point, double size)
{
    const auto& xform = volume.grid->transform();
    const Vec3 c = xform.worldToIndex(point);
    const double half = 0.5 * size / voxelSize(volume);
    if (half < 0.5) return 0.0;
    const auto acc = volume.grid->getConstAccessor();
    const Vec3 lo = c - Vec3(half), hi = c + Vec3(half);
    auto cornerOf = [&](int i) {
        return Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
    };
    double corner[8];
    for (int i = 0; i < 8; ++i) corner[i] = openvdb::tools::BoxSampler::sample(acc, cornerOf(i));
    if (volume.grid->getGridClass() == openvdb::GRID_LEVEL_SET) {
        const double band = 0.9 * std::abs(double(volume.grid->background()));
        bool outside = false;
        for (double v : corner) outside |= std::abs(v) >= band;
        if (outside) {
            auto f = [&](const Vec3& x) { return double(openvdb::tools::BoxSampler::sample(acc, x)); };
            const double f0 = f(c);
            const Vec3 g(0.5 * (f(c + Vec3(1, 0, 0)) - f(c - Vec3(1, 0, 0))),
                         0.5 * (f(c + Vec3(0, 1, 0)) - f(c - Vec3(0, 1, 0))),
                         0.5 * (f(c + Vec3(0, 0, 1)) - f(c - Vec3(0, 0, 1))));
            for (int i = 0; i < 8; ++i) corner[i] = f0 + g.dot(cornerOf(i) - c);
        }
    }
    double worst = 0.0;
    const openvdb::Coord a = openvdb::Coord::ceil(lo), b = openvdb::Coord::floor(hi);
    for (int z = a.z(); z <= b.z(); ++z)
        for (int y = a.y(); y <= b.y(); ++y)
            for (int x = a.x(); x <= b.x(); ++x) {
                auto at = [&](int dx, int dy, int dz) { return double(acc.getValue(openvdb::Coord(x + dx, y + dy, z + dz))); };
                const double f = at(0, 0, 0);
                const double gx = 0.5 * (at(1, 0, 0) - at(-1, 0, 0));
                const double gy = 0.5 * (at(0, 1, 0) - at(0, -1, 0));
                const double gz = 0.5 * (at(0, 0, 1) - at(0, 0, -1));
                const double g = std::sqrt(gx * gx + gy * gy + gz * gz);
                if (!(g > 1e-12) || std::abs(f - iso) > 2.0 * g) continue;
                const double u = (x - lo.x()) / (hi.x() - lo.x()), v = (y - lo.y()) / (hi.y() - lo.y()),
                             w = (z - lo.z()) / (hi.z() - lo.z());
                const double t = (1 - w) * ((1 - v) * ((1 - u) * corner[0] + u * corner[1]) +
                                            v * ((1 - u) * corner[2] + u * corner[3])) +
                                 w * ((1 - v) * ((1 - u) * corner[4] + u * corner[5]) +
                                      v * ((1 - u) * corner[6] + u * corner[7]));
                worst = std::max(worst, std::abs(f - t) / g);
            }
    return worst;
}

/// Compares featureError with the reference on @a count random cubes centred by @a centre
/// (index space), of 0.5 to 40 voxels; returns how many had a non-zero error.
template <typename Centre>
int compareOnRandomCubes(const Volume& volume, double iso, int count, Centre centre, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> size(0.5, 40.0);
    const double voxel = voxelSize(volume);
    int nonZero = 0;
    for (int n = 0; n < count; ++n) {
        const Vec3 world = volume.grid->transform().indexToWorld(centre(rng));
        const double edge = size(rng) * voxel;
        const double expected = referenceFeatureError(volume, iso, world, edge);
        EXPECT_EQ(featureError(volume, iso, world, edge), expected) << "cube " << n << " at " << world << " edge " << edge;
        nonZero += expected > 0.0;
    }
    return nonZero;
}

} // namespace

TEST(FeatureErrorBlocks, LevelSetSphereMatchesPlainAlgorithm)
{
    // Off-centre so the surface and the cubes cross negative coordinates and leaf boundaries anyhow.
    Volume volume;
    volume.grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(30.0f, openvdb::Vec3f(1.3f, -2.1f, 0.7f),
                                                                         0.5f, 3.0f);
    const double radius = 30.0 / 0.5;
    const Vec3 centre = volume.grid->transform().worldToIndex(Vec3(1.3, -2.1, 0.7));
    std::uniform_real_distribution<double> unit(-1.0, 1.0), offset(-6.0, 6.0);
    auto nearSurface = [&](std::mt19937& rng) {
        Vec3 d(unit(rng), unit(rng), unit(rng));
        if (d.length() < 1e-6) d = Vec3(1, 0, 0);
        return centre + d.unit() * (radius + offset(rng));
    };
    auto anywhere = [&](std::mt19937& rng) { return centre + Vec3(unit(rng), unit(rng), unit(rng)) * (radius + 20); };
    EXPECT_GT(compareOnRandomCubes(volume, 0.0, 400, nearSurface, 1), 300);
    compareOnRandomCubes(volume, 0.0, 200, anywhere, 2);
}

TEST(FeatureErrorBlocks, DenseGenericGridMatchesPlainAlgorithm)
{
    // Not a level set: a smooth function over a box (leaves everywhere, inactive ones too), a
    // tiled region beside it, and a scaled, shifted transform.
    Volume volume;
    volume.grid = openvdb::FloatGrid::create(-1.0f);
    volume.grid->setTransform(openvdb::math::Transform::createLinearTransform(0.7));
    volume.grid->transform().postTranslate(openvdb::Vec3d(0.31, -0.17, 0.05));
    auto& tree = volume.grid->tree();
    for (int x = -30; x <= 29; ++x)
        for (int y = -27; y <= 33; ++y)
            for (int z = -30; z <= 30; ++z) {
                const float f = float(std::sin(0.21 * x) + std::cos(0.17 * y) + 0.04 * z);
                if ((x + y + z) % 7 == 0) tree.setValueOff(openvdb::Coord(x, y, z), f);
                else tree.setValueOn(openvdb::Coord(x, y, z), f);
            }
    tree.fill(openvdb::CoordBBox(openvdb::Coord(32, -64, -64), openvdb::Coord(95, 63, 63)), 2.0f, true);
    std::uniform_real_distribution<double> coord(-40.0, 50.0);
    auto inBox = [&](std::mt19937& rng) { return Vec3(coord(rng), coord(rng), coord(rng)); };
    EXPECT_GT(compareOnRandomCubes(volume, 0.5, 400, inBox, 3), 200);
}

TEST(FeatureErrorBlocks, AdjacentTilesOfDifferentValuesMatchPlainAlgorithm)
{
    // Only tiles, no leaf: steps between tiles of different values have a gradient, which a
    // block read must see although no block there is a leaf.
    Volume volume;
    volume.grid = openvdb::FloatGrid::create(0.0f);
    auto& tree = volume.grid->tree();
    tree.fill(openvdb::CoordBBox(openvdb::Coord(0, -64, -64), openvdb::Coord(63, 63, 63)), 1.0f, true);
    tree.fill(openvdb::CoordBBox(openvdb::Coord(-64, -64, 0), openvdb::Coord(-1, 63, 127)), 0.75f, false);
    ASSERT_EQ(tree.leafCount(), 0u);
    std::uniform_real_distribution<double> coord(-30.0, 30.0), nearStep(-10.0, 10.0);
    auto nearX = [&](std::mt19937& rng) { return Vec3(nearStep(rng), coord(rng), coord(rng)); };
    auto nearZ = [&](std::mt19937& rng) { return Vec3(coord(rng), coord(rng), nearStep(rng)); };
    EXPECT_GT(compareOnRandomCubes(volume, 0.5, 200, nearX, 4), 100);
    EXPECT_GT(compareOnRandomCubes(volume, 0.375, 200, nearZ, 5), 50);
}
