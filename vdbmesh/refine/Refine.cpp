/// @file Refine.cpp
/// @brief Template refinement of hex and quad meshes (see Refine.h).
///
/// The passes, each parallel over elements:
/// 1. (hexes) flag conversion, Jacobi style: every pass reads the flags of the previous one,
///    so the result and the pass count do not depend on scheduling;
/// 2. every element lists the keys of its template's new points; the keys are sorted and made
///    unique, and a point's id is its rank: shared edge / face points are created once and the
///    numbering is independent of the thread count;
/// 3. new points are interpolated from the key alone (edge: its two ends; face: its four
///    corners; interior: the element), so a point gets the same position from either
///    neighbour, then projected if it is on the boundary;
/// 4. elements and boundary quads are written at offsets given by prefix sums of the template
///    sizes.

#include "vdbmesh/refine/Refine.h"
#include "vdbmesh/refine/Templates.h"

#include "vdbmesh/core/ElementGeometry.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>

namespace vdbmesh {

namespace {

constexpr int S = kTemplateScale;

enum : std::uint32_t { kEdgeKey = 0, kFaceKey = 1, kInsideKey = 2 };

/// Where a new point lies, in global terms.
/// - edge: a < b its end vertices, pos its distance from a in sixths;
/// - face: a the smallest corner id, b < c its two neighbours on the face, pos = 7 u + v with
///   (u, v) its coordinates along a->b and a->c in sixths;
/// - inside an element: a the element, pos its local coordinates in base 7.
struct PointKey {
    std::uint32_t kind = 0, a = 0, b = 0, c = 0, pos = 0;
    bool operator<(const PointKey& o) const
    {
        return std::tie(kind, a, b, c, pos) < std::tie(o.kind, o.a, o.b, o.c, o.pos);
    }
    bool operator==(const PointKey& o) const
    {
        return kind == o.kind && a == o.a && b == o.b && c == o.c && pos == o.pos;
    }
};

struct PointRecord {
    PointKey key;
    Index opposite = 0; ///< face keys: the face corner opposite a (same for both neighbours)
};

/// Interpolation weights of a new point on old vertices.
struct Stencil {
    int size = 0;
    std::array<Index, 8> ids{};
    std::array<double, 8> weights{};
    void add(Index id, double w)
    {
        ids[size] = id;
        weights[size] = w;
        ++size;
    }
};

size_t countFlags(const std::vector<char>& flags)
{
    return size_t(std::count_if(flags.begin(), flags.end(), [](char f) { return f != 0; }));
}

/// The (axis, value) plane of each face of the unit hex, in kHexFaces order.
const std::array<std::pair<int, int>, 6>& facePlanes()
{
    static const std::array<std::pair<int, int>, 6> planes = [] {
        std::array<std::pair<int, int>, 6> p{};
        const auto& corner = hexCornerCoords();
        for (int f = 0; f < 6; ++f)
            for (int axis = 0; axis < 3; ++axis) {
                const int v = corner[kHexFaces[f][0]][axis];
                bool same = true;
                for (int k : kHexFaces[f]) same = same && corner[k][axis] == v;
                if (same) p[f] = {axis, v};
            }
        return p;
    }();
    return planes;
}

int hexCornerIndex(const TemplateCoord3& p)
{
    const auto& corner = hexCornerCoords();
    for (int c = 0; c < 8; ++c)
        if (corner[c] == p) return c;
    return -1;
}

int quadCornerIndex(const TemplateCoord2& p)
{
    const auto& corner = quadCornerCoords();
    for (int c = 0; c < 4; ++c)
        if (corner[c] == p) return c;
    return -1;
}

bool onSide(int v) { return v == 0 || v == S; }

PointRecord edgeRecord(Index g0, Index g1, int t)
{
    PointRecord r;
    r.key.kind = kEdgeKey;
    if (g0 < g1) {
        r.key.a = g0;
        r.key.b = g1;
        r.key.pos = std::uint32_t(t);
    } else {
        r.key.a = g1;
        r.key.b = g0;
        r.key.pos = std::uint32_t(S - t);
    }
    return r;
}

/// The canonical frame of a face with corners @a ids (cyclic): the smallest id, then its
/// neighbour with the smaller id, the other neighbour, the opposite corner (positions in
/// the cycle).
std::array<int, 4> faceFrame(const std::array<Index, 4>& ids)
{
    int m = 0;
    for (int k = 1; k < 4; ++k)
        if (ids[k] < ids[m]) m = k;
    int u = (m + 1) % 4, v = (m + 3) % 4;
    if (ids[v] < ids[u]) std::swap(u, v);
    return {m, u, v, (m + 2) % 4};
}

PointRecord hexPointRecord(const Hex& hex, Index element, const TemplateCoord3& p)
{
    int fixed = 0;
    for (int k = 0; k < 3; ++k) fixed += onSide(p[k]);
    if (fixed == 2) {
        int axis = 0;
        while (onSide(p[axis])) ++axis;
        TemplateCoord3 q0 = p, q1 = p;
        q0[axis] = 0;
        q1[axis] = S;
        return edgeRecord(hex[hexCornerIndex(q0)], hex[hexCornerIndex(q1)], p[axis]);
    }
    if (fixed == 1) {
        int axis = 0;
        while (!onSide(p[axis])) ++axis;
        int f = 0;
        while (facePlanes()[f] != std::make_pair(axis, int(p[axis]))) ++f;
        const auto& corner = hexCornerCoords();
        std::array<Index, 4> ids{};
        for (int k = 0; k < 4; ++k) ids[k] = hex[kHexFaces[f][k]];
        const std::array<int, 4> frame = faceFrame(ids);
        const TemplateCoord3& o = corner[kHexFaces[f][frame[0]]];
        const TemplateCoord3& u = corner[kHexFaces[f][frame[1]]];
        const TemplateCoord3& v = corner[kHexFaces[f][frame[2]]];
        int du = 0, dv = 0;
        for (int k = 0; k < 3; ++k) {
            du += (int(p[k]) - o[k]) * (int(u[k]) - o[k]);
            dv += (int(p[k]) - o[k]) * (int(v[k]) - o[k]);
        }
        PointRecord r;
        r.key = {kFaceKey, ids[frame[0]], ids[frame[1]], ids[frame[2]],
                 std::uint32_t((du / S) * 7 + dv / S)};
        r.opposite = ids[frame[3]];
        return r;
    }
    PointRecord r;
    r.key = {kInsideKey, element, 0, 0, std::uint32_t(p[0] * 49 + p[1] * 7 + p[2])};
    return r;
}

PointRecord quadPointRecord(const Quad& quad, Index element, const TemplateCoord2& p)
{
    const int fixed = onSide(p[0]) + onSide(p[1]);
    if (fixed == 1) {
        const int axis = onSide(p[0]) ? 1 : 0;
        TemplateCoord2 q0 = p, q1 = p;
        q0[axis] = 0;
        q1[axis] = S;
        return edgeRecord(quad[quadCornerIndex(q0)], quad[quadCornerIndex(q1)], p[axis]);
    }
    PointRecord r;
    r.key = {kInsideKey, element, 0, 0, std::uint32_t(p[0] * 7 + p[1])};
    return r;
}

/// Stencil of an edge or face key (independent of the element that produced it).
bool sharedStencil(const PointRecord& r, Stencil& s)
{
    if (r.key.kind == kEdgeKey) {
        const double t = double(r.key.pos) / S;
        s.add(r.key.a, 1 - t);
        s.add(r.key.b, t);
        return true;
    }
    if (r.key.kind == kFaceKey) {
        const double u = double(r.key.pos / 7) / S, v = double(r.key.pos % 7) / S;
        s.add(r.key.a, (1 - u) * (1 - v));
        s.add(r.key.b, u * (1 - v));
        s.add(r.key.c, (1 - u) * v);
        s.add(r.opposite, u * v);
        return true;
    }
    return false;
}

Stencil hexStencil(const PointRecord& r, const std::vector<Hex>& hexes)
{
    Stencil s;
    if (sharedStencil(r, s)) return s;
    const Hex& hex = hexes[r.key.a];
    const double x[3] = {double(r.key.pos / 49) / S, double((r.key.pos / 7) % 7) / S,
                         double(r.key.pos % 7) / S};
    const auto& corner = hexCornerCoords();
    for (int c = 0; c < 8; ++c) {
        double w = 1;
        for (int k = 0; k < 3; ++k) w *= corner[c][k] ? x[k] : 1 - x[k];
        s.add(hex[c], w);
    }
    return s;
}

Stencil quadStencil(const PointRecord& r, const std::vector<Quad>& quads)
{
    Stencil s;
    if (sharedStencil(r, s)) return s;
    const Quad& quad = quads[r.key.a];
    const double x[2] = {double(r.key.pos / 7) / S, double(r.key.pos % 7) / S};
    const auto& corner = quadCornerCoords();
    for (int c = 0; c < 4; ++c) {
        double w = 1;
        for (int k = 0; k < 2; ++k) w *= corner[c][k] ? x[k] : 1 - x[k];
        s.add(quad[c], w);
    }
    return s;
}

/// Sorted, unique new-point records, and lookup of a key's id.
struct NewPoints {
    std::vector<PointRecord> records;
    Index base = 0; ///< id of the first new point (= number of old points)

    void finish()
    {
        tbb::parallel_sort(records.begin(), records.end(),
                           [](const PointRecord& x, const PointRecord& y) { return x.key < y.key; });
        records.erase(std::unique(records.begin(), records.end(),
                                  [](const PointRecord& x, const PointRecord& y) { return x.key == y.key; }),
                      records.end());
    }
    Index id(const PointKey& key) const
    {
        auto it = std::lower_bound(records.begin(), records.end(), key,
                                   [](const PointRecord& r, const PointKey& k) { return r.key < k; });
        return base + Index(it - records.begin());
    }
};

/// Edge (a < b) -> smallest tag, as a sorted list.
struct EdgeTags {
    std::vector<std::tuple<Index, Index, int>> entries;
    void add(Index a, Index b, int tag) { entries.emplace_back(std::min(a, b), std::max(a, b), tag); }
    void finish() { std::sort(entries.begin(), entries.end()); }
    int find(Index a, Index b) const
    {
        const auto key = std::make_tuple(std::min(a, b), std::max(a, b), std::numeric_limits<int>::min());
        auto it = std::lower_bound(entries.begin(), entries.end(), key);
        if (it == entries.end() || std::get<0>(*it) != std::min(a, b) || std::get<1>(*it) != std::max(a, b))
            return -1;
        return std::get<2>(*it);
    }
};

/// Boundary face (canonical frame a, b, c) -> (tag, boundary quad index), sorted.
struct FaceTags {
    std::vector<std::tuple<Index, Index, Index, int, size_t>> entries;
    void finish() { std::sort(entries.begin(), entries.end()); }
    /// First entry of the face, or entries.end().
    auto find(Index a, Index b, Index c) const
    {
        auto it = std::lower_bound(entries.begin(), entries.end(),
                                   std::make_tuple(a, b, c, std::numeric_limits<int>::min(), size_t(0)));
        if (it != entries.end() && std::get<0>(*it) == a && std::get<1>(*it) == b && std::get<2>(*it) == c)
            return it;
        return entries.end();
    }
};

std::array<Index, 3> canonicalFace(const std::array<Index, 4>& ids)
{
    const std::array<int, 4> frame = faceFrame(ids);
    return {ids[frame[0]], ids[frame[1]], ids[frame[2]]};
}

/// Jacobi-style conversion of hex corner flags to admissible patterns; returns the passes.
int convertFlags(const std::vector<Hex>& hexes, std::vector<char>& flags)
{
    const auto& table = hexConversionTable();
    const size_t n = flags.size();
    std::unique_ptr<std::atomic<char>[]> next(new std::atomic<char>[n]);
    int passes = 0;
    while (true) {
        ++passes;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) next[i].store(flags[i], std::memory_order_relaxed);
        });
        std::atomic<bool> changed{false};
        tbb::parallel_for(tbb::blocked_range<size_t>(0, hexes.size()),
                          [&](const tbb::blocked_range<size_t>& r) {
            for (size_t h = r.begin(); h != r.end(); ++h) {
                std::uint8_t pattern = 0;
                for (int c = 0; c < 8; ++c)
                    if (flags[hexes[h][c]]) pattern |= std::uint8_t(1u << c);
                const std::uint8_t add = table[pattern] & std::uint8_t(~pattern);
                if (!add) continue;
                for (int c = 0; c < 8; ++c)
                    if (add & (1u << c)) next[hexes[h][c]].store(1, std::memory_order_relaxed);
                changed.store(true, std::memory_order_relaxed);
            }
        });
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) flags[i] = next[i].load(std::memory_order_relaxed);
        });
        if (!changed.load()) return passes;
    }
}

std::vector<size_t> prefixSums(size_t n, const std::function<size_t(size_t)>& count)
{
    std::vector<size_t> offsets(n + 1, 0);
    for (size_t i = 0; i < n; ++i) offsets[i + 1] = offsets[i] + count(i);
    return offsets;
}

/// Interpolates the point arrays other than "surface" / "feature_rank" and builds those two.
std::vector<DataArray> extendPointData(const std::vector<DataArray>& in, size_t oldCount,
                                       const std::vector<PointRecord>& records,
                                       const std::vector<Stencil>& stencils,
                                       const std::vector<int>& newTags,
                                       const std::vector<int>& oldSurface)
{
    std::vector<DataArray> out;
    const size_t total = oldCount + records.size();
    for (const DataArray& a : in) {
        if (a.name == "surface" || a.size() != oldCount || a.components <= 0) continue;
        DataArray b{a.name, a.components, a.values};
        b.values.resize(total * size_t(a.components), 0.0);
        const size_t m = size_t(a.components);
        const bool rank = a.name == "feature_rank" && m == 1;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, records.size()),
                          [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                double* dst = &b.values[(oldCount + i) * m];
                if (rank) {
                    const PointRecord& rec = records[i];
                    const bool sharp = rec.key.kind == kEdgeKey && a.values[rec.key.a] >= 2 &&
                                       a.values[rec.key.b] >= 2;
                    dst[0] = newTags[i] < 0 ? 0.0 : sharp ? 2.0 : 1.0;
                    continue;
                }
                const Stencil& s = stencils[i];
                for (int k = 0; k < s.size; ++k)
                    for (size_t c = 0; c < m; ++c) dst[c] += s.weights[k] * a.values[s.ids[k] * m + c];
            }
        });
        out.push_back(std::move(b));
    }
    DataArray surface{"surface", 1, {}};
    surface.values.reserve(total);
    for (int t : oldSurface) surface.values.push_back(t);
    for (int t : newTags) surface.values.push_back(t);
    setArray(out, std::move(surface));
    return out;
}

/// Old vertices' "surface": the input array if it fits, else the smallest tag of the boundary
/// faces they are on (-1 if none).
std::vector<int> oldSurfaceTags(const std::vector<DataArray>& pointData, size_t count,
                                const std::vector<Quad>& quads, const std::vector<int>& tags)
{
    std::vector<int> result(count, -1);
    const DataArray* a = findArray(pointData, "surface");
    if (a && a->components == 1 && a->size() == count) {
        for (size_t i = 0; i < count; ++i) result[i] = int(a->values[i]);
        return result;
    }
    for (size_t q = 0; q < quads.size(); ++q) {
        const int t = q < tags.size() ? tags[q] : 0;
        for (Index v : quads[q])
            if (result[v] < 0 || t < result[v]) result[v] = t;
    }
    return result;
}

std::vector<DataArray> repeatCellData(const std::vector<DataArray>& in, size_t oldCount,
                                      const std::vector<size_t>& offsets)
{
    std::vector<DataArray> out;
    for (const DataArray& a : in) {
        if (a.size() != oldCount || a.components <= 0) continue;
        const size_t m = size_t(a.components);
        DataArray b{a.name, a.components, std::vector<double>(offsets.back() * m)};
        tbb::parallel_for(tbb::blocked_range<size_t>(0, oldCount), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t e = r.begin(); e != r.end(); ++e)
                for (size_t s = offsets[e]; s < offsets[e + 1]; ++s)
                    std::copy_n(&a.values[e * m], m, &b.values[s * m]);
        });
        out.push_back(std::move(b));
    }
    return out;
}

/// Moves the new vertices of @a mesh (from @a first on, at their interpolated positions) to
/// @a target, but not so far that a sub-hex's worst scaled corner Jacobian drops below
/// min(kProjectionMinJacobian, half its value before the move): the move of every vertex of such a
/// hex is halved, up to three times, then dropped. Rounds are Jacobi style (decided from the
/// positions of the previous round), so the result does not depend on scheduling.
void projectWithoutInverting(HexMesh& mesh, size_t first, const std::vector<Vec3>& target,
                             RefineReport& report)
{
    constexpr double kProjectionMinJacobian = 0.05;
    constexpr int kHalvings = 3;
    const size_t nNew = target.size();
    std::vector<Vec3> start(mesh.points.begin() + std::ptrdiff_t(first), mesh.points.end());
    std::vector<char> moves(nNew, 0);
    for (size_t i = 0; i < nNew; ++i) moves[i] = target[i] != start[i];
    report.projected = size_t(std::count(moves.begin(), moves.end(), char(1)));
    if (report.projected == 0) return;

    // Sub-hexes touching a moved vertex, with their worst corner before the move.
    std::vector<size_t> watched;
    for (size_t h = 0; h < mesh.hexes.size(); ++h)
        for (Index v : mesh.hexes[h])
            if (v >= first && moves[v - first]) {
                watched.push_back(h);
                break;
            }
    auto at = [&](Index v) { return mesh.points[v]; };
    std::vector<double> before(watched.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, watched.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k != r.end(); ++k)
            before[k] = hexMinScaledCornerJacobian(mesh.hexes[watched[k]], at);
    });

    std::vector<int> halvings(nNew, 0);
    std::unique_ptr<std::atomic<char>[]> shrink(new std::atomic<char>[nNew]);
    while (true) { // ends: every round raises some vertex's halvings, which are bounded
        for (size_t i = 0; i < nNew; ++i) {
            if (!moves[i]) continue;
            const double t = halvings[i] > kHalvings ? 0.0 : 1.0 / double(1 << halvings[i]);
            mesh.points[first + i] = start[i] + t * (target[i] - start[i]);
            shrink[i].store(0, std::memory_order_relaxed);
        }
        std::atomic<bool> any{false};
        tbb::parallel_for(tbb::blocked_range<size_t>(0, watched.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t k = r.begin(); k != r.end(); ++k) {
                const Hex& h = mesh.hexes[watched[k]];
                if (hexMinScaledCornerJacobian(h, at) >= std::min(kProjectionMinJacobian, 0.5 * before[k])) continue;
                for (Index v : h)
                    if (v >= first && moves[v - first] && halvings[v - first] <= kHalvings) {
                        shrink[v - first].store(1, std::memory_order_relaxed);
                        any.store(true, std::memory_order_relaxed);
                    }
            }
        });
        if (!any.load()) break;
        for (size_t i = 0; i < nNew; ++i)
            if (shrink[i].load(std::memory_order_relaxed)) ++halvings[i];
    }
    for (size_t i = 0; i < nNew; ++i)
        if (moves[i] && halvings[i] > 0) ++report.projectionLimited;
}

} // namespace

HexMesh refineHexes(const HexMesh& mesh, std::vector<char>& flags, const SurfaceProjector& project,
                    RefineReport* report)
{
    const size_t nPoints = mesh.points.size(), nHex = mesh.hexes.size();
    if (flags.size() != nPoints)
        throw std::invalid_argument("refineHexes: " + std::to_string(flags.size()) +
                                    " flags for a mesh of " + std::to_string(nPoints) +
                                    " points (give one flag per point)");
    if (!mesh.boundaryTags.empty() && mesh.boundaryTags.size() != mesh.boundary.size())
        throw std::invalid_argument("refineHexes: " + std::to_string(mesh.boundaryTags.size()) +
                                    " boundary tags for " + std::to_string(mesh.boundary.size()) +
                                    " boundary quads (give one tag per quad)");
    RefineReport rep;
    rep.elementsIn = nHex;
    rep.flaggedIn = countFlags(flags);
    for (char& f : flags) f = f ? 1 : 0;
    rep.passes = convertFlags(mesh.hexes, flags);
    rep.flaggedAfterConversion = countFlags(flags);

    // Templates per hex.
    std::vector<const HexTemplate*> tmpl(nHex);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nHex), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t h = r.begin(); h != r.end(); ++h) {
            std::uint8_t pattern = 0;
            for (int c = 0; c < 8; ++c)
                if (flags[mesh.hexes[h][c]]) pattern |= std::uint8_t(1u << c);
            tmpl[h] = &hexTemplate(pattern);
        }
    });

    // New points: keys from every hex, sorted and unique.
    NewPoints fresh;
    fresh.base = Index(nPoints);
    const std::vector<size_t> recordOffsets =
        prefixSums(nHex, [&](size_t h) { return tmpl[h]->points.size() - 8; });
    fresh.records.resize(recordOffsets.back());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nHex), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t h = r.begin(); h != r.end(); ++h) {
            const auto& pts = tmpl[h]->points;
            for (size_t i = 8; i < pts.size(); ++i)
                fresh.records[recordOffsets[h] + i - 8] = hexPointRecord(mesh.hexes[h], Index(h), pts[i]);
        }
    });
    fresh.finish();
    const size_t nNew = fresh.records.size();

    // Boundary edges and faces, with their tags.
    auto tagOf = [&](size_t q) { return mesh.boundaryTags.empty() ? 0 : mesh.boundaryTags[q]; };
    EdgeTags edgeTags;
    FaceTags faceTags;
    for (size_t q = 0; q < mesh.boundary.size(); ++q) {
        const Quad& quad = mesh.boundary[q];
        for (int k = 0; k < 4; ++k) edgeTags.add(quad[k], quad[(k + 1) % 4], tagOf(q));
        const auto f = canonicalFace({quad[0], quad[1], quad[2], quad[3]});
        faceTags.entries.emplace_back(f[0], f[1], f[2], tagOf(q), q);
    }
    edgeTags.finish();
    faceTags.finish();

    // Positions, tags and projection of the new points.
    HexMesh out;
    out.surfaces = mesh.surfaces;
    out.points = mesh.points;
    out.points.resize(nPoints + nNew);
    std::vector<Stencil> stencils(nNew);
    std::vector<int> newTags(nNew, -1);
    std::vector<Vec3> target(nNew); // projected positions, applied once the sub-hexes exist
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nNew), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
            const PointRecord& rec = fresh.records[i];
            stencils[i] = hexStencil(rec, mesh.hexes);
            Vec3 p(0.0);
            for (int k = 0; k < stencils[i].size; ++k) p += stencils[i].weights[k] * mesh.points[stencils[i].ids[k]];
            int tag = -1;
            if (rec.key.kind == kEdgeKey) {
                tag = edgeTags.find(rec.key.a, rec.key.b);
            } else if (rec.key.kind == kFaceKey) {
                auto it = faceTags.find(rec.key.a, rec.key.b, rec.key.c);
                if (it != faceTags.entries.end()) tag = std::get<3>(*it);
            }
            newTags[i] = tag;
            out.points[nPoints + i] = p;
            target[i] = tag >= 0 && project ? project(p, tag) : p;
        }
    });

    // Sub-hexes.
    auto localIds = [&](size_t h, std::array<Index, 64>& ids) {
        const auto& pts = tmpl[h]->points;
        for (int c = 0; c < 8; ++c) ids[c] = mesh.hexes[h][c];
        for (size_t i = 8; i < pts.size(); ++i)
            ids[i] = fresh.id(hexPointRecord(mesh.hexes[h], Index(h), pts[i]).key);
    };
    const std::vector<size_t> hexOffsets = prefixSums(nHex, [&](size_t h) { return tmpl[h]->hexes.size(); });
    out.hexes.resize(hexOffsets.back());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nHex), [&](const tbb::blocked_range<size_t>& r) {
        std::array<Index, 64> ids{};
        for (size_t h = r.begin(); h != r.end(); ++h) {
            localIds(h, ids);
            size_t o = hexOffsets[h];
            for (const Hex& sub : tmpl[h]->hexes) {
                Hex& dst = out.hexes[o++];
                for (int k = 0; k < 8; ++k) dst[k] = ids[sub[k]];
            }
        }
    });

    projectWithoutInverting(out, nPoints, target, rep);

    // Boundary quads: the refined faces of each boundary quad's hex.
    std::vector<size_t> owner(mesh.boundary.size(), size_t(-1));
    for (size_t h = 0; h < nHex; ++h)
        for (int f = 0; f < 6; ++f) {
            std::array<Index, 4> ids{};
            for (int k = 0; k < 4; ++k) ids[k] = mesh.hexes[h][kHexFaces[f][k]];
            const auto key = canonicalFace(ids);
            for (auto it = faceTags.find(key[0], key[1], key[2]);
                 it != faceTags.entries.end() && std::get<0>(*it) == key[0] &&
                 std::get<1>(*it) == key[1] && std::get<2>(*it) == key[2];
                 ++it)
                owner[std::get<4>(*it)] = h * 6 + size_t(f);
        }
    for (size_t q = 0; q < owner.size(); ++q)
        if (owner[q] == size_t(-1))
            throw std::invalid_argument("refineHexes: boundary quad " + std::to_string(q) +
                                        " is not a face of any hex (the mesh is not conforming)");
    const std::vector<size_t> quadOffsets = prefixSums(owner.size(), [&](size_t q) {
        return tmpl[owner[q] / 6]->faces[owner[q] % 6].size();
    });
    out.boundary.resize(quadOffsets.back());
    out.boundaryTags.resize(quadOffsets.back());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, owner.size()), [&](const tbb::blocked_range<size_t>& r) {
        std::array<Index, 64> ids{};
        for (size_t q = r.begin(); q != r.end(); ++q) {
            const size_t h = owner[q] / 6;
            localIds(h, ids);
            size_t o = quadOffsets[q];
            for (const Quad& sub : tmpl[h]->faces[owner[q] % 6]) {
                out.boundaryTags[o] = tagOf(q);
                Quad& dst = out.boundary[o++];
                for (int k = 0; k < 4; ++k) dst[k] = ids[sub[k]];
            }
        }
    });

    out.pointData = extendPointData(mesh.pointData, nPoints, fresh.records, stencils, newTags,
                                    oldSurfaceTags(mesh.pointData, nPoints, mesh.boundary, mesh.boundaryTags));
    out.cellData = repeatCellData(mesh.cellData, nHex, hexOffsets);

    rep.elementsOut = out.hexes.size();
    rep.newVertices = nNew;
    if (report) *report = rep;
    return out;
}

QuadMesh refineQuads(const QuadMesh& mesh, const std::vector<char>& flags,
                     const SurfaceProjector& project, RefineReport* report)
{
    const size_t nPoints = mesh.points.size(), nQuad = mesh.quads.size();
    if (flags.size() != nPoints)
        throw std::invalid_argument("refineQuads: " + std::to_string(flags.size()) +
                                    " flags for a mesh of " + std::to_string(nPoints) +
                                    " points (give one flag per point)");
    if (!mesh.tags.empty() && mesh.tags.size() != nQuad)
        throw std::invalid_argument("refineQuads: " + std::to_string(mesh.tags.size()) + " tags for " +
                                    std::to_string(nQuad) + " quads (give one tag per quad)");
    auto tagOf = [&](size_t q) { return mesh.tags.empty() ? 0 : mesh.tags[q]; };
    RefineReport rep;
    rep.elementsIn = nQuad;
    rep.flaggedIn = rep.flaggedAfterConversion = countFlags(flags);
    rep.passes = 0;

    std::vector<const QuadTemplate*> tmpl(nQuad);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nQuad), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t q = r.begin(); q != r.end(); ++q) {
            std::uint8_t pattern = 0;
            for (int c = 0; c < 4; ++c)
                if (flags[mesh.quads[q][c]]) pattern |= std::uint8_t(1u << c);
            tmpl[q] = &quadTemplate(pattern);
        }
    });

    NewPoints fresh;
    fresh.base = Index(nPoints);
    const std::vector<size_t> recordOffsets =
        prefixSums(nQuad, [&](size_t q) { return tmpl[q]->points.size() - 4; });
    fresh.records.resize(recordOffsets.back());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nQuad), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t q = r.begin(); q != r.end(); ++q) {
            const auto& pts = tmpl[q]->points;
            for (size_t i = 4; i < pts.size(); ++i)
                fresh.records[recordOffsets[q] + i - 4] = quadPointRecord(mesh.quads[q], Index(q), pts[i]);
        }
    });
    fresh.finish();
    const size_t nNew = fresh.records.size();

    EdgeTags edgeTags;
    for (size_t q = 0; q < nQuad; ++q)
        for (int k = 0; k < 4; ++k) edgeTags.add(mesh.quads[q][k], mesh.quads[q][(k + 1) % 4], tagOf(q));
    edgeTags.finish();

    QuadMesh out;
    out.surfaces = mesh.surfaces;
    out.points = mesh.points;
    out.points.resize(nPoints + nNew);
    std::vector<Stencil> stencils(nNew);
    std::vector<int> newTags(nNew, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nNew), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
            const PointRecord& rec = fresh.records[i];
            stencils[i] = quadStencil(rec, mesh.quads);
            Vec3 p(0.0);
            for (int k = 0; k < stencils[i].size; ++k) p += stencils[i].weights[k] * mesh.points[stencils[i].ids[k]];
            const int tag = rec.key.kind == kEdgeKey ? edgeTags.find(rec.key.a, rec.key.b) : tagOf(rec.key.a);
            if (project) p = project(p, tag);
            newTags[i] = tag;
            out.points[nPoints + i] = p;
        }
    });

    const std::vector<size_t> quadOffsets = prefixSums(nQuad, [&](size_t q) { return tmpl[q]->quads.size(); });
    out.quads.resize(quadOffsets.back());
    out.tags.resize(quadOffsets.back());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nQuad), [&](const tbb::blocked_range<size_t>& r) {
        std::array<Index, 16> ids{};
        for (size_t q = r.begin(); q != r.end(); ++q) {
            const auto& pts = tmpl[q]->points;
            for (int c = 0; c < 4; ++c) ids[c] = mesh.quads[q][c];
            for (size_t i = 4; i < pts.size(); ++i)
                ids[i] = fresh.id(quadPointRecord(mesh.quads[q], Index(q), pts[i]).key);
            size_t o = quadOffsets[q];
            for (const Quad& sub : tmpl[q]->quads) {
                out.tags[o] = tagOf(q);
                Quad& dst = out.quads[o++];
                for (int k = 0; k < 4; ++k) dst[k] = ids[sub[k]];
            }
        }
    });

    out.pointData = extendPointData(mesh.pointData, nPoints, fresh.records, stencils, newTags,
                                    oldSurfaceTags(mesh.pointData, nPoints, mesh.quads, mesh.tags));
    out.cellData = repeatCellData(mesh.cellData, nQuad, quadOffsets);

    rep.elementsOut = out.quads.size();
    rep.newVertices = nNew;
    if (report) *report = rep;
    return out;
}

std::vector<char> flagsInBox(const HexMesh& mesh, const Vec3& lo, const Vec3& hi)
{
    std::vector<char> flags(mesh.points.size(), 0);
    for (size_t i = 0; i < flags.size(); ++i) {
        const Vec3& p = mesh.points[i];
        flags[i] = p.x() >= lo.x() && p.y() >= lo.y() && p.z() >= lo.z() && p.x() <= hi.x() &&
                   p.y() <= hi.y() && p.z() <= hi.z();
    }
    return flags;
}

std::vector<char> flagsInSphere(const HexMesh& mesh, const Vec3& center, double radius)
{
    std::vector<char> flags(mesh.points.size(), 0);
    for (size_t i = 0; i < flags.size(); ++i) flags[i] = (mesh.points[i] - center).lengthSqr() <= radius * radius;
    return flags;
}

} // namespace vdbmesh
