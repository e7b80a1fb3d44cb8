/// @file BufferLayer.cpp
/// @brief insertBufferLayer (Smooth.h): pillowing of the whole boundary.

#include "vdbmesh/smooth/Smooth.h"

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/core/Error.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vdbmesh {

namespace {

constexpr Index kNoTwin = std::numeric_limits<Index>::max();
/// A twin direction d "sees" a boundary quad corner with inward normal c when d . c is at least
/// this (the layer hex on that quad is then valid at that corner, with some margin).
constexpr double kSeesCorner = 0.1;

/// Area vector of a quad (half the cross product of its diagonals): its normal times its area.
Vec3 quadAreaVector(const std::vector<Vec3>& p, const Quad& q)
{
    return 0.5 * (p[q[2]] - p[q[0]]).cross(p[q[3]] - p[q[1]]);
}

/// Smallest scaled Jacobian of a hex at its 8 corners and its centre (the Verdict points, so a
/// hex accepted here is not inverted by measureQuality's count either).
double hexMinScaled(const Hex& h, const std::vector<Vec3>& p)
{
    const auto at = [&](Index v) { return p[v]; };
    const double corners = hexMinScaledCornerJacobian(h, at);
    const Vec3 a = (p[h[1]] + p[h[2]] + p[h[5]] + p[h[6]]) - (p[h[0]] + p[h[3]] + p[h[4]] + p[h[7]]);
    const Vec3 b = (p[h[2]] + p[h[3]] + p[h[6]] + p[h[7]]) - (p[h[0]] + p[h[1]] + p[h[4]] + p[h[5]]);
    const Vec3 c = (p[h[4]] + p[h[5]] + p[h[6]] + p[h[7]]) - (p[h[0]] + p[h[1]] + p[h[2]] + p[h[3]]);
    const double lengths = a.length() * b.length() * c.length();
    return std::min(corners, lengths > 0 ? tripleProduct(a, b, c) / lengths : -1.0);
}

/// The smallest d . c over @a normals (1 for none).
double minDot(const std::vector<Vec3>& normals, const Vec3& d)
{
    double m = 1.0;
    for (const Vec3& c : normals) m = std::min(m, d.dot(c));
    return m;
}

/// The unit direction d that maximizes min_i d . c_i over unit normals c_i: the normalized point
/// of their convex hull nearest the origin (Gilbert's algorithm, a few Frank-Wolfe steps; the
/// sets have a handful of normals). Returns @a fallback when that point is the origin (the
/// normals span more than a hemisphere: no direction sees them all).
Vec3 mostInteriorDirection(const std::vector<Vec3>& normals, const Vec3& fallback)
{
    if (normals.empty()) return fallback;
    Vec3 x = normals[0];
    for (int iteration = 0; iteration < 64; ++iteration) {
        // The hull vertex furthest against x, and the nearest point to the origin on [x, s].
        size_t k = 0;
        for (size_t i = 1; i < normals.size(); ++i)
            if (normals[i].dot(x) < normals[k].dot(x)) k = i;
        const Vec3 step = normals[k] - x;
        const double s2 = step.lengthSqr();
        if (!(s2 > 1e-24)) break;
        const double lambda = std::clamp(-x.dot(step) / s2, 0.0, 1.0);
        if (lambda <= 0) break;
        x += step * lambda;
    }
    const double len = x.length();
    return len > 1e-6 ? x / len : fallback;
}

} // namespace

HexMesh insertBufferLayer(const HexMesh& mesh, const BufferLayerOptions& options, BufferLayerReport* report)
{
    BufferLayerReport local;
    BufferLayerReport& r = report ? *report : local;
    r = BufferLayerReport{};
    const size_t n = mesh.points.size();
    for (const Hex& h : mesh.hexes)
        for (Index v : h)
            if (v >= n) throw InputError("hex mesh", "a hex refers to vertex " + std::to_string(v) +
                                                         " of " + std::to_string(n) + " (corrupt mesh)");
    for (const Quad& q : mesh.boundary)
        for (Index v : q)
            if (v >= n) throw InputError("hex mesh", "a boundary quad refers to vertex " + std::to_string(v) +
                                                         " of " + std::to_string(n) + " (corrupt mesh)");

    // Twins, numbered after the existing points in vertex order (deterministic).
    std::vector<Index> twin(n, kNoTwin);
    std::vector<Index> original; // twin number -> original vertex
    for (const Quad& q : mesh.boundary)
        for (Index v : q)
            if (twin[v] == kNoTwin) twin[v] = 1; // mark first, number below
    for (size_t v = 0; v < n; ++v)
        if (twin[v] != kNoTwin) {
            twin[v] = Index(n + original.size());
            original.push_back(Index(v));
        }
    r.twins = original.size();

    // Inward direction and local size per boundary vertex.
    std::vector<Vec3> normal(n, Vec3(0.0));
    std::vector<double> edgeSum(n, 0.0);
    std::vector<int> edgeCount(n, 0);
    for (const Quad& q : mesh.boundary) {
        const Vec3 a = quadAreaVector(mesh.points, q);
        for (int c = 0; c < 4; ++c) {
            normal[q[c]] += a;
            edgeSum[q[c]] += (mesh.points[q[(c + 1) % 4]] - mesh.points[q[c]]).length();
            edgeSum[q[(c + 1) % 4]] += (mesh.points[q[(c + 1) % 4]] - mesh.points[q[c]]).length();
            edgeCount[q[c]] += 1;
            edgeCount[q[(c + 1) % 4]] += 1;
        }
    }
    // The mean direction to the interior vertices joined to v by hex edges: along the old hexes'
    // own edges, so the twin stays inside them where the surface normal is skewed to them.
    std::vector<Vec3> interiorDirection(n, Vec3(0.0));
    for (const Hex& h : mesh.hexes)
        for (const auto& e : kHexEdges) {
            const Index a = h[e[0]], b = h[e[1]];
            const bool ba = twin[a] != kNoTwin, bb = twin[b] != kNoTwin;
            if (ba && !bb) interiorDirection[a] += (mesh.points[b] - mesh.points[a]).unitSafe();
            if (bb && !ba) interiorDirection[b] += (mesh.points[a] - mesh.points[b]).unitSafe();
        }
    // Inward corner normals of the boundary quads at each boundary vertex: a twin direction d
    // keeps the layer hex on quad q valid at v exactly when d . c > 0 for q's corner normal c.
    std::vector<std::vector<Vec3>> cornerNormals(n);
    for (const Quad& q : mesh.boundary)
        for (int c = 0; c < 4; ++c) {
            const Vec3& x = mesh.points[q[c]];
            const Vec3 inward = (mesh.points[q[(c + 3) % 4]] - x).cross(mesh.points[q[(c + 1) % 4]] - x);
            const double len = inward.length();
            if (len > 0) cornerNormals[q[c]].push_back(inward / len);
        }
    // The layer's thickness at twin t: options.thickness of the mean boundary edge at its original.
    auto fullOffset = [&](size_t t) {
        const Index v = original[t];
        return options.thickness * (edgeCount[v] ? edgeSum[v] / edgeCount[v] : 0.0);
    };
    std::vector<double> offset(original.size());
    std::vector<Vec3> inward(original.size()), normalInward(original.size());
    for (size_t t = 0; t < original.size(); ++t) {
        const Index v = original[t];
        const double len = normal[v].length();
        Vec3 d = len > 0 ? -normal[v] / len : Vec3(0.0);
        // Halfway between the inward normal and the interior edges, if those point inward.
        const Vec3 e = interiorDirection[v].unitSafe();
        Vec3 blend = e.dot(d) > 0 ? (d + e).unitSafe() : d;
        normalInward[t] = d;
        // Where the quads around v disagree (a crease of a noisy scan), that direction can lie
        // outside some quad's corner: then take the direction that sees every corner best,
        // blended with the interior edges as far as it still sees them all.
        const std::vector<Vec3>& corners = cornerNormals[v];
        if (minDot(corners, blend) < kSeesCorner) {
            const Vec3 best = mostInteriorDirection(corners, d);
            if (minDot(corners, best) > minDot(corners, d)) d = best;
            normalInward[t] = d;
            blend = e.dot(d) > 0 ? (d + e).unitSafe() : d;
            if (minDot(corners, blend) < std::min(kSeesCorner, minDot(corners, d))) blend = d;
        }
        d = blend;
        inward[t] = d;
        offset[t] = fullOffset(t);
    }

    HexMesh out;
    out.surfaces = mesh.surfaces;
    out.boundary = mesh.boundary;
    out.boundaryTags = mesh.boundaryTags;
    out.points = mesh.points;
    out.points.resize(n + original.size());
    auto placeTwins = [&]() {
        for (size_t t = 0; t < original.size(); ++t)
            out.points[n + t] = mesh.points[original[t]] + inward[t] * offset[t];
    };
    placeTwins();

    out.hexes.reserve(mesh.hexes.size() + mesh.boundary.size());
    for (const Hex& h : mesh.hexes) {
        Hex k = h;
        for (Index& v : k)
            if (twin[v] != kNoTwin) v = twin[v];
        out.hexes.push_back(k);
    }
    // The quad is counter-clockwise seen from outside, as the canonical top face (4 5 6 7) is
    // seen from above; the twins below it are the bottom face, node i+4 above node i.
    for (const Quad& q : mesh.boundary)
        out.hexes.push_back(Hex{twin[q[0]], twin[q[1]], twin[q[2]], twin[q[3]], q[0], q[1], q[2], q[3]});
    r.newHexes = mesh.boundary.size();

    // Where a twin leaves an element invalid, pull every twin of that element halfway back
    // toward its original, and check again (with zero offsets the old hexes are the input's).
    std::vector<char> thinned(original.size(), 0);
    std::vector<char> bad(out.hexes.size(), 0);
    std::vector<char> moved(original.size(), 0); // twins placed again since the last check
    for (int round = 0;; ++round) {
        // After the first round only the hexes of twins that moved can have changed.
        tbb::parallel_for(tbb::blocked_range<size_t>(0, out.hexes.size()), [&](const tbb::blocked_range<size_t>& b) {
            for (size_t e = b.begin(); e != b.end(); ++e) {
                const Hex& h = out.hexes[e];
                if (round > 0 && std::none_of(h.begin(), h.end(), [&](Index v) { return v >= n && moved[v - n]; }))
                    continue;
                bad[e] = hexMinScaled(h, out.points) <= options.minValidCorner;
            }
        });
        std::vector<char> shrink(original.size(), 0);
        size_t badCount = 0;
        for (size_t e = 0; e < out.hexes.size(); ++e) {
            if (!bad[e]) continue;
            ++badCount;
            for (Index v : out.hexes[e])
                if (v >= n) shrink[v - n] = 1;
        }
        if (badCount == 0 || round == options.maxHalvings / 2 + options.maxHalvings) {
            r.invalid = badCount;
            // Where no halving made the hexes valid, a twin thinned to nothing only leaves a
            // collapsed edge the smoother cannot open (condition numbers of 1e8 on the MRI
            // scan): those twins go back to a sixteenth of the thickness, for the untangler.
            for (size_t t = 0; t < original.size(); ++t)
                if (shrink[t]) offset[t] = fullOffset(t) / 16.0;
            placeTwins();
            break;
        }
        // Halving does not help where the direction itself tilts a thin layer hex over (the
        // blend with the interior edges is skewed to a warped quad): those twins fall back to
        // the plain inward normal once, halfway through.
        moved = shrink;
        for (size_t t = 0; t < original.size(); ++t)
            if (shrink[t]) {
                offset[t] *= 0.5;
                if (round == options.maxHalvings / 2 && !(inward[t] == normalInward[t])) {
                    inward[t] = normalInward[t];
                    offset[t] = 0.5 * fullOffset(t);
                }
                thinned[t] = 1;
            }
        placeTwins();
    }
    for (char t : thinned) r.thinned += t;
    if (r.thinned)
        r.notes.push_back("buffer layer: " + std::to_string(r.thinned) +
                          " twin(s) placed closer to the boundary to keep elements valid");
    if (r.invalid)
        r.notes.push_back("buffer layer: " + std::to_string(r.invalid) +
                          " hex(es) have a corner with scaled Jacobian <= " +
                          std::to_string(options.minValidCorner) + " (smoothing should repair them)");

    // Point arrays: twins copy their original, except the two the contouring defines.
    for (const DataArray& a : mesh.pointData) {
        if (a.components <= 0 || a.size() != n) {
            r.notes.push_back("buffer layer: point array '" + a.name + "' does not match the points; dropped");
            continue;
        }
        DataArray b = a;
        b.values.reserve((n + original.size()) * size_t(a.components));
        for (size_t t = 0; t < original.size(); ++t)
            for (int c = 0; c < a.components; ++c) {
                double value = a.values[size_t(original[t]) * a.components + c];
                if (a.name == "surface") value = -1.0;
                else if (a.name == "feature_rank") value = 0.0;
                b.values.push_back(value);
            }
        out.pointData.push_back(std::move(b));
    }
    if (!mesh.cellData.empty())
        r.notes.push_back("buffer layer: cell arrays dropped (they described the hexes before the layer)");
    return out;
}

} // namespace vdbmesh
