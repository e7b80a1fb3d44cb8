/// @file Quality.h
/// @brief Element quality as METHOD.md section 5 defines it, per corner: Jacobian, scaled
/// Jacobian, condition number, Oddy; for quads (m=2, area signed by the surface normal) and
/// hexes (m=3). An element's value is its worst corner. The Verdict convention is also
/// offered, number for number what Verdict (the library inside VTK's vtkMeshQuality) reports.
///
/// At a corner x with neighbours x_1..x_m in right-handed order (hex: kHexCornerNeighbours in
/// vdbmesh/core/ElementGeometry.h; quad corner i: x_{i+1}, x_{i-1}), e_k = x_k - x, J = [e_1..e_m]:
/// - Jacobian det(J) (quad: the corner parallelogram's area signed by the normal);
/// - scaled Jacobian det(J) / (|e_1|...|e_m|), in [-1, 1];
/// - condition number (1/m) |J|_F |J^-1|_F, 1 for a right corner with equal edges;
/// - Oddy (|J^T J|_F^2 - (1/m) |J|_F^4) / det(J)^(4/m), 0 for a right corner with equal edges.
///
/// Condition number and Oddy are undefined where det(J) <= 0 (inverted or degenerate corner);
/// there they take the value kMetricUndefined (1e30, Verdict's VERDICT_DBL_MAX), which is also
/// the element's value. Statistics leave undefined values out of averages and histograms and
/// count them in MetricStats::undefined.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <array>
#include <string>
#include <vector>

namespace vdbmesh {

enum class Metric { Jacobian, ScaledJacobian, Condition, Oddy };
constexpr int kMetricCount = 4;
const char* metricName(Metric m); ///< "jacobian", "scaled_jacobian", "condition", "oddy"

/// Value of a metric where it is undefined (Verdict's VERDICT_DBL_MAX). Every metric value
/// is clamped to at most this, so `v >= kMetricUndefined` tests for it.
constexpr double kMetricUndefined = 1e30;
inline bool metricDefined(double v) { return v < kMetricUndefined && v > -kMetricUndefined; }

/// True for the metrics where larger is better (Jacobian, scaled Jacobian).
inline bool largerIsBetter(Metric m) { return m == Metric::Jacobian || m == Metric::ScaledJacobian; }

/// Values of the four metrics, indexed by Metric.
using MetricValues = std::array<double, kMetricCount>;

/// Corner metrics of a corner at @a x with edge vectors to its neighbours, in the
/// right-handed order (hex: 3 edges; quad: 2 edges plus the surface normal @a n).
/// @param e1,e2,e3  hex corner edges x_a - x, x_b - x, x_c - x (kHexCornerNeighbours order)
/// @param normal    quad: direction that signs the area (need not be unit length); a zero
///                  normal makes the corner degenerate (Jacobian 0)
MetricValues hexCornerMetrics(const Vec3& e1, const Vec3& e2, const Vec3& e3);
MetricValues quadCornerMetrics(const Vec3& e1, const Vec3& e2, const Vec3& normal);

/// How an element's value is formed from its corners.
enum class Convention {
    WorstCorner, ///< METHOD.md: worst of the element's corners (8 for hex, 4 for quad)
    Verdict      ///< Verdict: hex Jacobian/scaled Jacobian/Oddy also at the centre; quad as Verdict
};

/// Element metrics of one hex / quad (worse = smaller for Jacobian and scaled Jacobian,
/// larger for condition and Oddy). Inverted elements have a Jacobian <= 0.
///
/// WorstCorner: min Jacobian / scaled Jacobian, max condition / Oddy over the corners; a quad's
/// corners are signed by its own normal, the normalized cross product of its diagonals (the
/// normal Verdict uses), so a quad is "inverted" only if it is not convex in its own plane.
///
/// Verdict: the definitions of Verdict's hex_* / quad_* functions (the library in VTK 9.1):
/// - hex Jacobian: min over the 8 corners and the centre, whose edges are the centre principal
///   axes X_xi = (x1+x2+x5+x6 - x0-x3-x4-x7)/4 and likewise X_eta, X_zeta;
/// - hex scaled Jacobian: the same 9 points with normalized edges; an edge of squared length
///   <= 1e-30 makes it 1e30 (Verdict's value for that case);
/// - hex condition: max over the 8 corners; hex Oddy: max over corners and centre (>= 0);
/// - quad: corner areas signed by the centre normal; Jacobian / scaled Jacobian / condition
///   over the 4 corners, Oddy from the unsigned Gram determinant (so it stays finite for an
///   inverted quad); a quad collapsed to a triangle (x3 == x2) uses Verdict's triangle
///   Jacobian, scaled Jacobian and condition.
/// Where a corner's determinant is <= 1e-30 the condition (and hex Oddy) is kMetricUndefined.
/// (VTK 9.1's Verdict divides that 1e30 by 3 (hex) or 2 (quad) and reports 3.3e29 / 5e29; newer
/// Verdict reports 1e30. We report kMetricUndefined.)
MetricValues hexMetrics(const std::array<Vec3, 8>& x, Convention c = Convention::WorstCorner);
MetricValues quadMetrics(const std::array<Vec3, 4>& x, Convention c = Convention::WorstCorner);

/// Worst-corner metrics of a quad whose corners are signed by a given @a normal (e.g. the
/// outward normal of the surface it lies on), so a flipped quad shows up as inverted.
MetricValues quadMetrics(const std::array<Vec3, 4>& x, const Vec3& normal);

struct MetricStats {
    Metric metric;
    double best = 0, average = 0, worst = 0; ///< worst is kMetricUndefined if any is undefined
    size_t undefined = 0;              ///< elements where the metric is undefined (not averaged)
    double histMin = 0, histMax = 0;   ///< histogram range
    std::vector<size_t> histogram;     ///< equal bins over [histMin, histMax]; defined values
                                       ///< only, values outside the range in the end bins
};

/// Number of histogram bins in a QualityReport.
constexpr int kHistogramBins = 20;

struct QualityReport {
    std::string elementType;           ///< "hex" or "quad"
    Convention convention = Convention::WorstCorner;
    size_t vertices = 0, elements = 0, inverted = 0; ///< inverted: Jacobian <= 0
    /// Hexes not inverted at the convention's points whose Jacobian determinant is <= 0
    /// somewhere inside (a fold between the points, which solvers' quadrature points can land
    /// in), and those the whole-element bound left undecided (within rounding of 0): see
    /// JacobianBound.h. Always 0 for quads.
    size_t foldedInside = 0, undecidedInside = 0;
    /// The first of those (lowest index), and its centre; meaningless when there are none.
    size_t firstFolded = 0;
    Vec3 firstFoldedCentre{0.0};
    std::array<MetricStats, kMetricCount> metrics;
    double above02 = 0, above05 = 0, above08 = 0; ///< fraction with scaled Jacobian above
    /// The element of the smallest scaled Jacobian (an undefined one first; the lowest index
    /// among equals), as its index in the mesh's element list (the cell id of a written .vtu),
    /// and its centre (the mean of its vertices). Meaningless when there are no elements.
    size_t worstElement = 0;
    Vec3 worstCentre{0.0};
};

/// Per-element values (one array per metric, named by metricName) and a report.
/// Elements are measured in parallel (TBB); the report does not depend on the thread count.
/// Histogram ranges: scaled Jacobian [-1, 1], condition [1, max], Oddy [0, max], Jacobian
/// [min, max] (max / min over the defined values).
/// Throws InputError when an element refers to a vertex that does not exist.
/// @param arrays  if not null, the four per-element arrays are added (replaced by name) here
QualityReport measureQuality(const HexMesh& mesh, Convention c, std::vector<DataArray>* arrays = nullptr);
QualityReport measureQuality(const QuadMesh& mesh, Convention c, std::vector<DataArray>* arrays = nullptr);

/// The report as a table for the terminal, e.g.
/// @code
/// quality (hex, 1234 elements, 1500 vertices, Verdict convention: corners + centre)
/// metric            best        average     worst
/// jacobian          ...
/// inverted: 0   scaled Jacobian > 0.2: 100.0%  > 0.5: 98.1%  > 0.8: 60.2%
/// worst scaled Jacobian: hex 812 (0-based, the cell id of a written .vtu) at (0.91, -0.02, 0.33)
/// @endcode
std::string formatQualityTable(const QualityReport& report);

/// Writes the report's histograms as an SVG picture, one panel per metric. The file is written
/// to a temporary name next to @a path and renamed when complete.
/// Throws InputError(path, ...) when it cannot be written.
void writeHistogramSvg(const std::string& path, const QualityReport& report);

/// The same picture as a PNG (8-bit RGB, 1440 x 960 pixels, labels in a bitmap font), written
/// the same way.
void writeHistogramPng(const std::string& path, const QualityReport& report);

/// writeHistogramSvg or writeHistogramPng by @a path's extension (.svg, .png, any case); another
/// extension is an InputError.
void writeHistogramPicture(const std::string& path, const QualityReport& report);

} // namespace vdbmesh
