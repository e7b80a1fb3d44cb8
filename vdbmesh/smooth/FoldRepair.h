/// @file FoldRepair.h
/// @brief The smoother's last step on hex meshes: hexes valid at Verdict's 9 points that fold
/// between them (det J <= 0 at an edge midpoint or a face centre, which the whole-element
/// bound of vdbmesh/quality/JacobianBound.h finds) are made valid everywhere by moving their
/// vertices one at a time, never lowering the mesh's worst scaled Jacobian. Internal to
/// vdbmesh/smooth.
#pragma once

#include "vdbmesh/core/SurfaceProjector.h"
#include "vdbmesh/smooth/LocalImprover.h"

#include <vector>

namespace vdbmesh {
namespace smooth {
namespace internal {

struct FoldRepairReport {
    size_t folded = 0;   ///< hexes not shown valid everywhere before (Negative or Undecided)
    size_t repaired = 0; ///< of them, shown valid everywhere after
    size_t moves = 0;    ///< vertex moves kept
};

/// Repairs the folded hexes of @a hexes in place (in index order, so the result does not
/// depend on the thread count). A vertex of a folded hex (Kind::Free anywhere; Kind::Surface
/// projected back onto surface @a tags[v] after each trial, when @a project is set) tries a
/// pattern of moves (26 directions, steps of a quarter of its local size down to a sixty-
/// fourth) and keeps the one that most raises the least of its incident hexes' fold measures:
/// the smallest Bernstein coefficient of det J divided by the hex's mean edge lengths per axis
/// (a scaled Jacobian's bound), for each hex not shown valid everywhere; among moves that leave
/// none, the one with the best scaled Jacobian. A move is kept only if every incident hex keeps
/// its Verdict scaled Jacobian at or above min(its own, the floor) and its condition number at
/// or under max(its own, @a ceilingCondition, the mesh's worst at the start), where the floor
/// is the mesh's worst scaled Jacobian at the start: the repair never lowers it. Rounds over a
/// folded hex's vertices until it is valid or no move is kept, in attempts each only if the
/// one before left the fold, and each from the hex as it was (a fold none repairs stays as
/// it was): (1) Edge and Fixed vertices stay; (2) they slide on their surface (a boundary face
/// of sharp-edge vertices folded over itself); (3) boundary vertices may leave their surface.
FoldRepairReport repairFoldedHexes(const std::vector<Hex>& hexes, std::vector<Vec3>& points,
                                   const std::vector<Kind>& kinds, const std::vector<int>& tags,
                                   const Adjacency& incident, const SurfaceProjector& project,
                                   double ceilingCondition);

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
