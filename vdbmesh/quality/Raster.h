/// @file Raster.h
/// @brief An RGB picture in memory: filled and outlined rectangles, and text in the 5x7 bitmap
/// font (BitmapFont.h) scaled by whole pixels. What the histogram picture needs to become a PNG.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vdbmesh {
namespace picture {

struct Colour {
    std::uint8_t r, g, b;
};

/// Where a text's x lies: its left end, its centre or its right end.
enum class Anchor { Start, Middle, End };

class Raster {
public:
    /// A @a width x @a height picture filled with @a background.
    Raster(int width, int height, Colour background);

    int width() const { return mWidth; }
    int height() const { return mHeight; }
    /// Row @a y as width() RGB triples.
    const std::uint8_t* row(int y) const { return mPixels.data() + size_t(y) * size_t(mWidth) * 3; }

    /// The pixels [x0, x1) x [y0, y1), clipped to the picture.
    void fill(int x0, int y0, int x1, int y1, Colour c);
    /// The one-pixel outline of [x0, x1) x [y0, y1).
    void frame(int x0, int y0, int x1, int y1, Colour c);
    /// @a text with the glyphs' bottom row ending at @a baseline, each font pixel @a scale
    /// pixels wide, one font pixel between letters.
    void text(int x, int baseline, const std::string& text, int scale, Anchor anchor, Colour c);
    /// The width text() gives @a text at @a scale.
    static int textWidth(const std::string& text, int scale);
    /// Where text() starts @a text placed at @a x by @a anchor.
    static int textLeft(int x, const std::string& text, int scale, Anchor anchor);

private:
    int mWidth, mHeight;
    std::vector<std::uint8_t> mPixels; ///< RGB, rows top to bottom
};

} // namespace picture
} // namespace vdbmesh
