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
#include <cmath>
#include <limits>
#include <sstream>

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

/// level=auto by the sign test alone (no geometric tolerance), or with @a tolerance voxels.
ContourOptions autoLevel(double tolerance = std::numeric_limits<double>::infinity())
{
    ContourOptions o;
    o.autoLevel = true;
    o.levelTolerance = tolerance;
    return o;
}

} // namespace

TEST(StartingLevel, SphereGoesCoarse)
{
    SampleParams p;
    p.voxel = 0.02; // radius 50 voxels
    const Sample s = makeSample("sphere", p);
    const LevelChoice choice = selectStartingLevel(s.volume, autoLevel(), true);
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
    // The default tolerance picks a level at most as coarse, which keeps the handle too.
    ContourReport within;
    EXPECT_EQ(boundaryEuler(contourQuads(s.volume, autoLevel(0.4), &within).quads), std::vector<long>{0});
    EXPECT_LE(within.level, report.level);
}

TEST(StartingLevel, SmallCavityIsKept)
{
    auto solid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(40.0f, openvdb::Vec3f(0), 1.0f, 3.0f);
    auto cavity = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(4.0f, openvdb::Vec3f(10, 0, 0), 1.0f, 3.0f);
    openvdb::tools::csgDifference(*solid, *cavity);
    const Volume v{solid, 0.0, Inside::Below, "sphere-with-cavity"};
    ContourReport report;
    const HexMesh mesh = contourHexes(v, autoLevel(), &report);
    EXPECT_EQ(boundaryEuler(mesh.boundary), (std::vector<long>{2, 2}));
    EXPECT_GE(report.level, 1);
    EXPECT_LE(report.level, 2);
    ContourReport within;
    EXPECT_EQ(boundaryEuler(contourHexes(v, autoLevel(0.4), &within).boundary), (std::vector<long>{2, 2}));
    EXPECT_LE(within.level, report.level);
}

TEST(StartingLevel, SurfaceDeviationMeasuresTheDistanceToASphere)
{
    SampleParams p;
    p.voxel = 0.02; // radius 50 voxels
    const Sample s = makeSample("sphere", p);
    ContourOptions o;
    o.level = 3;
    const QuadMesh quads = contourQuads(s.volume, o);
    // The exact distance of the same points to the sphere (centre 0, radius 1).
    double exact = 0;
    auto distance = [&](const Vec3& x) { return std::abs(x.length() - 1.0) / p.voxel; };
    for (const Quad& q : quads.quads) {
        Vec3 centre(0.0);
        for (int c = 0; c < 4; ++c) {
            centre += 0.25 * quads.points[q[c]];
            exact = std::max(exact, distance(0.5 * (quads.points[q[c]] + quads.points[q[(c + 1) % 4]])));
        }
        exact = std::max(exact, distance(centre));
    }
    const double measured = surfaceDeviation(s.volume, 0.0, quads);
    EXPECT_GT(exact, 0.05); // coarse quads cut inside the sphere, so there is something to measure
    EXPECT_NEAR(measured, exact, 0.05 * exact + 0.02);
}

// The measure is of the level's resolution: a vertex the contour left off the surface (its
// validity passes do so where a projection would fold a quad) is measured on the surface.
TEST(StartingLevel, SurfaceDeviationMeasuresWithTheVerticesOnTheSurface)
{
    SampleParams p;
    p.voxel = 0.02;
    const Sample s = makeSample("sphere", p);
    ContourOptions o;
    o.level = 3;
    const QuadMesh quads = contourQuads(s.volume, o);
    const double onSurface = surfaceDeviation(s.volume, 0.0, quads);
    QuadMesh moved = quads;
    double worstMidpoint = 0; // the exact distance of the moved vertices' edge midpoints
    for (size_t v = 0; v < moved.points.size(); v += 97) {
        Vec3& x = moved.points[v];
        x *= 1.0 - 2.0 * p.voxel / x.length(); // 2 voxels inside, within the band
    }
    for (const Quad& q : moved.quads)
        for (int c = 0; c < 4; ++c)
            if (q[c] % 97 == 0) {
                const Vec3 m = 0.5 * (moved.points[q[c]] + moved.points[q[(c + 1) % 4]]);
                worstMidpoint = std::max(worstMidpoint, std::abs(m.length() - 1.0) / p.voxel);
            }
    EXPECT_GT(worstMidpoint, 0.9);
    EXPECT_NEAR(surfaceDeviation(s.volume, 0.0, moved), onSurface, 0.01);
}

// At voxel 0.0055 the torus's contour at levels 1 to 3 leaves a few vertices where the surface
// runs diagonally past a cell edge off the surface (up to 2.8 voxels at level 3): measured
// where they were, every level strayed over eps=0.2 and level 0 was chosen (19 million hexes
// where voxel 0.006 gives level 3).
TEST(StartingLevel, VerticesLeftOffTheSurfaceDoNotForceTheFinestLevel)
{
    SampleParams p;
    p.voxel = 0.0055;
    const Sample s = makeSample("torus", p);
    ContourOptions at;
    at.level = 1;
    const QuadMesh level1 = contourQuads(s.volume, at);
    double farthest = 0;
    for (const Vec3& x : level1.points) farthest = std::max(farthest, std::abs(s.distance(x)) / p.voxel);
    EXPECT_GT(farthest, 0.5); // the case this test is about
    ContourOptions o;
    o.levelTolerance = 0.2;
    const LevelChoice choice = selectStartingLevel(s.volume, o, true);
    EXPECT_GE(choice.level, 2) << choice.why;
}

TEST(StartingLevel, ChosenSurfaceStaysWithinTolerance)
{
    SampleParams p;
    p.voxel = 0.02;
    const Sample s = makeSample("sphere", p);
    ContourOptions topologyOnly;
    topologyOnly.levelTolerance = std::numeric_limits<double>::infinity();
    const int bound = selectStartingLevel(s.volume, topologyOnly, true).level;
    for (double tol : {0.1, 0.4, 1.0}) {
        ContourOptions o;
        o.levelTolerance = tol;
        const LevelChoice choice = selectStartingLevel(s.volume, o, true);
        EXPECT_LE(choice.level, bound) << choice.why;
        std::ostringstream eps;
        eps << "eps=" << tol;
        EXPECT_NE(choice.why.find(eps.str()), std::string::npos) << choice.why;
        auto deviationAt = [&](int level) {
            ContourOptions at;
            at.level = level;
            return surfaceDeviation(s.volume, 0.0, contourQuads(s.volume, at));
        };
        EXPECT_LE(deviationAt(choice.level), tol) << choice.why;
        // The next coarser level strays further (or breaks the topology).
        if (choice.level < bound) EXPECT_GT(deviationAt(choice.level + 1), tol) << choice.why;
    }
}

TEST(StartingLevel, TighterToleranceNeverChoosesACoarserLevel)
{
    const Sample s = makeSample("torus", SampleParams{});
    int previous = 100;
    for (double tol : {2.0, 0.5, 0.2, 0.05}) {
        ContourOptions o;
        o.levelTolerance = tol;
        const int level = selectStartingLevel(s.volume, o, false).level;
        EXPECT_LE(level, previous) << "eps=" << tol;
        previous = level;
    }
}

TEST(StartingLevel, ExteriorAndIntervalMeshesChooseTheirLevel)
{
    SampleParams p;
    p.voxel = 0.02;
    const Sample s = makeSample("sphere", p);
    ContourOptions exterior = autoLevel(0.4);
    exterior.region = Region::Exterior;
    exterior.sphereRadius = 2.0;
    ContourReport r;
    const HexMesh outside = contourHexes(s.volume, exterior, &r);
    EXPECT_GE(r.level, 1);
    EXPECT_EQ(boundaryEuler(outside.boundary), (std::vector<long>{2, 2})); // the sphere and the outer sphere

    ContourOptions interval = autoLevel(0.4);
    interval.region = Region::Interval;
    interval.iso = -0.04; // two voxels inside the narrow band on each side
    interval.iso2 = 0.04;
    const HexMesh shell = contourHexes(s.volume, interval, &r);
    EXPECT_EQ(boundaryEuler(shell.boundary), (std::vector<long>{2, 2}));
    // Both isosurfaces are within the tolerance at the chosen level.
    ContourOptions at;
    at.level = r.level;
    for (double iso : {-0.04, 0.04}) {
        at.iso = iso;
        EXPECT_LE(surfaceDeviation(s.volume, iso, contourQuads(s.volume, at)), 0.4) << r.notes.front();
    }
}

// The exterior is the interior's complement, tie margin included: at voxel 0.02 the torus's
// tangent planes z = +-0.4 run through grid points, whose values are float noise around the
// isovalue. With the margin toward the exterior those points were in neither domain, and level
// 1 failed the sign test there (level 0 for the exterior: 32 million hexes at voxel 0.012).
TEST(StartingLevel, ExteriorOfATorusTouchingGridPointsKeepsTheInteriorsLevel)
{
    SampleParams p;
    p.voxel = 0.02;
    const Sample s = makeSample("torus", p);
    ContourReport inside, outside;
    contourHexes(s.volume, autoLevel(0.4), &inside);
    ContourOptions exterior = autoLevel(0.4);
    exterior.region = Region::Exterior;
    const HexMesh mesh = contourHexes(s.volume, exterior, &outside);
    EXPECT_GE(inside.level, 2);
    EXPECT_EQ(outside.level, inside.level) << outside.notes.front();
    EXPECT_EQ(boundaryEuler(mesh.boundary), (std::vector<long>{0, 2})); // the torus and the outer sphere
}

// -quad level=auto hands back the surface the level choice measured instead of contouring the
// chosen level again: it must be exactly what contouring that level gives, with its report.
TEST(StartingLevel, AutoLevelQuadSurfaceIsTheChosenLevelsContour)
{
    SampleParams p;
    p.voxel = 0.02;
    for (const char* shape : {"sphere", "box"}) {
        const Sample s = makeSample(shape, p);
        ContourOptions o;
        o.autoLevel = true;
        ContourReport autoReport;
        const QuadMesh chosen = contourQuads(s.volume, o, &autoReport);
        ASSERT_GT(autoReport.level, 0) << shape << ": a tolerance-bound level above 0 was expected";
        ContourOptions fixed;
        fixed.level = autoReport.level;
        ContourReport fixedReport;
        const QuadMesh direct = contourQuads(s.volume, fixed, &fixedReport);
        EXPECT_EQ(chosen.quads, direct.quads) << shape;
        EXPECT_EQ(chosen.points, direct.points) << shape;
        EXPECT_EQ(chosen.tags, direct.tags) << shape;
        ASSERT_EQ(chosen.pointData.size(), direct.pointData.size());
        for (size_t i = 0; i < chosen.pointData.size(); ++i)
            EXPECT_EQ(chosen.pointData[i].values, direct.pointData[i].values) << chosen.pointData[i].name;
        EXPECT_EQ(autoReport.boundaryCells, fixedReport.boundaryCells);
        EXPECT_EQ(autoReport.projected, fixedReport.projected);
        // The contouring's stages are reported beside the level choice, once each.
        size_t starting = 0, vertices = 0;
        for (const auto& stage : autoReport.times.stages) {
            starting += stage.first == "starting level";
            vertices += stage.first == "cell vertices (QEF)";
        }
        EXPECT_EQ(starting, 1u);
        EXPECT_EQ(vertices, 1u);
        EXPECT_EQ(autoReport.notes.size(), fixedReport.notes.size() + 1) << "the level's reason, then the contour's notes";
    }
}
