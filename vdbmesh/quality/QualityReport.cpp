/// @file QualityReport.cpp
/// @brief The quality report as a terminal table and as a histogram picture, SVG or PNG (Quality.h).

#include "vdbmesh/quality/Quality.h"

#include "vdbmesh/core/AtomicFile.h"
#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/FileNames.h"
#include "vdbmesh/quality/PngEncode.h"
#include "vdbmesh/quality/Raster.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace vdbmesh {

namespace {

std::string conventionLabel(const QualityReport& report)
{
    if (report.convention == Convention::WorstCorner) return "worst corner";
    return report.elementType == "hex" ? "Verdict convention: corners + centre"
                                       : "Verdict convention: corners, centre normal";
}

/// A value for the table: 4 significant digits, "undefined" for kMetricUndefined.
std::string formatValue(double v)
{
    if (!metricDefined(v)) return "undefined";
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.4g", v);
    return buffer;
}

std::string padRight(const std::string& s, size_t width)
{
    return s.size() >= width ? s + " " : s + std::string(width - s.size(), ' ');
}

std::string percent(double fraction)
{
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.1f%%", 100.0 * fraction);
    return buffer;
}

/// Escapes the characters XML gives a meaning to.
std::string xmlEscape(const std::string& s)
{
    std::string out;
    for (char ch : s) {
        switch (ch) {
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '&': out += "&amp;"; break;
        case '"': out += "&quot;"; break;
        default: out += ch;
        }
    }
    return out;
}

} // namespace

std::string formatQualityTable(const QualityReport& report)
{
    std::ostringstream out;
    out << "quality (" << report.elementType << ", " << report.elements << " elements, "
        << report.vertices << " vertices, " << conventionLabel(report) << ")\n";
    constexpr size_t kName = 18, kColumn = 12;
    out << padRight("metric", kName) << padRight("best", kColumn) << padRight("average", kColumn)
        << "worst\n";
    for (const MetricStats& s : report.metrics) {
        const bool any = s.undefined < report.elements;
        out << padRight(metricName(s.metric), kName)
            << padRight(any ? formatValue(s.best) : "-", kColumn)
            << padRight(any ? formatValue(s.average) : "-", kColumn)
            << (report.elements > 0 ? formatValue(s.worst) : "-") << "\n";
    }
    out << "inverted: " << report.inverted << "   scaled Jacobian > 0.2: " << percent(report.above02)
        << "  > 0.5: " << percent(report.above05) << "  > 0.8: " << percent(report.above08) << "\n";
    if (report.elementType == "hex")
        out << "folded inside (Jacobian <= 0 between the measured points, by its Bernstein bound): "
            << report.foldedInside
            << (report.undecidedInside ? "   undecided: " + std::to_string(report.undecidedInside) : "") << "\n";
    if (report.foldedInside + report.undecidedInside > 0) {
        const Vec3& c = report.firstFoldedCentre;
        out << "first folded: hex " << report.firstFolded << " at (" << formatValue(c.x()) << ", "
            << formatValue(c.y()) << ", " << formatValue(c.z()) << ")\n";
    }
    if (report.elements > 0) {
        const Vec3& c = report.worstCentre;
        out << "worst scaled Jacobian: " << report.elementType << " " << report.worstElement
            << " (0-based, the cell id of a written .vtu) at (" << formatValue(c.x()) << ", "
            << formatValue(c.y()) << ", " << formatValue(c.z()) << ")\n";
    }
    for (const MetricStats& s : report.metrics) {
        if (s.undefined == 0) continue;
        out << metricName(s.metric) << " undefined for " << s.undefined
            << " elements (inverted or degenerate corners), left out of the average\n";
    }
    return out.str();
}

namespace {

/// What the histogram layout draws, in the SVG picture's coordinates; the SVG and the PNG
/// writers each paint it their way.
class HistogramCanvas {
public:
    virtual ~HistogramCanvas() = default;
    /// Text with its baseline at @a y, of font size @a size (pixels), placed by @a anchor.
    virtual void text(int x, int y, const std::string& text, int size, picture::Anchor anchor) = 0;
    virtual void beginPanel(const MetricStats& stats) = 0;
    virtual void endPanel() = 0;
    /// The plot's outline.
    virtual void frame(int x, int y, int w, int h) = 0;
    /// One bin's bar, of @a count elements.
    virtual void bar(size_t count, double x, double y, double w, double h) = 0;
};

/// The paper's Fig. 16: one panel per metric in a 2x2 grid, each bin's bar scaled to the fullest
/// bin of its panel, the range below and the fullest count beside it.
constexpr int kPanelW = 360, kPanelH = 220, kMargin = 40, kTitle = 40;
constexpr int kPlotW = kPanelW - 2 * kMargin, kPlotH = kPanelH - 2 * kMargin;
constexpr int kPictureW = 2 * kPanelW, kPictureH = kTitle + 2 * kPanelH;

void drawHistograms(const QualityReport& report, HistogramCanvas& canvas)
{
    using picture::Anchor;
    canvas.text(kPictureW / 2, 26,
                "quality (" + report.elementType + ", " + std::to_string(report.elements) + " elements, " +
                    conventionLabel(report) + ")",
                16, Anchor::Middle);
    for (int k = 0; k < kMetricCount; ++k) {
        const MetricStats& s = report.metrics[k];
        const int ox = (k % 2) * kPanelW + kMargin, oy = kTitle + (k / 2) * kPanelH + kMargin;
        size_t fullest = 0;
        for (size_t count : s.histogram) fullest = std::max(fullest, count);
        const double barW = s.histogram.empty() ? 0.0 : double(kPlotW) / double(s.histogram.size());
        canvas.beginPanel(s);
        canvas.text(ox + kPlotW / 2, oy - 12, metricName(s.metric), 13, Anchor::Middle);
        canvas.frame(ox, oy, kPlotW, kPlotH);
        for (size_t b = 0; b < s.histogram.size(); ++b) {
            const double h = fullest ? double(kPlotH) * double(s.histogram[b]) / double(fullest) : 0.0;
            canvas.bar(s.histogram[b], ox + barW * double(b), oy + kPlotH - h, barW * 0.9, h);
        }
        canvas.text(ox, oy + kPlotH + 16, formatValue(s.histMin), 11, Anchor::Start);
        canvas.text(ox + kPlotW, oy + kPlotH + 16, formatValue(s.histMax), 11, Anchor::End);
        canvas.text(ox - 4, oy + 10, std::to_string(fullest), 11, Anchor::End);
        if (s.undefined > 0)
            canvas.text(ox + kPlotW, oy + 14, std::to_string(s.undefined) + " undefined", 11, Anchor::End);
        canvas.endPanel();
    }
}

class SvgCanvas : public HistogramCanvas {
public:
    std::ostringstream svg;

    SvgCanvas()
    {
        svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kPictureW << "\" height=\"" << kPictureH
            << "\" viewBox=\"0 0 " << kPictureW << " " << kPictureH << "\" font-family=\"sans-serif\">\n"
            << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    }
    void text(int x, int y, const std::string& text, int size, picture::Anchor anchor) override
    {
        svg << "<text x=\"" << x << "\" y=\"" << y << "\" font-size=\"" << size << "\"";
        if (anchor != picture::Anchor::Start)
            svg << " text-anchor=\"" << (anchor == picture::Anchor::Middle ? "middle" : "end") << "\"";
        svg << ">" << xmlEscape(text) << "</text>\n";
    }
    void beginPanel(const MetricStats& stats) override
    {
        svg << "<g class=\"panel\" data-metric=\"" << metricName(stats.metric) << "\">\n";
    }
    void endPanel() override { svg << "</g>\n"; }
    void frame(int x, int y, int w, int h) override
    {
        svg << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << w << "\" height=\"" << h
            << "\" fill=\"none\" stroke=\"#888\"/>\n";
    }
    void bar(size_t count, double x, double y, double w, double h) override
    {
        svg << "<rect class=\"bin\" data-count=\"" << count << "\" x=\"" << x << "\" y=\"" << y
            << "\" width=\"" << w << "\" height=\"" << h << "\" fill=\"#3b6ea5\"/>\n";
    }
};

/// The same picture at kPngScale pixels per SVG unit, the text in the bitmap font at the
/// whole-pixel scale nearest a tenth of its size (the monospaced glyphs, 6 font pixels a
/// letter, are wider than a sans-serif font's), smaller where it would leave the picture (a
/// long title, a count of millions left of its plot).
class RasterCanvas : public HistogramCanvas {
public:
    RasterCanvas() : raster(kPictureW * kPngScale, kPictureH * kPngScale, kWhite) {}
    picture::Raster raster;

    void text(int x, int y, const std::string& text, int size, picture::Anchor anchor) override
    {
        const int px = x * kPngScale;
        int scale = std::max(1, int(std::lround(double(size * kPngScale) / 10.0)));
        auto fits = [&](int s) {
            const int left = picture::Raster::textLeft(px, text, s, anchor);
            return left >= 0 && left + picture::Raster::textWidth(text, s) <= raster.width();
        };
        while (scale > 1 && !fits(scale)) --scale;
        raster.text(px, y * kPngScale, text, scale, anchor, kInk);
    }
    void beginPanel(const MetricStats&) override {}
    void endPanel() override {}
    void frame(int x, int y, int w, int h) override
    {
        raster.frame(x * kPngScale, y * kPngScale, (x + w) * kPngScale, (y + h) * kPngScale, kFrame);
    }
    void bar(size_t count, double x, double y, double w, double h) override
    {
        auto px = [](double v) { return int(std::lround(v * kPngScale)); };
        // A bin with elements shows, however few: at least one pixel high.
        const int bottom = px(y + h), top = count > 0 ? std::min(px(y), bottom - 1) : px(y);
        raster.fill(px(x), top, px(x + w), bottom, kBar);
    }

    static constexpr int kPngScale = 2;
    static constexpr picture::Colour kWhite{255, 255, 255}, kInk{0, 0, 0}, kFrame{0x88, 0x88, 0x88},
        kBar{0x3b, 0x6e, 0xa5};
};

void writeWhole(const std::string& path, const std::string& bytes)
{
    AtomicFile file(path);
    file.stream().write(bytes.data(), std::streamsize(bytes.size()));
    file.commit();
}

} // namespace

void writeHistogramSvg(const std::string& path, const QualityReport& report)
{
    SvgCanvas canvas;
    drawHistograms(report, canvas);
    canvas.svg << "</svg>\n";
    writeWhole(path, canvas.svg.str());
}

void writeHistogramPng(const std::string& path, const QualityReport& report)
{
    RasterCanvas canvas;
    drawHistograms(report, canvas);
    writeWhole(path, picture::encodePng(canvas.raster));
}

void writeHistogramPicture(const std::string& path, const QualityReport& report)
{
    const std::string extension = lowerExtension(path);
    if (extension == ".png") writeHistogramPng(path, report);
    else if (extension == ".svg") writeHistogramSvg(path, report);
    else throw InputError(path, "histograms are written as .svg or .png pictures");
}

} // namespace vdbmesh
