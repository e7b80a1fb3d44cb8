/// @file Refine.h
/// @brief Adaptive template refinement without hanging nodes (METHOD.md section 3).
///
/// Refinement is decided per vertex (each mesh vertex is the vertex of one octree cell, so a
/// flagged vertex is a cell to refine) and applied per element by the 3-refinement templates
/// of Templates.h. Because the subdivision of an edge depends only on its two end flags, and
/// that of a face only on its four corner flags, neighbours always agree: the output is
/// conforming, with no hanging node.
///
/// Hexes first have their flags converted: a corner pattern with no template (e.g. two
/// opposite corners) flags more vertices, to the smallest admissible superset
/// (hexConversionTable()), repeated over all hexes until no flag changes.
///
/// Face templates come in two orientations, a quarter turn apart about the refined face's
/// normal (turnedHexTemplate()), and neighbours along a front take alternate ones
/// (AlternateFaceTemplates.h): a front of face templates all one way cannot be smoothed past a
/// worst scaled Jacobian of about 0.58.
///
/// New vertices are placed by (bi/tri)linear interpolation of the element's corners in its
/// parametric cell. New vertices on the boundary, i.e. on a boundary quad of the hex mesh or on
/// an edge of one (decided from the boundary quads, not from the corners' flags or positions),
/// are then moved onto their surface by the caller's projector. In a hex mesh, so are the
/// flagged old boundary vertices on a smooth patch of one surface that lie off it: the
/// contouring pulls a vertex toward its cell centre where its hex would be invalid on the
/// surface (a coarse cell at a convex corner, up to half the cell away), and the sub-hexes
/// around it, a third the size, need a smaller offset. A move is shortened (halved, up to
/// three times, then dropped) where it would push a sub-hex's worst scaled corner Jacobian
/// below min(0.05, half its value before the move): dual-contouring meshes have thin boundary
/// hexes whose thirds a full move could invert.
///
/// A vertex shared by several elements (on an edge or a face) is created once: it is keyed by
/// the global ids of the edge / face it lies on and its lattice position there, and vertices are
/// numbered in key order. Everything runs in parallel with TBB and the output does not depend
/// on the number of threads.
///
/// The output is a conforming mesh like any other, so refinement can be applied again to it
/// (with flags for its own vertices) for several levels.
#pragma once

#include "vdbmesh/core/Mesh.h"
#include "vdbmesh/core/StageTimes.h"
#include "vdbmesh/core/SurfaceProjector.h"

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace vdbmesh {

/// What a refinement pass did.
struct RefineReport {
    size_t flaggedIn = 0;              ///< flagged vertices given
    size_t flaggedAfterConversion = 0; ///< flagged vertices after conversion (quads: = flaggedIn)
    size_t elementsIn = 0;
    size_t elementsOut = 0;
    size_t newVertices = 0;
    int passes = 0;                    ///< conversion passes over all hexes (the last changes nothing)
    size_t projected = 0;              ///< new boundary vertices the projector moved
    size_t projectionLimited = 0;      ///< of those, moves shortened or dropped to keep sub-elements valid
    size_t oldProjected = 0;           ///< flagged old boundary vertices off their surface, projected too
    size_t oldProjectionLimited = 0;   ///< of those, moves shortened or dropped
    size_t invalidAtTemplate = 0;      ///< sub-elements invalid where the templates (and projection) put them
    size_t invalidLeft = 0;            ///< of those, still invalid after their new vertices moved
    StageTimes times;                  ///< wall-clock seconds per step of the pass
};

/// One pass of template refinement of the hexes whose vertices are flagged.
///
/// @param mesh     a conforming hex mesh with outward boundary quads (each a face of one hex)
/// @param flags    per vertex of @a mesh, 0 or 1 (nonzero counts as 1); converted in place to
///                 the admissible flags actually refined
/// @param project  moves new boundary vertices onto their surface (may be empty)
/// @param report   optional statistics
/// @return the refined mesh. Old vertices keep their index, and their position unless they
///   are flagged boundary vertices off their surface (see above); new ones follow.
///   Boundary quads are rebuilt from the refined boundary faces, each carrying its parent's
///   tag. Point data: "surface" is kept for old vertices and set for new ones (the tag of the
///   boundary quad / edge they lie on, the smallest if several; -1 inside); it is created from
///   the boundary quads if the input lacks it. "feature_rank" (if present) is kept for old
///   vertices; a new boundary vertex gets 2 if it lies on an edge whose two ends both have rank
///   >= 2 (a sharp feature line), else 1; a new interior vertex gets 0. Any other point array
///   is interpolated with the same weights as the positions. Cell data: each sub-hex copies
///   its parent's values.
/// @throw std::invalid_argument if @a flags does not have one entry per point, or a boundary
///   quad is not a face of a hex.
HexMesh refineHexes(const HexMesh& mesh, std::vector<char>& flags, const SurfaceProjector& project,
                    RefineReport* report = nullptr);

/// One pass of template refinement of a quad surface (all 16 corner patterns have a template,
/// so the flags are used as given). Every new vertex is projected onto the surface of the tag
/// of its quad (an edge vertex: the smaller tag of its two quads), as far as no sub-quad flips
/// over its parent's normal or folds against its own; sub-quads still invalid are repaired by
/// moving their vertices (see RefineReport), so a few may end off the surface. Tags, point and
/// cell data as for refineHexes(); quads with no tags count as tag 0.
/// @throw std::invalid_argument if @a flags does not have one entry per point, or tags are
///   given but not one per quad.
QuadMesh refineQuads(const QuadMesh& mesh, const std::vector<char>& flags,
                     const SurfaceProjector& project, RefineReport* report = nullptr);

/// Bit c set when corner c of @a element is flagged: the pattern that picks its template.
template <size_t N>
std::uint8_t flaggedCorners(const std::array<Index, N>& element, const std::vector<char>& flags)
{
    std::uint8_t pattern = 0;
    for (size_t c = 0; c < N; ++c)
        if (flags[element[c]]) pattern |= std::uint8_t(1u << c);
    return pattern;
}

/// The 256-entry table: for each corner bit pattern (bit i = corner i of the canonical hex),
/// the admissible superset with the fewest corners (unique, see Templates.h).
const std::array<std::uint8_t, 256>& hexConversionTable();

/// Flags of the vertices of @a mesh inside the axis-aligned box [@a lo, @a hi] (world space).
std::vector<char> flagsInBox(const HexMesh& mesh, const Vec3& lo, const Vec3& hi);

/// Flags of the vertices of @a mesh within distance @a radius of @a center.
std::vector<char> flagsInSphere(const HexMesh& mesh, const Vec3& center, double radius);

} // namespace vdbmesh
