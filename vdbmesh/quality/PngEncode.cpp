/// @file PngEncode.cpp
/// @brief PNG encoding of a Raster (PngEncode.h), after the PNG specification (ISO/IEC 15948):
/// chunks of big-endian length, type, data and a CRC-32 over type and data.

#include "vdbmesh/quality/PngEncode.h"

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace vdbmesh {
namespace picture {

namespace {

void putBigEndian(std::string& out, std::uint32_t v)
{
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(char((v >> shift) & 0xffu));
}

void putChunk(std::string& out, const char type[4], const std::string& data)
{
    putBigEndian(out, std::uint32_t(data.size()));
    const size_t typeAt = out.size();
    out.append(type, 4);
    out += data;
    // The CRC covers the type and the data, not the length.
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(out.data() + typeAt), uInt(4 + data.size()));
    putBigEndian(out, std::uint32_t(crc));
}

} // namespace

std::string encodePng(const Raster& raster)
{
    const int w = raster.width(), h = raster.height();
    std::string header;
    putBigEndian(header, std::uint32_t(w));
    putBigEndian(header, std::uint32_t(h));
    header.push_back(char(8)); // bits per channel
    header.push_back(char(2)); // colour type 2: RGB
    header.push_back(char(0)); // deflate
    header.push_back(char(0)); // filter method 0
    header.push_back(char(0)); // no interlace

    // Each row: its filter type (0, none), then its RGB triples.
    const size_t rowBytes = 1 + size_t(w) * 3;
    std::vector<Bytef> raw(rowBytes * size_t(h));
    for (int y = 0; y < h; ++y) {
        raw[size_t(y) * rowBytes] = 0;
        std::memcpy(&raw[size_t(y) * rowBytes + 1], raster.row(y), size_t(w) * 3);
    }
    uLongf packedSize = compressBound(uLong(raw.size()));
    std::vector<Bytef> packed(packedSize);
    if (compress2(packed.data(), &packedSize, raw.data(), uLong(raw.size()), Z_BEST_COMPRESSION) != Z_OK)
        throw std::runtime_error("PNG: zlib could not compress the picture");

    std::string png("\x89PNG\r\n\x1a\n", 8);
    putChunk(png, "IHDR", header);
    putChunk(png, "IDAT", std::string(reinterpret_cast<const char*>(packed.data()), packedSize));
    putChunk(png, "IEND", std::string());
    return png;
}

} // namespace picture
} // namespace vdbmesh
