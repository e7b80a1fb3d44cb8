/// @file test_measure.cpp
/// @brief measureQuality: determinism across thread counts, statistics, fractions and
/// histograms on constructed meshes, per-element arrays, the table and the SVG picture.

#include "QualityTestUtil.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/quality/Quality.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <regex>
#include <sstream>

using namespace vdbmesh;
using namespace vdbmesh::testing;

namespace {

constexpr int J = int(Metric::Jacobian), SJ = int(Metric::ScaledJacobian), K = int(Metric::Condition),
              O = int(Metric::Oddy);

QualityReport measureWithThreads(const HexMesh& mesh, Convention c, int threads, std::vector<DataArray>* arrays)
{
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    return measureQuality(mesh, c, arrays);
}

void expectIdentical(const QualityReport& a, const QualityReport& b)
{
    EXPECT_EQ(a.elements, b.elements);
    EXPECT_EQ(a.inverted, b.inverted);
    EXPECT_EQ(a.above02, b.above02);
    EXPECT_EQ(a.above05, b.above05);
    EXPECT_EQ(a.above08, b.above08);
    EXPECT_EQ(a.worstElement, b.worstElement);
    for (int k = 0; k < kMetricCount; ++k) {
        // Bitwise equality: the reduction order must not depend on the thread count.
        EXPECT_EQ(a.metrics[k].best, b.metrics[k].best) << k;
        EXPECT_EQ(a.metrics[k].average, b.metrics[k].average) << k;
        EXPECT_EQ(a.metrics[k].worst, b.metrics[k].worst) << k;
        EXPECT_EQ(a.metrics[k].undefined, b.metrics[k].undefined) << k;
        EXPECT_EQ(a.metrics[k].histMax, b.metrics[k].histMax) << k;
        EXPECT_EQ(a.metrics[k].histogram, b.metrics[k].histogram) << k;
    }
}

size_t total(const std::vector<size_t>& histogram)
{
    return std::accumulate(histogram.begin(), histogram.end(), size_t(0));
}

} // namespace

TEST(MeasureQuality, SameResultWithOneAndTwoThreads)
{
    // 27^3 = 19683 hexes, several reduction grains; strong jitter so some elements invert.
    HexMesh mesh = jitteredGrid(27, 0.45, 99);
    for (Convention c : {Convention::WorstCorner, Convention::Verdict}) {
        std::vector<DataArray> one, two;
        const QualityReport r1 = measureWithThreads(mesh, c, 1, &one);
        const QualityReport r2 = measureWithThreads(mesh, c, 2, &two);
        expectIdentical(r1, r2);
        ASSERT_EQ(one.size(), two.size());
        for (size_t a = 0; a < one.size(); ++a) EXPECT_EQ(one[a].values, two[a].values);
        EXPECT_GT(r1.inverted, 0u) << "the jitter should invert some elements";
        EXPECT_LT(r1.inverted, r1.elements);
    }
}

TEST(MeasureQuality, NamesTheWorstElementAndWhereItIs)
{
    // Scaled Jacobians 0.55, 0.15, 0.85, 0.15: the first of the two worst is named; each hex is
    // moved to its own place, so its centre tells it from the others.
    std::vector<std::array<Vec3, 8>> hexes;
    int k = 0;
    for (double s : {0.55, 0.15, 0.85, 0.15}) {
        auto h = shearedHex(std::asin(s));
        for (Vec3& x : h) x += Vec3(10.0 * k, -3.0 * k, 0.5);
        hexes.push_back(h);
        ++k;
    }
    const HexMesh mesh = meshOfHexes(hexes);
    const QualityReport r = measureQuality(mesh, Convention::Verdict);
    EXPECT_EQ(r.worstElement, 1u);
    Vec3 centre(0.0);
    for (const Vec3& x : hexes[1]) centre += x / 8.0;
    EXPECT_LT((r.worstCentre - centre).length(), 1e-12);
    const std::string table = formatQualityTable(r);
    EXPECT_NE(table.find("worst scaled Jacobian: hex 1 "), std::string::npos) << table;

    // An inverted element is worse than any valid one.
    hexes.push_back(hexes[2]);
    std::swap(hexes.back()[0], hexes.back()[4]);
    std::swap(hexes.back()[1], hexes.back()[5]);
    std::swap(hexes.back()[2], hexes.back()[6]);
    std::swap(hexes.back()[3], hexes.back()[7]);
    EXPECT_EQ(measureQuality(meshOfHexes(hexes), Convention::Verdict).worstElement, 4u);
}

TEST(MeasureQuality, StatisticsOfConstructedMesh)
{
    // Sheared hexes with scaled Jacobian 0.15, 0.25, 0.55, 0.85 and 1, and one mirrored hex
    // (scaled Jacobian -1, inverted).
    std::vector<std::array<Vec3, 8>> hexes;
    for (double s : {0.15, 0.25, 0.55, 0.85, 1.0}) hexes.push_back(shearedHex(std::asin(s)));
    const auto c = boxHex();
    hexes.push_back({{c[4], c[5], c[6], c[7], c[0], c[1], c[2], c[3]}});
    const HexMesh mesh = meshOfHexes(hexes);

    std::vector<DataArray> arrays;
    const QualityReport r = measureQuality(mesh, Convention::WorstCorner, &arrays);
    EXPECT_EQ(r.elementType, "hex");
    EXPECT_EQ(r.elements, 6u);
    EXPECT_EQ(r.vertices, 48u);
    EXPECT_EQ(r.inverted, 1u);
    EXPECT_DOUBLE_EQ(r.above02, 4.0 / 6.0);
    EXPECT_DOUBLE_EQ(r.above05, 3.0 / 6.0);
    EXPECT_DOUBLE_EQ(r.above08, 2.0 / 6.0);

    const MetricStats& sj = r.metrics[SJ];
    EXPECT_EQ(sj.metric, Metric::ScaledJacobian);
    EXPECT_NEAR(sj.best, 1.0, 1e-12);
    EXPECT_NEAR(sj.worst, -1.0, 1e-12);
    EXPECT_NEAR(sj.average, (0.15 + 0.25 + 0.55 + 0.85 + 1.0 - 1.0) / 6.0, 1e-12);
    EXPECT_EQ(sj.histMin, -1.0);
    EXPECT_EQ(sj.histMax, 1.0);
    ASSERT_EQ(sj.histogram.size(), size_t(kHistogramBins));
    EXPECT_EQ(total(sj.histogram), 6u);
    // Bins of width 0.1 from -1: -1 -> 0, 0.15 -> 11, 0.25 -> 12, 0.55 -> 15, 0.85 -> 18, 1 -> 19.
    for (int b : {0, 11, 12, 15, 18, 19}) EXPECT_EQ(sj.histogram[b], 1u) << b;

    // Condition and Oddy are undefined for the mirrored hex: counted, not averaged.
    for (int k : {K, O}) {
        const MetricStats& s = r.metrics[k];
        EXPECT_EQ(s.undefined, 1u);
        EXPECT_EQ(s.worst, kMetricUndefined);
        EXPECT_EQ(total(s.histogram) + s.undefined, r.elements);
    }
    const MetricStats& kappa = r.metrics[K];
    EXPECT_NEAR(kappa.best, 1.0, 1e-12);
    EXPECT_EQ(kappa.histMin, 1.0);
    EXPECT_DOUBLE_EQ(kappa.histMax, hexMetrics(hexes[0])[K]); // the most sheared one
    double sum = 0;
    for (int e = 0; e < 5; ++e) sum += hexMetrics(hexes[e])[K];
    EXPECT_NEAR(kappa.average, sum / 5.0, 1e-12);

    // Arrays: one per metric, named, one value per element, equal to hexMetrics.
    ASSERT_EQ(arrays.size(), size_t(kMetricCount));
    for (int k = 0; k < kMetricCount; ++k) {
        const DataArray* a = findArray(arrays, metricName(Metric(k)));
        ASSERT_NE(a, nullptr) << metricName(Metric(k));
        EXPECT_EQ(a->components, 1);
        ASSERT_EQ(a->size(), r.elements);
        for (size_t e = 0; e < r.elements; ++e) EXPECT_EQ(a->values[e], hexMetrics(hexes[e])[k]);
    }
    // Measuring again replaces the arrays instead of adding more.
    measureQuality(mesh, Convention::Verdict, &arrays);
    EXPECT_EQ(arrays.size(), size_t(kMetricCount));
}

TEST(MeasureQuality, HistogramsAddUpOnARealisticMesh)
{
    const HexMesh mesh = jitteredGrid(12, 0.3, 5);
    const QualityReport r = measureQuality(mesh, Convention::Verdict);
    EXPECT_EQ(r.elements, 12u * 12u * 12u);
    for (const MetricStats& s : r.metrics) {
        EXPECT_EQ(s.histogram.size(), size_t(kHistogramBins));
        EXPECT_EQ(total(s.histogram) + s.undefined, r.elements) << metricName(s.metric);
        EXPECT_LT(s.histMin, s.histMax);
        if (s.undefined == 0) {
            if (largerIsBetter(s.metric)) {
                EXPECT_LE(s.worst, s.average);
            } else {
                EXPECT_GE(s.worst, s.average);
            }
        }
    }
    EXPECT_GE(r.above02, r.above05);
    EXPECT_GE(r.above05, r.above08);
}

TEST(MeasureQuality, QuadMesh)
{
    QuadMesh mesh;
    mesh.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(2, 1.5, 0)};
    mesh.quads = {{0, 1, 4, 3}, {1, 2, 5, 4}};
    std::vector<DataArray> arrays;
    const QualityReport r = measureQuality(mesh, Convention::WorstCorner, &arrays);
    EXPECT_EQ(r.elementType, "quad");
    EXPECT_EQ(r.elements, 2u);
    EXPECT_EQ(r.inverted, 0u);
    EXPECT_DOUBLE_EQ(r.metrics[SJ].best, 1.0);
    const std::array<Vec3, 4> second{{mesh.points[1], mesh.points[2], mesh.points[5], mesh.points[4]}};
    EXPECT_DOUBLE_EQ(r.metrics[SJ].worst, quadMetrics(second)[SJ]);
    EXPECT_DOUBLE_EQ(findArray(arrays, "condition")->values[1], quadMetrics(second)[K]);
}

TEST(MeasureQuality, EmptyMeshAndBadIndices)
{
    const QualityReport empty = measureQuality(HexMesh{}, Convention::WorstCorner);
    EXPECT_EQ(empty.elements, 0u);
    for (const MetricStats& s : empty.metrics) EXPECT_EQ(total(s.histogram), 0u);
    EXPECT_NE(formatQualityTable(empty).find("0 elements"), std::string::npos);

    HexMesh bad = meshOfHexes(std::vector<std::array<Vec3, 8>>{boxHex()});
    bad.hexes[0][3] = 42;
    try {
        measureQuality(bad, Convention::WorstCorner);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("vertex 42"), std::string::npos) << e.what();
    }
}

TEST(MeasureQuality, TableShowsConventionAndNumbers)
{
    std::vector<std::array<Vec3, 8>> hexes{boxHex(), shearedHex(std::asin(0.5))};
    const HexMesh mesh = meshOfHexes(hexes);
    const std::string worst = formatQualityTable(measureQuality(mesh, Convention::WorstCorner));
    const std::string verdict = formatQualityTable(measureQuality(mesh, Convention::Verdict));
    EXPECT_NE(worst.find("quality (hex, 2 elements, 16 vertices, worst corner)"), std::string::npos) << worst;
    EXPECT_NE(verdict.find("Verdict convention: corners + centre"), std::string::npos) << verdict;
    EXPECT_NE(worst.find("inverted: 0"), std::string::npos) << worst;
    EXPECT_NE(worst.find("> 0.2: 100.0%"), std::string::npos) << worst;
    EXPECT_NE(worst.find("> 0.8: 50.0%"), std::string::npos) << worst;

    // One row per metric, columns aligned: best / average / worst of the scaled Jacobian.
    std::istringstream lines(worst);
    std::string line;
    int rows = 0;
    while (std::getline(lines, line)) {
        std::istringstream words(line);
        std::string name;
        words >> name;
        for (int k = 0; k < kMetricCount; ++k) {
            if (name != metricName(Metric(k))) continue;
            ++rows;
            EXPECT_EQ(line.find_first_not_of(' ', 18), 18u) << "best column at 18: " << line;
            double best, average, worstValue;
            ASSERT_TRUE(bool(words >> best >> average >> worstValue)) << line;
            if (k == SJ) {
                EXPECT_DOUBLE_EQ(best, 1.0);
                EXPECT_DOUBLE_EQ(average, 0.75);
                EXPECT_DOUBLE_EQ(worstValue, 0.5);
            }
        }
    }
    EXPECT_EQ(rows, kMetricCount);

    // Undefined values are shown as such and explained.
    std::vector<std::array<Vec3, 8>> withInverted{boxHex(), {{hexes[0][4], hexes[0][5], hexes[0][6], hexes[0][7],
                                                              hexes[0][0], hexes[0][1], hexes[0][2], hexes[0][3]}}};
    const std::string inv = formatQualityTable(measureQuality(meshOfHexes(withInverted), Convention::WorstCorner));
    EXPECT_NE(inv.find("inverted: 1"), std::string::npos) << inv;
    EXPECT_NE(inv.find("undefined"), std::string::npos) << inv;
    EXPECT_NE(inv.find("condition undefined for 1 elements"), std::string::npos) << inv;
}

TEST(MeasureQuality, HistogramSvgRoundTrips)
{
    const HexMesh mesh = jitteredGrid(8, 0.35, 17);
    const QualityReport r = measureQuality(mesh, Convention::WorstCorner);
    const std::string path = std::string(VDBMESH_BINARY_DIR) + "/quality_hist_" + std::to_string(::getpid()) + ".svg";
    writeHistogramSvg(path, r);

    std::ifstream file(path);
    ASSERT_TRUE(file.good()) << path;
    std::stringstream buffer;
    buffer << file.rdbuf();
    const std::string svg = buffer.str();
    std::remove(path.c_str());
    EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
    // No temporary left behind (AtomicFile writes ".NAME.tmp.XXXXXX" beside the file).
    const std::filesystem::path written(path);
    const std::string temporary = "." + written.filename().string() + ".tmp.";
    for (const auto& entry : std::filesystem::directory_iterator(written.parent_path()))
        EXPECT_NE(entry.path().filename().string().rfind(temporary, 0), 0u) << "temporary left behind: " << entry.path();

    // Parse back the panels and their bin counts: they must be the report's histograms.
    const std::regex panel("<g class=\"panel\" data-metric=\"([a-z_]+)\">([\\s\\S]*?)</g>");
    const std::regex bin("class=\"bin\" data-count=\"([0-9]+)\"");
    int panels = 0;
    for (std::sregex_iterator p(svg.begin(), svg.end(), panel), end; p != end; ++p) {
        const std::string name = (*p)[1];
        const std::string body = (*p)[2];
        const MetricStats* stats = nullptr;
        for (const auto& s : r.metrics)
            if (name == metricName(s.metric)) stats = &s;
        ASSERT_NE(stats, nullptr) << name;
        std::vector<size_t> counts;
        for (std::sregex_iterator b(body.begin(), body.end(), bin); b != end; ++b)
            counts.push_back(std::stoul((*b)[1]));
        EXPECT_EQ(counts, stats->histogram) << name;
        ++panels;
    }
    EXPECT_EQ(panels, kMetricCount);

    // A directory that does not exist is a one-line InputError naming the path.
    try {
        writeHistogramSvg("/nonexistent-dir/q.svg", r);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.file(), "/nonexistent-dir/q.svg");
    }
}
