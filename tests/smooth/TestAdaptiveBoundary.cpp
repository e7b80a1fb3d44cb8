/// @file TestAdaptiveBoundary.cpp
/// @brief Smoothing an adaptively refined mesh keeps its boundary on the isosurface.

#include "SmoothTestUtil.h"
#include "support/MeshChecks.h"

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/refine/Refine.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace vdbmesh;

// A coarse level contoured, a cap of it refined (so old coarse boundary vertices, some pulled
// off the surface by the contouring, sit next to refined ones), a buffer layer, smoothing:
// where the first settle onto the surface could go only part of the way on the unsmoothed
// mesh, the settle after the optimization finishes it.
TEST(SmoothAdaptive, BoundaryEndsOnTheIsosurface)
{
    const double voxel = 0.05;
    const Sample sample = test::smoothSample("sphere", voxel);
    const SurfaceProjector project = isosurfaceProjector(sample.volume, ContourOptions{});
    const test::AdaptiveMesh adaptive =
        test::refinedWithBufferLayer(sample, 1, project, [](const Vec3& p) { return p.x() > 0.5; });
    const HexMesh& contoured = adaptive.contoured;
    HexMesh mesh = adaptive.layered;
    ASSERT_GT(mesh.hexes.size(), contoured.hexes.size() + contoured.boundary.size());
    SmoothReport r;
    smoothHexMesh(mesh, project, SmoothOptions{}, &r);
    EXPECT_EQ(r.invertedAfter, 0u);
    EXPECT_GE(r.minScaledJacobianAfter, r.minScaledJacobianBefore);
    const auto [mean, worst] = test::surfaceDistance(sample, mesh.points, mesh.boundary, voxel);
    std::printf("adaptive sphere: %zu hexes, min scaled Jacobian %.3f, boundary off the sphere by %.4f voxel "
                "(mean), %.3f (worst)\n",
                mesh.hexes.size(), r.minScaledJacobianAfter, mean, worst);
    for (const std::string& note : r.notes) std::printf("  %s\n", note.c_str());
    EXPECT_LT(mean, 0.05);
    // As on a uniform level (TestSmooth). Without the band search, the refinement's projection
    // of old vertices and the settle after the optimization: mean 0.019, worst 0.70.
    EXPECT_LT(worst, 0.5);
}
