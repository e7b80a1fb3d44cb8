// The table of the paper's Fig. 17 for our shapes: input size, the starting level chosen by the
// topology test (level=auto), and the elements and times of the uniform and adaptive quad
// surface, interior hex and exterior hex meshes. Adaptive = feature error (eps, depth) from the
// chosen level. Not a test: it measures. Usage:
//   fig17_table [eps=0.4] [depth=6] [kitten=PATH] [dim=N]
// (kitten: the OBJ to voxelize, default tests/data/surfaces/kitten.obj in the source
// tree; dim: voxels along its longest axis, default 128).
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/HeapTuning.h"
#include "vdbmesh/inputs/ReadVolume.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/refine/Adapt.h"
#include "vdbmesh/smooth/Smooth.h"

#include <openvdb/openvdb.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace vdbmesh;

namespace {

double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Cell {
    size_t uniform = 0, adaptive = 0;
    double uniformSeconds = 0, adaptiveSeconds = 0; // adaptive: contour + refinement
};

/// Uniform and adaptive meshes of one kind at the automatically chosen level.
template <typename Mesh, typename Contour, typename Adapt, typename Count>
Cell measure(const Volume& volume, ContourOptions options, const RefineCriteria& criteria, Contour contour,
             Adapt adapt, Count count, int* level)
{
    Cell cell;
    options.autoLevel = true;
    ContourReport report;
    auto t0 = std::chrono::steady_clock::now();
    const Mesh uniform = contour(volume, options, &report);
    cell.uniformSeconds = seconds(t0);
    cell.uniform = count(uniform);
    if (level) *level = report.level;
    // The adaptive mesh starts from the same level (chosen again, so the time is the whole run).
    t0 = std::chrono::steady_clock::now();
    ContourReport again;
    const Mesh start = contour(volume, options, &again);
    ContourOptions fixed = options;
    fixed.autoLevel = false;
    fixed.level = again.level;
    const Mesh refined = adapt(start, criteria, volume, 0.0, isosurfaceProjector(volume, fixed));
    cell.adaptiveSeconds = seconds(t0);
    cell.adaptive = count(refined);
    return cell;
}

} // namespace

int main(int argc, char** argv)
{
    openvdb::initialize();
    vdbmesh::keepFreedHeapMapped(); // as the command tool does
    RefineCriteria criteria;
    criteria.kind = RefineCriteria::Kind::Feature;
    criteria.eps = 0.4;
    criteria.depth = 6; // until nothing is flagged: from 64-voxel cells, 4 passes reach 1 voxel
    std::string kitten = (std::filesystem::path(VDBMESH_SOURCE_DIR) / "tests" / "data" / "surfaces" / "kitten.obj").string();
    int dim = 128;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const size_t eq = a.find('=');
        const std::string key = a.substr(0, eq), value = eq == std::string::npos ? "" : a.substr(eq + 1);
        if (key == "eps") criteria.eps = std::atof(value.c_str());
        else if (key == "depth") criteria.depth = std::atoi(value.c_str());
        else if (key == "kitten") kitten = value;
        else if (key == "dim") dim = std::atoi(value.c_str());
        else {
            std::fprintf(stderr, "usage: fig17_table [eps=E] [depth=D] [kitten=PATH] [dim=N]\n");
            return 2;
        }
    }

    struct Input {
        std::string name;
        Volume volume;
    };
    std::vector<Input> inputs;
    SampleParams p;
    p.voxel = 0.02; // about 100 voxels across the unit shapes
    for (const char* name : {"sphere", "torus", "bubble", "box"}) inputs.push_back({name, makeSample(name, p).volume});
    try {
        ReadOptions r;
        r.dim = dim;
        inputs.push_back({"kitten", readVolume(kitten, r)});
    } catch (const InputError& e) {
        std::fprintf(stderr, "kitten skipped: %s\n", e.what());
    }

    std::printf("Fig. 17 table: feature error eps=%.2f voxels, depth=%d; level = cells of 2^level voxels "
                "(level=auto); times in seconds (adaptive: contour + refine)\n",
                criteria.eps, criteria.depth);
    std::printf("%-8s %-13s %9s %5s | %8s %8s %6s %6s | %8s %8s %6s %6s | %8s %8s %6s %6s\n", "shape",
                "grid (voxels)", "active", "level", "quad", "adapt", "t", "t", "hex-in", "adapt", "t", "t",
                "hex-out", "adapt", "t", "t");
    for (const Input& in : inputs) {
        const openvdb::CoordBBox box = in.volume.grid->evalActiveVoxelBoundingBox();
        const openvdb::Coord d = box.dim();
        char size[64];
        std::snprintf(size, sizeof size, "%dx%dx%d", d.x(), d.y(), d.z());
        int level = 0, levelIn = 0, levelOut = 0;
        ContourOptions o;
        const Cell quads = measure<QuadMesh>(
            in.volume, o, criteria,
            [](const Volume& v, const ContourOptions& c, ContourReport* r) { return contourQuads(v, c, r); },
            [](const QuadMesh& m, const RefineCriteria& c, const Volume& v, double iso, const SurfaceProjector& pr) {
                return adaptQuads(m, c, v, iso, pr);
            },
            [](const QuadMesh& m) { return m.quads.size(); }, &level);
        auto contourHex = [](const Volume& v, const ContourOptions& c, ContourReport* r) { return contourHexes(v, c, r); };
        auto adaptHex = [](const HexMesh& m, const RefineCriteria& c, const Volume& v, double iso,
                           const SurfaceProjector& pr) { return adaptHexes(m, c, v, iso, pr); };
        auto hexCount = [](const HexMesh& m) { return m.hexes.size(); };
        o.region = Region::Interior;
        const Cell inside = measure<HexMesh>(in.volume, o, criteria, contourHex, adaptHex, hexCount, &levelIn);
        o.region = Region::Exterior;
        const Cell outside = measure<HexMesh>(in.volume, o, criteria, contourHex, adaptHex, hexCount, &levelOut);
        char levels[32];
        if (level == levelIn && level == levelOut) std::snprintf(levels, sizeof levels, "%d", level);
        else std::snprintf(levels, sizeof levels, "%d/%d/%d", level, levelIn, levelOut);
        std::printf("%-8s %-13s %9llu %5s | %8zu %8zu %6.2f %6.2f | %8zu %8zu %6.2f %6.2f | %8zu %8zu %6.2f %6.2f\n",
                    in.name.c_str(), size, static_cast<unsigned long long>(in.volume.grid->activeVoxelCount()), levels,
                    quads.uniform, quads.adaptive, quads.uniformSeconds, quads.adaptiveSeconds, inside.uniform,
                    inside.adaptive, inside.uniformSeconds, inside.adaptiveSeconds, outside.uniform, outside.adaptive,
                    outside.uniformSeconds, outside.adaptiveSeconds);
        std::fflush(stdout);
    }
    return 0;
}
