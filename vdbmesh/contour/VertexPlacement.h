/// @file VertexPlacement.h
/// @brief Keeps the contoured mesh valid while its boundary vertices move: pulls QEF vertices
/// toward their cell centres where an element would be inverted, and moves boundary vertices
/// onto the isosurface (along the gradient, inside their cell) only where no element inverts.
#pragma once

#include "vdbmesh/contour/CellVertices.h"
#include "vdbmesh/contour/Elements.h"
#include "vdbmesh/core/ElementGeometry.h"

#include <vector>

namespace vdbmesh {
namespace contour {

/// Validity of the elements the vertex placement moves: corners above kMinValidCorner
/// (core/ElementGeometry.h).
struct HexValidity {
    const std::vector<Hex>* hexes;
    template <typename PointAt> bool operator()(size_t e, PointAt&& at) const
    {
        return hexCornersAndCentreAbove((*hexes)[e], at, kMinValidCorner);
    }
    template <typename Visit> void vertices(size_t e, Visit&& visit) const
    {
        for (Index v : (*hexes)[e]) visit(v);
    }
};

struct QuadValidity {
    const BoundaryQuads* quads;
    template <typename PointAt> bool operator()(size_t e, PointAt&& at) const
    {
        // Also against its own normal: the one quality measures (and solvers) sign its corners by.
        return quadCornersAbove(quads->quads[e], quads->outward(e), at, kMinValidCorner, true);
    }
    template <typename Visit> void vertices(size_t e, Visit&& visit) const
    {
        for (Index v : quads->quads[e]) visit(v);
    }
};

/// Indices 0..count-1 (all) or a sorted list of some of them.
struct IndexList {
    size_t count = 0;         ///< when all
    bool all = false;
    std::vector<size_t> list; ///< when not all

    size_t size() const { return all ? count : list.size(); }
    size_t operator[](size_t i) const { return all ? i : list[i]; }
};

/// Halves the distance to the cell centre of every boundary vertex of an invalid element until
/// all are valid (at the centres all are). Returns the number of vertices moved.
/// The elements with a boundary vertex, in order: the only ones boundary moves can change
/// (interior vertices stay at their cell centres). Computed once, used by both passes below.
template <typename Validity>
IndexList movableElements(const CellVertices& cells, const Validity& valid, size_t elementCount);

template <typename Validity>
size_t keepValid(const Domain& domain, CellVertices& cells, const Validity& valid, const IndexList& movable);

struct SettleResult {
    size_t moved = 0;  ///< vertices now on the isosurface (within tolerance)
    size_t kept = 0;   ///< boundary vertices left off it
    size_t pulled = 0; ///< vertices pulled toward their cell centre to keep elements valid
};

/// Moves boundary vertices onto their surface (Newton steps along the gradient of the trilinear
/// interpolant, inside their cell) where no element inverts, in one validity pass: every boundary vertex first takes
/// its projection (from its QEF position); the boundary vertices of an element then invalid go
/// back to their QEF positions, and those of an element still invalid are pulled halfway
/// toward their cell centres and projected again from there, again and again (at the centres
/// every element is valid). keepValid, then the projection with its own check, would check
/// every element twice, and leave a vertex whose QEF position is invalid off the surface even
/// where its projection is valid.
template <typename Validity>
SettleResult settleOntoSurface(const Domain& domain, CellVertices& cells, const Validity& valid,
                               const IndexList& movable);

} // namespace contour
} // namespace vdbmesh

#include "vdbmesh/contour/VertexPlacementImpl.h"
