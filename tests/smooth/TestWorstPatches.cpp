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
                     int threads, double blockEdges = SmoothOptions{}.zoneBlockEdges)
{
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
    Smoothing run{input, {}, {}};
    SmoothOptions o;
    o.zoneRounds = zoneRounds;
    o.zoneBlockEdges = blockEdges;
    o.worstPatches = patches;
    smoothHexMesh(run.mesh, project, o, &run.report);
    run.quality = measureQuality(run.mesh, Convention::Verdict);
    return run;
}

constexpr double kVoxel = 0.012;

/// The quality table's adaptive sphere (see the first test), built once for both tests.
struct AdaptiveSphere {
    Sample sample = test::smoothSample("sphere", kVoxel);
    SurfaceProjector project = isosurfaceProjector(sample.volume, ContourOptions{});
    HexMesh layered = test::refinedWithBufferLayer(sample, 3, project, [](const Vec3& p) {
                          return (p - Vec3(0.7, 0, 0)).length() <= 0.5;
                      }).layered;
};

const AdaptiveSphere& adaptiveSphere()
{
    static const AdaptiveSphere sphere;
    return sphere;
}

} // namespace

// The quality table's adaptive sphere: level 3 of a sphere at voxel 0.012, refined once in the
// region of interest sphere:0.7,0,0,0.5. The transition templates beside the coarse cells leave
// worst hexes whose corners are tied with their neighbours'. With the face templates all one
// way: 0.417 one vertex at a time, 0.565 with the patches alone, 0.589 with the zone first;
// alternating (AlternateFaceTemplates.h): 0.543 one vertex at a time, 0.627 with the zone.
TEST(WorstPatches, LiftTheWorstOfAnAdaptiveSphere)
{
    const AdaptiveSphere& a = adaptiveSphere();
    const SurfaceProjector& project = a.project;
    const HexMesh& layered = a.layered;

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
    const auto [mean, worst] = test::surfaceDistance(a.sample, with.mesh.points, with.mesh.boundary, kVoxel);
    EXPECT_LT(mean, 0.05);
    EXPECT_LT(worst, 0.5);

    const Smoothing one = smoothWith(layered, project, defaults.zoneRounds, defaults.worstPatches, 1);
    size_t differ = 0;
    for (size_t v = 0; v < one.mesh.points.size(); ++v) differ += !(one.mesh.points[v] == with.mesh.points[v]);
    EXPECT_EQ(differ, 0u);
}

// The zone in small blocks (cubes of 12 mean edges, 86 blocks in 10 rounds, each kept or undone
// on its own, at once): it still lifts the worst without inverting or passing the condition
// ceiling, and 1 and 2 threads give the same points.
TEST(WorstPatches, ZoneBlocksAreIndependent)
{
    const AdaptiveSphere& a = adaptiveSphere();
    const SurfaceProjector& project = a.project;
    const HexMesh& layered = a.layered;

    const Smoothing without = smoothWith(layered, project, 0, 0, 2);
    const Smoothing two = smoothWith(layered, project, SmoothOptions{}.zoneRounds, 0, 2, 12.0);
    for (const std::string& note : two.report.notes)
        if (note.find(" blocks in ") != std::string::npos) std::printf("  %s\n", note.c_str());
    EXPECT_GT(two.report.zoneBlocks, 20u) << "the zone must run in many blocks";
    const double worstWithout = without.quality.metrics[int(Metric::ScaledJacobian)].worst;
    const double worst = two.quality.metrics[int(Metric::ScaledJacobian)].worst;
    EXPECT_EQ(two.quality.inverted, 0u);
    EXPECT_GT(worst, worstWithout);
    EXPECT_LE(two.quality.metrics[int(Metric::Condition)].worst,
              std::max(3.0, without.quality.metrics[int(Metric::Condition)].worst) + 1e-9);
    const test::HexCheck h = test::checkHexes(two.mesh);
    EXPECT_TRUE(h.conforming) << h.problem;

    const Smoothing one = smoothWith(layered, project, SmoothOptions{}.zoneRounds, 0, 1, 12.0);
    size_t differ = 0;
    for (size_t v = 0; v < one.mesh.points.size(); ++v) differ += !(one.mesh.points[v] == two.mesh.points[v]);
    EXPECT_EQ(differ, 0u);
}
