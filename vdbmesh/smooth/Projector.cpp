/// @file Projector.cpp
/// @brief isosurfaceProjector (Smooth.h): closest-point steps on the domain's bounding surfaces.

#include "vdbmesh/smooth/Smooth.h"

#include "vdbmesh/contour/Domain.h"

#include <tbb/enumerable_thread_specific.h>

#include <cmath>
#include <memory>

namespace vdbmesh {

namespace {

/// What the projector closure owns: the grid (so the domain's raw pointer stays valid), the
/// domain, and one sampler per thread (a sampler holds a grid accessor, which is not shareable).
struct ProjectorState {
    openvdb::FloatGrid::ConstPtr grid;
    contour::Domain domain;
    tbb::enumerable_thread_specific<std::unique_ptr<contour::DomainSampler>> samplers;
    double tolerance = 0; ///< world units: 1e-4 of a voxel

    contour::DomainSampler& sampler()
    {
        auto& s = samplers.local();
        if (!s) s = std::make_unique<contour::DomainSampler>(domain);
        return *s;
    }
};

} // namespace

SurfaceProjector isosurfaceProjector(const Volume& volume, const ContourOptions& options)
{
    auto state = std::make_shared<ProjectorState>();
    state->grid = volume.grid;
    state->domain = contour::makeDomain(volume, options, /*hexMesh=*/true);
    state->tolerance = 1e-4 * std::cbrt(std::abs(state->domain.jacobian.det()));
    return [state](const Vec3& point, int tag) -> Vec3 {
        if (tag < 0 || tag >= int(state->domain.terms.size())) return point;
        contour::DomainSampler& sampler = state->sampler();
        const contour::Domain& domain = state->domain;
        Vec3 x = point;
        double g = sampler.value(tag, domain.worldToIndex(x));
        // Newton steps on g along its gradient; a step that makes |g| larger (far from the
        // narrow band, where the interpolant is flat) is halved instead of taken.
        for (int step = 0; step < 10 && std::abs(g) > state->tolerance; ++step) {
            const Vec3 grad = sampler.worldGradient(tag, domain.worldToIndex(x));
            const double g2 = grad.lengthSqr();
            if (!(g2 > 1e-24)) break;
            Vec3 delta = grad * (g / g2);
            bool improved = false;
            for (int half = 0; half < 6; ++half) {
                const Vec3 y = x - delta;
                const double gy = sampler.value(tag, domain.worldToIndex(y));
                if (std::isfinite(gy) && std::abs(gy) < std::abs(g)) {
                    x = y;
                    g = gy;
                    improved = true;
                    break;
                }
                delta *= 0.5;
            }
            if (!improved) break;
        }
        return x;
    };
}

} // namespace vdbmesh
