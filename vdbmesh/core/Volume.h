/// @file Volume.h
/// @brief A scalar volume to be meshed: an OpenVDB float grid (its transform holds voxel
/// spacing and origin, so index space maps to world space) with its isovalue and material side.
#pragma once

#include <openvdb/openvdb.h>

#include <optional>
#include <string>
#include <vector>

namespace vdbmesh {

/// Which side of the isovalue is material ("interior").
enum class Inside { Below, Above };

struct Volume {
    openvdb::FloatGrid::Ptr grid;
    std::optional<double> iso;     ///< none for a scan read without iso=
    Inside inside = Inside::Below; ///< level sets: below; scans (CT-like): above
    std::string source;            ///< file name or sample name, for messages
    std::string name;              ///< grid or sample name
    std::vector<std::string> notes; ///< what the reader chose for the user (one line each)
};

/// The isovalue, or an InputError naming the source when none was given.
double requireIso(const Volume& volume);

/// The edge of a cube with the volume of one voxel (world units): "a voxel" as a length, also
/// for anisotropic spacing.
double voxelSize(const Volume& volume);

} // namespace vdbmesh
