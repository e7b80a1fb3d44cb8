// Runs one contouring stage repeatedly on an OpenVDB level-set sphere or a triangle mesh made a
// level set, for a profiler (perf record -e cpu-clock, valgrind --tool=callgrind). Prints the
// per-stage times of the last run.
// Usage: profile_contour quad|hex [level=0|auto] [radius=200 | MESH@DIM] [repeats=3] [threads=all] [first=ours]
// (MESH@DIM as in bench_contour: DIM voxels along the mesh's longest side.)
// The two methods alternate which runs first; "first" (ours or volumeToMesh) says who starts.
// With repeats=1 each in fresh processes, first=ours and first=volumeToMesh compare both cold;
// first=only runs ours alone (for a profile of our stages only).
#include "PerfInput.h"

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/core/HeapTuning.h"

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
    const std::string level = argc > 2 ? argv[2] : "0";
    options.autoLevel = level == "auto";
    options.level = options.autoLevel ? 0 : std::atoi(level.c_str());
    const std::string input = argc > 3 ? argv[3] : "200";
    const int repeats = argc > 4 ? std::atoi(argv[4]) : 3;
    const int threads = argc > 5 ? std::atoi(argv[5]) : tbb::info::default_concurrency();
    const std::string first = argc > 6 ? argv[6] : "ours";
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::max(1, threads));
    if ((kind != "quad" && kind != "hex") || (first != "ours" && first != "volumeToMesh" && first != "only")) {
        std::fprintf(stderr, "usage: profile_contour quad|hex [level|auto] [radius] [repeats] [threads] [ours|volumeToMesh|only]\n");
        return 2;
    }
    const perf::PerfInput in = perf::perfInput(input);
    const Volume& volume = in.volume;
    size_t elements = 0;
    ContourReport report;
    double ours = 0, reference = 0; // summed, interleaved: a busy machine slows both alike
    using Clock = std::chrono::steady_clock;
    // Page faults and kernel time per method: on a VM a fault costs microseconds, and a large
    // run's time can be as much the kernel's (zeroing fresh pages) as the method's.
    struct Kernel { long faults = 0; double seconds = 0; } oursKernel, referenceKernel;
    const auto kernelNow = [] {
        rusage u{};
        getrusage(RUSAGE_SELF, &u);
        return Kernel{u.ru_minflt + u.ru_majflt, double(u.ru_stime.tv_sec) + 1e-6 * double(u.ru_stime.tv_usec)};
    };
    const auto addSince = [&](Kernel& sum, const Kernel& from) {
        const Kernel now = kernelNow();
        sum.faults += now.faults - from.faults;
        sum.seconds += now.seconds - from.seconds;
    };
    // One method's run, timed, with its page faults and kernel seconds. Its output is freed
    // by the caller after the clock stops (freeing a finished mesh is not the extraction's).
    const auto timed = [&](Kernel& kernel, auto&& run) {
        const Kernel k0 = kernelNow();
        const auto t0 = Clock::now();
        run();
        const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        addSince(kernel, k0);
        return seconds;
    };
    for (int r = 0; r < repeats; ++r) {
        report = ContourReport{};
        QuadMesh quadMesh;
        HexMesh hexMesh;
        std::vector<openvdb::Vec3s> points;
        std::vector<openvdb::Vec3I> triangles;
        std::vector<openvdb::Vec4I> quads;
        const auto runOurs = [&] {
            return timed(oursKernel, [&] {
                if (kind == "quad") {
                    quadMesh = contourQuads(volume, options, &report);
                    elements = quadMesh.quads.size();
                } else {
                    hexMesh = contourHexes(volume, options, &report);
                    elements = hexMesh.hexes.size();
                }
            });
        };
        const auto runReference = [&] {
            return timed(referenceKernel, [&] {
                openvdb::tools::volumeToMesh(*volume.grid, points, triangles, quads, 0.0, 0.0);
            });
        };
        // The method that runs first in a process pays for growing the heap (fresh pages,
        // faulted in one by one); the second reuses what the first freed. The order alternates
        // so that neither takes that cost every time.
        const bool oursFirst = (r + (first == "ours" ? 0 : 1)) % 2 == 0;
        double oursNow = 0, referenceNow = 0;
        if (first == "only") {
            oursNow = runOurs();
        } else if (oursFirst) {
            oursNow = runOurs();
            referenceNow = runReference();
        } else {
            referenceNow = runReference();
            oursNow = runOurs();
        }
        std::printf("  run %d (%s first): %.4f s, volumeToMesh %.4f s, ratio %.2f\n", r + 1,
                    oursFirst ? "ours" : "volumeToMesh", oursNow, referenceNow, oursNow / referenceNow);
        ours += oursNow;
        reference += referenceNow;
    }
    std::printf("%d thread(s): ", threads);
    std::printf("%s level %d %s: %zu elements, %.4f s per run, volumeToMesh %.4f s, ratio %.2f\n",
                kind.c_str(), options.level, in.label.c_str(), elements, ours / repeats, reference / repeats,
                ours / reference);
    std::printf("  page faults per run %ld (volumeToMesh %ld), kernel seconds per run %.3f (volumeToMesh %.3f)\n",
                oursKernel.faults / repeats, referenceKernel.faults / repeats, oursKernel.seconds / repeats,
                referenceKernel.seconds / repeats);
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::printf("  peak resident memory %.2f GiB (grid, mesh and volumeToMesh's output included)\n",
                double(usage.ru_maxrss) / (1024.0 * 1024.0));
    for (const auto& [name, seconds] : report.times.stages)
        std::printf("  %-24s %10.4f s\n", name.c_str(), seconds);
    return 0;
}
