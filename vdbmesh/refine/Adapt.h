/// @file Adapt.h
/// @brief What drives adaptivity (METHOD.md section 4) and the refinement loop: flag vertices by
/// the feature-sensitive error, regions of interest, a mask grid, an error field, or a user
/// callback; refine by templates; repeat to a depth or until nothing is flagged.
#pragma once

#include "vdbmesh/core/Mesh.h"
#include "vdbmesh/core/StageTimes.h"
#include "vdbmesh/core/SurfaceProjector.h"
#include "vdbmesh/core/Volume.h"
#include "vdbmesh/refine/ErrorField.h"

#include <openvdb/openvdb.h>

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace vdbmesh {

struct RoiBox {
    Vec3 lo, hi; ///< world space
};
struct RoiSphere {
    Vec3 center;
    double radius;
};

/// A user-defined error: true to refine around a vertex at @a point whose incident elements
/// have edges of about @a size (world units).
using RefinePredicate = std::function<bool(const Vec3& point, double size)>;

struct RefineCriteria {
    enum class Kind { None, Feature, Roi, Field, Callback } kind = Kind::None;
    double eps = 0.4;                 ///< Feature: tolerance in voxels
    std::vector<RoiBox> boxes;        ///< Roi
    std::vector<RoiSphere> spheres;   ///< Roi
    openvdb::GridBase::ConstPtr mask; ///< Roi: active voxels of this grid (any value type)
    openvdb::FloatGrid::ConstPtr field; ///< Field: per-point error, sampled at vertices
    /// Field: a per-element error of the mesh being refined (readVtuCellArray()); used instead
    /// of @c field when it has values. Elements above the threshold have their corners flagged;
    /// after a pass each sub-element carries its parent's value, so depth > 1 refines the same
    /// elements again (the field is not re-solved in between).
    ElementField elementField;
    double threshold = 0.0;           ///< Field: refine where the error exceeds this
    RefinePredicate callback;         ///< Callback
    int depth = 1;                    ///< refinement passes (refined elements refined again)
};

/// Parses "box:x0,y0,z0,x1,y1,z1" or "sphere:x,y,z,r" into @a criteria; throws UsageError.
void addRegionOfInterest(RefineCriteria& criteria, const std::string& spec);

/// Per-vertex flags of @a points under @a criteria. @a sizes are the vertices' local edge
/// lengths (world), @a onBoundary marks vertices on the isosurface (Feature looks only there).
/// @a volume and @a iso are the meshed volume (Feature).
std::vector<char> flagVertices(const std::vector<Vec3>& points, const std::vector<double>& sizes,
                               const std::vector<char>& onBoundary, const RefineCriteria& criteria,
                               const Volume& volume, double iso);

/// The feature-sensitive error at @a point over a cube of edge @a size (world): the largest
/// |F(p) - T(p)| / |grad F(p)| (in voxels) over the grid points p in the cube near the
/// isosurface, T the trilinear interpolant of F at the cube's corners. For a narrow-band level
/// set whose band does not reach a corner, T is F's tangent plane at @a point instead (see
/// Adapt.cpp: the band holds no values there). With @a stopAbove, it returns as soon as the
/// error is known to exceed it (a value above it, not necessarily the largest): the refinement
/// flags only ask whether the error exceeds eps.
double featureError(const Volume& volume, double iso, const Vec3& point, double size,
                    double stopAbove = std::numeric_limits<double>::infinity());

struct AdaptReport {
    int passes = 0;                  ///< refinement passes done
    std::vector<size_t> flagged;     ///< per pass, flagged vertices (after conversion for hexes)
    size_t elementsBefore = 0, elementsAfter = 0;
    size_t invalidAtTemplate = 0, invalidLeft = 0; ///< summed over the passes (RefineReport)
    /// Passes run again because a later pass would have refined their transition elements
    /// (whose parents were then refined whole; see adaptHexes).
    size_t reruns = 0;
    StageTimes times;                ///< wall-clock seconds: flagging, then the refinement steps (all passes)
};

/// Refines @a mesh by @a criteria, up to criteria.depth passes (stops when nothing is flagged
/// or elements reach one voxel). New boundary vertices go onto the surface with @a project.
/// A pass never refines the transition elements of an earlier one (the distorted parts of a
/// partial template, next to a refined region): where it would, their parent is refined whole
/// in the earlier pass, which runs again with the passes after it (AdaptReport::reruns). So
/// transitions are not nested, and every element spans one level.
/// @throw InputError if criteria.elementField is given but has not one value per element.
HexMesh adaptHexes(const HexMesh& mesh, const RefineCriteria& criteria, const Volume& volume,
                   double iso, const SurfaceProjector& project, AdaptReport* report = nullptr);
QuadMesh adaptQuads(const QuadMesh& mesh, const RefineCriteria& criteria, const Volume& volume,
                    double iso, const SurfaceProjector& project, AdaptReport* report = nullptr);

} // namespace vdbmesh
