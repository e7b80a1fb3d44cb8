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
///    neighbour, then projected if it is on the boundary, as far as no element it touches
///    drops below its bound (projectWithoutInverting);
/// 4. elements and boundary quads are written at offsets given by prefix sums of the template
///    sizes;
/// 5. elements still invalid (poor parents whose template positions fold a sub-element) are
///    repaired by moving their vertices (repairInvalid; serial, on the few vertices involved).
/// Steps that select or number things (prefix sums, unique keys, watched hexes) work on fixed
/// chunks or integer scans, and the large arrays are first touched by the loops that fill them
/// (FilledArray), so that nothing runs serially over the refined mesh.

#include "vdbmesh/refine/Refine.h"
#include "vdbmesh/refine/AlternateFaceTemplates.h"
#include "vdbmesh/refine/Templates.h"

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/core/LargeArrays.h"
#include "vdbmesh/core/ParallelIndex.h"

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
#include <type_traits>

namespace vdbmesh {

namespace {

constexpr int S = kTemplateScale;
/// Positions on a face or inside an element are keyed in base S + 1 (0..S per axis).
constexpr std::uint32_t kBase = S + 1;

enum : std::uint32_t { kEdgeKey = 0, kFaceKey = 1, kInsideKey = 2 };

/// Where a new point lies, in global terms.
/// - edge: a < b its end vertices, pos its distance from a in template units (kTemplateScale);
/// - face: a the smallest corner id, b < c its two neighbours on the face, pos = kBase u + v
///   with (u, v) its coordinates along a->b and a->c in template units;
/// - inside an element: a the element, pos its local coordinates in base kBase.
struct PointKey {
    std::uint32_t kind = 0, a = 0, b = 0, c = 0, pos = 0;
};

struct PointRecord {
    PointKey key;
    Index opposite = 0; ///< face keys: the face corner opposite a (same for both neighbours)
};

/// A PointRecord as sorted: the key packed into two words whose order is the key's (kind 2
/// bits, a, b, c 32 bits each, pos 30 bits), so that the sort compares two integers, and the
/// slot (element point) it came from. Trivially constructible: see FilledArray.
struct SortedRecord {
    std::uint64_t high, low;
    Index opposite;
    Index slot;

    /// Key order, then slot order: a total order, so that the sorted array is unique.
    bool operator<(const SortedRecord& o) const
    {
        return high != o.high ? high < o.high : low != o.low ? low < o.low : slot < o.slot;
    }
    bool sameKey(const SortedRecord& o) const { return high == o.high && low == o.low; }
    std::uint32_t kind() const { return std::uint32_t(high >> 62); }
    std::uint32_t a() const { return std::uint32_t(high >> 30); } // the cast drops the kind
};
static_assert(std::is_trivially_default_constructible<SortedRecord>::value, "left unset by resize()");

SortedRecord pack(const PointRecord& r, size_t slot)
{
    const PointKey& k = r.key;
    return {std::uint64_t(k.kind) << 62 | std::uint64_t(k.a) << 30 | std::uint64_t(k.b) >> 2,
            std::uint64_t(k.b & 3u) << 62 | std::uint64_t(k.c) << 30 | std::uint64_t(k.pos), r.opposite,
            Index(slot)};
}

PointRecord unpack(const SortedRecord& s)
{
    constexpr std::uint64_t kWord = 0xFFFFFFFFu, kPos = (std::uint64_t(1) << 30) - 1;
    PointRecord r;
    r.key.kind = std::uint32_t(s.high >> 62);
    r.key.a = std::uint32_t((s.high >> 30) & kWord);
    r.key.b = std::uint32_t((s.high & kPos) << 2 | s.low >> 62);
    r.key.c = std::uint32_t((s.low >> 30) & kWord);
    r.key.pos = std::uint32_t(s.low & kPos);
    r.opposite = s.opposite;
    return r;
}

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


/// Each element's template, @a templateOf(its flagged corners).
template <typename Element, typename Template>
std::vector<const Template*> templatesOf(const std::vector<Element>& elements, const std::vector<char>& flags,
                                         const Template& (*templateOf)(std::uint8_t))
{
    std::vector<const Template*> tmpl(elements.size());
    forEachIndex(elements.size(), [&](size_t e) { tmpl[e] = &templateOf(flaggedCorners(elements[e], flags)); });
    return tmpl;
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
                 std::uint32_t(du / S) * kBase + std::uint32_t(dv / S)};
        r.opposite = ids[frame[3]];
        return r;
    }
    PointRecord r;
    r.key = {kInsideKey, element, 0, 0, (std::uint32_t(p[0]) * kBase + p[1]) * kBase + p[2]};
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
    r.key = {kInsideKey, element, 0, 0, std::uint32_t(p[0]) * kBase + p[1]};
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
        const double u = double(r.key.pos / kBase) / S, v = double(r.key.pos % kBase) / S;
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
    const double x[3] = {double(r.key.pos / (kBase * kBase)) / S, double((r.key.pos / kBase) % kBase) / S,
                         double(r.key.pos % kBase) / S};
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
    const double x[2] = {double(r.key.pos / kBase) / S, double(r.key.pos % kBase) / S};
    const auto& corner = quadCornerCoords();
    for (int c = 0; c < 4; ++c) {
        double w = 1;
        for (int k = 0; k < 2; ++k) w *= corner[c][k] ? x[k] : 1 - x[k];
        s.add(quad[c], w);
    }
    return s;
}

/// The new points of a pass. Each element's template points past its corners are slots; every
/// slot's record is set, then finish() sorts them, keeps one per key (a new point's id is its
/// key's rank) and tells each slot its point's id.
class NewPoints {
public:
    /// @a base: the id of the first new point (= number of old points); @a leadingIds: every
    /// key's a is below it (a is an old point or an element).
    NewPoints(Index base, size_t slots, size_t leadingIds) : mBase(base), mLeadingIds(leadingIds)
    {
        if (slots > std::numeric_limits<Index>::max())
            throw std::length_error("refinement: " + std::to_string(slots) +
                                    " new element points, more than 32-bit indices can number");
        resizeLarge(mRecords, slots);
    }

    void set(size_t slot, const PointRecord& r) { mRecords[slot] = pack(r, slot); }

    void finish()
    {
        sortRecords();
        const size_t slots = mRecords.size();
        auto isFirst = [&](size_t i) { return i == 0 || !mRecords[i - 1].sameKey(mRecords[i]); };
        const std::vector<size_t> ranks = chunkOffsets(slots, isFirst);
        FilledArray<SortedRecord> unique;
        resizeLarge(unique, ranks.back());
        resizeLarge(mSlotIds, slots);
        forEachChunk(slots, [&](size_t begin, size_t end, size_t c) {
            size_t rank = ranks[c]; // keys before this chunk (the first slot starts one)
            for (size_t i = begin; i != end; ++i) {
                if (isFirst(i)) unique[rank++] = mRecords[i];
                mSlotIds[mRecords[i].slot] = mBase + Index(rank - 1);
            }
        });
        mRecords.swap(unique);
    }

    /// After finish(): the number of new points, the record of new point @a i, the id of the
    /// point of @a slot.
    size_t size() const { return mRecords.size(); }
    PointRecord record(size_t i) const { return unpack(mRecords[i]); }
    Index idOfSlot(size_t slot) const { return mSlotIds[slot]; }
    /// Frees the slots' ids once the elements are written (the point records stay).
    void releaseSlotIds() { releaseLarge(mSlotIds); }

private:
    /// A counting sort on the leading fields (kind, a >> shift), every pass parallel (a
    /// comparison sort's first partition is serial), then each bucket, a few records, sorted
    /// alone. There are at most as many buckets as records (but at least three), and the order
    /// is a total one, so the result does not depend on the thread count.
    void sortRecords()
    {
        const size_t slots = mRecords.size();
        int shift = 0;
        while ((mLeadingIds >> shift) > 0 && 3 * ((mLeadingIds >> shift) + 1) > slots) ++shift;
        const size_t perKind = (mLeadingIds >> shift) + 1, buckets = 3 * perKind;
        auto bucketOf = [&](const SortedRecord& r) { return r.kind() * perKind + (r.a() >> shift); };

        std::unique_ptr<std::atomic<Index>[]> fill(new std::atomic<Index>[buckets]);
        forEachIndex(buckets, [&](size_t b) { fill[b].store(0, std::memory_order_relaxed); });
        forEachIndex(slots, [&](size_t i) { fill[bucketOf(mRecords[i])].fetch_add(1, std::memory_order_relaxed); });
        const std::vector<size_t> starts =
            prefixSums(buckets, [&](size_t b) { return size_t(fill[b].load(std::memory_order_relaxed)); });
        forEachIndex(buckets, [&](size_t b) { fill[b].store(Index(starts[b]), std::memory_order_relaxed); });

        FilledArray<SortedRecord> sorted;
        resizeLarge(sorted, slots);
        forEachIndex(slots, [&](size_t i) {
            const SortedRecord& r = mRecords[i];
            sorted[fill[bucketOf(r)].fetch_add(1, std::memory_order_relaxed)] = r;
        });
        mRecords.swap(sorted);
        releaseLarge(sorted);
        forEachIndex(buckets, [&](size_t b) {
            if (starts[b + 1] - starts[b] > 1)
                std::sort(mRecords.begin() + std::ptrdiff_t(starts[b]),
                          mRecords.begin() + std::ptrdiff_t(starts[b + 1]));
        });
    }

    Index mBase;
    size_t mLeadingIds;
    FilledArray<SortedRecord> mRecords;
    FilledArray<Index> mSlotIds;
};

/// The new points of @a count elements: element e's template points past its @a corners
/// corners, a slot each (@a slotOffsets, filled here), with the records @a recordOf(e, point),
/// sorted and made unique. The same for hexes and quads; marks its steps on @a clock.
template <typename Templates, typename RecordOf>
NewPoints templatePoints(size_t count, const Templates& tmpl, size_t corners, size_t nPoints, RecordOf&& recordOf,
                         std::vector<size_t>& slotOffsets, StageClock& clock)
{
    slotOffsets = prefixSums(count, [&](size_t e) { return tmpl[e]->points.size() - corners; });
    clock.mark("templates");
    NewPoints fresh(Index(nPoints), slotOffsets.back(), std::max(nPoints, count));
    forEachIndex(count, [&](size_t e) {
        const auto& pts = tmpl[e]->points;
        for (size_t i = corners; i < pts.size(); ++i) fresh.set(slotOffsets[e] + i - corners, recordOf(e, pts[i]));
    });
    clock.mark("point keys");
    fresh.finish();
    clock.mark("sort keys");
    return fresh;
}

/// Edge (a < b) -> smallest tag, as a sorted list.
struct EdgeTags {
    std::vector<std::tuple<Index, Index, int>> entries;
    /// The four edges of each of @a quads, with @a tagOf(quad).
    template <typename TagOf>
    EdgeTags(const std::vector<Quad>& quads, const TagOf& tagOf)
    {
        entries.resize(4 * quads.size());
        forEachIndex(quads.size(), [&](size_t q) {
            for (int k = 0; k < 4; ++k) {
                const Index a = quads[q][k], b = quads[q][(k + 1) % 4];
                entries[4 * q + size_t(k)] = std::make_tuple(std::min(a, b), std::max(a, b), tagOf(q));
            }
        });
        tbb::parallel_sort(entries.begin(), entries.end()); // a total order: equal entries are alike
    }
    int find(Index a, Index b) const
    {
        const auto key = std::make_tuple(std::min(a, b), std::max(a, b), std::numeric_limits<int>::min());
        auto it = std::lower_bound(entries.begin(), entries.end(), key);
        if (it == entries.end() || std::get<0>(*it) != std::min(a, b) || std::get<1>(*it) != std::max(a, b))
            return -1;
        return std::get<2>(*it);
    }
};

std::array<Index, 3> canonicalFace(const std::array<Index, 4>& ids)
{
    const std::array<int, 4> frame = faceFrame(ids);
    return {ids[frame[0]], ids[frame[1]], ids[frame[2]]};
}

/// Boundary face (canonical frame a, b, c) -> (tag, boundary quad index), sorted.
struct FaceTags {
    std::vector<std::tuple<Index, Index, Index, int, size_t>> entries;
    template <typename TagOf>
    FaceTags(const std::vector<Quad>& quads, const TagOf& tagOf)
    {
        entries.resize(quads.size());
        forEachIndex(quads.size(), [&](size_t q) {
            const auto f = canonicalFace({quads[q][0], quads[q][1], quads[q][2], quads[q][3]});
            entries[q] = std::make_tuple(f[0], f[1], f[2], tagOf(q), q);
        });
        tbb::parallel_sort(entries.begin(), entries.end());
    }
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

/// Jacobi-style conversion of hex corner flags to admissible patterns; returns the passes.
/// Every pass reads the flags of the previous one and adds to a copy of them, then the flags
/// take the vertices it added (most of the ~25 passes of a large mesh add a few).
int convertFlags(const std::vector<Hex>& hexes, std::vector<char>& flags)
{
    const auto& table = hexConversionTable();
    const size_t n = flags.size();
    std::unique_ptr<std::atomic<char>[]> next(new std::atomic<char>[n]);
    forEachIndex(n, [&](size_t v) { next[v].store(flags[v], std::memory_order_relaxed); });
    int passes = 0;
    while (true) {
        ++passes;
        std::atomic<bool> changed{false};
        forEachIndex(hexes.size(), [&](size_t h) {
            const std::uint8_t pattern = flaggedCorners(hexes[h], flags);
            const std::uint8_t add = table[pattern] & std::uint8_t(~pattern);
            if (!add) return;
            for (int c = 0; c < 8; ++c)
                if (add & (1u << c)) next[hexes[h][c]].store(1, std::memory_order_relaxed);
            changed.store(true, std::memory_order_relaxed);
        });
        if (!changed.load()) return passes;
        const std::vector<size_t> added =
            indicesWhere(n, [&](size_t v) { return !flags[v] && next[v].load(std::memory_order_relaxed); });
        forEachIndex(added.size(), [&](size_t k) { flags[added[k]] = 1; });
    }
}

/// Interpolates the point arrays other than "surface" / "feature_rank" and builds those two.
/// @a stencilOf(i): the interpolation stencil of new point i (worked out again rather than
/// stored: a stencil is a hundred bytes, millions of them were the pass's largest array).
template <typename StencilOf>
std::vector<DataArray> extendPointData(const std::vector<DataArray>& in, size_t oldCount,
                                       const NewPoints& fresh, const StencilOf& stencilOf,
                                       const FilledArray<int>& newTags,
                                       const std::vector<int>& oldSurface)
{
    std::vector<DataArray> out;
    const size_t total = oldCount + fresh.size();
    for (const DataArray& a : in) {
        if (a.name == "surface" || a.size() != oldCount || a.components <= 0) continue;
        const size_t m = size_t(a.components);
        DataArray b{a.name, a.components, {}};
        reserveLarge(b.values, total * m);
        b.values.assign(a.values.begin(), a.values.end());
        b.values.resize(total * m, 0.0);
        const bool rank = a.name == "feature_rank" && m == 1;
        forEachIndex(fresh.size(), [&](size_t i) {
            double* dst = &b.values[(oldCount + i) * m];
            if (rank) {
                const PointRecord rec = fresh.record(i);
                const bool sharp = rec.key.kind == kEdgeKey && a.values[rec.key.a] >= 2 &&
                                   a.values[rec.key.b] >= 2;
                dst[0] = newTags[i] < 0 ? 0.0 : sharp ? 2.0 : 1.0;
                return;
            }
            const Stencil s = stencilOf(i);
            for (int k = 0; k < s.size; ++k)
                for (size_t c = 0; c < m; ++c) dst[c] += s.weights[k] * a.values[s.ids[k] * m + c];
        });
        out.push_back(std::move(b));
    }
    DataArray surface{"surface", 1, {}};
    resizeLarge(surface.values, total);
    forEachIndex(total, [&](size_t v) {
        surface.values[v] = v < oldCount ? oldSurface[v] : newTags[v - oldCount];
    });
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
        DataArray b{a.name, a.components, {}};
        resizeLarge(b.values, offsets.back() * m);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, oldCount), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t e = r.begin(); e != r.end(); ++e)
                for (size_t s = offsets[e]; s < offsets[e + 1]; ++s)
                    std::copy_n(&a.values[e * m], m, &b.values[s * m]);
        });
        out.push_back(std::move(b));
    }
    return out;
}

/// The scaled corner Jacobian refinement keeps its elements above where it can: a projection
/// stops short of lowering an element under it, and the repair aims at it.
constexpr double kProjectionMinJacobian = 0.05;

/// Moves each vertex movers[i] of @a points to target[i], but not so far that an element's
/// worst value (@a worst(e, pointAt), a scaled corner measure) drops below
/// min(kProjectionMinJacobian, half its value before the move): the move of every vertex of
/// such an element is halved, up to three times, then dropped. Rounds are Jacobi style
/// (decided from the positions of the previous round), so the result does not depend on
/// scheduling. @a elements is a vector of hexes or quads. Returns per mover whether its move
/// was shortened or dropped.
template <typename Element, typename Worst>
FilledArray<char> projectWithoutInverting(std::vector<Vec3>& points, const std::vector<Element>& elements,
                                          Worst&& worst, const std::vector<Index>& movers,
                                          const std::vector<Vec3>& target)
{
    constexpr int kHalvings = 3;
    constexpr Index kNoSlot = std::numeric_limits<Index>::max();
    const size_t m = movers.size();
    FilledArray<char> limited;
    resizeLarge(limited, m);
    if (m == 0) return limited;
    FilledArray<Vec3> start;
    FilledArray<int> halvings;
    FilledArray<Index> slot; // vertex -> its index in movers
    resizeLarge(start, m);
    resizeLarge(halvings, m);
    resizeLarge(slot, points.size());
    forEachIndex(points.size(), [&](size_t v) { slot[v] = kNoSlot; });
    forEachIndex(m, [&](size_t i) {
        start[i] = points[movers[i]];
        halvings[i] = 0;
        slot[movers[i]] = Index(i);
    });

    // Elements touching a moved vertex, with their worst corner before the move.
    auto moved = [&](Index v) { return slot[v] != kNoSlot; };
    const std::vector<size_t> watched = indicesWhere(elements.size(), [&](size_t e) {
        return std::any_of(elements[e].begin(), elements[e].end(), moved);
    });
    auto at = [&](Index v) { return points[v]; };
    FilledArray<double> before;
    resizeLarge(before, watched.size());
    forEachIndex(watched.size(), [&](size_t k) { before[k] = worst(watched[k], at); });

    std::unique_ptr<std::atomic<char>[]> shrink(new std::atomic<char>[m]);
    while (true) { // ends: every round raises some vertex's halvings, which are bounded
        forEachIndex(m, [&](size_t i) {
            const double t = halvings[i] > kHalvings ? 0.0 : 1.0 / double(1 << halvings[i]);
            points[movers[i]] = start[i] + t * (target[i] - start[i]);
            shrink[i].store(0, std::memory_order_relaxed);
        });
        std::atomic<bool> any{false};
        forEachIndex(watched.size(), [&](size_t k) {
            if (worst(watched[k], at) >= std::min(kProjectionMinJacobian, 0.5 * before[k])) return;
            for (Index v : elements[watched[k]])
                if (moved(v) && halvings[slot[v]] <= kHalvings) {
                    shrink[slot[v]].store(1, std::memory_order_relaxed);
                    any.store(true, std::memory_order_relaxed);
                }
        });
        if (!any.load()) break;
        forEachIndex(m, [&](size_t i) {
            if (shrink[i].load(std::memory_order_relaxed)) ++halvings[i];
        });
    }
    forEachIndex(m, [&](size_t i) { limited[i] = halvings[i] > 0; });
    return limited;
}

/// Elements still invalid (worst value <= kMinValidCorner) after the projection: a poor parent
/// whose template positions already fold a sub-element. The vertices of those elements move one
/// at a time, in index order, by steepest ascent of the total shortfall of their elements below
/// kProjectionMinJacobian (finite differences, a halving line search from half their mean edge
/// length). First only the new ones (index >= @a firstNew), each kept on its surface if it is on one
/// (@a newTags >= 0); then, for what is still invalid, old and new ones alike, free of the
/// surface. A move is kept only if it lowers the shortfall and makes no valid element invalid.
/// Rounds repeat while an element is invalid and some vertex moved (at most kRounds per
/// phase). The sets are small (a few vertices per ten thousand elements), so the moves run
/// serially, in a fixed order. @a valid(e, pointAt) is worst(e, pointAt) > kMinValidCorner,
/// maybe faster (it scans every element).
/// Returns how many elements were invalid before / are invalid after.
template <typename Element, typename Worst, typename Valid>
std::pair<size_t, size_t> repairInvalid(std::vector<Vec3>& points, const std::vector<Element>& elements,
                                        Worst&& worst, Valid&& valid, size_t firstNew,
                                        const FilledArray<int>& newTags, const SurfaceProjector& project)
{
    constexpr int kRounds = 50;
    auto at = [&](Index v) { return points[v]; };
    const std::vector<size_t> bad = indicesWhere(elements.size(), [&](size_t e) { return !valid(e, at); });
    if (bad.empty()) return {0, 0};

    std::vector<Index> movable;
    for (size_t e : bad)
        for (Index v : elements[e]) movable.push_back(v);
    std::sort(movable.begin(), movable.end());
    movable.erase(std::unique(movable.begin(), movable.end()), movable.end());
    // (vertex, element) for every element around a movable vertex, sorted by vertex.
    auto isMovable = [&](Index v) { return std::binary_search(movable.begin(), movable.end(), v); };
    const std::vector<size_t> around = indicesWhere(elements.size(), [&](size_t e) {
        return std::any_of(elements[e].begin(), elements[e].end(), isMovable);
    });
    std::vector<std::pair<Index, size_t>> incidence;
    for (size_t e : around)
        for (Index v : elements[e])
            if (isMovable(v)) incidence.emplace_back(v, e);
    std::sort(incidence.begin(), incidence.end());

    struct Standing {
        double shortfall = 0;      ///< sum over the elements of max(kProjectionMinJacobian - worst, 0)
        std::vector<char> invalid; ///< per element, worst <= kMinValidCorner
        bool any() const { return std::find(invalid.begin(), invalid.end(), 1) != invalid.end(); }
        /// No element invalid here that is valid in @a other.
        bool noNewInvalid(const Standing& other) const
        {
            for (size_t k = 0; k < invalid.size(); ++k)
                if (invalid[k] > other.invalid[k]) return false;
            return true;
        }
    };
    auto standing = [&](size_t first, size_t last) {
        Standing s;
        s.invalid.resize(last - first);
        for (size_t k = first; k < last; ++k) {
            const double w = worst(incidence[k].second, at);
            s.shortfall += std::max(kProjectionMinJacobian - w, 0.0);
            s.invalid[k - first] = w <= kMinValidCorner;
        }
        return s;
    };
    // One steepest-ascent move of vertex v (its elements incidence[first, last)); true if kept.
    auto ascend = [&](Index v, size_t first, size_t last, const Standing& now, const auto& place) {
        const Vec3 start = points[v];
        const int tag = v >= firstNew ? newTags[v - firstNew] : -1;
        double edge = 0;
        size_t edges = 0;
        for (size_t k = first; k < last; ++k)
            for (Index u : elements[incidence[k].second]) edge += (points[u] - start).length(), ++edges;
        edge /= double(edges);
        const double h = 1e-4 * edge;
        Vec3 descent(0.0); // minus the shortfall's gradient, through the placement
        for (int d = 0; d < 3; ++d) {
            Vec3 p = start;
            p[d] += h;
            points[v] = place(p, tag);
            const double plus = standing(first, last).shortfall;
            p[d] = start[d] - h;
            points[v] = place(p, tag);
            descent[d] = (standing(first, last).shortfall - plus) / (2 * h);
        }
        const double length = descent.length();
        if (length > 0) {
            const Vec3 direction = descent / length;
            for (double step = 0.5 * edge; step > 1e-3 * h; step *= 0.5) {
                points[v] = place(start + step * direction, tag);
                const Standing next = standing(first, last);
                if (next.shortfall < now.shortfall && next.noNewInvalid(now)) return true;
            }
        }
        points[v] = start;
        return false;
    };
    // First on their surfaces; where that cannot make an element valid, free (a valid element
    // a fraction of a cell off the surface is better than an inverted one).
    size_t invalid = bad.size();
    for (bool onSurface : {true, false}) {
        auto place = [&](const Vec3& p, int tag) { return onSurface && tag >= 0 && project ? project(p, tag) : p; };
        for (int round = 0; round < kRounds && invalid > 0; ++round) {
            bool movedAny = false;
            for (size_t first = 0; first < incidence.size();) {
                const Index v = incidence[first].first;
                size_t last = first;
                while (last < incidence.size() && incidence[last].first == v) ++last;
                const Standing now = standing(first, last);
                if ((v >= firstNew || !onSurface) && now.any()) movedAny |= ascend(v, first, last, now, place);
                first = last;
            }
            if (!movedAny) break;
            // Over every element a move can reach (a move keeps valid ones valid; counted anyway).
            invalid = countWhere(around.size(), [&](size_t k) { return !valid(around[k], at); });
        }
    }
    return {bad.size(), invalid};
}

/// @a old followed by the new points at their template positions, each the weighted sum of
/// its stencil (@a stencilOf(record)), into @a points; each new point's surface tag
/// (@a tagOf(record), -1 inside) into @a newTags.
template <typename StencilOf, typename TagOf>
void placeNewPoints(const std::vector<Vec3>& old, const NewPoints& fresh, const StencilOf& stencilOf,
                    const TagOf& tagOf, std::vector<Vec3>& points, FilledArray<int>& newTags)
{
    const size_t nPoints = old.size(), nNew = fresh.size();
    reserveLarge(points, nPoints + nNew);
    points.assign(old.begin(), old.end());
    points.resize(nPoints + nNew);
    resizeLarge(newTags, nNew);
    forEachIndex(nNew, [&](size_t i) {
        const PointRecord rec = fresh.record(i);
        const Stencil stencil = stencilOf(rec);
        Vec3 p(0.0);
        for (int k = 0; k < stencil.size; ++k) p += stencil.weights[k] * old[stencil.ids[k]];
        newTags[i] = tagOf(rec);
        points[nPoints + i] = p;
    });
}

/// Points and where the projector moves them: vertex ids (or new-point numbers), their targets.
struct OnSurface {
    std::vector<size_t> points;
    FilledArray<Vec3> targets;
};

/// The new points on the boundary (@a newTags >= 0; new point i is vertex @a base + i of
/// @a points) with their targets on their surfaces. Only those: the interior ones stay where
/// they are, and a target for every new point was one of the pass's largest arrays.
OnSurface projectOntoSurfaces(const std::vector<Vec3>& points, size_t base, const FilledArray<int>& newTags,
                              const SurfaceProjector& project)
{
    OnSurface s;
    if (!project) return s;
    s.points = indicesWhere(newTags.size(), [&](size_t i) { return newTags[i] >= 0; });
    resizeLarge(s.targets, s.points.size());
    forEachIndex(s.points.size(), [&](size_t k) {
        const size_t vertex = base + s.points[k];
        s.targets[k] = project(points[vertex], newTags[s.points[k]]);
        s.points[k] = vertex;
    });
    return s;
}

/// Appends the points of @a s that their projection moves (target != position in @a points),
/// in order, to @a movers / @a target; returns how many.
size_t appendMoved(const OnSurface& s, const std::vector<Vec3>& points, std::vector<Index>& movers,
                   std::vector<Vec3>& target)
{
    const std::vector<size_t> moved =
        indicesWhere(s.points.size(), [&](size_t k) { return s.targets[k] != points[s.points[k]]; });
    const size_t first = movers.size();
    movers.resize(first + moved.size());
    target.resize(first + moved.size());
    forEachIndex(moved.size(), [&](size_t j) {
        movers[first + j] = Index(s.points[moved[j]]);
        target[first + j] = s.targets[moved[j]];
    });
    return moved.size();
}

/// Per vertex of @a count, whether its boundary quads lie on more than one surface (an
/// interval volume's rim: it stays where the contouring put it, on both).
std::vector<char> onSeveralSurfaces(size_t count, const std::vector<Quad>& quads, const std::vector<int>& tags)
{
    std::vector<int> first(count, -1);
    std::vector<char> several(count, 0);
    for (size_t q = 0; q < quads.size(); ++q) {
        const int t = q < tags.size() ? tags[q] : 0;
        for (Index v : quads[q]) {
            if (first[v] < 0) first[v] = t;
            else if (first[v] != t) several[v] = 1;
        }
    }
    return several;
}

/// The old boundary vertices a refinement settles onto their surface, with their targets
/// appended to @a movers / @a target: flagged (their elements are refined around them), on one
/// surface, on a smooth patch (feature_rank 1, or no such array: a sharp feature vertex stays
/// where its QEF put it), and off that surface. Returns how many.
size_t addSettlingOldVertices(const HexMesh& mesh, const std::vector<char>& flags, const std::vector<int>& oldTags,
                              const SurfaceProjector& project, std::vector<Index>& movers, std::vector<Vec3>& target)
{
    if (!project) return 0;
    const size_t n = mesh.points.size();
    const DataArray* rank = findArray(mesh.pointData, "feature_rank");
    const bool ranked = rank && rank->components == 1 && rank->size() == n;
    const std::vector<char> several = onSeveralSurfaces(n, mesh.boundary, mesh.boundaryTags);
    auto candidate = [&](size_t v) {
        return flags[v] && oldTags[v] >= 0 && !several[v] && !(ranked && rank->values[v] > 1);
    };
    std::vector<size_t> candidates = indicesWhere(n, candidate);
    FilledArray<Vec3> onSurface;
    resizeLarge(onSurface, candidates.size());
    forEachIndex(candidates.size(), [&](size_t k) {
        const size_t v = candidates[k];
        onSurface[k] = project(mesh.points[v], oldTags[v]);
    });
    return appendMoved(OnSurface{std::move(candidates), std::move(onSurface)}, mesh.points, movers, target);
}

/// For each of the @a count boundary quads in @a faceTags, the hex face (6 h + f) it is; the
/// last in hex order if several. size_t(-1) for none.
std::vector<size_t> boundaryOwners(const std::vector<Hex>& hexes, const FaceTags& faceTags, size_t count)
{
    // The latest face found + 1 (0: none), raised by compare-exchange: the same at any schedule.
    std::unique_ptr<std::atomic<size_t>[]> latest(new std::atomic<size_t>[count]);
    forEachIndex(count, [&](size_t q) { latest[q].store(0, std::memory_order_relaxed); });
    forEachIndex(hexes.size(), [&](size_t h) {
        for (int f = 0; f < 6; ++f) {
            std::array<Index, 4> ids{};
            for (int k = 0; k < 4; ++k) ids[k] = hexes[h][kHexFaces[f][k]];
            const auto key = canonicalFace(ids);
            const size_t face = h * 6 + size_t(f) + 1;
            for (auto it = faceTags.find(key[0], key[1], key[2]);
                 it != faceTags.entries.end() && std::get<0>(*it) == key[0] &&
                 std::get<1>(*it) == key[1] && std::get<2>(*it) == key[2];
                 ++it) {
                std::atomic<size_t>& slot = latest[std::get<4>(*it)];
                size_t seen = slot.load(std::memory_order_relaxed);
                while (seen < face && !slot.compare_exchange_weak(seen, face, std::memory_order_relaxed)) {
                }
            }
        }
    });
    std::vector<size_t> owner(count);
    forEachIndex(count, [&](size_t q) { owner[q] = latest[q].load(std::memory_order_relaxed) - 1; });
    return owner;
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
    StageClock clock(&rep.times);
    rep.elementsIn = nHex;
    rep.flaggedIn = countFlags(flags);
    for (char& f : flags) f = f ? 1 : 0;
    rep.passes = convertFlags(mesh.hexes, flags);
    rep.flaggedAfterConversion = countFlags(flags);
    clock.mark("flag conversion");

    std::vector<const HexTemplate*> tmpl = templatesOf(mesh.hexes, flags, hexTemplate);
    const std::vector<char> turned = refine::alternateFaceTemplates(mesh.hexes, flags);
    forEachIndex(nHex, [&](size_t h) {
        if (turned[h]) tmpl[h] = &turnedHexTemplate(flaggedCorners(mesh.hexes[h], flags));
    });
    clock.mark("face template turns");

    // New points: the template points of every hex past its corners (a slot each), sorted and
    // unique.
    std::vector<size_t> slotOffsets;
    NewPoints fresh = templatePoints(
        nHex, tmpl, 8, nPoints,
        [&](size_t h, const auto& point) { return hexPointRecord(mesh.hexes[h], Index(h), point); }, slotOffsets,
        clock);
    const size_t nNew = fresh.size();

    // Boundary edges and faces, with their tags.
    auto tagOf = [&](size_t q) { return mesh.boundaryTags.empty() ? 0 : mesh.boundaryTags[q]; };
    const EdgeTags edgeTags(mesh.boundary, tagOf);
    const FaceTags faceTags(mesh.boundary, tagOf);
    clock.mark("boundary tags");

    // Positions and tags of the new points, then the projections of those on the boundary.
    HexMesh out;
    out.surfaces = mesh.surfaces;
    FilledArray<int> newTags;
    placeNewPoints(
        mesh.points, fresh, [&](const PointRecord& rec) { return hexStencil(rec, mesh.hexes); },
        [&](const PointRecord& rec) {
            if (rec.key.kind == kEdgeKey) return edgeTags.find(rec.key.a, rec.key.b);
            if (rec.key.kind == kFaceKey) {
                auto it = faceTags.find(rec.key.a, rec.key.b, rec.key.c);
                if (it != faceTags.entries.end()) return std::get<3>(*it);
            }
            return -1;
        },
        out.points, newTags);
    const OnSurface onSurface = projectOntoSurfaces(out.points, nPoints, newTags, project);
    clock.mark("new points");

    // Sub-hexes.
    auto localIds = [&](size_t h, std::array<Index, 64>& ids) {
        const size_t points = tmpl[h]->points.size();
        for (int c = 0; c < 8; ++c) ids[c] = mesh.hexes[h][c];
        for (size_t i = 8; i < points; ++i) ids[i] = fresh.idOfSlot(slotOffsets[h] + i - 8);
    };
    const std::vector<size_t> hexOffsets = prefixSums(nHex, [&](size_t h) { return tmpl[h]->hexes.size(); });
    resizeLarge(out.hexes, hexOffsets.back());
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

    clock.mark("sub-hexes");
    // New boundary vertices go onto their surface, and so do the flagged old ones: the
    // contouring kept some off it (a coarse cell's vertex pulled toward its centre to keep its
    // hex valid), and the smaller sub-hexes around them allow a smaller offset.
    const std::vector<int> oldTags = oldSurfaceTags(mesh.pointData, nPoints, mesh.boundary, mesh.boundaryTags);
    std::vector<Index> movers;
    std::vector<Vec3> moverTargets;
    appendMoved(onSurface, out.points, movers, moverTargets);
    rep.projected = movers.size();
    rep.oldProjected = addSettlingOldVertices(mesh, flags, oldTags, project, movers, moverTargets);
    const FilledArray<char> limited = projectWithoutInverting(
        out.points, out.hexes, [&](size_t h, const auto& at) { return hexMinScaledCornerJacobian(out.hexes[h], at); },
        movers, moverTargets);
    rep.projectionLimited = countWhere(rep.projected, [&](size_t i) { return limited[i] != 0; });
    rep.oldProjectionLimited = countWhere(rep.oldProjected, [&](size_t k) { return limited[rep.projected + k] != 0; });
    clock.mark("projection");
    std::tie(rep.invalidAtTemplate, rep.invalidLeft) = repairInvalid(
        out.points, out.hexes,
        [&](size_t h, const auto& at) {
            return std::min(hexMinScaledCornerJacobian(out.hexes[h], at), hexCenterScaledJacobian(out.hexes[h], at));
        },
        [&](size_t h, const auto& at) { return hexCornersAndCentreAbove(out.hexes[h], at, kMinValidCorner); }, nPoints,
        newTags, project);
    clock.mark("repair");

    // Boundary quads: the refined faces of each boundary quad's hex.
    const std::vector<size_t> owner = boundaryOwners(mesh.hexes, faceTags, mesh.boundary.size());
    for (size_t q = 0; q < owner.size(); ++q)
        if (owner[q] == size_t(-1))
            throw std::invalid_argument("refineHexes: boundary quad " + std::to_string(q) +
                                        " is not a face of any hex (the mesh is not conforming)");
    clock.mark("boundary owners");
    const std::vector<size_t> quadOffsets = prefixSums(owner.size(), [&](size_t q) {
        return tmpl[owner[q] / 6]->faces[owner[q] % 6].size();
    });
    resizeLarge(out.boundary, quadOffsets.back());
    resizeLarge(out.boundaryTags, quadOffsets.back());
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

    clock.mark("boundary quads");
    fresh.releaseSlotIds(); // before the point data: their arrays can take its memory
    out.pointData = extendPointData(mesh.pointData, nPoints, fresh,
                                    [&](size_t i) { return hexStencil(fresh.record(i), mesh.hexes); }, newTags,
                                    oldTags);
    out.cellData = repeatCellData(mesh.cellData, nHex, hexOffsets);
    clock.mark("point and cell data");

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
    StageClock clock(&rep.times);
    rep.elementsIn = nQuad;
    rep.flaggedIn = rep.flaggedAfterConversion = countFlags(flags);
    rep.passes = 0;

    const std::vector<const QuadTemplate*> tmpl = templatesOf(mesh.quads, flags, quadTemplate);

    std::vector<size_t> slotOffsets;
    const NewPoints fresh = templatePoints(
        nQuad, tmpl, 4, nPoints,
        [&](size_t q, const auto& point) { return quadPointRecord(mesh.quads[q], Index(q), point); }, slotOffsets,
        clock);
    const size_t nNew = fresh.size();

    const EdgeTags edgeTags(mesh.quads, tagOf);
    clock.mark("boundary tags");

    QuadMesh out;
    out.surfaces = mesh.surfaces;
    FilledArray<int> newTags;
    placeNewPoints(
        mesh.points, fresh, [&](const PointRecord& rec) { return quadStencil(rec, mesh.quads); },
        [&](const PointRecord& rec) {
            return rec.key.kind == kEdgeKey ? edgeTags.find(rec.key.a, rec.key.b) : tagOf(rec.key.a);
        },
        out.points, newTags);
    const OnSurface onSurface = projectOntoSurfaces(out.points, nPoints, newTags, project);
    clock.mark("new points");

    const std::vector<size_t> quadOffsets = prefixSums(nQuad, [&](size_t q) { return tmpl[q]->quads.size(); });
    resizeLarge(out.quads, quadOffsets.back());
    resizeLarge(out.tags, quadOffsets.back());
    FilledArray<Vec3> parentNormal; // per sub-quad, its parent quad's unit normal
    resizeLarge(parentNormal, quadOffsets.back());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nQuad), [&](const tbb::blocked_range<size_t>& r) {
        std::array<Index, 16> ids{};
        for (size_t q = r.begin(); q != r.end(); ++q) {
            const size_t points = tmpl[q]->points.size();
            for (int c = 0; c < 4; ++c) ids[c] = mesh.quads[q][c];
            for (size_t i = 4; i < points; ++i) ids[i] = fresh.idOfSlot(slotOffsets[q] + i - 4);
            size_t o = quadOffsets[q];
            const Vec3 normal = quadOwnNormal(mesh.quads[q], [&](Index v) { return mesh.points[v]; });
            for (const Quad& sub : tmpl[q]->quads) {
                out.tags[o] = tagOf(q);
                parentNormal[o] = normal;
                Quad& dst = out.quads[o++];
                for (int k = 0; k < 4; ++k) dst[k] = ids[sub[k]];
            }
        }
    });
    clock.mark("sub-quads");

    // New vertices go onto the surface as far as every sub-quad stays valid, against its
    // parent's normal (no sub-quad flips over) and against its own (none folds in its plane).
    std::vector<Index> movers;
    std::vector<Vec3> moverTargets;
    rep.projected = appendMoved(onSurface, out.points, movers, moverTargets);
    const auto subQuadWorst = [&](size_t e, const auto& at) {
        const Quad& sub = out.quads[e];
        const double flip = quadMinScaledCornerArea(sub, parentNormal[e], at);
        return std::min(flip, quadMinScaledCornerArea(sub, quadOwnNormal(sub, at), at));
    };
    const FilledArray<char> limited = projectWithoutInverting(out.points, out.quads, subQuadWorst, movers, moverTargets);
    rep.projectionLimited = countWhere(rep.projected, [&](size_t i) { return limited[i] != 0; });
    clock.mark("projection");
    std::tie(rep.invalidAtTemplate, rep.invalidLeft) =
        repairInvalid(out.points, out.quads, subQuadWorst,
                      [&](size_t e, const auto& at) { return subQuadWorst(e, at) > kMinValidCorner; }, nPoints, newTags,
                      project);
    releaseLarge(parentNormal);
    clock.mark("repair");
    out.pointData = extendPointData(mesh.pointData, nPoints, fresh,
                                    [&](size_t i) { return quadStencil(fresh.record(i), mesh.quads); }, newTags,
                                    oldSurfaceTags(mesh.pointData, nPoints, mesh.quads, mesh.tags));
    out.cellData = repeatCellData(mesh.cellData, nQuad, quadOffsets);
    clock.mark("point and cell data");

    rep.elementsOut = out.quads.size();
    rep.newVertices = nNew;
    if (report) *report = rep;
    return out;
}

std::vector<char> flagsInBox(const HexMesh& mesh, const Vec3& lo, const Vec3& hi)
{
    std::vector<char> flags(mesh.points.size(), 0);
    forEachIndex(flags.size(), [&](size_t i) {
        const Vec3& p = mesh.points[i];
        flags[i] = p.x() >= lo.x() && p.y() >= lo.y() && p.z() >= lo.z() && p.x() <= hi.x() &&
                   p.y() <= hi.y() && p.z() <= hi.z();
    });
    return flags;
}

std::vector<char> flagsInSphere(const HexMesh& mesh, const Vec3& center, double radius)
{
    std::vector<char> flags(mesh.points.size(), 0);
    forEachIndex(flags.size(), [&](size_t i) { flags[i] = (mesh.points[i] - center).lengthSqr() <= radius * radius; });
    return flags;
}

} // namespace vdbmesh
