#include "vdbmesh/contour/Elements.h"

#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>

namespace vdbmesh {
namespace contour {

namespace {

using openvdb::Coord;
using PointLeaves = openvdb::tree::LeafManager<const openvdb::MaskTree>;
using PointAccessor = openvdb::tree::ValueAccessor<const openvdb::MaskTree>;
using CellAccessor = openvdb::tree::ValueAccessor<const openvdb::UInt32Tree>;

/// Counts per leaf of @a points, lets @a allocate size the output for the total, then each leaf
/// fills its own range: the order is the tree's, whatever the thread count.
template <typename Count, typename Allocate, typename Fill>
void perLeafInOrder(const openvdb::MaskTree& points, Count count, Allocate allocate, Fill fill)
{
    PointLeaves leaves(points);
    const size_t n = leaves.leafCount();
    std::vector<size_t> offsets(n + 1, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) offsets[i + 1] = count(leaves.leaf(i));
    });
    for (size_t i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
    allocate(offsets[n]);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) fill(leaves.leaf(i), offsets[i]);
    });
}

const Coord kAxis[3] = {Coord(1, 0, 0), Coord(0, 1, 0), Coord(0, 0, 1)};

} // namespace

BoundaryQuads buildBoundaryQuads(const Domain& domain, const openvdb::MaskTree& points,
                                 const openvdb::MaskTree& surface, const CellVertices& cells)
{
    BoundaryQuads out;
    auto count = [&](const openvdb::MaskTree::LeafNodeType& leaf) {
        PointAccessor acc(points);
        size_t n = 0;
        for (auto it = leaf.cbeginValueOn(); it; ++it)
            for (int d = 0; d < 6; ++d)
                n += !acc.isValueOn(it.getCoord() + (d & 1 ? -kAxis[d / 2] : kAxis[d / 2]));
        return n;
    };
    auto allocate = [&](size_t total) {
        out.quads.resize(total);
        out.tags.resize(total);
        out.outward.resize(total);
    };
    auto fill = [&](const openvdb::MaskTree::LeafNodeType& leaf, size_t q) {
        PointAccessor acc(points);
        CellAccessor cellAcc(*cells.index);
        DomainSampler sampler(domain);
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
            const Coord p = it.getCoord();
            for (int d = 0; d < 6; ++d) {
                const int a = d / 2;
                const bool negative = d & 1;
                const Coord outside = p + (negative ? -kAxis[a] : kAxis[a]);
                if (acc.isValueOn(outside)) continue;
                // The four cells around edge p-outside, counter-clockwise seen from +a.
                const Coord e0 = negative ? outside : p;
                const Coord b = kAxis[(a + 1) % 3], c = kAxis[(a + 2) % 3];
                const Coord around[4] = {e0 - b - c, e0 - c, e0, e0 - b};
                Quad quad;
                for (int k = 0; k < 4; ++k) quad[k] = cellAcc.getValue(around[k]);
                if (negative != domain.mirrored) std::swap(quad[1], quad[3]);
                out.quads[q] = quad;
                out.tags[q] = std::max(0, sampler.violated(fine(outside, domain.stride)));
                out.outward[q] = domain.worldNormalOfAxis(a) * (negative ? -1.0 : 1.0);
                ++q;
            }
        }
    };
    perLeafInOrder(surface, count, allocate, fill);
    return out;
}

std::vector<Hex> buildHexes(const Domain& domain, const openvdb::MaskTree& points,
                            const CellVertices& cells)
{
    std::vector<Hex> hexes;
    // Canonical order: bottom face counter-clockwise from +z, then the top face.
    static const Coord kCorner[8] = {Coord(0, 0, 0), Coord(1, 0, 0), Coord(1, 1, 0), Coord(0, 1, 0),
                                     Coord(0, 0, 1), Coord(1, 0, 1), Coord(1, 1, 1), Coord(0, 1, 1)};
    static const int kMirror[8] = {0, 3, 2, 1, 4, 7, 6, 5};
    auto count = [](const openvdb::MaskTree::LeafNodeType& leaf) { return size_t(leaf.onVoxelCount()); };
    auto fill = [&](const openvdb::MaskTree::LeafNodeType& leaf, size_t h) {
        CellAccessor cellAcc(*cells.index);
        for (auto it = leaf.cbeginValueOn(); it; ++it, ++h) {
            const Coord base = it.getCoord() - Coord(1);
            for (int k = 0; k < 8; ++k)
                hexes[h][k] = cellAcc.getValue(base + kCorner[domain.mirrored ? kMirror[k] : k]);
        }
    };
    perLeafInOrder(points, count, [&](size_t total) { hexes.resize(total); }, fill);
    return hexes;
}

} // namespace contour
} // namespace vdbmesh
