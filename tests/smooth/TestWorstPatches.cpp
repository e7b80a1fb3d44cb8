/// @file TestWorstPatches.cpp
/// @brief The smoother's last phases, the worst zone (WorstZone.h) and the patches
/// (WorstPatches.h): vertices moved together lift an adaptive mesh's worst element where one
/// vertex at a time stalled; they never lower it, keep the boundary on the isosurface and the
/// condition numbers under the ceiling, and give the same points with 1 and 2 threads.

#include "SmoothTestUtil.h"
#include "support/MeshChecks.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstdio>

using namespace vdbmesh;

namespace {

struct Smoothing {
    HexMesh mesh;
    SmoothReport report;
    QualityReport quality;
};

Smoothing smoothWith(const HexMesh& input, const SurfaceProjector& project, int zoneRounds, int patches,
                     int threads)
{
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
    Smoothing run{input, {}, {}};
    SmoothOptions o;
    o.zoneRounds = zoneRounds;
    o.worstPatches = patches;
    smoothHexMesh(run.mesh, project, o, &run.report);
    run.quality = measureQuality(run.mesh, Convention::Verdict);
    return run;
}

} // namespace

// The quality table's adaptive sphere: level 3 of a sphere at voxel 0.012, refined once in the
// region of interest sphere:0.7,0,0,0.5. The transition templates beside the coarse cells leave
// worst hexes whose corners are tied with their neighbours'. With the face templates all one
// way: 0.417 one vertex at a time, 0.565 with the patches alone, 0.589 with the zone first;
// alternating (AlternateFaceTemplates.h): 0.543 one vertex at a time, 0.627 with the zone.
TEST(WorstPatches, LiftTheWorstOfAnAdaptiveSphere)
{
    const double voxel = 0.012;
    const Sample sample = test::smoothSample("sphere", voxel);
    const SurfaceProjector project = isosurfaceProjector(sample.volume, ContourOptions{});
    auto inRegion = [](const Vec3& p) { return (p - Vec3(0.7, 0, 0)).length() <= 0.5; };
    const HexMesh layered = test::refinedWithBufferLayer(sample, 3, project, inRegion).layered;

    const SmoothOptions defaults;
    const Smoothing without = smoothWith(layered, project, 0, 0, 2);
    const Smoothing with = smoothWith(layered, project, defaults.zoneRounds, defaults.worstPatches, 2);
    const auto& sjWithout = without.quality.metrics[int(Metric::ScaledJacobian)];
    const auto& sjWith = with.quality.metrics[int(Metric::ScaledJacobian)];
    const double conditionWithout = without.quality.metrics[int(Metric::Condition)].worst;
    const double conditionWith = with.quality.metrics[int(Metric::Condition)].worst;
    std::printf("adaptive sphere, %zu hexes: min scaled Jacobian %.4f one vertex at a time, %.4f with zone and patches; worst "
                "condition %.3f / %.3f\n",
                layered.hexes.size(), sjWithout.worst, sjWith.worst, conditionWithout, conditionWith);
    for (const std::string& note : with.report.notes) std::printf("  %s\n", note.c_str());
    EXPECT_EQ(with.quality.inverted, 0u);
    EXPECT_GE(sjWith.worst, 0.6);
    EXPECT_GT(sjWith.worst, sjWithout.worst + 0.05);
    EXPECT_LE(conditionWith, std::max(3.0, conditionWithout) + 1e-9);
    const test::HexCheck h = test::checkHexes(with.mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    const auto [mean, worst] = test::surfaceDistance(sample, with.mesh.points, with.mesh.boundary, voxel);
    EXPECT_LT(mean, 0.05);
    EXPECT_LT(worst, 0.5);

    const Smoothing one = smoothWith(layered, project, defaults.zoneRounds, defaults.worstPatches, 1);
    size_t differ = 0;
    for (size_t v = 0; v < one.mesh.points.size(); ++v) differ += !(one.mesh.points[v] == with.mesh.points[v]);
    EXPECT_EQ(differ, 0u);
}
