/// @file TestProjector.cpp
/// @brief isosurfaceProjector: onto the level set, from inside and beyond its narrow band.

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/smooth/Smooth.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbmesh;

// Within the band, the Newton steps on the interpolant reach the sphere along its normal.
TEST(Projector, ReachesTheSurfaceFromWithinTheNarrowBand)
{
    SampleParams params;
    params.voxel = 0.05;
    const Sample s = makeSample("sphere", params);
    const SurfaceProjector project = isosurfaceProjector(s.volume, ContourOptions{});
    const Vec3 direction = Vec3(-2.0, 1.0, 0.5).unit();
    for (double voxels : {-2.0, -0.7, 0.3, 1.5, 2.0}) {
        const Vec3 end = project(direction * (params.radius + voxels * params.voxel), 0);
        EXPECT_NEAR(end.length(), params.radius, 0.02 * params.voxel) << voxels << " voxels off";
        EXPECT_LT((end - direction * params.radius).length(), 0.1 * params.voxel) << voxels << " voxels off";
    }
}

// A narrow-band level set is flat beyond its band (3 voxels), where no gradient points to the
// surface; the projector searches its way back to the band, then steps onto the surface. (The
// contouring leaves coarse cells' vertices up to half a cell off, beyond the band.)
TEST(Projector, ReachesTheSurfaceFromBeyondTheNarrowBand)
{
    SampleParams params;
    params.voxel = 0.05;
    const Sample s = makeSample("sphere", params);
    const SurfaceProjector project = isosurfaceProjector(s.volume, ContourOptions{});
    const Vec3 direction = Vec3(1.0, 2.0, 3.0).unit();
    for (double voxels : {-6.0, -4.5, -3.5, 3.5, 4.5, 6.0}) {
        const Vec3 start = direction * (params.radius + voxels * params.voxel);
        const Vec3 end = project(start, 0);
        EXPECT_NEAR(end.length(), params.radius, 0.02 * params.voxel) << voxels << " voxels off";
        // Onto the nearest part of the surface, not somewhere else on it.
        EXPECT_LT((end - direction * params.radius).length(), 0.5 * params.voxel) << voxels << " voxels off";
    }
}

// Far beyond the band (more than the searches cover) the point stays where it is rather than
// wander: the projector never makes |value| larger.
TEST(Projector, FarBeyondTheBandStaysPut)
{
    SampleParams params;
    params.voxel = 0.05;
    const Sample s = makeSample("sphere", params);
    const SurfaceProjector project = isosurfaceProjector(s.volume, ContourOptions{});
    const Vec3 start(0.0, 0.0, 0.2); // 16 voxels inside
    const Vec3 end = project(start, 0);
    EXPECT_LE(std::abs(end.length() - params.radius), std::abs(start.length() - params.radius) + 1e-12);
}
