/// @file MeasureQuality.cpp
/// @brief measureQuality (Quality.h): per-element metrics in parallel, then statistics and
/// histograms by a deterministic reduction, so the report is bit-identical for any thread count.

#include "vdbmesh/quality/Quality.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/quality/JacobianBound.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vdbmesh {

namespace {

/// Grain of the reductions. With parallel_deterministic_reduce the range is split the same
/// way whatever the number of threads, so sums are added in the same order.
constexpr size_t kGrain = 4096;

/// Pass 1: the metrics of every element, each written to its own slot; for a hex not
/// inverted at the metric's points, whether it is anywhere inside (inside[e] = 1 + the
/// HexValidity), else inside[e] = 0.
template <typename MeshT>
struct MeasureElements {
    const MeshT* mesh;
    Convention convention;
    MetricValues* out;
    char* inside;

    void operator()(const tbb::blocked_range<size_t>& range) const;
};

template <>
void MeasureElements<HexMesh>::operator()(const tbb::blocked_range<size_t>& range) const
{
    std::array<Vec3, 8> x;
    for (size_t e = range.begin(); e != range.end(); ++e) {
        for (int k = 0; k < 8; ++k) x[k] = mesh->points[mesh->hexes[e][k]];
        out[e] = hexMetrics(x, convention);
        inside[e] = out[e][int(Metric::Jacobian)] > 0 ? char(1 + int(hexJacobianBound(x).validity)) : 0;
    }
}

template <>
void MeasureElements<QuadMesh>::operator()(const tbb::blocked_range<size_t>& range) const
{
    std::array<Vec3, 4> x;
    for (size_t e = range.begin(); e != range.end(); ++e) {
        for (int k = 0; k < 4; ++k) x[k] = mesh->points[mesh->quads[e][k]];
        out[e] = quadMetrics(x, convention);
        inside[e] = 0;
    }
}

/// Pass 2: per metric the min, max and sum of the defined values and the undefined count;
/// the inverted count and the scaled Jacobian thresholds.
struct SumStats {
    const MetricValues* values;
    std::array<double, kMetricCount> lo, hi, sum;
    std::array<size_t, kMetricCount> defined{};
    size_t inverted = 0, above02 = 0, above05 = 0, above08 = 0;

    explicit SumStats(const MetricValues* v) : values(v) { reset(); }
    SumStats(const SumStats& other, tbb::split) : values(other.values) { reset(); }

    void reset()
    {
        lo.fill(std::numeric_limits<double>::infinity());
        hi.fill(-std::numeric_limits<double>::infinity());
        sum.fill(0.0);
    }

    void operator()(const tbb::blocked_range<size_t>& range)
    {
        for (size_t e = range.begin(); e != range.end(); ++e) {
            const MetricValues& m = values[e];
            for (int k = 0; k < kMetricCount; ++k) {
                if (!metricDefined(m[k])) continue;
                lo[k] = std::min(lo[k], m[k]);
                hi[k] = std::max(hi[k], m[k]);
                sum[k] += m[k];
                ++defined[k];
            }
            const double sj = m[int(Metric::ScaledJacobian)];
            const bool sjDefined = metricDefined(sj);
            if (m[int(Metric::Jacobian)] <= 0.0) ++inverted;
            if (sjDefined && sj > 0.2) ++above02;
            if (sjDefined && sj > 0.5) ++above05;
            if (sjDefined && sj > 0.8) ++above08;
        }
    }

    void join(const SumStats& rhs)
    {
        for (int k = 0; k < kMetricCount; ++k) {
            lo[k] = std::min(lo[k], rhs.lo[k]);
            hi[k] = std::max(hi[k], rhs.hi[k]);
            sum[k] += rhs.sum[k]; // left + right, in range order
            defined[k] += rhs.defined[k];
        }
        inverted += rhs.inverted;
        above02 += rhs.above02;
        above05 += rhs.above05;
        above08 += rhs.above08;
    }
};

/// Pass 3: histogram counts of the defined values (integers, so any order gives the same).
struct CountBins {
    const MetricValues* values;
    std::array<double, kMetricCount> lo, width;
    std::array<std::array<size_t, kHistogramBins>, kMetricCount> bins{};

    CountBins(const MetricValues* v, const std::array<double, kMetricCount>& l,
              const std::array<double, kMetricCount>& w) : values(v), lo(l), width(w) {}
    CountBins(const CountBins& other, tbb::split) : values(other.values), lo(other.lo), width(other.width) {}

    void operator()(const tbb::blocked_range<size_t>& range)
    {
        for (size_t e = range.begin(); e != range.end(); ++e) {
            for (int k = 0; k < kMetricCount; ++k) {
                const double v = values[e][k];
                if (!metricDefined(v)) continue;
                const double t = std::floor((v - lo[k]) / width[k]);
                const int bin = t < 0 ? 0 : t >= kHistogramBins ? kHistogramBins - 1 : int(t);
                ++bins[k][bin];
            }
        }
    }

    void join(const CountBins& rhs)
    {
        for (int k = 0; k < kMetricCount; ++k)
            for (int b = 0; b < kHistogramBins; ++b) bins[k][b] += rhs.bins[k][b];
    }
};

/// Histogram range of a metric from the extremes of its defined values.
void histogramRange(Metric metric, double lo, double hi, bool any, double& histMin, double& histMax)
{
    switch (metric) {
    case Metric::ScaledJacobian: histMin = -1.0; histMax = 1.0; return;
    case Metric::Condition: histMin = 1.0; histMax = any ? hi : 2.0; break;
    case Metric::Oddy: histMin = 0.0; histMax = any ? hi : 1.0; break;
    case Metric::Jacobian: histMin = any ? lo : 0.0; histMax = any ? hi : 1.0; break;
    }
    // A range of zero width (all elements alike, e.g. a cube grid) still needs bins.
    if (!(histMax > histMin)) histMax = histMin + std::max(1.0, std::abs(histMin)) * 1e-6;
}

template <typename MeshT, size_t N>
void checkIndices(const MeshT& mesh, const std::vector<std::array<Index, N>>& cells, const char* kind)
{
    const size_t n = mesh.points.size();
    for (size_t e = 0; e < cells.size(); ++e) {
        for (Index v : cells[e]) {
            if (v >= n) {
                throw InputError("", std::string(kind) + " " + std::to_string(e) + " uses vertex " +
                    std::to_string(v) + " but the mesh has " + std::to_string(n) +
                    " vertices (the mesh is inconsistent; rebuild it)");
            }
        }
    }
}

/// The mean of an element's vertices.
template <size_t N>
Vec3 elementCentre(const std::vector<Vec3>& points, const std::array<Index, N>& cell)
{
    Vec3 c(0.0);
    for (Index v : cell) c += points[v];
    return c / double(N);
}

template <typename MeshT, size_t N>
QualityReport measure(const MeshT& mesh, const std::vector<std::array<Index, N>>& cells, const char* type,
                      Convention c, std::vector<DataArray>* arrays)
{
    const size_t elements = cells.size();
    std::vector<MetricValues> values(elements);
    std::vector<char> inside(elements);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, elements, 1024),
                      MeasureElements<MeshT>{&mesh, c, values.data(), inside.data()});

    SumStats sums(values.data());
    tbb::parallel_deterministic_reduce(tbb::blocked_range<size_t>(0, elements, kGrain), sums);

    QualityReport report;
    report.elementType = type;
    report.convention = c;
    report.vertices = mesh.points.size();
    report.elements = elements;
    report.inverted = sums.inverted;
    report.foldedInside = size_t(std::count(inside.begin(), inside.end(), char(1 + int(HexValidity::Negative))));
    report.undecidedInside = size_t(std::count(inside.begin(), inside.end(), char(1 + int(HexValidity::Undecided))));
    const auto folded = std::find_if(inside.begin(), inside.end(), [](char c) { return c > 1; });
    if (folded != inside.end()) {
        report.firstFolded = size_t(folded - inside.begin());
        report.firstFoldedCentre = elementCentre(mesh.points, cells[report.firstFolded]);
    }
    if (elements > 0) {
        report.above02 = double(sums.above02) / double(elements);
        report.above05 = double(sums.above05) / double(elements);
        report.above08 = double(sums.above08) / double(elements);
    }

    std::array<double, kMetricCount> histLo, histWidth;
    for (int k = 0; k < kMetricCount; ++k) {
        const Metric metric = Metric(k);
        MetricStats& s = report.metrics[k];
        s.metric = metric;
        s.undefined = elements - sums.defined[k];
        const bool any = sums.defined[k] > 0;
        if (any) {
            s.average = sums.sum[k] / double(sums.defined[k]);
            s.best = largerIsBetter(metric) ? sums.hi[k] : sums.lo[k];
            s.worst = largerIsBetter(metric) ? sums.lo[k] : sums.hi[k];
        }
        // An undefined value is the worst there is (an inverted or degenerate element).
        if (s.undefined > 0) s.worst = largerIsBetter(metric) ? -kMetricUndefined : kMetricUndefined;
        if (!any && s.undefined > 0) s.best = s.worst;
        histogramRange(metric, sums.lo[k], sums.hi[k], any, s.histMin, s.histMax);
        histLo[k] = s.histMin;
        histWidth[k] = (s.histMax - s.histMin) / kHistogramBins;
    }

    // Serial, so the first of equal minima is the one named whatever the thread count.
    const int sj = int(Metric::ScaledJacobian);
    double worst = std::numeric_limits<double>::infinity();
    for (size_t e = 0; e < elements; ++e) {
        const double v = metricDefined(values[e][sj]) ? values[e][sj] : -std::numeric_limits<double>::infinity();
        if (v < worst) {
            worst = v;
            report.worstElement = e;
        }
    }
    if (elements > 0) report.worstCentre = elementCentre(mesh.points, cells[report.worstElement]);

    CountBins counts(values.data(), histLo, histWidth);
    tbb::parallel_reduce(tbb::blocked_range<size_t>(0, elements, kGrain), counts);
    for (int k = 0; k < kMetricCount; ++k)
        report.metrics[k].histogram.assign(counts.bins[k].begin(), counts.bins[k].end());

    if (arrays) {
        for (int k = 0; k < kMetricCount; ++k) {
            DataArray array;
            array.name = metricName(Metric(k));
            array.components = 1;
            array.values.resize(elements);
            for (size_t e = 0; e < elements; ++e) array.values[e] = values[e][k];
            setArray(*arrays, std::move(array));
        }
    }
    return report;
}

} // namespace

QualityReport measureQuality(const HexMesh& mesh, Convention c, std::vector<DataArray>* arrays)
{
    checkIndices(mesh, mesh.hexes, "hex");
    return measure(mesh, mesh.hexes, "hex", c, arrays);
}

QualityReport measureQuality(const QuadMesh& mesh, Convention c, std::vector<DataArray>* arrays)
{
    checkIndices(mesh, mesh.quads, "quad");
    return measure(mesh, mesh.quads, "quad", c, arrays);
}

} // namespace vdbmesh
