/// @file PngEncode.h
/// @brief A Raster (Raster.h) as the bytes of a PNG file: 8-bit RGB, no interlace, every row
/// with filter 0 (none), the image data deflated by zlib. Readers of any kind take it.
#pragma once

#include "vdbmesh/quality/Raster.h"

#include <string>

namespace vdbmesh {
namespace picture {

/// The PNG file of @a raster (signature, IHDR, one IDAT, IEND), each chunk with its CRC.
std::string encodePng(const Raster& raster);

} // namespace picture
} // namespace vdbmesh
