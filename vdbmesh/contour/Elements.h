/// @file Elements.h
/// @brief The elements of dual contouring: a quad around every sign-change edge (its four cells'
/// vertices, counter-clockwise around the outward direction), a hex around every material point
/// (its eight cells' vertices in canonical order).
#pragma once

#include "vdbmesh/contour/CellVertices.h"

#include <vector>

namespace vdbmesh {
namespace contour {

struct BoundaryQuads {
    std::vector<Quad> quads;
    std::vector<int> tags;      ///< the surface the edge crosses
    std::vector<unsigned char> side; ///< per quad: d of its edge's direction (+x, -x, +y, -y, +z, -z)
    Vec3 normals[6];                 ///< world normal of the dual plane of each direction

    /// World direction quad @a q must face (the normal of its dual plane).
    const Vec3& outward(size_t q) const { return normals[side[q]]; }
};

/// Quads around the sign-change edges of the @a surface points (see surfacePoints), in its
/// leaf order (deterministic).
BoundaryQuads buildBoundaryQuads(const Domain& domain, const openvdb::MaskTree& points,
                                 const openvdb::MaskTree& surface, const CellVertices& cells);

/// One hex per material point, in the leaf order of @a points (deterministic).
std::vector<Hex> buildHexes(const Domain& domain, const openvdb::MaskTree& points,
                            const CellVertices& cells);

} // namespace contour
} // namespace vdbmesh
