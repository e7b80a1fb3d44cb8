/// @file Samples.h
/// @brief Built-in analytic shapes as narrow-band level sets, each with its exact signed
/// distance and volume, for tests and demos: sphere, torus, box (sharp edges), bubble (two
/// overlapping spheres).
#pragma once

#include "vdbmesh/core/Volume.h"
#include "vdbmesh/core/Mesh.h"

#include <functional>
#include <string>
#include <vector>

namespace vdbmesh {

struct SampleParams {
    double voxel = 0.05;      ///< world size of a voxel
    double radius = 1.0;      ///< sphere / bubble radius; torus major radius
    double minor = 0.4;       ///< torus minor radius
    Vec3 half{0.8, 0.6, 0.4}; ///< box half extents
    double separation = 1.2;  ///< bubble: distance between the two centres
    Vec3 center{0.0};         ///< world centre
    double halfWidth = 3.0;   ///< narrow band half width in voxels
};

struct Sample {
    Volume volume;                        ///< level set, iso 0, inside below
    double exactVolume = 0;               ///< analytic volume of the interior
    std::function<double(const Vec3&)> distance; ///< exact signed distance (negative inside)
    int genus = 0;                        ///< genus of the surface
};

/// Names of the built-in samples: "sphere", "torus", "box", "bubble".
const std::vector<std::string>& sampleNames();

/// Makes sample @a name; throws UsageError for an unknown name or bad parameters.
Sample makeSample(const std::string& name, const SampleParams& params = {});

} // namespace vdbmesh
