/// @file TestBitmapFont.cpp
/// @brief The 5x7 label font: every printable glyph drawn, fitting, and unlike every other;
/// anything else a hollow box; and the shapes that numbers and metric names depend on.

#include "vdbmesh/quality/BitmapFont.h"

#include <gtest/gtest.h>

#include <array>
#include <string>

namespace vdbmesh {
namespace picture {
namespace {

using Glyph = std::array<unsigned, kGlyphHeight>;

Glyph glyph(char c)
{
    Glyph g{};
    for (int r = 0; r < kGlyphHeight; ++r) g[r] = glyphRow(c, r);
    return g;
}

/// The glyph as string art, so a failure shows what was drawn.
std::string art(char c)
{
    std::string s;
    for (int r = 0; r < kGlyphHeight; ++r) {
        for (int b = kGlyphWidth - 1; b >= 0; --b) s += (glyphRow(c, r) >> b) & 1u ? '#' : '.';
        s += '\n';
    }
    return s;
}

constexpr unsigned kFull = 0x1f, kSides = 0x11;

bool isHollowBox(const Glyph& g)
{
    for (int r = 0; r < kGlyphHeight; ++r)
        if (g[r] != (r == 0 || r == kGlyphHeight - 1 ? kFull : kSides)) return false;
    return true;
}

TEST(BitmapFont, SpaceIsBlank)
{
    for (int r = 0; r < kGlyphHeight; ++r) EXPECT_EQ(glyphRow(' ', r), 0u) << "row " << r;
}

TEST(BitmapFont, EveryOtherPrintableGlyphHasInkWithinFiveBits)
{
    for (int code = 33; code <= 126; ++code) {
        const char c = char(code);
        unsigned ink = 0;
        for (int r = 0; r < kGlyphHeight; ++r) {
            EXPECT_LT(glyphRow(c, r), 1u << kGlyphWidth) << "'" << c << "' row " << r;
            ink |= glyphRow(c, r);
        }
        EXPECT_NE(ink, 0u) << "'" << c << "' is blank";
        // A printable glyph drawn as the fallback box would hide a missing table entry.
        EXPECT_FALSE(isHollowBox(glyph(c))) << "'" << c << "'";
    }
}

TEST(BitmapFont, NonSpaceGlyphsArePairwiseDifferent)
{
    for (int a = 33; a <= 126; ++a)
        for (int b = a + 1; b <= 126; ++b)
            EXPECT_NE(glyph(char(a)), glyph(char(b)))
                << "'" << char(a) << "' and '" << char(b) << "' look alike:\n" << art(char(a));
}

TEST(BitmapFont, OtherCharactersGiveTheHollowBox)
{
    for (char c : {'\t', '\0', '\n', char(31), char(127), char(128), char(200), char(255)})
        EXPECT_TRUE(isHollowBox(glyph(c))) << "code " << int(static_cast<unsigned char>(c))
                                           << ":\n" << art(c);
}

TEST(BitmapFont, RowsOutsideTheGlyphAreBlank)
{
    EXPECT_EQ(glyphRow('A', -1), 0u);
    EXPECT_EQ(glyphRow('A', kGlyphHeight), 0u);
    EXPECT_EQ(glyphRow('\t', kGlyphHeight), 0u);
}

TEST(BitmapFont, MinusHasInkOnlyInItsMiddleRow)
{
    for (int r = 0; r < kGlyphHeight; ++r) {
        if (r == kGlyphHeight / 2)
            EXPECT_NE(glyphRow('-', r), 0u);
        else
            EXPECT_EQ(glyphRow('-', r), 0u) << "row " << r;
    }
}

TEST(BitmapFont, SpotShapes)
{
    // The look-alikes a number or a metric name could be misread by.
    EXPECT_NE(glyph('1'), glyph('l'));
    EXPECT_NE(glyph('1'), glyph('I'));
    EXPECT_NE(glyph('l'), glyph('I'));
    EXPECT_NE(glyph('0'), glyph('O'));
    EXPECT_NE(glyph('0'), glyph('o'));
    EXPECT_NE(glyph('.'), glyph(','));
    // '+' is '-' with a vertical stroke through it; '_' sits on the bottom row only.
    EXPECT_EQ(glyphRow('+', kGlyphHeight / 2), glyphRow('-', kGlyphHeight / 2));
    EXPECT_NE(glyphRow('+', kGlyphHeight / 2 - 1), 0u);
    for (int r = 0; r + 1 < kGlyphHeight; ++r) EXPECT_EQ(glyphRow('_', r), 0u) << "row " << r;
    EXPECT_EQ(glyphRow('_', kGlyphHeight - 1), kFull);
    // '.' is ink at the bottom only; 'I' has a full-height stem in its middle column.
    for (int r = 0; r < kGlyphHeight - 2; ++r) EXPECT_EQ(glyphRow('.', r), 0u) << "row " << r;
    EXPECT_NE(glyphRow('.', kGlyphHeight - 1), 0u);
    for (int r = 0; r < kGlyphHeight; ++r) EXPECT_TRUE(glyphRow('I', r) & 0x4u) << "row " << r;
    // Lowercase: 'a', 'e', 'o' have nothing in the top two rows; 'l' reaches the top row;
    // 'g' and 'p' reach the bottom row below a body that starts higher than 'o's.
    for (char c : {'a', 'e', 'o'})
        EXPECT_EQ(glyphRow(c, 0) | glyphRow(c, 1), 0u) << "'" << c << "':\n" << art(c);
    EXPECT_NE(glyphRow('l', 0), 0u);
    for (char c : {'g', 'p'}) {
        EXPECT_NE(glyphRow(c, kGlyphHeight - 1), 0u) << "'" << c << "'";
        EXPECT_NE(glyphRow(c, 1), 0u) << "'" << c << "'";
    }
    // Spelled out in full, so a redrawn 'A' is a decision, not an accident.
    EXPECT_EQ(glyph('A'), (Glyph{0x04, 0x0a, 0x11, 0x11, 0x1f, 0x11, 0x11}));
}

} // namespace
} // namespace picture
} // namespace vdbmesh
