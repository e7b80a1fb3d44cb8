// The automatic starting level keeps the finest level's topology: a coarse level is chosen for a
// plain sphere, but not one that loses a thin handle or a small cavity.
#include "support/MeshChecks.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/contour/StartingLevel.h"
#include "vdbmesh/inputs/Samples.h"

#include <openvdb/tools/Composite.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <gtest/gtest.h>

#include <algorithm>

using namespace vdbmesh;

namespace {

std::vector<long> boundaryEuler(const std::vector<Quad>& quads)
{
    const test::SurfaceCheck c = test::checkSurface(quads);
    EXPECT_TRUE(c.manifold) << c.problem;
    std::vector<long> e = c.euler;
    std::sort(e.begin(), e.end());
    return e;
}

ContourOptions autoLevel()
{
    ContourOptions o;
    o.autoLevel = true;
    return o;
}

} // namespace

TEST(StartingLevel, SphereGoesCoarse)
{
    SampleParams p;
    p.voxel = 0.02; // radius 50 voxels
    const Sample s = makeSample("sphere", p);
    const LevelChoice choice = selectStartingLevel(s.volume, ContourOptions{}, true);
    EXPECT_GE(choice.level, 3) << choice.why;
    ContourReport report;
    const HexMesh mesh = contourHexes(s.volume, autoLevel(), &report);
    EXPECT_EQ(report.level, choice.level);
    EXPECT_EQ(boundaryEuler(mesh.boundary), std::vector<long>{2});
}

TEST(StartingLevel, ThinHandleIsKept)
{
    SampleParams p;
    p.voxel = 0.02;
    p.radius = 1.0;
    p.minor = 0.1; // the tube is 10 voxels across
    const Sample s = makeSample("torus", p);
    ContourReport report;
    const QuadMesh quads = contourQuads(s.volume, autoLevel(), &report);
    EXPECT_EQ(boundaryEuler(quads.quads), std::vector<long>{0});
    // The level above the chosen one really loses the handle (so the test can tell).
    ContourOptions coarser;
    coarser.level = report.level + 1;
    bool lost = true;
    try {
        const QuadMesh c = contourQuads(s.volume, coarser);
        const test::SurfaceCheck check = test::checkSurface(c.quads);
        lost = !(check.euler == std::vector<long>{0});
    } catch (const std::exception&) {
        lost = true; // no surface at all
    }
    EXPECT_TRUE(lost);
}

TEST(StartingLevel, SmallCavityIsKept)
{
    auto solid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(40.0f, openvdb::Vec3f(0), 1.0f, 3.0f);
    auto cavity = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(4.0f, openvdb::Vec3f(10, 0, 0), 1.0f, 3.0f);
    openvdb::tools::csgDifference(*solid, *cavity);
    Volume v;
    v.grid = solid;
    v.iso = 0.0;
    v.source = "sphere-with-cavity";
    ContourReport report;
    const HexMesh mesh = contourHexes(v, autoLevel(), &report);
    EXPECT_EQ(boundaryEuler(mesh.boundary), (std::vector<long>{2, 2}));
    EXPECT_GE(report.level, 1);
    EXPECT_LE(report.level, 2);
}
