// Benchmark: dual contouring against OpenVDB's own tools::volumeToMesh on the same grid, in the
// same process, with 1 and with all threads. Prints elements, seconds, elements per second and
// the ratios. Usage: bench_contour [radius_in_voxels | MESH@DIM ...]   (default 100 200): a
// number is a level-set sphere of that radius (tools::createLevelSetSphere); MESH@DIM a triangle
// mesh (.obj .ply .stl .off) made a level set by vdbmesh's reader (tools::meshToLevelSet) with
// DIM voxels along its longest side.
#include "PerfInput.h"

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/core/HeapTuning.h"

#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

using namespace vdbmesh;

namespace {

/// Best of @a repeats wall-clock runs, in seconds.
double timeIt(const std::function<void()>& f, int repeats = 3)
{
    double best = 1e300;
    for (int r = 0; r < repeats; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
}

struct Row {
    std::string what;
    int threads;
    size_t elements;
    double seconds;
};

void print(const Row& r, double reference)
{
    std::printf("%-28s %3d %12zu %10.4f %14.0f %8.2f\n", r.what.c_str(), r.threads, r.elements,
                r.seconds, double(r.elements) / r.seconds, reference > 0 ? r.seconds / reference : 0.0);
}

/// One more run of @a run with a report, printed stage by stage (where the time goes).
void printStages(const std::function<void(ContourReport&)>& run)
{
    ContourReport report;
    run(report);
    for (const auto& [name, seconds] : report.times.stages)
        std::printf("    %-24s %10.4f s  %5.1f%%\n", name.c_str(), seconds,
                    100.0 * seconds / report.times.total());
}

/// The rows for one grid: volumeToMesh, our quad surface and hex meshes from @a firstHexLevel
/// to 2, with 1 and @a all threads, each followed by its stages.
void benchGrid(const std::string& label, const Volume& volume, int firstHexLevel, int all)
{
    const openvdb::FloatGrid::Ptr& grid = volume.grid;
    std::printf("\n%s, %llu active voxels, %d hardware threads\n", label.c_str(),
                (unsigned long long)grid->activeVoxelCount(), all);
    std::printf("%-28s %3s %12s %10s %14s %8s\n", "stage", "thr", "elements", "seconds",
                "elements/s", "ratio");
    for (int threads : {1, all}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        // Each run's output is kept until all runs are timed, for both methods: freeing a
        // finished mesh is the caller's business, not the extraction's.
        struct VdbOutput {
            std::vector<openvdb::Vec3s> points;
            std::vector<openvdb::Vec3I> triangles;
            std::vector<openvdb::Vec4I> quads;
        };
        std::vector<VdbOutput> vdbOutputs;
        vdbOutputs.reserve(3);
        const double ref = timeIt([&] {
            vdbOutputs.emplace_back();
            VdbOutput& o = vdbOutputs.back();
            openvdb::tools::volumeToMesh(*grid, o.points, o.triangles, o.quads, volume.iso.value_or(0.0), 0.0);
        });
        const Row vdb{"openvdb volumeToMesh", threads,
                      vdbOutputs.back().quads.size() + vdbOutputs.back().triangles.size(), ref};
        print(vdb, ref);
        vdbOutputs.clear();
        size_t n = 0;
        std::vector<QuadMesh> quadOutputs;
        quadOutputs.reserve(3);
        const double quadTime = timeIt([&] {
            quadOutputs.push_back(contourQuads(volume, ContourOptions{}));
            n = quadOutputs.back().quads.size();
        });
        quadOutputs.clear();
        print(Row{"vdbmesh -quad level=0", threads, n, quadTime}, ref);
        printStages([&](ContourReport& r) { contourQuads(volume, ContourOptions{}, &r); });
        for (int level = firstHexLevel; level <= 2; ++level) {
            ContourOptions o;
            o.level = level;
            const double t = timeIt([&] { n = contourHexes(volume, o).hexes.size(); }, level == 0 ? 1 : 3);
            print(Row{"vdbmesh -hex level=" + std::to_string(level), threads, n, t}, ref);
            if (level == 1) printStages([&](ContourReport& r) { contourHexes(volume, o, &r); });
        }
    }
}

} // namespace

int main(int argc, char** argv)
{
    openvdb::initialize();
    keepFreedHeapMapped(); // as the command tool does (volumeToMesh gains from it too)
    std::vector<std::string> inputs(argv + 1, argv + argc);
    if (inputs.empty()) inputs = {"100", "200"};
    const int all = tbb::info::default_concurrency();

    for (const std::string& input : inputs) {
        const perf::PerfInput p = perf::perfInput(input);
        // Level 0 of radius 200 is 33 million hexes: minutes and gigabytes, so from 150 up (and
        // for meshes) the hex rows start at level 1.
        benchGrid(p.label, p.volume, p.radius > 0 && p.radius < 150 ? 0 : 1, all);
    }
    std::printf("\nratio = seconds / volumeToMesh seconds at the same thread count\n");
    return 0;
}
