/// @file PerfInput.h
/// @brief The benchmarks' inputs by name, shared by bench_contour and profile_contour: a number
/// is a level-set sphere of that radius in voxels (tools::createLevelSetSphere, voxel size 1,
/// half-width 3), MESH@DIM a triangle mesh (.obj .ply .stl .off) made a level set by vdbmesh's
/// reader (tools::meshToLevelSet) with DIM voxels along its longest side.
#pragma once

#include "vdbmesh/core/Volume.h"
#include "vdbmesh/inputs/ReadVolume.h"

#include <openvdb/tools/LevelSetSphere.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace vdbmesh {
namespace perf {

struct PerfInput {
    Volume volume;
    std::string label;   ///< "sphere radius 200 voxels", "MESH as a level set, 400 voxels ..."
    double radius = 0;   ///< a sphere's radius in voxels; 0 for a mesh
};

inline PerfInput perfInput(const std::string& input)
{
    PerfInput p;
    const size_t at = input.find('@');
    if (at == std::string::npos) {
        p.radius = std::atof(input.c_str());
        p.volume = Volume{openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(float(p.radius), openvdb::Vec3f(0),
                                                                                   1.0f, 3.0f),
                          0.0, Inside::Below, "sphere"};
        char label[64];
        std::snprintf(label, sizeof label, "sphere radius %.0f voxels", p.radius);
        p.label = label;
    } else {
        ReadOptions options;
        options.dim = std::atoi(input.c_str() + at + 1);
        const std::string path = input.substr(0, at);
        p.volume = readVolume(path, options);
        p.label = path + " as a level set, " + std::to_string(*options.dim) + " voxels along its longest side";
    }
    return p;
}

} // namespace perf
} // namespace vdbmesh
