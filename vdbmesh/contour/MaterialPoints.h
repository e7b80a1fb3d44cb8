/// @file MaterialPoints.h
/// @brief The set of material grid points of a Domain at its octree level, as a sparse mask in
/// coarse coordinates (coarse point c is fine point c * stride), and its repair into a
/// well-composed set whose dual boundary is a 2-manifold.
#pragma once

#include "vdbmesh/contour/Domain.h"

#include <openvdb/openvdb.h>

namespace vdbmesh {
namespace contour {

/// How much of the set must be explicit voxels rather than tiles.
enum class Voxelize {
    Boundary, ///< only points next to non-material ones (enough for surfaces)
    All,      ///< every point (a hex is built around each)
    None      ///< tiles as they fall (for questions about the set, not surfacePoints)
};

/// Material points of @a domain. Throws InputError when the material is unbounded or empty.
openvdb::MaskTree::Ptr materialPoints(const Domain& domain, Voxelize voxelize);

/// materialPoints(D at level k + 1, @a voxelize) from @a points = materialPoints(D at level k,
/// any voxelization), without the grid: coarse point c is level k's point 2c, so the finer
/// set, subsampled, is the coarser. The same points; tiles and leaves may differ.
openvdb::MaskTree::Ptr coarserMaterialPoints(const openvdb::MaskTree& points, Voxelize voxelize);

/// The material points with a non-material face neighbour (leaf voxels only). Every sign-change
/// edge starts at one of them, and every cell with mixed corners has one as a corner.
openvdb::MaskTree::Ptr surfacePoints(const openvdb::MaskTree& points);

/// Adds grid points until no 2x2x2 block holds a critical configuration (two points touching
/// only along an edge or at a corner, for the set or its complement). The point added is the
/// candidate closest to material. Returns the number of points added; @a surface, when given,
/// receives surfacePoints() of the repaired set (computed by the last pass anyway).
size_t makeWellComposed(openvdb::MaskTree& points, const Domain& domain,
                        openvdb::MaskTree::Ptr* surface = nullptr);

/// True when the 2x2x2 block with minimum corner @a c is a critical configuration.
bool isCriticalBlock(const openvdb::tree::ValueAccessor<const openvdb::MaskTree>& acc, const openvdb::Coord& c);
/// The same for a block given by its corners' material flags (corner i at (i&1, i>>1&1, i>>2&1)).
bool isCriticalBlock(const bool material[8]);

} // namespace contour
} // namespace vdbmesh
