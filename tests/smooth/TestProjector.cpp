/// @file TestProjector.cpp
/// @brief isosurfaceProjector: onto the level set, from inside and beyond its narrow band.

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/smooth/Smooth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>

using namespace vdbmesh;

namespace {

const double kRadius = SampleParams{}.radius;
constexpr double kVoxel = 0.05;

/// Projects the points @a offsets voxels off the sphere along @a direction: each must land on the
/// sphere and within @a spread voxels of the nearest point of it (not somewhere else on it).
void expectLandsOnTheSphere(const Vec3& direction, std::initializer_list<double> offsets, double spread)
{
    SampleParams params;
    params.voxel = kVoxel;
    const Sample s = makeSample("sphere", params);
    const SurfaceProjector project = isosurfaceProjector(s.volume, ContourOptions{});
    const Vec3 unit = direction.unit();
    for (double voxels : offsets) {
        const Vec3 end = project(unit * (kRadius + voxels * kVoxel), 0);
        EXPECT_NEAR(end.length(), kRadius, 0.02 * kVoxel) << voxels << " voxels off";
        EXPECT_LT((end - unit * kRadius).length(), spread * kVoxel) << voxels << " voxels off";
    }
}

} // namespace

// Within the band, the Newton steps on the interpolant reach the sphere along its normal.
TEST(Projector, ReachesTheSurfaceFromWithinTheNarrowBand)
{
    expectLandsOnTheSphere(Vec3(-2.0, 1.0, 0.5), {-2.0, -0.7, 0.3, 1.5, 2.0}, 0.1);
}

// A narrow-band level set is flat beyond its band (3 voxels), where no gradient points to the
// surface; the projector searches its way back to the band, then steps onto the surface. (The
// contouring leaves coarse cells' vertices up to half a cell off, beyond the band.)
TEST(Projector, ReachesTheSurfaceFromBeyondTheNarrowBand)
{
    expectLandsOnTheSphere(Vec3(1.0, 2.0, 3.0), {-6.0, -4.5, -3.5, 3.5, 4.5, 6.0}, 0.5);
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
