// The PNG histogram picture (writeHistogramPng): a valid PNG (signature, chunk CRCs, IHDR,
// zlib-deflated rows with filter 0) whose bars, read back from its pixels, are the report's
// histograms panel by panel.

#include "QualityTestUtil.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/quality/Quality.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace vdbmesh;
using namespace vdbmesh::testing;

namespace {

std::uint32_t bigEndian(const std::string& s, size_t at)
{
    return std::uint32_t((unsigned char)s[at]) << 24 | std::uint32_t((unsigned char)s[at + 1]) << 16 |
           std::uint32_t((unsigned char)s[at + 2]) << 8 | std::uint32_t((unsigned char)s[at + 3]);
}

struct Decoded {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb; ///< rows top to bottom
    unsigned char at(int x, int y, int channel) const { return rgb[(size_t(y) * size_t(width) + size_t(x)) * 3 + size_t(channel)]; }
};

/// Decodes the PNG subset the writer promises (8-bit RGB, no interlace, filter 0 on every
/// row), checking every chunk's CRC on the way. Fails the test on anything else.
Decoded decodePng(const std::string& png)
{
    Decoded d;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    std::string idat;
    std::vector<std::string> types;
    for (size_t at = 8; at + 12 <= png.size();) {
        const std::uint32_t length = bigEndian(png, at);
        const std::string type = png.substr(at + 4, 4);
        types.push_back(type);
        EXPECT_LE(at + 12 + length, png.size()) << type;
        const uLong crc = crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(png.data() + at + 4), uInt(4 + length));
        EXPECT_EQ(bigEndian(png, at + 8 + length), std::uint32_t(crc)) << "CRC of " << type;
        const std::string data = png.substr(at + 8, length);
        if (type == "IHDR") {
            d.width = int(bigEndian(data, 0));
            d.height = int(bigEndian(data, 4));
            EXPECT_EQ(data.substr(8), std::string("\x08\x02\x00\x00\x00", 5)) << "8-bit RGB, no interlace";
        } else if (type == "IDAT") {
            idat += data;
        }
        at += 12 + length;
    }
    EXPECT_EQ(types.front(), "IHDR");
    EXPECT_EQ(types.back(), "IEND");
    const size_t rowBytes = 1 + size_t(d.width) * 3;
    std::vector<unsigned char> raw(rowBytes * size_t(d.height));
    uLongf size = uLongf(raw.size());
    EXPECT_EQ(uncompress(raw.data(), &size, reinterpret_cast<const Bytef*>(idat.data()), uLong(idat.size())), Z_OK);
    EXPECT_EQ(size, raw.size());
    d.rgb.resize(size_t(d.width) * size_t(d.height) * 3);
    for (int y = 0; y < d.height; ++y) {
        EXPECT_EQ(raw[size_t(y) * rowBytes], 0) << "filter of row " << y;
        std::copy_n(&raw[size_t(y) * rowBytes + 1], size_t(d.width) * 3, &d.rgb[size_t(y) * size_t(d.width) * 3]);
    }
    return d;
}

/// Writes @a r as a PNG and checks it: valid, 1440 x 960, each panel's bars (runs of the bar
/// colour, left to right) the report's nonzero bins in proportion, every one visible.
void expectPngOfReport(const QualityReport& r)
{
    const std::string path = std::string(VDBMESH_BINARY_DIR) + "/quality_hist_" + std::to_string(::getpid()) + ".PNG";
    writeHistogramPicture(path, r); // by its extension, in any case
    std::ifstream file(path, std::ios::binary);
    ASSERT_TRUE(file.good()) << path;
    std::stringstream buffer;
    buffer << file.rdbuf();
    std::remove(path.c_str());
    const Decoded d = decodePng(buffer.str());
    ASSERT_EQ(d.width, 1440);
    ASSERT_EQ(d.height, 960);

    // The panels: a 2x2 grid under an 80-pixel title band, in metric order. Per pixel column,
    // the height of the bar colour; runs of equal height are the bars (zero bins draw none).
    const int panelW = d.width / 2, panelH = (d.height - 80) / 2;
    auto isBar = [&](int x, int y) { return d.at(x, y, 0) == 0x3b && d.at(x, y, 1) == 0x6e && d.at(x, y, 2) == 0xa5; };
    for (int k = 0; k < kMetricCount; ++k) {
        const MetricStats& s = r.metrics[k];
        const int x0 = (k % 2) * panelW, y0 = 80 + (k / 2) * panelH;
        std::vector<int> bars;
        int last = 0;
        for (int x = x0; x < x0 + panelW; ++x) {
            int h = 0;
            for (int y = y0; y < y0 + panelH; ++y) h += isBar(x, y);
            if (h > 0 && h != last) bars.push_back(h);
            last = h;
        }
        std::vector<size_t> counts;
        size_t fullest = 0;
        for (size_t c : s.histogram) {
            if (c) counts.push_back(c);
            fullest = std::max(fullest, c);
        }
        ASSERT_EQ(bars.size(), counts.size()) << metricName(s.metric);
        // The fullest bin spans the plot (280 pixels); the others in proportion, to a pixel.
        for (size_t i = 0; i < counts.size(); ++i)
            EXPECT_NEAR(bars[i], 280.0 * double(counts[i]) / double(fullest), 1.0) << metricName(s.metric) << " bar " << i;
        // The panel is labelled: black text pixels above the plot (its metric name).
        int ink = 0;
        for (int y = y0; y < y0 + 80; ++y)
            for (int x = x0; x < x0 + panelW; ++x) ink += d.at(x, y, 0) == 0 && d.at(x, y, 1) == 0 && d.at(x, y, 2) == 0;
        EXPECT_GT(ink, 50) << metricName(s.metric);
    }
}

TEST(HistogramPng, IsAValidPngWhoseBarsAreTheHistograms)
{
    // A small mesh, and a large one whose fullest bins dwarf bins of a few elements (under a
    // pixel in proportion: drawn one pixel high, so that no bin with elements is lost).
    const QualityReport r = measureQuality(jitteredGrid(8, 0.35, 17), Convention::Verdict);
    expectPngOfReport(r);
    expectPngOfReport(measureQuality(jitteredGrid(27, 0.45, 99), Convention::Verdict));

    // Another extension is refused; a missing directory is a one-line InputError naming it.
    EXPECT_THROW(writeHistogramPicture(std::string(VDBMESH_BINARY_DIR) + "/q.gif", r), InputError);
    try {
        writeHistogramPng("/nonexistent-dir/q.png", r);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.file(), "/nonexistent-dir/q.png");
    }
}

} // namespace
