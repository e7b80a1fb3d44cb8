/// @file SmoothTestUtil.h
/// @brief Helpers of the smoothing tests: the contoured sample meshes, distances of boundary
/// vertices to the exact surface, and a one-line quality summary.
#pragma once

#include "support/MeshChecks.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/refine/Refine.h"
#include "vdbmesh/smooth/Smooth.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace vdbmesh {
namespace test {

inline Sample smoothSample(const std::string& name, double voxel)
{
    SampleParams p;
    p.voxel = voxel;
    return makeSample(name, p);
}

/// Mean and max |exact distance| of the vertices used by @a quads, in voxels.
inline std::pair<double, double> surfaceDistance(const Sample& s, const std::vector<Vec3>& points,
                                                 const std::vector<Quad>& quads, double voxel)
{
    return test::surfaceDistance(points, quads, s.distance, voxel);
}

/// One table row: vertices, elements, best/average/worst of scaled Jacobian, condition and
/// Jacobian, inverted count, fraction above 0.5.
inline std::string qualityRow(const std::string& label, const QualityReport& q)
{
    const MetricStats& sj = q.metrics[int(Metric::ScaledJacobian)];
    const MetricStats& k = q.metrics[int(Metric::Condition)];
    const MetricStats& j = q.metrics[int(Metric::Jacobian)];
    char line[512];
    std::snprintf(line, sizeof line,
                  "| %-22s | %7zu | %7zu | %.3f / %.3f / %.3f | %.3f / %.3f / %.3g | %.2e / %.2e / %.2e | %zu | %.2f%% |",
                  label.c_str(), q.vertices, q.elements, sj.best, sj.average, sj.worst, k.best, k.average, k.worst,
                  j.best, j.average, j.worst, q.inverted, 100.0 * q.above05);
    return line;
}

/// An adaptive mesh as `-hex ... -smooth` builds it: level @a level of @a sample contoured,
/// refined once at the vertices where @a refine(point) holds, then given a buffer layer.
struct AdaptiveMesh {
    HexMesh contoured, layered;
};
template <typename Where>
AdaptiveMesh refinedWithBufferLayer(const Sample& sample, int level, const SurfaceProjector& project, Where refine)
{
    ContourOptions coarse;
    coarse.level = level;
    AdaptiveMesh m;
    m.contoured = contourHexes(sample.volume, coarse);
    std::vector<char> flags(m.contoured.points.size(), 0);
    for (size_t v = 0; v < flags.size(); ++v) flags[v] = refine(m.contoured.points[v]);
    m.layered = insertBufferLayer(refineHexes(m.contoured, flags, project));
    return m;
}

} // namespace test
} // namespace vdbmesh
