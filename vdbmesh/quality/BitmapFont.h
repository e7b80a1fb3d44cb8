/// @file BitmapFont.h
/// @brief A hand-drawn 5x7 bitmap font of printable ASCII, for labels drawn into PNG pictures.
#pragma once

namespace vdbmesh {
namespace picture {

constexpr int kGlyphWidth = 5, kGlyphHeight = 7;

/// Row @a row (0 = top, < kGlyphHeight) of the glyph of @a c: 5 bits, bit 4 the leftmost
/// column. Printable ASCII (32..126); any other character gives a hollow box.
unsigned glyphRow(char c, int row);

} // namespace picture
} // namespace vdbmesh
