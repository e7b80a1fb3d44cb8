/// @file CellVertices.h
/// @brief One mesh vertex per cell that touches a material grid point: the QEF minimizer of the
/// cell's Hermite data for a boundary cell, the cell centre for an interior cell.
#pragma once

#include "vdbmesh/contour/CellIndex.h"
#include "vdbmesh/contour/Domain.h"
#include "vdbmesh/core/LargeArrays.h"

#include <openvdb/openvdb.h>

#include <vector>

namespace vdbmesh {
namespace contour {

/// A cell's minimum corner (coarse), trivially constructible: see FilledArray.
struct CellCoord {
    int32_t x, y, z;
    Vec3 asVec3d() const { return Vec3(double(x), double(y), double(z)); }
};

/// The per-vertex arrays other than the positions (which become the mesh's) are FilledArrays:
/// buildCellVertices writes every entry of each in its parallel pass.
struct CellVertices {
    CellIndex index;                  ///< coarse cell (min corner) -> vertex index
    std::vector<Vec3> positions;      ///< world space
    FilledArray<CellCoord> cell;      ///< per vertex: its coarse cell
    FilledArray<char> boundary;       ///< per vertex: 1 for a boundary cell
    FilledArray<signed char> tag;     ///< per vertex: the surface most of its edges cross (-1 inside)
    FilledArray<signed char> rank;    ///< per vertex: QEF rank (1 smooth, 2 edge, 3 corner; 0 inside)
    size_t boundaryCount = 0;
    int stride = 1;
    /// At stride 1, the projection onto the isosurface worked out while the cell's corner
    /// samples were at hand (settleOntoSurface's Newton steps on that cell's own trilinear
    /// interpolant), per vertex: kProjectLater (none: moved since, or a step left the cell),
    /// kProjectionRejected, kProjectedOff (accepted, not yet within tolerance) or
    /// kProjectedOn; the point in @c projected. Empty when not asked for. (settleOntoSurface
    /// may reuse @c projected: afterwards it holds the positions from before the projection.)
    FilledArray<signed char> projection;
    FilledArray<Vec3> projected;      ///< set only where @c projection says so
    static constexpr signed char kProjectLater = 0, kProjectionRejected = 1, kProjectedOff = 2, kProjectedOn = 3;

    /// World-space centre of vertex @a v's cell: a position where every element is valid.
    Vec3 center(const Domain& domain, size_t v) const
    {
        return domain.indexToWorld((cell[v].asVec3d() + Vec3(0.5)) * double(stride));
    }
};

/// Cells with 1..7 material corners (boundary) and, when @a withInterior, 8 (interior).
/// The cells searched are those within one of @a seeds: the surface points when only boundary
/// cells are wanted, all material points otherwise.
/// Vertex numbering follows the tree's leaf order, independent of the thread count.
/// @param projectionCandidates  fill CellVertices::projection (used at stride 1 only)
CellVertices buildCellVertices(const Domain& domain, const openvdb::MaskTree& points,
                               const openvdb::MaskTree& seeds, bool withInterior,
                               bool projectionCandidates = false);

/// Newton steps of the projection onto the isosurface at most.
constexpr int kProjectionSteps = 8;

/// The tolerance of settleOntoSurface: a thousandth of a voxel, in world units.
double projectionTolerance(const Domain& domain);

/// One step of the projection onto surface g = 0 from world point @a x, where g has the value
/// @a g and world gradient @a gradient: x - gradient g / |gradient|^2 (false if the gradient
/// vanishes).
inline bool projectionStep(Vec3& x, double g, const Vec3& gradient)
{
    const double g2 = gradient.lengthSqr();
    if (!(g2 > 1e-24)) return false;
    x -= gradient * (g / g2);
    return true;
}

/// Where the edge from material fine point @a from to non-material fine point @a to crosses
/// surface @a term (fine index space), found on the finest grid along the edge.
Vec3 edgeCrossing(const DomainSampler& sampler, int term, const openvdb::Coord& from,
                  const openvdb::Coord& to, int stride);

} // namespace contour
} // namespace vdbmesh
