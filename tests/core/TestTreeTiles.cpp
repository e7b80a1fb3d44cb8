/// countMaterialVoxels against the tree-wide value iterator it replaced, on trees with tiles at
/// every level: a level set's inactive interior, active and inactive fills, a root tile.
#include "vdbmesh/core/MemoryBudget.h"

#include <openvdb/tools/LevelSetSphere.h>

#include <gtest/gtest.h>

#include <cstdint>

namespace {

/// Every value of the tree, each tile counted by the voxels it stands for (the old way).
std::uint64_t referenceCount(const openvdb::FloatGrid& grid, double iso, bool above)
{
    const float f = float(iso);
    std::uint64_t count = 0;
    for (auto it = grid.tree().cbeginValueAll(); it; ++it) {
        const float v = *it;
        if (above ? v > f : v < f) count += it.getVoxelCount();
    }
    return count;
}

openvdb::FloatGrid::Ptr tiledGrid()
{
    openvdb::initialize();
    auto grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(40.0f, openvdb::Vec3f(0), 1.0f, 3.0f);
    auto& tree = grid->tree();
    // Lower-node tiles (8^3) and upper-node tiles (128^3), active and not, and a root tile.
    tree.fill(openvdb::CoordBBox(openvdb::Coord(512), openvdb::Coord(512 + 255)), -2.0f, true);
    tree.fill(openvdb::CoordBBox(openvdb::Coord(-1024), openvdb::Coord(-1024 + 127)), 5.0f, false);
    tree.fill(openvdb::CoordBBox(openvdb::Coord(2048, 0, 0), openvdb::Coord(2048 + 15, 7, 7)), -1.0f, true);
    tree.fill(openvdb::CoordBBox(openvdb::Coord(8192), openvdb::Coord(8192 + 4095)), 0.5f, false);
    return grid;
}

} // namespace

TEST(TreeTiles, MaterialCountMatchesTheValueIterator)
{
    const auto grid = tiledGrid();
    for (const double iso : {0.0, -1.5, 0.25, 1.0, 10.0})
        for (const bool above : {false, true})
            EXPECT_EQ(vdbmesh::countMaterialVoxels(*grid, iso, above), referenceCount(*grid, iso, above))
                << "iso " << iso << (above ? " above" : " below");
    // The root tile alone holds 4096^3 voxels: it must be counted.
    EXPECT_GT(vdbmesh::countMaterialVoxels(*grid, 1.0, false), std::uint64_t(4096) * 4096 * 4096);
}
