/// @file TestProjector.cpp
/// @brief isosurfaceProjector: onto the level set, from inside and beyond its narrow band.

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/smooth/Smooth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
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

/// A scan-like volume (material above iso 50) that varies along x only: value(x) on the voxels
/// x = 0..@a xMax, y and z in [-3, 3].
Volume scanAlongX(int xMax, const std::function<float(int)>& value, const char* name)
{
    auto grid = openvdb::FloatGrid::create(0.0f);
    auto acc = grid->getAccessor();
    for (int x = 0; x <= xMax; ++x)
        for (int y = -3; y <= 3; ++y)
            for (int z = -3; z <= 3; ++z) acc.setValue(openvdb::Coord(x, y, z), value(x));
    Volume volume;
    volume.grid = grid;
    volume.iso = 50.0;
    volume.inside = Inside::Above;
    volume.source = name;
    return volume;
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

// Where a scan's gradient is weak, a full Newton step g / |grad g| reaches far: here 20 voxels,
// past the near sheet to a plateau just above the isovalue, where |g| is smaller, so the
// halving test took it. Steps of at most half a voxel walk onto the near sheet instead.
TEST(Projector, WeakGradientsDoNotJumpPastTheNearSheet)
{
    // A gentle ramp (0.5 per voxel) up to a one-voxel sheet at x = 10..11, then a plateau at 52,
    // two above the isovalue 50.
    const Volume volume = scanAlongX(
        40, [](int x) { return x < 10 ? 36.0f + 0.5f * float(x) : x <= 11 ? 100.0f : 52.0f; }, "ramp and sheet");
    const SurfaceProjector project = isosurfaceProjector(volume, ContourOptions{});
    // From x = 8.2 (value 40.1) the surface is where the interpolant between x = 9 (40.5) and
    // x = 10 (100) meets 50.
    const Vec3 end = project(Vec3(8.2, 0.0, 0.0), 0);
    EXPECT_NEAR(end.x(), 9.0 + 9.5 / 59.5, 1e-3);
    EXPECT_NEAR(end.y(), 0.0, 1e-9);
    EXPECT_NEAR(end.z(), 0.0, 1e-9);
}

// isosurfaceDistance on the sphere's level set: the distance of points off it by known amounts,
// within the band (the projection), beyond it (the projector stays put: the voxel edges that
// cross the surface nearby tell), and far beyond (nothing crosses within the search: its
// radius, a lower bound).
TEST(Projector, DistanceBoundToTheSphere)
{
    SampleParams params;
    params.voxel = kVoxel;
    const Sample s = makeSample("sphere", params);
    const SurfaceDistanceBound distance = isosurfaceDistance(s.volume, ContourOptions{});
    const Vec3 unit = Vec3(1.0, -2.0, 0.7).unit();
    for (double voxels : {0.0, 0.03, -0.4, 1.7, -2.5}) {
        const double d = distance(unit * (kRadius + voxels * kVoxel), 0);
        EXPECT_NEAR(d / kVoxel, std::abs(voxels), 0.02) << voxels << " voxels off";
    }
    // 4.5 voxels outside: beyond the band, where the searches of the projector take it back.
    // An upper bound, and the sphere is nearer than a cell's diagonal beyond that.
    const double beyond = distance(unit * (kRadius + 4.5 * kVoxel), 0) / kVoxel;
    EXPECT_GE(beyond, 4.5 - 0.02);
    EXPECT_LE(beyond, 4.5 + 0.1);
    // 16 voxels inside: no crossing within 6 voxels, so at least 6 (the projector stays put there).
    const double far = distance(Vec3(0.0, 0.0, 0.2), 0) / kVoxel;
    EXPECT_NEAR(far, 6.0, 1e-9);
    EXPECT_DOUBLE_EQ(distance(unit, 7), 0.0); // not a surface of the domain
}

// A scan-like grid with two parallel sheets of high values at x = 10 and x = 14 (one voxel thick)
// and a weak slope toward the far one: from x = 11.6 the nearer surface (x = 10.71) is 0.89
// voxels away whatever the gradient says; the bound is never below the true distance.
TEST(Projector, DistanceBoundFindsTheNearerSheet)
{
    // Sheets of 100 on a slope of 2 per voxel toward x = 14.
    const Volume volume = scanAlongX(
        24, [](int x) { return ((x == 10 || x == 14) ? 100.0f : 0.0f) + 2.0f * float(x); }, "two sheets");
    const SurfaceDistanceBound distance = isosurfaceDistance(volume, ContourOptions{});
    // Value 2x + 100 on a sheet: the iso 50 crossings are where the interpolant meets 50 between
    // x = 9 (18) and 10 (120), x = 10 (120) and 11 (22), x = 13 (26) and 14 (128), 14 and 15 (30).
    const double crossings[] = {9.0 + 32.0 / 102.0, 10.0 + 70.0 / 98.0, 13.0 + 24.0 / 102.0, 14.0 + 78.0 / 98.0};
    // On a grid line the nearest crossing is on a voxel edge: the bound is the distance. From
    // x = 11.6 the gradient leads to the far sheet (1.64 voxels); the edges find the near one.
    for (double x : {11.6, 12.0, 12.5, 9.0}) {
        double nearest = 1e9;
        for (double c : crossings) nearest = std::min(nearest, std::abs(c - x));
        const double onLine = distance(Vec3(x, 0.0, 0.0), 0);
        EXPECT_GE(onLine, nearest - 1e-9) << "x = " << x;
        EXPECT_LE(onLine, nearest + 1e-3) << "x = " << x;
        // Off the line: still an upper bound, within the edge's offset of it.
        const double off = distance(Vec3(x, 0.3, -0.2), 0);
        EXPECT_GE(off, nearest - 1e-9) << "x = " << x;
        EXPECT_LE(off, std::sqrt(nearest * nearest + 0.13) + 1e-3) << "x = " << x;
    }
}
