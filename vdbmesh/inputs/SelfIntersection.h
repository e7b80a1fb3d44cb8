/// @file SelfIntersection.h
/// @brief Finds two faces of a polygon soup that cross or overlap each other. A surface that
/// intersects itself has no well-defined inside, so readTriangleMesh() refuses it unless told
/// to mesh the union of what it encloses.
///
/// Faces are tested as triangles: quads split along their 0-2 diagonal (as meshToLevelSet
/// splits them) and n-gons as the fans the reader made; the pieces of one face are never
/// tested against each other. Faces that share vertices (by index: the reader welds equal
/// points) meet there by construction, so:
/// - sharing an edge, they intersect only when they fold onto each other (coplanar, on the
///   same side of the edge);
/// - sharing one vertex, only when the rest of one crosses the other, or touches it along a
///   segment across its inside (or, coplanar, their corners at that vertex overlap);
/// - sharing no vertex, when one crosses the other, or when disjoint parts of the surface
///   touch over an area (coplanar faces overlapping) or along a segment across the inside of
///   one face: the surface pinches there, and the level set cannot tell inside from outside.
/// Touching only at isolated points, or only edge along edge, does not count: skipping a
/// needle triangle (below) leaves the edges on its two sides lying along each other.
/// Triangles thinner than the tolerance (needles and caps, common in CAD exports) have no
/// plane of their own and are skipped; the faces around them decide.
///
/// The tolerance is 1e-12 of the bounding-box diagonal: far above the rounding of the double
/// precision predicates, far below the float precision of the points, so coplanar contact is
/// seen where the file's coordinates are exactly coplanar and otherwise the exact geometry of
/// the float points decides.
///
/// Broad phase: a bounding-volume hierarchy over the triangles' boxes (memory proportional to
/// the triangle count). Each triangle is tested against the boxes it overlaps, in parallel;
/// the answer is the smallest pair in face order, whatever the thread count.
#pragma once

#include "vdbmesh/inputs/Readers.h"

#include <openvdb/math/Vec3.h>

#include <cstddef>
#include <optional>

namespace vdbmesh {

/// Two faces that intersect, and a point they share.
struct SelfIntersection {
    /// Faces, first < second: the file's 0-based face numbers from PolygonSoup::triangleFaces
    /// and quadFaces when those are filled, otherwise soup faces numbered triangles first,
    /// then quads.
    std::size_t first = 0, second = 0;
    openvdb::Vec3d point; ///< a point of both faces (within the tolerance)
};

/// Returns the intersecting pair of faces of @a soup that is smallest in face order
/// (lexicographic on (first, second)), or nothing when no two faces intersect.
std::optional<SelfIntersection> findSelfIntersection(const PolygonSoup& soup);

namespace internal {

/// True when triangle @a p is thinner than @a tol (its smallest height): such triangles have
/// no plane of their own and are skipped.
bool thinnerThan(const openvdb::Vec3d p[3], double tol);

/// Exact-enough test of triangles @a a and @a b (vertex positions @a pa, @a pb and their
/// indices @a ia, @a ib, equal indices meaning a shared vertex) under the rules of the file
/// comment, with distance tolerance @a tol. Returns a point of the intersection or nothing
/// (always nothing when one triangle is thinnerThan() @a tol).
std::optional<openvdb::Vec3d> trianglesIntersect(const openvdb::Vec3d pa[3],
                                                 const openvdb::Index32 ia[3],
                                                 const openvdb::Vec3d pb[3],
                                                 const openvdb::Index32 ib[3], double tol);

} // namespace internal
} // namespace vdbmesh
