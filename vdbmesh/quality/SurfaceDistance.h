/// @file SurfaceDistance.h
/// @brief How far a mesh's boundary vertices are from the surfaces they lie on: the check that
/// smoothing (which may let vertices off a folded scan surface and pull them back) kept the
/// boundary where the volume's isosurface is.
#pragma once

#include "vdbmesh/core/Mesh.h"
#include "vdbmesh/core/SurfaceProjector.h"

#include <string>

namespace vdbmesh {

struct SurfaceDistance {
    size_t vertices = 0;        ///< boundary vertices measured
    double mean = 0, max = 0;   ///< distance to their surface, in units of @a unit below
    Vec3 farthest{0.0};         ///< the vertex at the largest distance (world space)
    size_t beyondOne = 0;       ///< vertices farther than 1 unit
};

/// The distance of each boundary vertex (a vertex of a boundary quad; every vertex of a quad
/// mesh) to its surface, distance(p, tag) / @a unit, with tag the first quad's of the vertex.
/// Measured in parallel, summed in vertex order: the same for any thread count. Nothing is
/// measured without a distance function.
SurfaceDistance surfaceDistance(const HexMesh& mesh, const SurfaceDistanceBound& distance, double unit);
SurfaceDistance surfaceDistance(const QuadMesh& mesh, const SurfaceDistanceBound& distance, double unit);

/// "boundary distance to its surface (voxels): mean 0.012, max 0.31 at (x, y, z), 0 of 1234
/// vertices farther than 1"
std::string formatSurfaceDistance(const SurfaceDistance& d);

} // namespace vdbmesh
