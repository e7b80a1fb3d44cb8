/// @file BrainScan.h
/// @brief The MRI head scan of Debian's libvolpack1-dev (brainsmall.den: 128 x 128 x 84 bytes
/// after a 62-byte header), the tests' real scan: noisy, with thin sheets one voxel across.
#pragma once

#include "vdbmesh/core/Volume.h"

namespace vdbmesh {
namespace test {

/// The isovalue the tests mesh the scan at.
constexpr double kBrainIso = 60;

/// The scan as `-read brainsmall.den dims=128,128,84 offset=62 type=uint8 iso=60` reads it.
Volume brainScan();

} // namespace test
} // namespace vdbmesh
