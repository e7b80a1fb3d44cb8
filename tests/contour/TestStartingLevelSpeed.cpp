// The shortcuts of the automatic starting level give what the direct computations give: level
// k + 1's material points subsampled from level k's equal those classified from the grid, and
// the sign test that scans only the leaves holding both signs finds every failure a scan of
// all midpoints finds.
#include "vdbmesh/contour/Domain.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/contour/MaterialPoints.h"
#include "vdbmesh/contour/StartingLevel.h"
#include "vdbmesh/inputs/Samples.h"

#include <openvdb/tools/Prune.h>

#include <gtest/gtest.h>

#include <limits>
#include <sstream>
#include <string>
#include <vector>

using namespace vdbmesh;
using namespace vdbmesh::contour;
using openvdb::Coord;

namespace {

/// The points of @a points as leaf voxels only, so two sets compare by topology.
openvdb::MaskTree voxelsOf(const openvdb::MaskTree& points)
{
    openvdb::MaskTree copy(points);
    copy.voxelizeActiveTiles();
    openvdb::tools::pruneInactive(copy);
    return copy;
}

void expectSamePoints(const openvdb::MaskTree& expected, const openvdb::MaskTree& actual, const std::string& what)
{
    EXPECT_EQ(expected.activeVoxelCount(), actual.activeVoxelCount()) << what;
    EXPECT_TRUE(voxelsOf(expected).hasSameTopology(voxelsOf(actual))) << what;
}

Domain domainAt(const Volume& volume, ContourOptions o, int level)
{
    o.level = level;
    return makeDomain(volume, o, true);
}

struct Case {
    std::string name;
    Sample sample;
    ContourOptions options;
};

std::vector<Case> cases()
{
    SampleParams p;
    p.voxel = 0.05;
    std::vector<Case> all;
    all.push_back({"sphere", makeSample("sphere", p), {}});
    SampleParams off = p;
    off.center = Vec3(0.37, -0.21, 0.13); // material on both sides of 0 on some axes, not others
    all.push_back({"off-centre torus", makeSample("torus", off), {}});
    SampleParams box = p;
    box.voxel = 0.004;
    box.half = Vec3(0.8, 0.6, 0.6); // 400 x 300 x 300 voxels: tiles of 128^3 inside
    all.push_back({"box", makeSample("box", box), {}});
    ContourOptions exterior;
    exterior.region = Region::Exterior;
    exterior.sphereRadius = 1.7; // not on a coarse grid point
    all.push_back({"exterior", makeSample("sphere", p), exterior});
    ContourOptions interval;
    interval.region = Region::Interval;
    interval.iso = -0.1;
    interval.iso2 = 0.1;
    all.push_back({"interval", makeSample("bubble", p), interval});
    return all;
}

/// Ju et al.'s test on every midpoint of level k + 1's edges, faces and cubes (points of level
/// k with an odd coordinate) near the material: how many share no corner's sign, and the
/// smallest such.
struct Failures {
    size_t count = 0;
    Coord first{std::numeric_limits<int>::max()};
};

Failures bruteForceSignTest(const openvdb::MaskTree& points)
{
    openvdb::CoordBBox box;
    points.evalActiveVoxelBoundingBox(box);
    box.expand(2);
    const openvdb::tree::ValueAccessor<const openvdb::MaskTree> acc(points);
    Failures f;
    for (auto it = box.begin(); it; ++it) {
        const Coord q = *it;
        const bool odd[3] = {(q.x() & 1) != 0, (q.y() & 1) != 0, (q.z() & 1) != 0};
        if (!odd[0] && !odd[1] && !odd[2]) continue; // a coarse grid point
        const bool sign = acc.isValueOn(q);
        bool shared = false;
        for (int c = 0; c < 8 && !shared; ++c) {
            Coord corner = q;
            for (int a = 0; a < 3; ++a)
                if (odd[a]) corner[a] += (c >> a & 1) ? 1 : -1;
            shared = acc.isValueOn(corner) == sign;
        }
        if (shared) continue;
        ++f.count;
        if (q < f.first) f.first = q;
    }
    return f;
}

} // namespace

TEST(StartingLevelSpeed, CoarserPointsEqualTheGridsAtEveryLevel)
{
    for (const Case& c : cases()) {
        openvdb::MaskTree::Ptr chained = materialPoints(domainAt(c.sample.volume, c.options, 0), Voxelize::None);
        for (int level = 1; level <= 5; ++level) {
            const std::string what = c.name + " at level " + std::to_string(level);
            const Domain domain = domainAt(c.sample.volume, c.options, level);
            const openvdb::MaskTree::Ptr grid = materialPoints(domain, Voxelize::Boundary);
            ASSERT_FALSE(grid->empty()) << what; // else the comparison shows little
            // From level - 1 once, from the grid's points in each voxelization...
            const openvdb::MaskTree::Ptr finer = materialPoints(domainAt(c.sample.volume, c.options, level - 1), Voxelize::All);
            for (Voxelize v : {Voxelize::None, Voxelize::Boundary, Voxelize::All})
                expectSamePoints(*grid, *coarserMaterialPoints(*finer, v), what + ", voxelize " + std::to_string(int(v)));
            // ... and from level 0 through every level between (tiles as they fall).
            chained = coarserMaterialPoints(*chained, Voxelize::None);
            expectSamePoints(*grid, *chained, what + ", chained");
            // Boundary's promise: the points next to non-material ones are leaf voxels.
            const openvdb::MaskTree::Ptr boundary = coarserMaterialPoints(*finer, Voxelize::Boundary);
            expectSamePoints(*surfacePoints(*grid), *surfacePoints(*boundary), what + ", surface points");
            const openvdb::MaskTree::Ptr all = coarserMaterialPoints(*finer, Voxelize::All);
            EXPECT_EQ(all->activeTileCount(), 0u) << what;
        }
    }
}

TEST(StartingLevelSpeed, CoarserPointsOfAnEmptyLevelAreEmpty)
{
    SampleParams p;
    p.voxel = 0.05;
    p.radius = 0.1;                // 2 voxels around fine point (4, 4, 4): a level 2 point, and
    p.center = Vec3(0.2, 0.2, 0.2); // more than 2 voxels from every level 3 point
    const Sample s = makeSample("sphere", p);
    openvdb::MaskTree::Ptr points = materialPoints(domainAt(s.volume, {}, 0), Voxelize::None);
    for (int level = 1; level <= 4; ++level) {
        points = coarserMaterialPoints(*points, Voxelize::Boundary);
        EXPECT_EQ(points->empty(), materialPoints(domainAt(s.volume, {}, level), Voxelize::Boundary)->empty()) << level;
    }
    EXPECT_TRUE(points->empty());
}

TEST(StartingLevelSpeed, SignTestFindsWhatAScanOfEveryMidpointFinds)
{
    // A thin torus: some level changes its topology, and the choice says how many midpoints fail.
    SampleParams p;
    p.voxel = 0.02;
    p.minor = 0.1; // the tube is 10 voxels across
    p.center = Vec3(0.013, -0.027, 0.0);
    const Sample s = makeSample("torus", p);
    ContourOptions o;
    o.autoLevel = true;
    o.levelTolerance = std::numeric_limits<double>::infinity(); // the sign test alone
    int failing = -1;
    Failures expected;
    for (int k = 0; k < 6 && failing < 0; ++k) {
        expected = bruteForceSignTest(*materialPoints(domainAt(s.volume, {}, k), Voxelize::All));
        if (expected.count > 0) failing = k;
    }
    ASSERT_GE(failing, 0) << "no level changes the topology: the test cannot tell";
    const LevelChoice choice = selectStartingLevel(s.volume, o, true);
    EXPECT_EQ(choice.level, failing) << choice.why;
    const Domain domain = domainAt(s.volume, {}, failing);
    const Vec3 at = domain.indexToWorld(fine(expected.first, domain.stride).asVec3d());
    std::ostringstream why;
    why << expected.count << " sign-test failure(s), the first near world (" << at.x() << ", " << at.y() << ", "
        << at.z() << ")";
    EXPECT_NE(choice.why.find(why.str()), std::string::npos) << choice.why << "\nexpected: " << why.str();
}
