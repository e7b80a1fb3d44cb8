// What drives adaptivity: regions of interest refine inside and nowhere else; the feature error
// refines where the coarse cells miss the shape, and reaches the accuracy of a uniform mesh with
// a small fraction of its elements (the ratio is printed and asserted).
#include "support/MeshChecks.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/smooth/Smooth.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/refine/Adapt.h"
#include "vdbmesh/refine/Templates.h"

#include <openvdb/tools/Composite.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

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

// Adaptivity pays: a large sphere with a small bump needs fine elements only at the bump. The
// adaptive mesh (feature error, from 8-voxel cells, two passes) is compared with the coarsest
// uniform mesh whose maximum boundary error is no larger. The error is the distance of the
// boundary face centres from the input's own isosurface (the level set's value there, in
// voxels): how far the mesh's surface strays between its vertices, which is what element size
// controls. Not the vertices (they are projected onto the isosurface, and the few the
// contouring could not project are kept as they are by refinement: printed), and not the
// analytic shape (printed too): the sampled union rounds the crease where the bump meets the
// sphere by a fraction of a voxel, an error of the data that no mesh of it can remove.
// eps = 0.8 voxels: the big sphere bends away from a flat 8-voxel cell by about 0.5 voxels
// (within tolerance), the bump by several (refined).
TEST(Adapt, FeatureRefinementReachesTheUniformErrorWithFarFewerElements)
{
    const float R = 48, r = 5;
    auto big = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(R, openvdb::Vec3f(0), 1.0f, 3.0f);
    auto bump = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(r, openvdb::Vec3f(R + 1, 0, 0), 1.0f, 3.0f);
    openvdb::tools::csgUnion(*big, *bump);
    const Volume v{big, 0.0, Inside::Below, "sphere-with-bump"};
    const auto acc = v.grid->getConstAccessor();
    auto levelSet = [&](const Vec3& x) {
        return std::abs(double(openvdb::tools::BoxSampler::sample(acc, v.grid->transform().worldToIndex(x))));
    };
    auto levelSetError = [&](const HexMesh& m) {
        double worst = 0;
        for (const Quad& q : m.boundary)
            worst = std::max(worst, levelSet(0.25 * (m.points[q[0]] + m.points[q[1]] + m.points[q[2]] + m.points[q[3]])));
        return worst;
    };
    auto vertexError = [&](const HexMesh& m) {
        double worst = 0;
        for (const Quad& q : m.boundary)
            for (Index i : q) worst = std::max(worst, levelSet(m.points[i]));
        return worst;
    };
    auto shapeError = [&](const HexMesh& m) {
        double worst = 0;
        auto at = [&](const Vec3& x) { return std::abs(std::min(x.length() - R, (x - Vec3(R + 1, 0, 0)).length() - r)); };
        for (const Quad& q : m.boundary) {
            worst = std::max(worst, at(0.25 * (m.points[q[0]] + m.points[q[1]] + m.points[q[2]] + m.points[q[3]])));
            for (Index i : q) worst = std::max(worst, at(m.points[i]));
        }
        return worst;
    };

    ContourOptions o;
    o.level = 3;
    const HexMesh coarse = contourHexes(v, o);
    RefineCriteria c;
    c.kind = RefineCriteria::Kind::Feature;
    c.eps = 0.8;
    c.depth = 2;
    AdaptReport report;
    const HexMesh adaptive = adaptHexes(coarse, c, v, 0.0, isosurfaceProjector(v, o), &report);
    expectValid(adaptive);
    ASSERT_GE(report.passes, 1);
    const double adaptiveError = levelSetError(adaptive);
    EXPECT_LT(adaptiveError, levelSetError(coarse));
    // The feature error flags the bump, not the whole sphere: a small part of the mesh changes.
    EXPECT_LT(adaptive.hexes.size(), 4 * coarse.hexes.size());

    // The coarsest uniform level at least as accurate (level 0 bounds it if none is).
    size_t uniformElements = 0;
    int uniformLevel = 0;
    double uniformError = 0, uniformShapeError = 0, uniformVertexError = 0;
    for (int level = 2; level >= 0; --level) {
        ContourOptions u;
        u.level = level;
        const HexMesh uniform = contourHexes(v, u);
        uniformElements = uniform.hexes.size();
        uniformLevel = level;
        uniformError = levelSetError(uniform);
        uniformShapeError = shapeError(uniform);
        uniformVertexError = vertexError(uniform);
        if (uniformError <= adaptiveError) break;
    }
    const double ratio = double(adaptive.hexes.size()) / double(uniformElements);
    std::printf("adaptivity: coarse level 3 %zu hexes (face error %.2f voxels), adaptive %zu hexes in %d passes "
                "(face error %.2f; vertices %.2f; to the analytic shape %.2f), coarsest uniform as good: level %d, "
                "%zu hexes (face error %.2f; vertices %.2f; shape %.2f): adaptive / uniform = %.3f\n",
                coarse.hexes.size(), levelSetError(coarse), adaptive.hexes.size(), report.passes, adaptiveError,
                vertexError(adaptive), shapeError(adaptive), uniformLevel, uniformElements, uniformError,
                uniformVertexError, uniformShapeError, ratio);
    // (If no uniform level reaches the adaptive error, level 0 is a lower bound of what it takes.)
    EXPECT_LT(ratio, 0.5);
}

namespace {

/// Largest ratio of two edges of one element, over @a elements.
template <typename Element, typename Point, typename Edges>
double worstEdgeRatio(const std::vector<Element>& elements, const std::vector<Point>& points, const Edges& edges)
{
    double worst = 1.0;
    for (const Element& e : elements) {
        double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
        for (const auto& edge : edges) {
            const auto& a = points[e[edge[0]]];
            const auto& b = points[e[edge[1]]];
            double l2 = 0.0;
            for (size_t k = 0; k < a.size(); ++k) l2 += (double(a[k]) - double(b[k])) * (double(a[k]) - double(b[k]));
            lo = std::min(lo, std::sqrt(l2));
            hi = std::max(hi, std::sqrt(l2));
        }
        worst = std::max(worst, hi / lo);
    }
    return worst;
}


/// Vec3 as an indexable point for worstEdgeRatio.
std::vector<std::array<double, 3>> asArrays(const std::vector<Vec3>& points)
{
    std::vector<std::array<double, 3>> out(points.size());
    for (size_t i = 0; i < points.size(); ++i) out[i] = {points[i].x(), points[i].y(), points[i].z()};
    return out;
}

} // namespace

// A second pass that refined the first pass's transition elements would stack a transition
// inside a transition: elements spanning two levels (on this box, quads with edges 5.4 times
// apart). Instead their parents are refined whole in a rerun of the first pass, and no element
// has edges further apart than the templates' own elements on a unit cell (quads 3, hexes 4.96)
// times those of the coarse mesh (1.5). (For hexes the ratio tells less: the placed interior
// points of the edge and face templates already make long diagonals, 4.96 against 4.99 for
// the nested hexes here; the reruns say the rule acted.)
TEST(Adapt, LaterPassesRefineNoTransitionElementOfAnEarlierOne)
{
    double quadBound = 1.0, hexBound = 1.0;
    for (unsigned p = 0; p < 16; ++p) {
        const QuadTemplate& t = quadTemplate(std::uint8_t(p));
        quadBound = std::max(quadBound, worstEdgeRatio(t.quads, t.points, kQuadEdges));
    }
    for (unsigned p = 0; p < 256; ++p)
        if (hexPatternAdmissible(std::uint8_t(p))) {
            const HexTemplate& t = hexTemplate(std::uint8_t(p));
            hexBound = std::max(hexBound, worstEdgeRatio(t.hexes, t.points, kHexEdges));
        }
    std::printf("templates' worst edge ratio: quads %.3f, hexes %.3f\n", quadBound, hexBound);
    ASSERT_LT(quadBound, 3.01);
    ASSERT_LT(hexBound, 5.0);

    SampleParams p;
    p.voxel = 0.01;
    const Sample s = makeSample("box", p); // flat faces: the templates' positions are kept
    ContourOptions o;
    o.level = 3;
    RefineCriteria c;
    c.kind = RefineCriteria::Kind::Roi;
    addRegionOfInterest(c, "sphere:0,0,0.4,0.25");
    c.depth = 2;
    const SurfaceProjector project = isosurfaceProjector(s.volume, o);

    // A parent's own edges differ (the box's boundary layer: 1.5), and its parts inherit that.
    const QuadMesh coarseQuads = contourQuads(s.volume, o);
    const HexMesh coarseHexes = contourHexes(s.volume, o);
    quadBound *= worstEdgeRatio(coarseQuads.quads, asArrays(coarseQuads.points), kQuadEdges);
    hexBound *= worstEdgeRatio(coarseHexes.hexes, asArrays(coarseHexes.points), kHexEdges);

    AdaptReport quadReport;
    const QuadMesh quads = adaptQuads(coarseQuads, c, s.volume, 0.0, project, &quadReport);
    EXPECT_EQ(quadReport.passes, 2);
    EXPECT_GE(quadReport.reruns, 1u);
    const double quadRatio = worstEdgeRatio(quads.quads, asArrays(quads.points), kQuadEdges);
    EXPECT_LE(quadRatio, quadBound * 1.01);

    AdaptReport hexReport;
    const HexMesh hexes = adaptHexes(coarseHexes, c, s.volume, 0.0, project, &hexReport);
    expectValid(hexes);
    EXPECT_EQ(hexReport.passes, 2);
    EXPECT_GE(hexReport.reruns, 1u);
    const double hexRatio = worstEdgeRatio(hexes.hexes, asArrays(hexes.points), kHexEdges);
    EXPECT_LE(hexRatio, hexBound * 1.01);
    std::printf("two passes on the box: worst edge ratio quads %.3f (%zu reruns), hexes %.3f (%zu reruns)\n",
                quadRatio, quadReport.reruns, hexRatio, hexReport.reruns);
}
