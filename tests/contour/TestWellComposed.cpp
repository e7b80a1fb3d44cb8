// The non-manifold repair (makeWellComposed) after its first scan reads again only the leaves
// around the points it adds: its result must be what full scans give. On random voxel sets that
// span leaf borders (many critical blocks, repairs that create leaves and chain over passes),
// the repaired set is well composed by a fresh full scan (it adds nothing more), and the surface
// points it returns are surfacePoints() of the repaired set.
#include "vdbmesh/contour/Domain.h"
#include "vdbmesh/contour/MaterialPoints.h"

#include <openvdb/tools/Prune.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

using namespace vdbmesh;
using namespace vdbmesh::contour;
using openvdb::Coord;

namespace {

/// A grid whose voxels in [lo, hi)^3 are material (-1) where a hash of the voxel is under
/// @a density (of 1000), background +1 elsewhere.
Volume randomVoxels(int lo, int hi, unsigned density, uint64_t seed)
{
    auto grid = openvdb::FloatGrid::create(1.0f);
    auto acc = grid->getAccessor();
    for (int x = lo; x < hi; ++x)
        for (int y = lo; y < hi; ++y)
            for (int z = lo; z < hi; ++z) {
                uint64_t h = (uint64_t(x + 1000) * 73856093u) ^ (uint64_t(y + 1000) * 19349663u) ^
                             (uint64_t(z + 1000) * 83492791u) ^ seed;
                h *= 0x9E3779B97F4A7C15ull;
                h ^= h >> 31;
                acc.setValue(Coord(x, y, z), (h % 1000) < density ? -1.0f : 1.0f);
            }
    return Volume{grid, 0.0, Inside::Below, "random voxels"};
}

openvdb::MaskTree voxelsOf(const openvdb::MaskTree& points)
{
    openvdb::MaskTree copy(points);
    copy.voxelizeActiveTiles();
    openvdb::tools::pruneInactive(copy);
    return copy;
}

} // namespace

TEST(WellComposed, RepairWithLocalRescansEqualsFullScans)
{
    size_t totalAdded = 0;
    int repaired = 0;
    // Boxes across the leaf borders at 0 and 8 and 16; sparse and dense material.
    for (unsigned density : {80u, 300u, 500u, 700u}) {
        for (uint64_t seed : {1ull, 2ull, 3ull}) {
            const Volume v = randomVoxels(-6, 21, density, seed);
            ContourOptions o;
            o.level = 0;
            const Domain domain = makeDomain(v, o, true);
            openvdb::MaskTree::Ptr points = materialPoints(domain, Voxelize::All);
            const size_t before = points->activeVoxelCount();
            openvdb::MaskTree::Ptr surface;
            const size_t added = makeWellComposed(*points, domain, &surface);
            const std::string what = "density " + std::to_string(density) + " seed " + std::to_string(seed);
            ASSERT_TRUE(surface) << what;
            EXPECT_EQ(points->activeVoxelCount(), before + added) << what;
            totalAdded += added;
            // Well composed by a fresh full scan: it finds nothing more to add.
            openvdb::MaskTree again(*points);
            openvdb::MaskTree::Ptr surfaceAgain;
            EXPECT_EQ(makeWellComposed(again, domain, &surfaceAgain), 0u) << what << ": still critical blocks";
            const openvdb::MaskTree::Ptr full = surfacePoints(*points);
            EXPECT_EQ(surface->activeVoxelCount(), full->activeVoxelCount()) << what;
            EXPECT_TRUE(voxelsOf(*surface).hasSameTopology(voxelsOf(*full))) << what;
            repaired += added > 0;
        }
    }
    // The cases do exercise the repair (many points, in most sets).
    EXPECT_GT(totalAdded, 100u);
    EXPECT_GE(repaired, 8);
}
