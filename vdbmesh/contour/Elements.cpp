#include "vdbmesh/contour/Elements.h"

#include "vdbmesh/contour/LeafBlock.h"
#include "vdbmesh/core/LargeArrays.h"

#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>

#include <cstdint>
#include <memory>

namespace vdbmesh {
namespace contour {

namespace {

using openvdb::Coord;
using PointLeaves = openvdb::tree::LeafManager<const openvdb::MaskTree>;
using MaskAccessor = openvdb::tree::ValueAccessor<const openvdb::MaskTree>;

/// Counts per leaf of @a points, lets @a allocate size the output for the total, then each leaf
/// fills its own range: the order is the tree's, whatever the thread count. @a makeState makes
/// the per-task state (accessors, blocks) handed to @a count and @a fill, once per range.
template <typename MakeState, typename Count, typename Allocate, typename Fill>
void perLeafInOrder(const openvdb::MaskTree& points, MakeState makeState, Count count, Allocate allocate, Fill fill)
{
    PointLeaves leaves(points);
    const size_t n = leaves.leafCount();
    std::vector<size_t> offsets(n + 1, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
        auto state = makeState();
        for (size_t i = r.begin(); i != r.end(); ++i) offsets[i + 1] = count(state, leaves.leaf(i));
    });
    for (size_t i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
    allocate(offsets[n]);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
        auto state = makeState();
        for (size_t i = r.begin(); i != r.end(); ++i) fill(state, leaves.leaf(i), offsets[i]);
    });
}

const Coord kAxis[3] = {Coord(1, 0, 0), Coord(0, 1, 0), Coord(0, 0, 1)};

/// For the edge from point p to its neighbour in direction d (+x, -x, +y, -y, +z, -z) along
/// axis a, the four cells around it, counter-clockwise seen from +a, as offsets from p: with
/// e0 the edge's lower end (p, or the neighbour for a negative d) and b, c the next axes,
/// e0 - b - c, e0 - c, e0, e0 - b. Worked out once instead of per quad.
struct CellsAroundEdge {
    int offset[6][4][3];
    CellsAroundEdge()
    {
        for (int d = 0; d < 6; ++d) {
            const int a = d / 2, b = (a + 1) % 3, c = (a + 2) % 3;
            int e0[3] = {0, 0, 0};
            if (d & 1) e0[a] = -1;
            for (int k = 0; k < 4; ++k)
                for (int i = 0; i < 3; ++i) offset[d][k][i] = e0[i];
            offset[d][0][b] -= 1;
            offset[d][0][c] -= 1;
            offset[d][1][c] -= 1;
            offset[d][3][b] -= 1;
        }
    }
    const int (&operator[](int d) const)[4][3] { return offset[d]; }
};

const CellsAroundEdge kCellsAroundEdge;

/// Per surface point row (x, y) of a leaf with point rows @a points, the points whose neighbour
/// in direction d (+x, -x, +y, -y, +z, -z) is not material: bit z of out[d].
void openSides(const ZRows& points, unsigned surface, int x, int y, unsigned out[6])
{
    const unsigned row = points(x, y); // bit k: z = k - 1
    out[0] = surface & ~(points(x + 1, y) >> 1);
    out[1] = surface & ~(points(x - 1, y) >> 1);
    out[2] = surface & ~(points(x, y + 1) >> 1);
    out[3] = surface & ~(points(x, y - 1) >> 1);
    out[4] = surface & ~(row >> 2);
    out[5] = surface & ~row;
}

/// A surface leaf's byte row (x, y): its surface points along z.
unsigned surfaceRow(const openvdb::MaskTree::LeafNodeType& leaf, int x, int y)
{
    return leaf.getValueMask().getWord<uint8_t>(openvdb::Index(x * 8 + y));
}

} // namespace

BoundaryQuads buildBoundaryQuads(const Domain& domain, const openvdb::MaskTree& points,
                                 const openvdb::MaskTree& surface, const CellVertices& cells)
{
    BoundaryQuads out;
    for (int d = 0; d < 6; ++d) out.normals[d] = domain.worldNormalOfAxis(d / 2) * (d & 1 ? -1.0 : 1.0);
    struct State {
        MaskAccessor points;
        MaskAccessor cells;
        DomainSampler sampler;
        LeafBlock<openvdb::MaskTree> pointBlock;
        CellIndex::Block cellBlock;
    };
    auto makeState = [&] {
        return std::make_unique<State>(State{MaskAccessor(points), MaskAccessor(*cells.index.cells), DomainSampler(domain), {},
                                             CellIndex::Block(cells.index)});
    };
    auto count = [&](std::unique_ptr<State>& st, const openvdb::MaskTree::LeafNodeType& leaf) {
        st->pointBlock.read(st->points, leaf.origin());
        const ZRows pointRows(st->pointBlock);
        size_t n = 0;
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y) {
                const unsigned row = surfaceRow(leaf, x, y);
                if (!row) continue;
                unsigned open[6];
                openSides(pointRows, row, x, y, open);
                // The six bytes counted at once (without a popcount instruction in the baseline
                // x86-64 target, each count is a library call).
                uint64_t all = 0;
                for (int d = 0; d < 6; ++d) all |= uint64_t(open[d] & 0xFFu) << (8 * d);
                n += size_t(__builtin_popcountll(all));
            }
        return n;
    };
    auto allocate = [&](size_t total) {
        resizeLarge(out.quads, total);
        resizeLarge(out.tags, total);
        resizeLarge(out.side, total);
    };
    // One bounding surface: every non-material point violates it (no sampling needed).
    const bool oneTerm = domain.terms.size() == 1;
    auto fill = [&](std::unique_ptr<State>& st, const openvdb::MaskTree::LeafNodeType& leaf, size_t q) {
        st->pointBlock.read(st->points, leaf.origin());
        const ZRows pointRows(st->pointBlock);
        st->cellBlock.read(st->cells, leaf.origin());
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y) {
                unsigned row = surfaceRow(leaf, x, y);
                if (!row) continue;
                unsigned open[6];
                openSides(pointRows, row, x, y, open);
                for (; row; row &= row - 1) {
                    const int z = __builtin_ctz(row);
                    for (int d = 0; d < 6; ++d) {
                        if (!(open[d] >> z & 1u)) continue;
                        const bool negative = d & 1;
                        Quad quad;
                        for (int k = 0; k < 4; ++k) {
                            const int* o = kCellsAroundEdge[d][k];
                            quad[k] = st->cellBlock.value(x + o[0], y + o[1], z + o[2]);
                        }
                        if (negative != domain.mirrored) std::swap(quad[1], quad[3]);
                        out.quads[q] = quad;
                        if (oneTerm) {
                            out.tags[q] = 0;
                        } else {
                            const Coord outside = leaf.origin().offsetBy(x, y, z) + (negative ? -kAxis[d / 2] : kAxis[d / 2]);
                            out.tags[q] = std::max(0, st->sampler.violated(fine(outside, domain.stride)));
                        }
                        out.side[q] = static_cast<unsigned char>(d);
                        ++q;
                    }
                }
            }
    };
    perLeafInOrder(surface, makeState, count, allocate, fill);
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
    struct State {
        MaskAccessor cells;
        CellIndex::Block cellBlock;
    };
    auto makeState = [&] { return std::make_unique<State>(State{MaskAccessor(*cells.index.cells), CellIndex::Block(cells.index)}); };
    auto count = [](std::unique_ptr<State>&, const openvdb::MaskTree::LeafNodeType& leaf) {
        return size_t(leaf.onVoxelCount());
    };
    Coord corner[8];
    for (int k = 0; k < 8; ++k) corner[k] = kCorner[domain.mirrored ? kMirror[k] : k] - Coord(1);
    auto fill = [&](std::unique_ptr<State>& st, const openvdb::MaskTree::LeafNodeType& leaf, size_t h) {
        st->cellBlock.read(st->cells, leaf.origin());
        for (auto it = leaf.getValueMask().beginOn(); it; ++it, ++h) {
            const openvdb::Index i = it.pos();
            const int x = int(i >> 6), y = int((i >> 3) & 7), z = int(i & 7);
            for (int k = 0; k < 8; ++k)
                hexes[h][k] = st->cellBlock.value(x + corner[k].x(), y + corner[k].y(), z + corner[k].z());
        }
    };
    perLeafInOrder(points, makeState, count, [&](size_t total) { resizeLarge(hexes, total); }, fill);
    return hexes;
}

} // namespace contour
} // namespace vdbmesh
