/// @file SmoothWithLayer.cpp
/// @brief smoothHexMeshWithLayer (Smooth.h): the buffer layer by choice, then the smoother;
/// Auto keeps the better of the meshes with and without the layer.

#include "vdbmesh/smooth/Smooth.h"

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
    if (choice == BufferChoice::Auto && !goodEnough(r.smooth, options)) {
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
