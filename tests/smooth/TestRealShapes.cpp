// Quality improvement on a real scanned shape: the Stanford bunny at 48 voxels across
// (`-read bunny.obj dim=48 -hex -smooth`). Its ear tips are a few voxels thin, so the contoured
// surface bends there by more than a box corner around single vertices (weak features), and
// no hex corner on such a fan of boundary quads reaches the target while its vertex stays on
// the isosurface (0.55 before SmoothOptions::surfaceTether). With the tether the worst scaled
// Jacobian reaches the target, and the boundary stays within the tether of the isosurface.
#include "SmoothTestUtil.h"
#include "support/MeshChecks.h"
#include "vdbmesh/inputs/ReadVolume.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace vdbmesh;

TEST(SmoothRealShapes, BunnyEarTipsReachTheTarget)
{
    ReadOptions ro;
    ro.dim = 48;
    const Volume volume = readVolume(std::string(VDBMESH_SOURCE_DIR) + "/tests/data/surfaces/bunny.obj", ro);
    ContourOptions co;
    co.autoLevel = true; // the CLI's default
    const HexMesh contoured = contourHexes(volume, co);
    HexMesh mesh = insertBufferLayer(contoured);
    const SurfaceProjector project = isosurfaceProjector(volume, co);
    SmoothReport r;
    smoothHexMesh(mesh, project, SmoothOptions{}, &r);
    const QualityReport after = measureQuality(mesh, Convention::Verdict);
    std::cout << test::qualityRow("bunny smoothed", after) << "\n";
    for (const std::string& n : r.notes) std::cout << "  " << n << "\n";

    EXPECT_EQ(after.inverted, 0u);
    EXPECT_GE(after.metrics[int(Metric::ScaledJacobian)].worst, 0.6);
    EXPECT_LE(after.metrics[int(Metric::Condition)].worst, 3.0);
    EXPECT_GT(r.tethered, 0u) << "the ear tips need the tether; without it this mesh stays under 0.6";
    for (const std::string& n : r.notes) EXPECT_EQ(n.find("WARNING"), std::string::npos) << n;

    // Boundary vertices: on the isosurface but for the few tethered ones, which come back to
    // it as far as the quality allows (the ear tips keep them about a third of a voxel off;
    // the bound is the one the analytic shapes meet, Smooth.BoundaryStaysOnTheIsosurface).
    const double voxel = volume.grid->voxelSize()[0];
    std::vector<char> boundary(mesh.points.size(), 0);
    for (const Quad& q : mesh.boundary)
        for (Index v : q) boundary[v] = 1;
    double sum = 0, worst = 0;
    size_t count = 0;
    for (size_t v = 0; v < mesh.points.size(); ++v) {
        if (!boundary[v]) continue;
        const double d = (project(mesh.points[v], 0) - mesh.points[v]).length() / voxel;
        sum += d;
        worst = std::max(worst, d);
        ++count;
    }
    std::cout << "  boundary distance to the isosurface (voxels): mean " << sum / double(count) << ", max " << worst
              << "\n";
    EXPECT_LT(sum / double(count), 0.01);
    EXPECT_LT(worst, 0.5);
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
    EXPECT_EQ(h.inverted, 0u);
}
