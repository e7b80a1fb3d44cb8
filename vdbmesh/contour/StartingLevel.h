/// @file StartingLevel.h
/// @brief The starting octree level (METHOD.md section 1): bottom-up, the coarsest level whose
/// contour has the same topology as the finest, by the sign test of Ju et al.: the contours of
/// level k+1 and k agree when, for every coarse edge, face and cube, the sign at its middle fine
/// point equals the sign of at least one of its coarse corners.
#pragma once

#include "vdbmesh/contour/DualContour.h"

#include <string>

namespace vdbmesh {

struct LevelChoice {
    int level = 0;
    std::string why; ///< one line for the user
};

/// Compares level k with k+1 for k = 0, 1, ... and stops at the first pair that differs (or at
/// @a maxLevel, or where the coarser level would lose the surface); returns k.
LevelChoice selectStartingLevel(const Volume& volume, const ContourOptions& options, bool hexMesh,
                                int maxLevel = 6);

} // namespace vdbmesh
