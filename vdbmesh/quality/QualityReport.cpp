/// @file QualityReport.cpp
/// @brief The quality report as a terminal table and as an SVG histogram picture (Quality.h).

#include "vdbmesh/quality/Quality.h"

#include "vdbmesh/core/Error.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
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

void writeHistogramSvg(const std::string& path, const QualityReport& report)
{
    // Layout: one panel per metric in a 2x2 grid, bars scaled to the fullest bin of the panel.
    constexpr int kPanelW = 360, kPanelH = 220, kMargin = 40, kTitle = 40;
    constexpr int kPlotW = kPanelW - 2 * kMargin, kPlotH = kPanelH - 2 * kMargin;
    const int width = 2 * kPanelW, height = kTitle + 2 * kPanelH;

    std::ostringstream svg;
    svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\">\n"
        << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        << "<text x=\"" << width / 2 << "\" y=\"26\" font-size=\"16\" text-anchor=\"middle\">"
        << xmlEscape("quality (" + report.elementType + ", " + std::to_string(report.elements) +
                     " elements, " + conventionLabel(report) + ")")
        << "</text>\n";

    for (int k = 0; k < kMetricCount; ++k) {
        const MetricStats& s = report.metrics[k];
        const int ox = (k % 2) * kPanelW + kMargin, oy = kTitle + (k / 2) * kPanelH + kMargin;
        size_t fullest = 0;
        for (size_t count : s.histogram) fullest = std::max(fullest, count);
        const double barW = s.histogram.empty() ? 0.0 : double(kPlotW) / double(s.histogram.size());

        svg << "<g class=\"panel\" data-metric=\"" << metricName(s.metric) << "\">\n"
            << "<text x=\"" << ox + kPlotW / 2 << "\" y=\"" << oy - 12
            << "\" font-size=\"13\" text-anchor=\"middle\">" << metricName(s.metric) << "</text>\n"
            << "<rect x=\"" << ox << "\" y=\"" << oy << "\" width=\"" << kPlotW << "\" height=\"" << kPlotH
            << "\" fill=\"none\" stroke=\"#888\"/>\n";
        for (size_t b = 0; b < s.histogram.size(); ++b) {
            const double h = fullest ? double(kPlotH) * double(s.histogram[b]) / double(fullest) : 0.0;
            svg << "<rect class=\"bin\" data-count=\"" << s.histogram[b] << "\" x=\"" << ox + barW * double(b)
                << "\" y=\"" << oy + kPlotH - h << "\" width=\"" << barW * 0.9 << "\" height=\"" << h
                << "\" fill=\"#3b6ea5\"/>\n";
        }
        svg << "<text x=\"" << ox << "\" y=\"" << oy + kPlotH + 16 << "\" font-size=\"11\">"
            << formatValue(s.histMin) << "</text>\n"
            << "<text x=\"" << ox + kPlotW << "\" y=\"" << oy + kPlotH + 16
            << "\" font-size=\"11\" text-anchor=\"end\">" << formatValue(s.histMax) << "</text>\n"
            << "<text x=\"" << ox - 4 << "\" y=\"" << oy + 10 << "\" font-size=\"11\" text-anchor=\"end\">"
            << fullest << "</text>\n";
        if (s.undefined > 0)
            svg << "<text x=\"" << ox + kPlotW << "\" y=\"" << oy + 14
                << "\" font-size=\"11\" text-anchor=\"end\">" << s.undefined << " undefined</text>\n";
        svg << "</g>\n";
    }
    svg << "</svg>\n";

    // Written under a temporary name, then renamed, so a failed run leaves no partial picture.
    const std::string temp = path + ".tmp" + std::to_string(::getpid());
    {
        std::ofstream file(temp, std::ios::binary | std::ios::trunc);
        if (!file) throw InputError(path, std::string("cannot write: ") + std::strerror(errno) +
                                              " (check that the directory exists and is writable)");
        const std::string text = svg.str();
        file.write(text.data(), std::streamsize(text.size()));
        file.close();
        if (!file) {
            std::remove(temp.c_str());
            throw InputError(path, "cannot write (disk full?)");
        }
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        std::remove(temp.c_str());
        throw InputError(path, std::string("cannot rename the finished file into place: ") + std::strerror(err));
    }
}

} // namespace vdbmesh
