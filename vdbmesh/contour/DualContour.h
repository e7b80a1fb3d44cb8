/// @file DualContour.h
/// @brief Dual contouring (METHOD.md section 2) on OpenVDB's sparse tree at octree level k
/// (cells of 2^k voxels): an all-quad isosurface, or an all-hex mesh of the interior, the
/// exterior up to an outer sphere, or the interval volume between two isovalues.
///
/// One QEF vertex per boundary cell, computed per leaf in parallel; vertex numbering follows
/// the tree's order, so the output does not depend on the thread count. Grid-point
/// configurations that would make the boundary non-manifold are repaired before any element
/// is built, and boundary vertices are moved onto the isosurface without inverting elements.
#pragma once

#include "vdbmesh/core/StageTimes.h"

#include "vdbmesh/core/Mesh.h"
#include "vdbmesh/core/Volume.h"

#include <optional>
#include <string>
#include <vector>

namespace vdbmesh {

/// Which domain a hex mesh fills.
enum class Region { Interior, Exterior, Interval };

struct ContourOptions {
    int level = 0;                      ///< octree level: cells of 2^level voxels
    bool autoLevel = false;             ///< choose the level (selectStartingLevel), up to maxLevel
    int maxLevel = 6;
    /// autoLevel: the largest distance (voxels) the chosen level's surface may stray from the
    /// isosurface, so that a smooth shape does not end as a handful of cells
    double levelTolerance = 0.4;
    std::optional<double> iso;          ///< overrides the volume's isovalue
    Region region = Region::Interior;   ///< hex meshes only
    std::optional<double> iso2;         ///< Interval: the second isovalue
    std::optional<double> sphereRadius; ///< Exterior: outer sphere radius (world units)
    bool project = true;                ///< move boundary vertices onto the isosurface
};

/// What the contouring did, for the user.
struct ContourReport {
    int level = 0;
    size_t boundaryCells = 0;
    size_t addedPoints = 0;             ///< grid points added to repair non-manifold patterns
    size_t projected = 0;               ///< boundary vertices moved onto the isosurface
    size_t projectionKept = 0;          ///< moves refused (would leave the cell or invert)
    size_t pulledToCenter = 0;          ///< QEF vertices moved toward the cell centre to stay valid
    std::vector<std::string> notes;     ///< one line each, e.g. what was repaired
    StageTimes times;                   ///< wall-clock seconds per contouring stage
};

/// @a options with level=auto resolved: the level selectStartingLevel() chooses for this mesh
/// kind (its reason added to report->notes, its time as the "starting level" stage, and
/// autoLevel off); any other options come back as they are. contourQuads / contourHexes call
/// it; a caller that needs the level first (to size the mesh) calls it and passes the result.
/// With @a surface (quad surfaces only), the chosen level's surface when the choice contoured
/// it already (else left empty); @a report then describes that contouring too.
ContourOptions resolveLevel(const Volume& volume, const ContourOptions& options, bool hexMesh,
                            ContourReport* report = nullptr, QuadMesh* surface = nullptr);

/// Both meshes carry two point arrays: "surface" (the tag of the surface a boundary vertex lies
/// on, -1 for interior vertices) and "feature_rank" (the QEF rank of a boundary vertex: 1 on a
/// smooth patch, 2 on a sharp edge, 3 at a corner; 0 inside).

/// The isosurface of @a volume as outward-oriented quads. Throws InputError when the volume
/// has no crossing at the isovalue.
QuadMesh contourQuads(const Volume& volume, const ContourOptions& options,
                      ContourReport* report = nullptr);

/// A conforming hex mesh of the chosen region; its boundary quads are tagged by surface.
HexMesh contourHexes(const Volume& volume, const ContourOptions& options,
                     ContourReport* report = nullptr);

} // namespace vdbmesh
