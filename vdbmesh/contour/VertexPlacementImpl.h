/// @file VertexPlacementImpl.h
/// @brief Implementation of VertexPlacement.h (templates on the element kind).
#pragma once

#include "vdbmesh/core/LargeArrays.h"
#include "vdbmesh/core/ParallelIndex.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

namespace vdbmesh {
namespace contour {

namespace internal {

/// Halvings of a vertex's distance to its cell centre before it goes onto the centre (where
/// every element is valid).
constexpr int kHalvings = 30;

/// Pulls toward the cell centre, each projected onto the surface again, before a boundary
/// vertex whose elements stay invalid goes onto the centre (revertUntilValid). Projections
/// from further pulls land where the last one did: on the radius-400 bunny's level-1 hexes,
/// none of the 53,000 vertices that reached the surface got there after more than 4 pulls,
/// while pairs of vertices kept each other's hexes invalid, projected and pulled back in
/// turn, for 60 more passes (each a scan of all boundary hexes) until the 30th pull.
constexpr int kProjectedPulls = 4;

/// @a p moved halfway toward the cell centre @a c, or onto it once @a halvings reach kHalvings.
inline Vec3 towardCentre(const Vec3& c, const Vec3& p, int halvings)
{
    return halvings >= kHalvings ? c : c + 0.5 * (p - c);
}

/// One flag per vertex, set from parallel loops; first touched (and cleared) in parallel.
class Marks {
public:
    explicit Marks(size_t n) : mFlags(new std::atomic<unsigned char>[n]), mSize(n)
    {
        adviseHugePages(mFlags.get(), n);
        clear();
    }
    void clear()
    {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, mSize), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t v = r.begin(); v != r.end(); ++v) mFlags[v].store(0, std::memory_order_relaxed);
        });
    }
    void set(size_t v) { mFlags[v].store(1, std::memory_order_relaxed); }
    /// Clears the flags of @a vertices only (the ones set since the last clear).
    void clear(const std::vector<size_t>& vertices)
    {
        for (size_t v : vertices) mFlags[v].store(0, std::memory_order_relaxed);
    }
    bool operator[](size_t v) const { return mFlags[v].load(std::memory_order_relaxed) != 0; }

private:
    std::unique_ptr<std::atomic<unsigned char>[]> mFlags;
    size_t mSize;
};

/// The boundary vertices of the invalid elements of @a elements, sorted, each once, and set in
/// @a marks. Invalid elements are few after the first pass (a few hundred of half a million
/// quads), so the passes work on this list instead of on every vertex.
template <typename Validity>
std::vector<size_t> markInvalid(const CellVertices& cells, const Validity& valid, const IndexList& elements,
                                Marks& marks)
{
    auto at = [&](Index v) -> const Vec3& { return cells.positions[v]; };
    const std::vector<size_t> bad =
        sparseIndicesWhere(elements.size(), [&](size_t i) { return !valid(elements[i], at); });
    std::vector<size_t> vertices;
    for (size_t i : bad)
        valid.vertices(elements[i], [&](Index v) {
            if (cells.boundary[v]) vertices.push_back(v);
        });
    tbb::parallel_sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
    for (size_t v : vertices) marks.set(v);
    return vertices;
}

/// The elements of @a elements with a vertex in @a marks, in order: after a pass moved the
/// marked vertices, the only ones whose validity can have changed.
template <typename Validity>
IndexList touching(const IndexList& elements, const Validity& valid, const Marks& marks)
{
    IndexList out;
    out.list = sparseIndicesWhere(elements.size(), [&](size_t i) {
        bool hit = false;
        valid.vertices(elements[i], [&](Index v) { hit |= marks[v]; });
        return hit;
    });
    // Positions in @a elements to the elements themselves (still in order).
    forEachIndex(out.list.size(), [&](size_t k) { out.list[k] = elements[out.list[k]]; });
    out.count = out.list.size();
    return out;
}

/// The boundary vertices, in order (all of them for a surface mesh).
inline IndexList boundaryVertices(const CellVertices& cells)
{
    IndexList out;
    out.count = cells.positions.size();
    out.all = cells.boundaryCount == out.count;
    if (out.all) return out;
    reserveLarge(out.list, cells.boundaryCount);
    for (size_t v = 0; v < out.count; ++v)
        if (cells.boundary[v]) out.list.push_back(v);
    return out;
}

} // namespace internal

template <typename Validity>
IndexList movableElements(const CellVertices& cells, const Validity& valid, size_t elementCount)
{
    IndexList out;
    out.count = elementCount;
    // Every vertex on the boundary (a surface mesh): every element is movable.
    out.all = cells.boundaryCount == cells.positions.size();
    if (out.all) return out;
    out.list = indicesWhere(elementCount, [&](size_t e) {
        bool movable = false;
        valid.vertices(e, [&](Index v) { movable |= cells.boundary[v] != 0; });
        return movable;
    });
    return out;
}

template <typename Validity>
size_t keepValid(const Domain& domain, CellVertices& cells, const Validity& valid, const IndexList& movable)
{
    const size_t n = cells.positions.size();
    internal::Marks marks(n);
    std::vector<char> moved;
    assignLarge(moved, n, char(0));
    IndexList recheck; // after the first pass: the elements the last moves touched
    std::vector<size_t> marked;
    for (int pass = 0; pass <= internal::kHalvings; ++pass) {
        if (pass > 0) {
            recheck = internal::touching(movable, valid, marks);
            marks.clear(marked);
        }
        marked = internal::markInvalid(cells, valid, pass == 0 ? movable : recheck, marks);
        if (marked.empty()) break;
        forEachIndex(marked.size(), [&](size_t k) {
            const size_t v = marked[k];
            moved[v] = 1;
            if (!cells.projection.empty()) cells.projection[v] = CellVertices::kProjectLater;
            const Vec3 c = cells.center(domain, v);
            cells.positions[v] = internal::towardCentre(c, cells.positions[v], pass);
        });
    }
    return countWhere(n, [&](size_t v) { return moved[v] != 0; });
}

namespace internal {

/// Newton steps from @a x onto boundary vertex @a v's surface (along the gradient, world space);
/// true, with @a x moved and @a on set when it lies on the surface within @a tolerance, where
/// the end point stays in the vertex's cell and is no further from the surface.
inline bool newtonOntoSurface(const Domain& domain, const DomainSampler& sampler, const CellVertices& cells,
                              size_t v, double tolerance, Vec3& x, bool& on)
{
    const double s = domain.stride;
    const int term = cells.tag[v];
    const Vec3 lo = cells.cell[v].asVec3d() * s, hi = lo + Vec3(s);
    Vec3 y = x;
    Vec3 grad;
    double g = sampler.valueAndGradient(term, domain.worldToIndex(y), grad);
    const double g0 = std::abs(g);
    for (int step = 0; step < kProjectionSteps && std::abs(g) > tolerance; ++step) {
        if (!projectionStep(y, g, grad)) break;
        g = sampler.valueAndGradient(term, domain.worldToIndex(y), grad);
    }
    const Vec3 at = domain.worldToIndex(y);
    const bool inside = at.x() >= lo.x() && at.y() >= lo.y() && at.z() >= lo.z() && at.x() <= hi.x() &&
                        at.y() <= hi.y() && at.z() <= hi.z();
    if (!(inside && std::isfinite(g) && std::abs(g) <= g0)) return false;
    x = y;
    on = std::abs(g) <= tolerance;
    return true;
}

/// Boundary vertices, their positions before projection and whether each now lies on its
/// surface.
struct Projected {
    IndexList boundary;
    std::vector<Vec3> copy;   ///< positions before (when not kept in cells.projected)
    Vec3* before = nullptr;   ///< indexed like boundary
    std::vector<char> onSurface;
};

/// Moves every boundary vertex to its projection (worked out while it was placed, or Newton
/// steps here), inside its cell; keeps the old positions in the result (settleOntoSurface's first half).
inline Projected projectBoundary(const Domain& domain, CellVertices& cells)
{
    Projected out;
    const size_t n = cells.positions.size();
    // Positions before the move, of boundary vertices only (interior ones do not move). When
    // every vertex is a boundary one and the projections were worked out while placing them
    // (a surface at stride 1), each vertex trades its position for its entry of
    // cells.projected, which so keeps the old positions: no copy of its own.
    out.boundary = boundaryVertices(cells);
    const IndexList& boundary = out.boundary;
    const bool inPlace = boundary.all && !cells.projection.empty();
    if (!inPlace) {
        resizeLarge(out.copy, boundary.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, boundary.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) out.copy[i] = cells.positions[boundary[i]];
        });
    }
    assignLarge(out.onSurface, n, char(0));
    std::vector<char>& onSurface = out.onSurface;
    const double tolerance = projectionTolerance(domain);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, boundary.size()), [&](const tbb::blocked_range<size_t>& r) {
        DomainSampler sampler(domain);
        for (size_t i = r.begin(); i != r.end(); ++i) {
            const size_t v = boundary[i];
            const signed char done = cells.projection.empty() ? CellVertices::kProjectLater : cells.projection[v];
            const bool keeps = cells.tag[v] < 0 || done == CellVertices::kProjectionRejected;
            // Worked out while the vertex was placed (and it has not moved since).
            const bool worked = !keeps && done != CellVertices::kProjectLater;
            if (inPlace && worked) std::swap(cells.positions[v], cells.projected[v]);
            else if (inPlace) cells.projected[v] = cells.positions[v];
            if (keeps) continue;
            if (worked) {
                if (!inPlace) cells.positions[v] = cells.projected[v];
                onSurface[v] = done == CellVertices::kProjectedOn;
                continue;
            }
            bool on = false;
            if (newtonOntoSurface(domain, sampler, cells, v, tolerance, cells.positions[v], on)) onSurface[v] = on;
        }
    });
    out.before = inPlace ? cells.projected.data() : out.copy.data();
    return out;
}

/// Puts the boundary vertices of invalid elements of @a movable back to @a before (indexed like
/// @a boundary) until none is invalid. A vertex already back there and still in an invalid
/// element moves, with its entry of @a before, halfway toward its cell centre and is
/// projected again from there (@a onSurface updated), back to the pulled point if that too is
/// invalid; after kProjectedPulls such pulls it goes onto the centre, where every element is
/// valid, so this ends too. @a reverted (per vertex) marks the vertices at @a before,
/// @a halvings counts the pulls.
template <typename Validity>
void revertUntilValid(const Domain& domain, CellVertices& cells, const Validity& valid, const IndexList& movable,
                      const IndexList& boundary, Vec3* before, std::vector<char>& reverted,
                      std::vector<unsigned char>& halvings, std::vector<char>& onSurface)
{
    const double tolerance = projectionTolerance(domain);
    const size_t n = cells.positions.size();
    Marks marks(n);
    assignLarge(reverted, n, char(0));
    assignLarge(halvings, n, (unsigned char)0);
    IndexList recheck; // after the first pass: the elements the last changes touched
    std::vector<size_t> marked;
    // Every change is a step toward the centre, so a few passes settle real meshes; the bound
    // only guards against a map under which cell centres would not give valid elements.
    const int kMaxPasses = 1000;
    for (int pass = 0; pass < kMaxPasses; ++pass) {
        const bool first = pass == 0;
        if (!first) {
            recheck = touching(movable, valid, marks);
            marks.clear(marked);
        }
        marked = markInvalid(cells, valid, first ? movable : recheck, marks);
        if (marked.empty()) break;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, marked.size()), [&](const tbb::blocked_range<size_t>& r) {
            DomainSampler sampler(domain);
            for (size_t k = r.begin(); k != r.end(); ++k) {
                const size_t v = marked[k];
                // Its place in @a boundary (the sorted boundary vertices).
                const size_t i = boundary.all ? v
                                              : size_t(std::lower_bound(boundary.list.begin(), boundary.list.end(), v) -
                                                       boundary.list.begin());
                if (!reverted[v]) {
                    cells.positions[v] = before[i];
                    reverted[v] = 1;
                    continue;
                }
                // Back already: pulled toward the centre, then projected again from there.
                const Vec3 c = cells.center(domain, v);
                const bool last = halvings[v] >= kProjectedPulls;
                before[i] = last ? c : towardCentre(c, before[i], halvings[v]);
                halvings[v] = (unsigned char)std::min(int(halvings[v]) + 1, 255);
                Vec3 x = before[i];
                bool on = false;
                if (!last && cells.tag[v] >= 0 && newtonOntoSurface(domain, sampler, cells, v, tolerance, x, on)) {
                    cells.positions[v] = x;
                    reverted[v] = 0;
                    onSurface[v] = on;
                } else {
                    cells.positions[v] = before[i];
                }
            }
        });
    }
}

} // namespace internal

template <typename Validity>
SettleResult settleOntoSurface(const Domain& domain, CellVertices& cells, const Validity& valid,
                               const IndexList& movable)
{
    internal::Projected projected = internal::projectBoundary(domain, cells);
    const IndexList& boundary = projected.boundary;
    std::vector<char> reverted;
    std::vector<unsigned char> halvings;
    internal::revertUntilValid(domain, cells, valid, movable, boundary, projected.before, reverted, halvings,
                               projected.onSurface);
    SettleResult result;
    result.moved = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, boundary.size()), size_t(0),
        [&](const tbb::blocked_range<size_t>& r, size_t m) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                const size_t v = boundary[i];
                m += size_t(projected.onSurface[v] && !reverted[v]);
            }
            return m;
        },
        [](size_t a, size_t b) { return a + b; });
    result.kept = boundary.size() - result.moved;
    result.pulled = countWhere(cells.positions.size(), [&](size_t v) { return halvings[v] != 0; });
    return result;
}

} // namespace contour
} // namespace vdbmesh
