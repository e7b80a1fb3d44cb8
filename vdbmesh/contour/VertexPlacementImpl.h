/// @file VertexPlacementImpl.h
/// @brief Implementation of VertexPlacement.h (templates on the element kind).
#pragma once

#include "vdbmesh/core/LargeArrays.h"
#include "vdbmesh/core/ParallelIndex.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

namespace vdbmesh {
namespace contour {

namespace internal {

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
    bool operator[](size_t v) const { return mFlags[v].load(std::memory_order_relaxed) != 0; }

private:
    std::unique_ptr<std::atomic<unsigned char>[]> mFlags;
    size_t mSize;
};

/// Marks (1) every boundary vertex of every invalid element of @a elements; returns how many
/// elements are invalid.
template <typename Validity>
size_t markInvalid(const CellVertices& cells, const Validity& valid, const IndexList& elements, Marks& marks)
{
    auto at = [&](Index v) { return cells.positions[v]; };
    return tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, elements.size()), size_t(0),
        [&](const tbb::blocked_range<size_t>& r, size_t bad) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                const size_t e = elements[i];
                if (valid(e, at)) continue;
                ++bad;
                valid.vertices(e, [&](Index v) {
                    if (cells.boundary[v]) marks.set(v);
                });
            }
            return bad;
        },
        [](size_t a, size_t b) { return a + b; });
}

/// The elements of @a elements with a vertex in @a marks, in order: after a pass moved the
/// marked vertices, the only ones whose validity can have changed.
template <typename Validity>
IndexList touching(const IndexList& elements, const Validity& valid, const Marks& marks)
{
    IndexList out;
    out.list = indicesWhere(elements.size(), [&](size_t i) {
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
    const int kHalvings = 30;
    IndexList recheck; // after the first pass: the elements the last moves touched
    for (int pass = 0; pass <= kHalvings; ++pass) {
        if (pass > 0) {
            recheck = internal::touching(movable, valid, marks);
            marks.clear();
        }
        if (internal::markInvalid(cells, valid, pass == 0 ? movable : recheck, marks) == 0) break;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t v = r.begin(); v != r.end(); ++v) {
                if (!marks[v]) continue;
                moved[v] = 1;
                if (!cells.projection.empty()) cells.projection[v] = CellVertices::kProjectLater;
                const Vec3 c = cells.center(domain, v);
                cells.positions[v] = pass == kHalvings ? c : c + 0.5 * (cells.positions[v] - c);
            }
        });
    }
    return countWhere(n, [&](size_t v) { return moved[v] != 0; });
}

template <typename Validity>
ProjectionResult projectOntoSurface(const Domain& domain, CellVertices& cells,
                                    const Validity& valid, const IndexList& movable)
{
    const size_t n = cells.positions.size();
    // Positions before the move, of boundary vertices only (interior ones do not move). When
    // every vertex is a boundary one and the projections were worked out while placing them
    // (a surface at stride 1), each vertex trades its position for its entry of
    // cells.projected, which so keeps the old positions: no copy of its own.
    const IndexList boundary = internal::boundaryVertices(cells);
    const bool inPlace = boundary.all && !cells.projection.empty();
    std::vector<Vec3> copy;
    if (!inPlace) {
        resizeLarge(copy, boundary.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, boundary.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) copy[i] = cells.positions[boundary[i]];
        });
    }
    const double s = domain.stride;
    std::vector<char> onSurface;
    assignLarge(onSurface, n, char(0));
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
            const int term = cells.tag[v];
            const Vec3 lo = cells.cell[v].asVec3d() * s, hi = lo + Vec3(s);
            Vec3 x = cells.positions[v];
            Vec3 grad;
            double g = sampler.valueAndGradient(term, domain.worldToIndex(x), grad);
            const double g0 = std::abs(g);
            for (int step = 0; step < kProjectionSteps && std::abs(g) > tolerance; ++step) {
                if (!projectionStep(x, g, grad)) break;
                g = sampler.valueAndGradient(term, domain.worldToIndex(x), grad);
            }
            const Vec3 at = domain.worldToIndex(x);
            const bool inside = at.x() >= lo.x() && at.y() >= lo.y() && at.z() >= lo.z() &&
                                at.x() <= hi.x() && at.y() <= hi.y() && at.z() <= hi.z();
            if (inside && std::isfinite(g) && std::abs(g) <= g0) {
                cells.positions[v] = x;
                onSurface[v] = std::abs(g) <= tolerance;
            }
        }
    });
    // Indexed like boundary (all: by vertex).
    const Vec3* before = inPlace ? cells.projected.data() : copy.data();
    // Undo the moves around elements they invert, until none is inverted. Each pass undoes at
    // least one move (the positions before were valid), so this ends.
    internal::Marks marks(n);
    std::vector<char> reverted;
    assignLarge(reverted, n, char(0));
    IndexList recheck; // after the first pass: the elements the last reverts touched
    for (bool first = true;; first = false) {
        if (!first) {
            recheck = internal::touching(movable, valid, marks);
            marks.clear();
        }
        if (internal::markInvalid(cells, valid, first ? movable : recheck, marks) == 0) break;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, boundary.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                const size_t v = boundary[i];
                if (!marks[v]) continue;
                cells.positions[v] = before[i];
                reverted[v] = 1;
            }
        });
    }
    ProjectionResult result;
    result.moved = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, boundary.size()), size_t(0),
        [&](const tbb::blocked_range<size_t>& r, size_t m) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                const size_t v = boundary[i];
                m += size_t(onSurface[v] && !reverted[v]);
            }
            return m;
        },
        [](size_t a, size_t b) { return a + b; });
    result.kept = boundary.size() - result.moved;
    return result;
}

} // namespace contour
} // namespace vdbmesh
