/// @file CloseMesh.h
/// @brief The level set of a polygon soup that need not be closed: a morphological closing
/// (ReadOptions::closeRadius, `-read close=R`). Internal to vdbmesh/inputs.
#pragma once

#include "vdbmesh/inputs/Readers.h"

#include <openvdb/openvdb.h>

namespace vdbmesh {

/// The solid a soup bounds, with its holes and gaps narrower than 2 @a radius voxels closed:
/// the shell of points within @a radius of the surface (from its unsigned distance), the
/// regions that shell encloses filled in, then the whole eroded by @a radius. Concave edges
/// come out rounded by @a radius. Returns a level set of @a halfWidth voxels on each side, with
/// @a xform. A closing contains what it closes; where the shell bridged no hole (one wider than
/// the closing, or a surface that bounds nothing) the erosion leaves at most a sliver of where
/// the surface was. So the result stands only if 99% of the soup's points (its faces' vertices
/// and centres) lie within a voxel of it or inside; else null, with @a outside the share
/// that does not.
openvdb::FloatGrid::Ptr closedLevelSet(const PolygonSoup& soup, const openvdb::math::Transform& xform,
                                       double radius, double halfWidth, double* outside = nullptr);

} // namespace vdbmesh
