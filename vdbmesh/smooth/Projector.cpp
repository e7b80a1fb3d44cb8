/// @file Projector.cpp
/// @brief isosurfaceProjector (Smooth.h): closest-point steps on the domain's bounding surfaces.

#include "vdbmesh/smooth/Smooth.h"

#include "vdbmesh/contour/Domain.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace vdbmesh {

namespace {

/// Band searches (searchTowardBand) per projection at most.
constexpr int kBandSearches = 3;
/// A Newton step moves at most kMaxStepVoxels, a projection takes kNewtonSteps at most (a reach
/// of 15 voxels; it was 10 uncapped steps).
/// Where a scan's gradient is weak, the full step g / |grad g| jumped to another sheet of the
/// isosurface, up to 86 voxels away on the MRI head (which |g| alone does not tell from the
/// near one). Walking there by half voxels finds the sheet the vertex is on. Adaptive MRI
/// hexes: mean boundary distance 0.67 -> 0.30 voxel, worst scaled Jacobian 0.221 -> 0.355
/// (a step cap of 1 / 0.25 voxel: 0.333 / 0.183, distance 0.34 / 0.28).
constexpr double kMaxStepVoxels = 0.5;
constexpr int kNewtonSteps = 30;
/// isosurfaceDistance: a projection shorter than this many voxels is taken as the distance;
/// beyond it, the voxel edges up to kCrossingSearchVoxels around the point are searched too.
constexpr double kExactBelow = 0.1;
constexpr int kCrossingSearchVoxels = 6;

/// What the projector closure owns: the grid (so the domain's raw pointer stays valid), the
/// domain, and per thread a sampler and an accessor (neither is shareable).
struct ProjectorState {
    openvdb::FloatGrid::ConstPtr grid;
    contour::Domain domain;
    tbb::enumerable_thread_specific<std::unique_ptr<contour::DomainSampler>> samplers;
    tbb::enumerable_thread_specific<std::unique_ptr<openvdb::FloatGrid::ConstAccessor>> accessors;
    double voxel = 0;      ///< world units: the edge of a cube of one voxel's volume
    double tolerance = 0;  ///< world units: 1e-4 of a voxel
    bool levelSet = false; ///< a narrow-band level set (a scan's inactive voxels are data, not "far")

    contour::DomainSampler& sampler()
    {
        auto& s = samplers.local();
        if (!s) s = std::make_unique<contour::DomainSampler>(domain);
        return *s;
    }

    /// Whether the trilinear stencil at @a index touches an inactive voxel of surface @a tag's
    /// level set: beyond its narrow band (or at its edge), where the interpolant is flat or
    /// bent toward the background value. Never for an analytic surface or a scan.
    bool beyondBand(int tag, const Vec3& index)
    {
        if (!levelSet || domain.terms[tag].kind != contour::Term::Kind::Grid) return false;
        auto& a = accessors.local();
        if (!a) a = std::make_unique<openvdb::FloatGrid::ConstAccessor>(grid->getConstAccessor());
        const openvdb::Coord c = openvdb::Coord::floor(index);
        for (int i = 0; i < 8; ++i)
            if (!a->isValueOn(c.offsetBy(i & 1, (i >> 1) & 1, (i >> 2) & 1))) return true;
        return false;
    }
};

/// Beyond a level set's narrow band its interpolant is flat (the background value): no
/// gradient points to the surface. From such a point @a x (value @a g), samples in the 26
/// directions of a cube's neighbours at 1 to kBandSearchVoxels voxels (the nearest radius
/// first) find where the band begins, the sample of the smallest |value| at the first radius
/// that lowers it. That sample may lie off to the side (the directions are 27 degrees apart
/// at most), so @a x moves along the band's gradient there instead, by as much as the sample
/// lies along it, when that lowers |value| too; else to the sample. Returns whether it moved.
bool searchTowardBand(const contour::DomainSampler& sampler, const contour::Domain& domain, int tag, Vec3& x,
                      double& g)
{
    constexpr int kBandSearchVoxels = 4;
    const Vec3 at = domain.worldToIndex(x);
    for (int radius = 1; radius <= kBandSearchVoxels; ++radius) {
        Vec3 best = at;
        double bestValue = g;
        for (int i = -1; i <= 1; ++i)
            for (int j = -1; j <= 1; ++j)
                for (int k = -1; k <= 1; ++k) {
                    if (!i && !j && !k) continue;
                    const Vec3 d(i, j, k);
                    const Vec3 y = at + d * (double(radius) / d.length());
                    const double gy = sampler.value(tag, y);
                    if (std::isfinite(gy) && std::abs(gy) < std::abs(bestValue)) {
                        best = y;
                        bestValue = gy;
                    }
                }
        if (!(std::abs(bestValue) < std::abs(g))) continue;
        const Vec3 sample = domain.indexToWorld(best);
        Vec3 normal = sampler.worldGradient(tag, best);
        const double length = normal.length();
        if (length > 0) {
            normal /= length;
            const Vec3 along = x + normal * (sample - x).dot(normal);
            const double ga = sampler.value(tag, domain.worldToIndex(along));
            if (std::isfinite(ga) && std::abs(ga) < std::abs(g)) {
                x = along;
                g = ga;
                return true;
            }
        }
        x = sample;
        g = bestValue;
        return true;
    }
    return false;
}

std::shared_ptr<ProjectorState> makeState(const Volume& volume, const ContourOptions& options)
{
    auto state = std::make_shared<ProjectorState>();
    state->grid = volume.grid;
    state->domain = contour::makeDomain(volume, options, /*hexMesh=*/true);
    state->voxel = std::cbrt(std::abs(state->domain.jacobian.det()));
    state->tolerance = 1e-4 * state->voxel;
    state->levelSet = volume.grid->getGridClass() == openvdb::GRID_LEVEL_SET;
    return state;
}

/// The projection itself (isosurfaceProjector); @a tag is a surface of the domain.
Vec3 projectOnto(ProjectorState& state, const Vec3& point, int tag)
{
    contour::DomainSampler& sampler = state.sampler();
    const contour::Domain& domain = state.domain;
    Vec3 x = point;
    double g = sampler.value(tag, domain.worldToIndex(x));
    // Newton steps on g along its gradient; a step that makes |g| larger (far from the
    // narrow band, where the interpolant is flat) is halved instead of taken. From beyond
    // the band the point first searches its way to it (a few times at most), and the
    // steps go on from there.
    int searches = 0;
    for (int step = 0; step < kNewtonSteps && std::abs(g) > state.tolerance; ++step) {
        // Beyond the band the gradient is that of the flat background, not a way to the
        // surface.
        if (searches < kBandSearches && state.beyondBand(tag, domain.worldToIndex(x)) &&
            searchTowardBand(sampler, domain, tag, x, g)) {
            ++searches;
            step = -1; // the Newton steps start over from the band
            continue;
        }
        const Vec3 grad = sampler.worldGradient(tag, domain.worldToIndex(x));
        const double g2 = grad.lengthSqr();
        if (!(g2 > 1e-24)) break;
        Vec3 delta = grad * (g / g2);
        const double length = delta.length();
        if (length > kMaxStepVoxels * state.voxel) delta *= kMaxStepVoxels * state.voxel / length;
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
}

/// The distance from @a point to the nearest point where a voxel edge within @a radius voxels
/// (per axis, of the voxel holding the point) crosses grid surface @a tag, or +infinity. Along
/// a voxel edge the trilinear interpolant is linear, so each crossing is a point of the surface.
double nearestEdgeCrossing(ProjectorState& state, const Vec3& point, int tag, int radius)
{
    const contour::DomainSampler& sampler = state.sampler();
    const contour::Domain& domain = state.domain;
    const openvdb::Coord c = openvdb::Coord::floor(domain.worldToIndex(point));
    const int n = 2 * radius + 2; // voxels per axis in the box [c - radius, c + radius + 1]
    std::vector<double> g(size_t(n) * n * n);
    auto at = [n](int i, int j, int k) { return (size_t(k) * n + j) * n + i; };
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                g[at(i, j, k)] = sampler.value(tag, c.offsetBy(i - radius, j - radius, k - radius));
    double nearest = std::numeric_limits<double>::infinity();
    auto edge = [&](int i, int j, int k, int axis) {
        const int di = axis == 0, dj = axis == 1, dk = axis == 2;
        if (i + di >= n || j + dj >= n || k + dk >= n) return;
        const double a = g[at(i, j, k)], b = g[at(i + di, j + dj, k + dk)];
        if (!((a <= 0 && b > 0) || (a > 0 && b <= 0))) return;
        const double t = a / (a - b);
        const Vec3 index = c.offsetBy(i - radius, j - radius, k - radius).asVec3d() + Vec3(di, dj, dk) * t;
        nearest = std::min(nearest, (domain.indexToWorld(index) - point).length());
    };
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                for (int axis = 0; axis < 3; ++axis) edge(i, j, k, axis);
    return nearest;
}

} // namespace

SurfaceProjector isosurfaceProjector(const Volume& volume, const ContourOptions& options)
{
    auto state = makeState(volume, options);
    return [state](const Vec3& point, int tag) -> Vec3 {
        if (tag < 0 || tag >= int(state->domain.terms.size())) return point;
        return projectOnto(*state, point, tag);
    };
}

SurfaceDistanceBound isosurfaceDistance(const Volume& volume, const ContourOptions& options)
{
    auto state = makeState(volume, options);
    return [state](const Vec3& point, int tag) -> double {
        if (tag < 0 || tag >= int(state->domain.terms.size())) return 0.0;
        const Vec3 end = projectOnto(*state, point, tag);
        // The projection counts if it reached the surface: |g| under the tolerance, or a
        // first-order distance under a thousandth of a voxel (a scan's values are not lengths).
        const contour::DomainSampler& sampler = state->sampler();
        const Vec3 index = state->domain.worldToIndex(end);
        const double g = std::abs(sampler.value(tag, index));
        const double slope = sampler.worldGradient(tag, index).length();
        const bool reached = g <= state->tolerance || g <= 1e-3 * state->voxel * slope;
        const double projected = reached ? (end - point).length() : std::numeric_limits<double>::infinity();
        // A sphere is exact; on a grid, the gradient may have led past a nearer sheet, or
        // nowhere (beyond a level set's band): the voxel edges around the point may cross closer.
        if (state->domain.terms[tag].kind != contour::Term::Kind::Grid || projected <= kExactBelow * state->voxel)
            return projected;
        const int radius = std::isfinite(projected)
                               ? std::min(kCrossingSearchVoxels, int(std::ceil(projected / state->voxel)))
                               : kCrossingSearchVoxels;
        const double crossing = nearestEdgeCrossing(*state, point, tag, radius);
        // No crossing at all within the searched voxels: the surface is at least that far
        // (a trilinear cell whose corners share a sign does not cross it).
        if (!std::isfinite(crossing) && !std::isfinite(projected)) return radius * state->voxel;
        return std::min(projected, crossing);
    };
}

} // namespace vdbmesh
