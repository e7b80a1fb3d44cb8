/// @file SmoothWithLayer.cpp
/// @brief smoothHexMeshWithLayer (Smooth.h): the buffer layer by choice, then the smoother;
/// Auto keeps the better of the meshes with and without the layer.

#include "vdbmesh/smooth/Smooth.h"

#include "vdbmesh/quality/Quality.h"

#include <sstream>
#include <tuple>
#include <utility>

namespace vdbmesh {

namespace {

/// Valid everywhere first, then the worst scaled Jacobian.
bool better(const SmoothReport& a, const SmoothReport& b)
{
    return std::make_tuple(-double(a.invertedAfter), -double(a.foldedAfter), a.minScaledJacobianAfter) >
           std::make_tuple(-double(b.invertedAfter), -double(b.foldedAfter), b.minScaledJacobianAfter);
}

bool goodEnough(const SmoothReport& r, const SmoothOptions& options)
{
    return r.invertedAfter == 0 && r.foldedAfter == 0 && r.minScaledJacobianAfter >= options.targetScaledJacobian;
}

/// A valid layered mesh under the scaled Jacobian target by less than this is compared with the
/// input smoothed without the layer only where that input, as it came, already scores as well
/// (a grid-aligned box, whose corner hexes the layer bends). Elsewhere the unlayered mesh has
/// hexes with two faces on the curved boundary, the cause the layer removes, and smoothing it
/// too costs more than the layered mesh did, for nothing: a variant of the shape passes left
/// the million-hex ROI sphere's layered mesh at 0.5999 (in 26 s), and smoothing it without
/// the layer then took 155 s more and ended lower (the layer kept).
constexpr double kNearTarget = 0.05;

/// Whether Auto smooths the input without the layer too (@a layered is not good enough); if
/// not, says why in @a note.
bool worthComparing(const HexMesh& input, const SmoothReport& layered, const SmoothOptions& options,
                    std::string& note)
{
    if (layered.invertedAfter || layered.foldedAfter) return true;
    if (layered.minScaledJacobianAfter < options.targetScaledJacobian - kNearTarget) return true;
    const QualityReport q = measureQuality(input, Convention::Verdict);
    const double inputWorst = q.metrics[int(Metric::ScaledJacobian)].worst;
    if (q.inverted == 0 && inputWorst >= layered.minScaledJacobianAfter) return true;
    std::ostringstream os;
    os << "buffer=auto: with the layer, worst scaled Jacobian " << layered.minScaledJacobianAfter
       << ", within " << kNearTarget << " of the target " << options.targetScaledJacobian
       << "; the input without the layer starts at " << inputWorst << ": not smoothed without the layer";
    note = os.str();
    return false;
}

} // namespace

void smoothHexMeshWithLayer(HexMesh& mesh, const SurfaceProjector& project, BufferChoice choice,
                            const SmoothOptions& options, LayeredSmoothReport* report)
{
    LayeredSmoothReport local;
    LayeredSmoothReport& r = report ? *report : local;
    r = LayeredSmoothReport{};
    if (choice == BufferChoice::Off) {
        smoothHexMesh(mesh, project, options, &r.smooth);
        return;
    }
    // Auto may need the input again; On replaces it at once.
    HexMesh input;
    if (choice == BufferChoice::Auto) input = mesh;
    StageTimes times;
    StageClock clock(&times);
    mesh = insertBufferLayer(mesh, BufferLayerOptions{}, &r.layer);
    clock.mark("buffer layer");
    smoothHexMesh(mesh, project, options, &r.smooth);
    r.layered = true;
    if (choice == BufferChoice::Auto && !goodEnough(r.smooth, options) &&
        worthComparing(input, r.smooth, options, r.decision)) {
        smoothHexMesh(input, project, options, &r.other); // the input as it came, without the layer
        r.comparedBoth = true;
        if (better(r.other, r.smooth)) {
            std::swap(r.other, r.smooth);
            mesh = std::move(input);
            r.layered = false;
        }
        times.add(r.layered ? "smoothing without the layer (not kept)" : "smoothing with the layer (not kept)",
                  r.other.times.total());
    }
    for (const auto& stage : r.smooth.times.stages) times.add(stage.first, stage.second);
    r.smooth.times = std::move(times);
}

} // namespace vdbmesh
