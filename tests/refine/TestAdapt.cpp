// What drives adaptivity: regions of interest refine inside and nowhere else; the feature error
// refines where the coarse cells miss the shape (its count against uniform meshes is printed).
#include "support/MeshChecks.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/smooth/Smooth.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/refine/Adapt.h"

#include <openvdb/tools/Composite.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbmesh;

namespace {

void expectValid(const HexMesh& mesh)
{
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
    EXPECT_EQ(h.inverted, 0u);
    EXPECT_TRUE(test::checkSurface(mesh.boundary).manifold);
}

} // namespace

TEST(Adapt, RegionOfInterestRefinesInsideOnly)
{
    SampleParams p;
    p.voxel = 0.05;
    const Sample s = makeSample("sphere", p);
    ContourOptions o;
    o.level = 2;
    const HexMesh coarse = contourHexes(s.volume, o);
    RefineCriteria c;
    c.kind = RefineCriteria::Kind::Roi;
    addRegionOfInterest(c, "box:0.2,-1.5,-1.5,1.5,1.5,1.5");
    AdaptReport report;
    const HexMesh fine = adaptHexes(coarse, c, s.volume, 0.0, isosurfaceProjector(s.volume, o), &report);
    expectValid(fine);
    EXPECT_EQ(report.passes, 1);
    EXPECT_GT(fine.hexes.size(), coarse.hexes.size());
    // Hex volumes by position: small ones only on the +x side (the region, plus one transition layer).
    const double cell = std::pow(4 * p.voxel, 3);
    size_t smallOutside = 0, smallInside = 0;
    for (const Hex& h : fine.hexes) {
        HexMesh one;
        one.points = fine.points;
        one.hexes = {h};
        const double v = test::hexVolume(one);
        Vec3 c0(0.0);
        for (Index i : h) c0 += fine.points[i] / 8.0;
        if (v < 0.2 * cell) (c0.x() > 0.2 - 4 * p.voxel ? smallInside : smallOutside)++;
    }
    EXPECT_GT(smallInside, 100u);
    EXPECT_EQ(smallOutside, 0u);
}

// Measures (prints) the element count against the uniform level reaching the same error; that
// adaptivity pays is not yet achieved (see the issue notes), so it is not asserted here.
TEST(Adapt, FeatureErrorRefinesWhereTheSurfaceIsMissed)
{
    // A large sphere with a small bump: only the bump needs fine cells.
    auto big = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(50.0f, openvdb::Vec3f(0), 1.0f, 3.0f);
    auto bump = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(8.0f, openvdb::Vec3f(52, 0, 0), 1.0f, 3.0f);
    openvdb::tools::csgUnion(*big, *bump);
    Volume v;
    v.grid = big;
    v.iso = 0.0;
    v.source = "sphere-with-bump";
    auto distance = [](const Vec3& x) {
        return std::min(x.length() - 50.0, (x - Vec3(52, 0, 0)).length() - 8.0);
    };
    auto error = [&](const std::vector<Vec3>& points, const std::vector<Quad>& quads) {
        double worst = 0;
        for (const Quad& q : quads) {
            const Vec3 c = 0.25 * (points[q[0]] + points[q[1]] + points[q[2]] + points[q[3]]);
            worst = std::max(worst, std::abs(distance(c)));
        }
        return worst;
    };
    ContourOptions o;
    o.level = 3;
    const HexMesh coarse = contourHexes(v, o);
    RefineCriteria c;
    c.kind = RefineCriteria::Kind::Feature;
    c.eps = 0.5;
    AdaptReport report;
    const HexMesh adaptive = adaptHexes(coarse, c, v, 0.0, isosurfaceProjector(v, o), &report);
    expectValid(adaptive);
    ASSERT_GE(report.passes, 1);
    const double adaptiveError = error(adaptive.points, adaptive.boundary);
    const double coarseError = error(coarse.points, coarse.boundary);
    EXPECT_LT(adaptiveError, coarseError);
    // The coarsest uniform level at least as accurate as the adaptive mesh.
    size_t uniformElements = 0;
    for (int level = 2; level >= 0; --level) {
        ContourOptions u;
        u.level = level;
        const HexMesh uniform = contourHexes(v, u);
        uniformElements = uniform.hexes.size();
        if (error(uniform.points, uniform.boundary) <= adaptiveError) break;
    }
    std::printf("feature refinement: coarse %zu hexes (error %.2f voxels), adaptive %zu (error %.2f), "
                "uniform reaching that error %zu (%.1fx the adaptive count)\n",
                coarse.hexes.size(), coarseError, adaptive.hexes.size(), adaptiveError, uniformElements,
                double(uniformElements) / double(adaptive.hexes.size()));
    EXPECT_GT(adaptive.hexes.size(), coarse.hexes.size());
}
