/// @file Writers.h
/// @brief Internal to vdbmesh/outputs: one writer per format, and the helpers they share
/// (checked mesh views, round-trip number formatting, explicit byte order, surface names).
///
/// WriteMesh.cpp validates the mesh, opens an AtomicFile and calls one of these; each writer
/// only converts from the canonical node order (Mesh.h) to its format's order and writes.
#pragma once

#include "vdbmesh/core/Mesh.h"
#include "vdbmesh/core/AtomicFile.h"

#include <charconv>
#include <cstdint>
#include <cstring>
#include <ostream>
#include <string>
#include <vector>

namespace vdbmesh {
namespace outputs {

// ---- writers (one .cpp each) ----------------------------------------------------------------

void writeVtu(AtomicFile& file, const HexMesh& mesh);
void writeVtu(AtomicFile& file, const QuadMesh& mesh);
/// @param ascii  ASCII instead of binary (WriteOptions::ascii)
void writeLegacyVtk(AtomicFile& file, const HexMesh& mesh, bool ascii = false);
void writeLegacyVtk(AtomicFile& file, const QuadMesh& mesh, bool ascii = false);
void writeGmsh(AtomicFile& file, const HexMesh& mesh);
void writeGmsh(AtomicFile& file, const QuadMesh& mesh);
void writeAbaqus(AtomicFile& file, const HexMesh& mesh);
void writeAbaqus(AtomicFile& file, const QuadMesh& mesh);
void writeMedit(AtomicFile& file, const HexMesh& mesh);
void writeMedit(AtomicFile& file, const QuadMesh& mesh);
void writeObj(AtomicFile& file, const QuadMesh& mesh);
void writePly(AtomicFile& file, const QuadMesh& mesh);

#ifdef VDBMESH_HAVE_EXODUS
/// Exodus II: the Exodus library writes the file by name, so these take the final path and
/// go through their own AtomicFile's temporary name (WriteExodus.cpp).
void writeExodus(const std::string& path, const HexMesh& mesh);
void writeExodus(const std::string& path, const QuadMesh& mesh);
#endif

// ---- shared helpers -------------------------------------------------------------------------

/// Tag of quad @a i, 0 when the mesh has no tags (validated non-negative by writeMesh).
inline int tagOf(const std::vector<int>& tags, size_t i) { return tags.empty() ? 0 : tags[i]; }

/// The name of surface @a tag, or "surface<tag>" when the mesh names fewer surfaces.
inline std::string surfaceName(const SurfaceNames& names, int tag)
{
    if (tag >= 0 && size_t(tag) < names.size() && !names[size_t(tag)].empty())
        return names[size_t(tag)];
    return "surface" + std::to_string(tag);
}

/// Sorted list of the distinct tags that occur (0 alone when @a tags is empty and count > 0).
std::vector<int> distinctTags(const std::vector<int>& tags, size_t count);

/// Appends the shortest decimal text that reads back as exactly @a v (round-trip, like
/// max_digits10 but without trailing noise), independent of the locale.
inline void putNumber(std::ostream& os, double v)
{
    char buf[40];
    const auto res = std::to_chars(buf, buf + sizeof(buf), v);
    os.write(buf, res.ptr - buf);
}

/// Appends @a v in at most 20 characters, the width of a real field in Abaqus / CalculiX input
/// (ccx reads a longer number wrongly or not at all): 13 significant digits, which is at most
/// sign, 13 digits, point and a 3-digit exponent.
inline void putFixedWidthNumber(std::ostream& os, double v)
{
    char buf[40];
    const auto res = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, 13);
    os.write(buf, res.ptr - buf);
}

/// Appends an integer as text (locale independent).
template<typename Int>
inline void putInt(std::ostream& os, Int v)
{
    char buf[24];
    const auto res = std::to_chars(buf, buf + sizeof(buf), v);
    os.write(buf, res.ptr - buf);
}

/// Writes @a v as @a Bytes bytes, little or big endian whatever the host order.
template<typename T>
inline void putBinary(std::ostream& os, T v, bool bigEndian)
{
    static_assert(sizeof(T) <= 8, "scalar types only");
    std::uint64_t bits = 0;
    if constexpr (sizeof(T) == 8) {
        std::memcpy(&bits, &v, 8);
    } else if constexpr (sizeof(T) == 4) {
        std::uint32_t b32;
        std::memcpy(&b32, &v, 4);
        bits = b32;
    } else if constexpr (sizeof(T) == 2) {
        std::uint16_t b16;
        std::memcpy(&b16, &v, 2);
        bits = b16;
    } else {
        std::uint8_t b8;
        std::memcpy(&b8, &v, 1);
        bits = b8;
    }
    unsigned char out[8];
    for (size_t i = 0; i < sizeof(T); ++i) {
        const size_t shift = 8 * (bigEndian ? sizeof(T) - 1 - i : i);
        out[i] = static_cast<unsigned char>((bits >> shift) & 0xff);
    }
    os.write(reinterpret_cast<const char*>(out), sizeof(T));
}

} // namespace outputs
} // namespace vdbmesh
