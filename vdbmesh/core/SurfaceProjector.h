/// @file SurfaceProjector.h
/// @brief The surface constraint later stages share: a function that moves a world-space point
/// onto boundary surface @a tag (an index into a mesh's surfaces), and one that measures how far
/// a point is from it.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <functional>

namespace vdbmesh {

/// Moves @a point (world space) onto surface @a tag; returns the new position. Called
/// concurrently from several threads: it must be thread-safe and deterministic. An empty
/// function leaves points where they are.
using SurfaceProjector = std::function<Vec3(const Vec3& point, int tag)>;

/// The distance (world units, an upper bound where not exact) from @a point to surface @a tag.
/// Thread-safe and deterministic, like a SurfaceProjector.
using SurfaceDistanceBound = std::function<double(const Vec3& point, int tag)>;

} // namespace vdbmesh
