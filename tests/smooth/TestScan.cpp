// Quality improvement on a real MRI head scan (volpack's brainsmall.den, Debian package
// libvolpack1-dev): thin, noisy structures whose QEF vertices are mostly "features" and whose
// boundary quads fold at creases. With the buffer layer, no hex may stay inverted, the worst
// scaled Jacobian must rise above the contoured mesh's, and the boundary must come closer to
// the isosurface than the contouring left it. A sub-box of the scan keeps the test fast.
#include "SmoothTestUtil.h"
#include "support/BrainScan.h"
#include "support/MeshChecks.h"
#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/inputs/ReadVolume.h"
#include "vdbmesh/refine/Adapt.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Clip.h>
#include <tbb/global_control.h>

#include <iostream>

using namespace vdbmesh;

namespace {

using test::brainScan;
using test::kBrainIso;

/// The scan cut to the index box [lo, hi] (outside it the background, so the cut is a flat face).
Volume brainBox(const openvdb::Vec3d& lo, const openvdb::Vec3d& hi)
{
    Volume v = brainScan();
    const openvdb::math::Transform& xform = v.grid->transform();
    v.grid = openvdb::tools::clip(*v.grid, openvdb::BBoxd(xform.indexToWorld(lo), xform.indexToWorld(hi)));
    return v;
}

/// The shortest hex edge of @a m.
double shortestHexEdge(const HexMesh& m)
{
    double shortest = 1e300;
    for (const Hex& h : m.hexes)
        for (const auto& e : kHexEdges) shortest = std::min(shortest, (m.points[h[e[0]]] - m.points[h[e[1]]]).length());
    return shortest;
}

/// The scan at level 2 with its projector; refined() contours it and refines by the criteria
/// (the contoured hex count into @a contouredHexes).
struct LevelTwoScan {
    Volume volume = brainScan();
    ContourOptions options = [] {
        ContourOptions co;
        co.level = 2;
        return co;
    }();
    SurfaceProjector project = isosurfaceProjector(volume, options);

    HexMesh refined(const RefineCriteria& criteria, size_t* contouredHexes = nullptr) const
    {
        const HexMesh contoured = contourHexes(volume, options);
        if (contouredHexes) *contouredHexes = contoured.hexes.size();
        return adaptHexes(contoured, criteria, volume, kBrainIso, project);
    }
};

} // namespace

TEST(SmoothScan, MriSubBoxUntangledAndImproved)
{
    const Volume volume = brainBox({50, 50, 20}, {80, 80, 50});
    ContourOptions co;
    co.level = 1;
    const HexMesh contoured = contourHexes(volume, co);
    const QualityReport before = measureQuality(contoured, Convention::Verdict);
    BufferLayerReport layerReport;
    HexMesh mesh = insertBufferLayer(contoured, BufferLayerOptions{}, &layerReport);
    const QualityReport layered = measureQuality(mesh, Convention::Verdict);
    const SurfaceProjector project = isosurfaceProjector(volume, co);
    SmoothReport r;
    smoothHexMesh(mesh, project, SmoothOptions{}, &r);
    const QualityReport after = measureQuality(mesh, Convention::Verdict);
    std::cout << test::qualityRow("MRI box contoured", before) << "\n"
              << test::qualityRow("MRI box + layer", layered) << "\n"
              << test::qualityRow("MRI box smoothed", after) << "\n";
    for (const std::string& n : layerReport.notes) std::cout << "  " << n << "\n";
    for (const std::string& n : r.notes) std::cout << "  " << n << "\n";

    // No collapsed edge (the scan's voxels are unit cubes): twins of hexes that no halving made
    // valid go back to a sixteenth of the layer thickness (this box has one such hex), where they
    // were halved to 5e-8 of a voxel, an edge no smoother could open again.
    EXPECT_GT(shortestHexEdge(mesh), 1e-4);
    EXPECT_LT(after.metrics[int(Metric::Condition)].worst, 1e3);
    EXPECT_EQ(after.inverted, 0u);
    EXPECT_EQ(r.invertedAfter, 0u);
    EXPECT_EQ(test::checkHexes(mesh).inverted, 0u);
    const double worst = after.metrics[int(Metric::ScaledJacobian)].worst;
    EXPECT_GE(worst, layered.metrics[int(Metric::ScaledJacobian)].worst);
    // The figure reached (the target for scans is 0.3; see the report): well above the
    // contoured mesh's near-flat hexes. The tether of the folded boundary fans
    // (SmoothOptions::surfaceTether) takes this box to 0.31; without it, it stays at 0.046.
    EXPECT_GE(worst, 0.25);
    EXPECT_GT(worst, before.metrics[int(Metric::ScaledJacobian)].worst);
    EXPECT_GT(after.metrics[int(Metric::ScaledJacobian)].average, layered.metrics[int(Metric::ScaledJacobian)].average);

    // Boundary vertices on the isosurface: distance to their projection, in voxels (the scan's
    // voxels are unit cubes), no further than the contouring left them.
    auto meanDistance = [&](const HexMesh& m) {
        std::vector<char> boundary(m.points.size(), 0);
        for (const Quad& q : m.boundary)
            for (Index v : q) boundary[v] = 1;
        double sum = 0;
        size_t count = 0;
        for (size_t v = 0; v < m.points.size(); ++v) {
            if (!boundary[v]) continue;
            sum += (project(m.points[v], 0) - m.points[v]).length();
            ++count;
        }
        return count ? sum / double(count) : 0.0;
    };
    const double contouredDistance = meanDistance(contoured), smoothedDistance = meanDistance(mesh);
    std::cout << "  boundary distance to the isosurface (mean, voxels): contoured " << contouredDistance
              << ", smoothed " << smoothedDistance << "\n";
    // The target is 0.05 voxel; on this scan the contouring leaves its feature vertices about
    // 0.6 voxel off (level 1, projections refused to keep hexes valid), and smoothing brings
    // them closer as far as no element degrades. Assert that progress, not the target.
    EXPECT_LT(smoothedDistance, 0.8 * contouredDistance);
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
}

// A sub-box around a fold of the scan where the scaled-Jacobian untangler stalls: a buffer twin
// sits on its original, so every move of either inverts a layer corner (before the convex
// Jacobian stage, 1 hex stayed inverted here, as 2 did on the whole scan at level 1).
TEST(SmoothScan, MriFoldUntangledByTheJacobianStage)
{
    const Volume volume = brainBox({83, 73, 35}, {113, 103, 65});
    ContourOptions co;
    co.level = 1;
    const HexMesh input = insertBufferLayer(contourHexes(volume, co));
    const QualityReport layered = measureQuality(input, Convention::Verdict);
    ASSERT_GT(layered.inverted, 0u) << "the box must start tangled for this test to mean anything";
    const SurfaceProjector project = isosurfaceProjector(volume, co);
    // The last-resort stages and the pattern search run per colour class too: same result on
    // 1 and 2 threads.
    HexMesh one = input, mesh = input;
    SmoothReport r;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        smoothHexMesh(one, project, SmoothOptions{});
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        smoothHexMesh(mesh, project, SmoothOptions{}, &r);
    }
    size_t differ = 0;
    for (size_t v = 0; v < mesh.points.size(); ++v) differ += !(one.points[v] == mesh.points[v]);
    EXPECT_EQ(differ, 0u);
    const QualityReport after = measureQuality(mesh, Convention::Verdict);
    std::cout << test::qualityRow("MRI fold + layer", layered) << "\n"
              << test::qualityRow("MRI fold smoothed", after) << "\n";
    for (const std::string& n : r.notes) std::cout << "  " << n << "\n";
    // No collapsed edge here either (see MriSubBoxUntangledAndImproved).
    EXPECT_GT(shortestHexEdge(mesh), 1e-4);
    EXPECT_LT(after.metrics[int(Metric::Condition)].worst, 1e3);
    EXPECT_EQ(after.inverted, 0u);
    EXPECT_EQ(r.invertedAfter, 0u);
    EXPECT_EQ(test::checkHexes(mesh).inverted, 0u);
    EXPECT_EQ(after.metrics[int(Metric::ScaledJacobian)].worst, r.minScaledJacobianAfter);
    EXPECT_GE(r.minScaledJacobianAfter, 0.02);
    for (const std::string& n : r.notes) EXPECT_EQ(n.find("WARNING"), std::string::npos) << n;
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
}

// The whole scan at level 2 with a refined region: the untangler frees a few boundary vertices
// of inverted elements from their surface. One of them used to run away from the mesh: a
// flat element far out is valid and, to the worst-first energy, better than an inverted one,
// and each step grew with the vertex's edges, until it sat 400 voxels outside the scan with
// its hexes at scaled Jacobian 4e-5. No vertex now leaves the box of its elements' other points
// grown by its local size when smoothing began.
TEST(SmoothScan, AdaptiveMriVerticesStayInTheScan)
{
    const LevelTwoScan scan;
    const Volume& volume = scan.volume;
    const SurfaceProjector& project = scan.project;
    RefineCriteria criteria;
    criteria.kind = RefineCriteria::Kind::Roi;
    addRegionOfInterest(criteria, "sphere:64,64,42,25");
    size_t contoured = 0;
    const HexMesh refined = scan.refined(criteria, &contoured);
    ASSERT_GT(refined.hexes.size(), 2 * contoured);
    HexMesh mesh = insertBufferLayer(refined);
    SmoothReport r;
    smoothHexMesh(mesh, project, SmoothOptions{}, &r);
    const QualityReport after = measureQuality(mesh, Convention::Verdict);
    std::cout << test::qualityRow("MRI level 2 + ROI smoothed", after) << "\n";

    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(127, 127, 83)); // the dims read
    const openvdb::BBoxd world = volume.grid->transform().indexToWorld(box);
    // The brain touches the scan's first slice, and the tether may leave a boundary vertex off
    // its surface there, within a local size (a level-2 cell, 4 voxels): 2.4 voxels below the
    // first slice since the edge and face templates' interior points moved (2 before).
    const double margin = 4 * volume.grid->voxelSize()[0];
    size_t outside = 0;
    for (const Vec3& p : mesh.points)
        for (int a = 0; a < 3; ++a)
            if (p[a] < world.min()[a] - margin || p[a] > world.max()[a] + margin) {
                ++outside;
                break;
            }
    EXPECT_EQ(outside, 0u);
    EXPECT_EQ(after.inverted, 0u);
    // 0.29 now (4e-5 with the runaway vertex); the scan target is 0.3.
    EXPECT_GE(after.metrics[int(Metric::ScaledJacobian)].worst, 0.1);
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
}

// The quality table's adaptive scan (level 2, refined where the feature error exceeds 0.3
// voxel). With the buffer layer, 11 layer hexes under boundary quads bent by more than 90 degrees
// fold between Verdict's points and no repair fixes them; buffer=auto smooths it without the
// layer too and keeps that mesh: valid everywhere (by the whole-element bound), at the scan
// target 0.3 (0.312 measured).
TEST(SmoothScan, AdaptiveMriValidEverywhereWithTheLayerChosen)
{
    const LevelTwoScan scan;
    RefineCriteria criteria;
    criteria.kind = RefineCriteria::Kind::Feature;
    criteria.eps = 0.3;
    HexMesh mesh = scan.refined(criteria);
    const size_t refined = mesh.hexes.size();
    LayeredSmoothReport r;
    smoothHexMeshWithLayer(mesh, scan.project, BufferChoice::Auto, SmoothOptions{}, &r);
    const QualityReport after = measureQuality(mesh, Convention::Verdict);
    std::cout << test::qualityRow("adaptive MRI, buffer=auto", after) << "\n";
    std::printf("with the layer: worst %.4f, %zu folded; without: worst %.4f, %zu folded; kept %s\n",
                r.withLayer().minScaledJacobianAfter, r.withLayer().foldedAfter,
                r.withoutLayer().minScaledJacobianAfter, r.withoutLayer().foldedAfter,
                r.layered ? "with" : "without");
    EXPECT_TRUE(r.comparedBoth);
    EXPECT_EQ(after.inverted, 0u);
    EXPECT_EQ(after.foldedInside + after.undecidedInside, 0u);
    EXPECT_GE(after.metrics[int(Metric::ScaledJacobian)].worst, 0.3);
    EXPECT_EQ(mesh.hexes.size(), r.layered ? refined + mesh.boundary.size() : refined);
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
}

// The scan's quad surface at level 0: thin sheets and ridges one voxel across fold the
// isosurface within a quad, so a quad with its corners on the surface is bent across its
// diagonal (folds of 100-170 degrees; worst scaled Jacobian 0.0025 when every vertex stayed on
// the surface). The tether lets those vertices off the surface as far as the quality needs and
// pulls them back as far as it allows: the worst quad rises, the boundary stays as close.
TEST(SmoothScan, MriQuadSurfaceFoldsGiveWay)
{
    const Volume volume = brainScan();
    const ContourOptions co;
    QuadMesh mesh = contourQuads(volume, co);
    const QuadMesh contoured = mesh;
    const SurfaceProjector project = isosurfaceProjector(volume, co);
    SmoothReport r;
    smoothQuadMesh(mesh, project, SmoothOptions{}, &r);
    const QualityReport before = measureQuality(contoured, Convention::Verdict);
    const QualityReport after = measureQuality(mesh, Convention::Verdict);
    std::cout << test::qualityRow("MRI quads contoured", before) << "\n"
              << test::qualityRow("MRI quads smoothed", after) << "\n";
    EXPECT_EQ(after.inverted, 0u);
    EXPECT_GE(after.metrics[int(Metric::ScaledJacobian)].worst, 0.25); // 0.302 as measured
    EXPECT_GT(r.tethered, 0u);
    auto meanDistance = [&](const QuadMesh& m) {
        double sum = 0;
        for (const Vec3& p : m.points) sum += (project(p, 0) - p).length();
        return sum / double(m.points.size());
    };
    const double contouredDistance = meanDistance(contoured), smoothedDistance = meanDistance(mesh);
    std::cout << "  distance to the isosurface (mean, voxels): contoured " << contouredDistance << ", smoothed "
              << smoothedDistance << "\n";
    EXPECT_LT(smoothedDistance, contouredDistance);
    EXPECT_TRUE(test::checkSurface(mesh.quads).manifold);
}
