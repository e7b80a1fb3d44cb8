/// @file StartingLevel.h
/// @brief The starting octree level (METHOD.md section 1): bottom-up, the coarsest level whose
/// contour has the same topology as the finest, by the sign test of Ju et al.: the contours of
/// level k+1 and k agree when, for every coarse edge, face and cube, the sign at its middle fine
/// point equals the sign of at least one of its coarse corners.
///
/// The sign test alone takes a plain sphere down to a handful of cells (nothing in it bounds the
/// geometric error), so the level is also the coarsest whose surface stays within
/// ContourOptions::levelTolerance voxels of the isosurface.
#pragma once

#include "vdbmesh/contour/DualContour.h"

#include <string>

namespace vdbmesh {

struct LevelChoice {
    int level = 0;
    std::string why; ///< one line for the user
};

/// Compares level k with k+1 for k = 0, 1, ... and stops at the first pair that differs (or at
/// @a maxLevel, or where the coarser level would lose the surface): the topological bound K.
/// Then, from K (or a finer level that keeps 8 cells across the shape's smallest side) down,
/// the first level whose quad surface lies within options.levelTolerance voxels of each
/// isosurface of the domain. A tolerance that is not positive and finite keeps K.
/// @param surface  if given, for a quad surface (not @a hexMesh): the chosen level's surface
/// as contourQuads makes it with @a options at that level (the search contours it to measure
/// it) and, in @a surfaceReport, its report; left empty when no level's surface was measured.
LevelChoice selectStartingLevel(const Volume& volume, const ContourOptions& options, bool hexMesh,
                                int maxLevel = 6, QuadMesh* surface = nullptr,
                                ContourReport* surfaceReport = nullptr);

/// The largest first-order distance |F - iso| / |grad F| (voxels) of the edge midpoints and
/// centres of @a mesh's quads from the isosurface F = @a iso, with the quads' vertices first
/// moved onto it (Newton steps): the level's resolution, not the few vertices its contour left
/// off the surface to keep quads valid. Points beyond a level set's narrow band count as more
/// than the band's width.
double surfaceDeviation(const Volume& volume, double iso, const QuadMesh& mesh);

} // namespace vdbmesh
