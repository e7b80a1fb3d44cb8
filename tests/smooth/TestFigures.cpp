// The figures of the report at voxel 0.05 (slow: run on demand with
//   test_smooth --gtest_also_run_disabled_tests --gtest_filter='*Figures005*'
// ). It prints the before/after table for the samples and checks only what every run must hold.
#include "SmoothTestUtil.h"
#include "support/MeshChecks.h"

#include <gtest/gtest.h>

#include <chrono>
#include <iostream>

using namespace vdbmesh;

namespace {

void figures(double voxel, const std::vector<std::string>& names)
{
    std::cout << "| mesh (voxel " << voxel
              << ") | vertices | elements | SJ best/avg/worst | condition best/avg/worst | Jacobian best/avg/worst | "
                 "inverted | SJ>0.5 |\n";
    for (const std::string& name : names) {
        const Sample s = test::smoothSample(name, voxel);
        const HexMesh contoured = contourHexes(s.volume, ContourOptions{});
        std::cout << test::qualityRow(name + " hex contoured", measureQuality(contoured, Convention::Verdict)) << "\n";
        const auto t0 = std::chrono::steady_clock::now();
        BufferLayerReport layer;
        HexMesh mesh = insertBufferLayer(contoured, BufferLayerOptions{}, &layer);
        for (const auto& n : layer.notes) std::cout << "  note: " << n << "\n";
        std::cout << test::qualityRow(name + " hex + layer", measureQuality(mesh, Convention::Verdict)) << "\n";
        SmoothReport r;
        smoothHexMesh(mesh, isosurfaceProjector(s.volume, ContourOptions{}), SmoothOptions{}, &r);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::cout << test::qualityRow(name + " hex smoothed", measureQuality(mesh, Convention::Verdict)) << "\n";
        const auto d = test::surfaceDistance(s, mesh.points, mesh.boundary, voxel);
        std::cout << "  " << name << ": " << seconds << " s, untangle passes " << r.untanglePasses << ", passes "
                  << r.passes << ", moves " << r.moves << ", surface distance mean " << d.first << " max "
                  << d.second << " voxel\n";
        for (const auto& n : r.notes) std::cout << "  note: " << n << "\n";
        EXPECT_EQ(r.invertedAfter, 0u) << name;
        EXPECT_GE(r.minScaledJacobianAfter, r.minScaledJacobianBefore) << name;

        QuadMesh quads = contourQuads(s.volume, ContourOptions{});
        std::cout << test::qualityRow(name + " quad contoured", measureQuality(quads, Convention::Verdict)) << "\n";
        smoothQuadMesh(quads, isosurfaceProjector(s.volume, ContourOptions{}), SmoothOptions{}, &r);
        std::cout << test::qualityRow(name + " quad smoothed", measureQuality(quads, Convention::Verdict)) << "\n";
        const auto dq = test::surfaceDistance(s, quads.points, quads.quads, voxel);
        std::cout << "  " << name << " quads: surface distance mean " << dq.first << " max " << dq.second << "\n";
    }
}

} // namespace

TEST(SmoothFigures, DISABLED_Figures005) { figures(0.05, {"sphere", "torus", "bubble", "box"}); }
TEST(SmoothFigures, DISABLED_Figures010) { figures(0.1, {"sphere", "torus", "bubble", "box"}); }
