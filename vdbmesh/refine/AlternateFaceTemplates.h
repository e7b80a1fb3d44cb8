/// @file AlternateFaceTemplates.h
/// @brief Which face templates are turned a quarter (turnedHexTemplate()): along a refinement
/// front, face templates side by side in the same orientation leave a worst element that no
/// smoothing lifts past about 0.58 (a flat front is one periodic cell repeated, whose corners
/// cannot move apart), while neighbours in alternate orientations, like a checkerboard, reach
/// 0.61-0.63 (ROI sphere 0.591 -> 0.627, a centred ROI box 0.575 -> 0.614). Internal to
/// vdbmesh/refine.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <vector>

namespace vdbmesh {
namespace refine {

/// Per hex, 1 where its face template is to be turned. Wherever two face templates share a
/// side face, that face is a strip face (HexTemplate::stripFaces) of exactly one of the two.
/// The face templates are visited breadth first from the lowest index, so the choice is
/// deterministic; where a cycle of face templates cannot alternate (an odd cycle, possible
/// on meshes refined before), the first choice made stays.
/// @param flags  admissible flags (after conversion), one per vertex
std::vector<char> alternateFaceTemplates(const std::vector<Hex>& hexes, const std::vector<char>& flags);

} // namespace refine
} // namespace vdbmesh
