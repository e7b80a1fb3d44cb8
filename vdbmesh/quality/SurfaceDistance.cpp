#include "vdbmesh/quality/SurfaceDistance.h"

#include <tbb/parallel_for.h>

#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

namespace vdbmesh {
namespace {

SurfaceDistance measure(const std::vector<Vec3>& points, const std::vector<Quad>& quads, const std::vector<int>& tags,
                        const SurfaceDistanceBound& bound, double unit)
{
    // Each boundary vertex's tag: its first quad's (kNone: not on the boundary).
    constexpr int kNone = std::numeric_limits<int>::min();
    std::vector<int> tagOf(points.size(), kNone);
    for (size_t q = 0; q < quads.size(); ++q)
        for (Index v : quads[q])
            if (v < points.size() && tagOf[v] == kNone) tagOf[v] = q < tags.size() ? tags[q] : 0;
    std::vector<double> distance(points.size(), -1.0);
    if (bound)
        tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t v = r.begin(); v != r.end(); ++v)
                if (tagOf[v] != kNone) distance[v] = bound(points[v], tagOf[v]) / unit;
        });
    SurfaceDistance d;
    double sum = 0;
    for (size_t v = 0; v < points.size(); ++v) {
        if (distance[v] < 0) continue;
        ++d.vertices;
        sum += distance[v];
        d.beyondOne += distance[v] > 1.0;
        if (distance[v] > d.max || d.vertices == 1) {
            d.max = distance[v];
            d.farthest = points[v];
        }
    }
    if (d.vertices) d.mean = sum / double(d.vertices);
    return d;
}

} // namespace

SurfaceDistance surfaceDistance(const HexMesh& mesh, const SurfaceDistanceBound& distance, double unit)
{
    return measure(mesh.points, mesh.boundary, mesh.boundaryTags, distance, unit);
}

SurfaceDistance surfaceDistance(const QuadMesh& mesh, const SurfaceDistanceBound& distance, double unit)
{
    return measure(mesh.points, mesh.quads, mesh.tags, distance, unit);
}

std::string formatSurfaceDistance(const SurfaceDistance& d)
{
    std::ostringstream s;
    s << std::setprecision(3) << "boundary distance to its surface (voxels): mean " << d.mean << ", max " << d.max;
    // Where every vertex is on its surface, no vertex is the farthest.
    if (d.max > 0)
        s << " at (" << std::setprecision(4) << d.farthest[0] << ", " << d.farthest[1] << ", " << d.farthest[2] << ")";
    s << ", " << d.beyondOne << " of " << d.vertices << " vertices farther than 1\n";
    return s.str();
}

} // namespace vdbmesh
