// Runs one contouring stage repeatedly on an OpenVDB level-set sphere, for a profiler
// (perf record -e cpu-clock, valgrind --tool=callgrind). Prints the per-stage times of the last run.
// Usage: profile_contour quad|hex [level=0] [radius=200] [repeats=3] [threads=all]
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/core/HeapTuning.h"

#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>

#include <cstdio>
#include <cstdlib>
#include <string>

using namespace vdbmesh;

int main(int argc, char** argv)
{
    openvdb::initialize();
    keepFreedHeapMapped(); // as the command tool does (volumeToMesh gains from it too)
    const std::string kind = argc > 1 ? argv[1] : "quad";
    ContourOptions options;
    options.level = argc > 2 ? std::atoi(argv[2]) : 0;
    const double radius = argc > 3 ? std::atof(argv[3]) : 200.0;
    const int repeats = argc > 4 ? std::atoi(argv[4]) : 3;
    const int threads = argc > 5 ? std::atoi(argv[5]) : tbb::info::default_concurrency();
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::max(1, threads));
    if (kind != "quad" && kind != "hex") {
        std::fprintf(stderr, "usage: profile_contour quad|hex [level] [radius] [repeats] [threads]\n");
        return 2;
    }
    const auto ball = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(float(radius), openvdb::Vec3f(0), 1.0f, 3.0f);
    const Volume volume{ball, 0.0, Inside::Below, "sphere"};
    size_t elements = 0;
    ContourReport report;
    double ours = 0, reference = 0; // summed, interleaved: a busy machine slows both alike
    using Clock = std::chrono::steady_clock;
    for (int r = 0; r < repeats; ++r) {
        report = ContourReport{};
        // Both outputs are freed after the clock stops: freeing a finished mesh is the
        // caller's business, not the extraction's.
        QuadMesh quadMesh;
        HexMesh hexMesh;
        auto t0 = Clock::now();
        if (kind == "quad") {
            quadMesh = contourQuads(volume, options, &report);
            elements = quadMesh.quads.size();
        } else {
            hexMesh = contourHexes(volume, options, &report);
            elements = hexMesh.hexes.size();
        }
        auto t1 = Clock::now();
        std::vector<openvdb::Vec3s> points;
        std::vector<openvdb::Vec3I> triangles;
        std::vector<openvdb::Vec4I> quads;
        openvdb::tools::volumeToMesh(*volume.grid, points, triangles, quads, 0.0, 0.0);
        auto t2 = Clock::now();
        ours += std::chrono::duration<double>(t1 - t0).count();
        reference += std::chrono::duration<double>(t2 - t1).count();
    }
    std::printf("%d thread(s): ", threads);
    std::printf("%s level %d radius %.0f: %zu elements, %.4f s per run, volumeToMesh %.4f s, ratio %.2f\n",
                kind.c_str(), options.level, radius, elements, ours / repeats, reference / repeats,
                ours / reference);
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::printf("  peak resident memory %.2f GiB (grid, mesh and volumeToMesh's output included)\n",
                double(usage.ru_maxrss) / (1024.0 * 1024.0));
    for (const auto& [name, seconds] : report.times.stages)
        std::printf("  %-24s %10.4f s\n", name.c_str(), seconds);
    return 0;
}
