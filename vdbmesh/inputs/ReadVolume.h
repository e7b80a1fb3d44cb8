/// @file ReadVolume.h
/// @brief Reads any supported volume file into a Volume (an OpenVDB FloatGrid whose transform
/// holds voxel spacing and origin, with isovalue and material side).
///
/// By extension:
/// - `.vdb` (and `stdin.vdb` for standard input): grid `grid=NAME` or `grid=INDEX` (its place in
///   the file, where no grid has that name), default the first float grid (noted when others exist);
///   level sets (iso 0, inside below) and fog/scalar grids (inside above, no default iso).
/// - `.nii`, `.nii.gz`, `.nrrd`, `.nhdr`, `.mha`, `.mhd`, a directory (DICOM series): through ITK.
/// - `.raw`, or any file given `dims=`: raw samples (`type=`, `spacing=`, `endian=`, `offset=`).
/// - `.obj`, `.ply`, `.stl`, `.off`: triangle meshes turned into a narrow-band level set with
///   openvdb::tools::meshToLevelSet (`voxel=` size or `dim=` voxels along the longest axis).
///   The mesh must be closed (every edge shared by exactly two faces): an open mesh has no
///   inside and is refused. A closed mesh that intersects itself (overlapping shells, as CAD
///   exports often have, or a face folded through another) is refused too, naming two faces
///   that cross (SelfIntersection.h), unless ReadOptions::acceptSelfIntersection is set: then
///   meshToLevelSet signs voxels by flood fill from outside, so the level set encloses the
///   union of the regions the shells bound.
/// Before anything large is allocated, sizes are checked against the file (a header or dims=
/// claiming more data than the file holds) and against ReadOptions::memoryBudget. Samples
/// that are NaN or infinite are refused with their count and the first position; an iso=
/// outside the range of the data is refused (checkIsoInRange()).
/// Every problem throws InputError("FILE", "what is wrong (what to do)").
#pragma once

#include "vdbmesh/core/Volume.h"
#include "vdbmesh/core/Mesh.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace vdbmesh {

struct ReadOptions {
    std::string grid;                   ///< .vdb: grid name or index; empty = first float grid
    std::optional<double> iso;          ///< overrides the default isovalue
    std::optional<Inside> inside;       ///< overrides the default material side
    // Raw volumes (also any file when dims is given)
    std::optional<std::array<int, 3>> dims; ///< samples along x, y, z
    std::string type = "uint8";         ///< int8 uint8 int16 uint16 int32 uint32 float32 float64
    std::optional<Vec3> spacing;        ///< world size of a voxel (raw; overrides others)
    std::optional<Vec3> origin;         ///< world position of sample (0,0,0)
    std::string endian = "little";      ///< little | big
    std::size_t offset = 0;             ///< header bytes to skip
    // Triangle meshes
    std::optional<double> voxel;        ///< voxel size in mesh units
    std::optional<int> dim;             ///< or: voxels along the longest bounding-box axis
    double halfWidth = 3.0;             ///< narrow-band half width in voxels
    /// Mesh a self-intersecting mesh as the union of the regions it encloses (CLI
    /// selfintersect=union) instead of refusing it.
    bool acceptSelfIntersection = false;
    /// Close the mesh morphologically by this many voxels (CLI close=R; see CloseMesh.h):
    /// holes and gaps narrower than 2R are bridged, so an open or self-intersecting mesh is
    /// read too; concave edges are rounded by R. 0: the mesh must be closed.
    double closeRadius = 0;
    /// Memory the reader may allocate, in bytes (0: defaultMemoryBudget(), see
    /// core/MemoryBudget.h); checked before dense buffers and level set conversion.
    std::uint64_t memoryBudget = 0;
};

/// Reads @a path (see the file comment for formats). Throws InputError.
Volume readVolume(const std::string& path, const ReadOptions& options = {});

/// Throws InputError(volume.source, ...) when @a iso lies outside the range of the volume's
/// active values (no surface there), or is not finite. @a option names where the isovalue
/// came from in the message ("iso=").
void checkIsoInRange(const Volume& volume, double iso, const std::string& option = "iso=");

/// True when the extension (or a directory) is a volume format this build can read.
bool isVolumeFile(const std::string& path);

} // namespace vdbmesh
