/// @file Raster.cpp
/// @brief The RGB picture's drawing (Raster.h).

#include "vdbmesh/quality/Raster.h"

#include "vdbmesh/quality/BitmapFont.h"

#include <algorithm>

namespace vdbmesh {
namespace picture {

Raster::Raster(int width, int height, Colour background)
    : mWidth(std::max(width, 1)), mHeight(std::max(height, 1)), mPixels(size_t(mWidth) * size_t(mHeight) * 3)
{
    fill(0, 0, mWidth, mHeight, background);
}

void Raster::fill(int x0, int y0, int x1, int y1, Colour c)
{
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    x1 = std::min(x1, mWidth);
    y1 = std::min(y1, mHeight);
    for (int y = y0; y < y1; ++y) {
        std::uint8_t* p = mPixels.data() + (size_t(y) * size_t(mWidth) + size_t(x0)) * 3;
        for (int x = x0; x < x1; ++x, p += 3) {
            p[0] = c.r;
            p[1] = c.g;
            p[2] = c.b;
        }
    }
}

void Raster::frame(int x0, int y0, int x1, int y1, Colour c)
{
    fill(x0, y0, x1, y0 + 1, c);
    fill(x0, y1 - 1, x1, y1, c);
    fill(x0, y0, x0 + 1, y1, c);
    fill(x1 - 1, y0, x1, y1, c);
}

int Raster::textWidth(const std::string& text, int scale)
{
    if (text.empty()) return 0;
    return int(text.size()) * (kGlyphWidth + 1) * scale - scale;
}

int Raster::textLeft(int x, const std::string& text, int scale, Anchor anchor)
{
    const int w = textWidth(text, scale);
    return anchor == Anchor::Start ? x : anchor == Anchor::Middle ? x - w / 2 : x - w;
}

void Raster::text(int x, int baseline, const std::string& text, int scale, Anchor anchor, Colour c)
{
    int left = textLeft(x, text, scale, anchor);
    const int top = baseline - kGlyphHeight * scale;
    for (char ch : text) {
        for (int r = 0; r < kGlyphHeight; ++r) {
            const unsigned bits = glyphRow(ch, r);
            for (int col = 0; col < kGlyphWidth; ++col)
                if (bits >> (kGlyphWidth - 1 - col) & 1u)
                    fill(left + col * scale, top + r * scale, left + (col + 1) * scale, top + (r + 1) * scale, c);
        }
        left += (kGlyphWidth + 1) * scale;
    }
}

} // namespace picture
} // namespace vdbmesh
