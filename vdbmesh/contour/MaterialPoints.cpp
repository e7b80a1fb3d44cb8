#include "vdbmesh/contour/MaterialPoints.h"

#include "vdbmesh/contour/LeafBlock.h"

#include "vdbmesh/core/Error.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>

#ifdef __SSE2__
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <vector>

namespace vdbmesh {
namespace contour {

namespace {

using openvdb::Coord;
using openvdb::CoordBBox;
using FloatTree = openvdb::FloatTree;

using LowerMaskNode = LowerNodeOf<openvdb::MaskTree>;

/// Links lowest internal nodes made apart (in parallel) into @a points, each under its upper
/// node (made where missing); null entries are skipped. Each origin at most once.
void linkLowerNodes(openvdb::MaskTree& points, std::vector<std::unique_ptr<LowerMaskNode>>& made)
{
    using MaskUpper = openvdb::MaskTree::RootNodeType::ChildNodeType;
    auto& root = points.root();
    for (auto& lower : made) {
        if (!lower) continue;
        MaskUpper* upper = root.probeNode<MaskUpper>(lower->origin());
        if (!upper) {
            upper = new MaskUpper(lower->origin(), false, false);
            root.addChild(upper);
        }
        upper->addChild(lower.release());
    }
}

int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
int ceilDiv(int a, int b) { return -floorDiv(-a, b); }

/// Coarse points whose fine position lies in the fine box @a fine.
CoordBBox coarseBoxOf(const CoordBBox& fine, int stride)
{
    return CoordBBox(Coord(ceilDiv(fine.min().x(), stride), ceilDiv(fine.min().y(), stride),
                           ceilDiv(fine.min().z(), stride)),
                     Coord(floorDiv(fine.max().x(), stride), floorDiv(fine.max().y(), stride),
                           floorDiv(fine.max().z(), stride)));
}

/// True when fine point @a o is a point of the coarse grid of stride @a s (a power of 2): an
/// aligned block of voxels at most @a s wide (a leaf, a tile) holds a coarse point only at its
/// origin, and only when this bit test passes there; no divisions.
bool onCoarseGrid(const Coord& o, int s) { return ((o.x() | o.y() | o.z()) & (s - 1)) == 0; }

/// The float that decides, for every float v, double(v) < iso (@a below: v < bound) or
/// double(v) > iso (v > bound): iso rounded up, or down, to a float. With it the leaf test
/// compares floats, four at a time, and gives the double test's answers exactly.
float floatBound(double iso, bool below)
{
    float bound = float(iso);
    if (below && double(bound) < iso) bound = std::nextafter(bound, std::numeric_limits<float>::infinity());
    if (!below && double(bound) > iso) bound = std::nextafter(bound, -std::numeric_limits<float>::infinity());
    return bound;
}

/// Bit b set when v[b] is below (@a Below) or above @a bound, for b < 64.
template <bool Below> uint64_t sideBits(const float* v, float bound)
{
    uint64_t bits = 0;
#ifdef __SSE2__
    const __m128 b = _mm_set1_ps(bound);
    for (int q = 0; q < 16; ++q) {
        const __m128 x = _mm_loadu_ps(v + 4 * q);
        bits |= uint64_t(_mm_movemask_ps(Below ? _mm_cmplt_ps(x, b) : _mm_cmpgt_ps(x, b))) << (4 * q);
    }
#else
    for (int i = 0; i < 64; ++i) bits |= uint64_t(Below ? v[i] < bound : v[i] > bound) << i;
#endif
    return bits;
}

/// Material mask of a fine leaf's values @a data for grid terms only: sign (F - iso) < 0 for
/// every term, i.e. F below iso (sign 1) or above it (sign -1).
openvdb::util::NodeMask<3> materialOfLeaf(const Domain& domain, const float* data)
{
    openvdb::util::NodeMask<3> material;
    material.setOn();
    for (const Term& t : domain.terms) {
        const bool below = t.sign > 0.0;
        const float bound = floatBound(t.iso, below);
        for (openvdb::Index w = 0; w < 8; ++w)
            material.getWord<uint64_t>(w) &= below ? sideBits<true>(data + 64 * w, bound)
                                                   : sideBits<false>(data + 64 * w, bound);
    }
    return material;
}

/// classifyLeafPoints at stride 1 with grid terms only: each grid leaf is the point leaf at
/// the same origin. The point leaves are made, classified and gathered under their parent
/// nodes in parallel, one grid node (128^3 voxels) per task, so that the nodes' tables are
/// zero-filled in parallel too; only the parents are linked into the tree serially.
void classifyFineLeaves(const Domain& domain, const FloatTree& tree, openvdb::MaskTree& points)
{
    using MaskLeaf = openvdb::MaskTree::LeafNodeType;
    using FineLower = FloatTree::RootNodeType::ChildNodeType::ChildNodeType;
    std::vector<const FineLower*> fine;
    tree.getNodes(fine);
    std::vector<std::unique_ptr<LowerMaskNode>> made(fine.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, fine.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t n = r.begin(); n != r.end(); ++n) {
            if (fine[n]->getChildMask().isOff()) continue; // tiles only: the tile pass's
            made[n] = std::make_unique<LowerMaskNode>(fine[n]->origin(), false, false);
            for (auto leaf = fine[n]->cbeginChildOn(); leaf; ++leaf) {
                auto points = std::make_unique<MaskLeaf>(leaf->origin());
                points->setValueMask(materialOfLeaf(domain, leaf->buffer().data()));
                made[n]->addLeaf(points.release());
            }
        }
    });
    linkLowerNodes(points, made);
}

/// The coarse points of every leaf of @a tree, classified in place: the mask leaves that cover
/// them are created first (serially, one per coarse leaf), then each fills its own voxels in
/// parallel, so no thread writes another's leaf and nothing is collected in between.
/// (At stride 1 with grid terms only: classifyFineLeaves.)
void classifyLeafPoints(const Domain& domain, const FloatTree& tree, openvdb::MaskTree& points)
{
    const int s = domain.stride;
    bool gridOnly = true;
    for (const Term& t : domain.terms) gridOnly &= t.kind == Term::Kind::Grid;
    if (s == 1 && gridOnly) return classifyFineLeaves(domain, tree, points);
    {
        openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(points);
        constexpr int kLeafDim = int(FloatTree::LeafNodeType::DIM);
        // A stride of a leaf or more: a leaf holds a coarse point only at its origin, so only
        // the leaves there are looked at (the tree's leaf iterator over every leaf of a
        // radius-1000 sphere took 0.02 s for each level the level choice measures).
        if (s >= kLeafDim) {
            std::vector<const LowerNodeOf<FloatTree>*> nodes;
            tree.getNodes(nodes);
            for (const auto* node : nodes)
                forEachSlotOnGrid(*node, s, [&](openvdb::Index n) {
                    if (!node->isChildMaskOn(n)) return;
                    const Coord f = node->offsetToGlobalCoord(n);
                    acc.touchLeaf(Coord(f.x() / s, f.y() / s, f.z() / s));
                });
        } else {
            for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
                const CoordBBox box = coarseBoxOf(leaf->getNodeBoundingBox(), s);
                if (box.empty()) continue;
                const int d = openvdb::MaskTree::LeafNodeType::DIM;
                for (int x = box.min().x() & ~(d - 1); x <= box.max().x(); x += d)
                    for (int y = box.min().y() & ~(d - 1); y <= box.max().y(); y += d)
                        for (int z = box.min().z() & ~(d - 1); z <= box.max().z(); z += d)
                            acc.touchLeaf(Coord(x, y, z));
            }
        }
    }
    openvdb::tree::LeafManager<openvdb::MaskTree> leaves(points);
    tbb::parallel_for(leaves.leafRange(), [&](const openvdb::tree::LeafManager<openvdb::MaskTree>::LeafRange& r) {
        DomainSampler sampler(domain);
        openvdb::FloatGrid::ConstAccessor acc = domain.grid->getConstAccessor();
        for (auto leaf = r.begin(); leaf; ++leaf) {
            // Grid values straight from the leaf buffers (one probe per fine leaf visited).
            Coord cachedOrigin = Coord::max();
            const float* data = nullptr;
            float tile = 0.0f;
            openvdb::util::NodeMask<3> material;
            for (openvdb::Index i = 0; i < openvdb::MaskTree::LeafNodeType::SIZE; ++i) {
                const Coord f = fine(leaf->offsetToGlobalCoord(i), s);
                const Coord origin(f.x() & ~7, f.y() & ~7, f.z() & ~7);
                if (origin != cachedOrigin) {
                    cachedOrigin = origin;
                    const FloatTree::LeafNodeType* fineLeaf = acc.probeConstLeaf(f);
                    data = fineLeaf ? fineLeaf->buffer().data() : nullptr;
                    if (!data) tile = acc.getValue(f);
                }
                const float v = data ? data[FloatTree::LeafNodeType::coordToOffset(f)] : tile;
                if (sampler.violated(f, v) < 0) material.setOn(i);
            }
            leaf->setValueMask(material);
        }
    });
}

/// Points of a box (coarse), scanned in parallel over z slabs, for domains the tree alone
/// does not bound (the exterior up to an outer sphere).
void collectBox(const Domain& domain, const CoordBBox& box, openvdb::MaskTree& points)
{
    const int nz = box.dim().z();
    std::vector<std::vector<Coord>> slabs(size_t(std::max(nz, 0)));
    tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& r) {
        DomainSampler sampler(domain);
        for (int k = r.begin(); k != r.end(); ++k) {
            const int z = box.min().z() + k;
            for (int y = box.min().y(); y <= box.max().y(); ++y)
                for (int x = box.min().x(); x <= box.max().x(); ++x) {
                    const Coord c(x, y, z);
                    if (sampler.violated(fine(c, domain.stride)) < 0) slabs[k].push_back(c);
                }
        }
    });
    openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(points);
    for (const auto& slab : slabs)
        for (const Coord& c : slab) acc.setValueOn(c);
}

/// For a leaf-sized tile and its neighbour leaf in direction o (step (o % 3 - 1, o / 3 % 3 - 1,
/// o / 9 - 1)): the neighbour's points within one of the tile, as a mask of that leaf.
const std::array<openvdb::util::NodeMask<3>, 27>& borderLayers()
{
    static const std::array<openvdb::util::NodeMask<3>, 27> table = [] {
        std::array<openvdb::util::NodeMask<3>, 27> t;
        for (int o = 0; o < 27; ++o) {
            const int step[3] = {o % 3 - 1, (o / 3) % 3 - 1, o / 9 - 1};
            for (openvdb::Index i = 0; i < 512; ++i) {
                const int local[3] = {int(i >> 6), int((i >> 3) & 7), int(i & 7)};
                bool near = true;
                for (int a = 0; a < 3; ++a) near &= step[a] == 0 || local[a] == (step[a] > 0 ? 0 : 7);
                if (near) t[size_t(o)].setOn(i);
            }
        }
        return t;
    }();
    return table;
}

/// Every point of @a part is on in @a mask.
bool allOn(const openvdb::util::NodeMask<3>& mask, const openvdb::util::NodeMask<3>& part)
{
    for (openvdb::Index w = 0; w < 8; ++w)
        if ((mask.getWord<uint64_t>(w) & part.getWord<uint64_t>(w)) != part.getWord<uint64_t>(w)) return false;
    return true;
}

/// Makes explicit (leaf voxels) the tile points that touch a non-material point (26-neighbours),
/// so that every point next to the boundary is a leaf voxel and surfaces are found by visiting
/// leaves only. Costs the tiles' surface, not their volume; a tile's side that faces a material
/// tile at least as large is skipped whole, so the cost is that of the surface, not of the
/// tiles' own borders deep inside the material.
void voxelizeTileBorders(openvdb::MaskTree& points)
{
    using MaskLeaf = openvdb::MaskTree::LeafNodeType;
    using LowerNode = LowerNodeOf<openvdb::MaskTree>;
    struct Tile {
        CoordBBox box;
        int depth; ///< tree depth holding the tile (root 0): smaller is larger
    };
    std::vector<Tile> tiles;
    auto it = points.cbeginValueOn();
    it.setMaxDepth(it.getLeafDepth() - 1); // tiles only, not every leaf voxel
    for (; it; ++it) tiles.push_back({it.getBoundingBox(), int(it.getLeafDepth() - it.getLevel())});
    // Found in parallel (reads only), set serially (the tree is edited).
    std::vector<std::vector<Coord>> touched(tiles.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, tiles.size()), [&](const tbb::blocked_range<size_t>& r) {
        openvdb::tree::ValueAccessor<const openvdb::MaskTree> acc(points);
        for (size_t i = r.begin(); i != r.end(); ++i) {
            const Tile& t = tiles[i];
            std::vector<Coord>& touch = touched[i];
            const CoordBBox& b = t.box;
            const int dim = b.dim().x();
            CoordBBox shell = b;
            shell.expand(1);
            // A leaf-sized tile (most): its neighbours in the same internal node are read from
            // that node's table, and a neighbour leaf's points from its mask.
            const LowerNode* node = dim == int(MaskLeaf::DIM) ? acc.probeConstNode<LowerNode>(b.min()) : nullptr;
            const CoordBBox nodeBox = node ? node->getNodeBoundingBox() : CoordBBox();
            for (int o = 0; o < 27; ++o) {
                const Coord step(o % 3 - 1, (o / 3) % 3 - 1, o / 9 - 1);
                if (step == Coord(0)) continue;
                const Coord shift(step.x() * dim, step.y() * dim, step.z() * dim);
                const CoordBBox side(b.min() + shift, b.max() + shift);
                const MaskLeaf* leaf = nullptr; // the neighbour, when it is a leaf found so
                if (node && nodeBox.isInside(side.min())) {
                    // A leaf (deeper than the tile: scanned) or a tile of the tile's own size.
                    const openvdb::Index n = LowerNode::coordToOffset(side.min());
                    leaf = leafChildAt(*node, n);
                    if (!leaf && node->isValueMaskOn(n)) continue;
                } else {
                    const int depth = acc.getValueDepth(side.min());
                    if (depth >= 0 && depth <= t.depth && acc.isValueOn(side.min())) continue;
                }
                if (leaf && allOn(leaf->getValueMask(), borderLayers()[size_t(o)])) continue;
                CoordBBox part = shell;
                part.intersect(side);
                for (auto q = part.begin(); q; ++q) {
                    if (leaf ? leaf->isValueOn(*q) : acc.isValueOn(*q)) continue;
                    // *q is outside: every tile point within one of it touches it.
                    CoordBBox near((*q).offsetBy(-1), (*q).offsetBy(1));
                    near.intersect(b);
                    for (auto n = near.begin(); n; ++n) touch.push_back(*n);
                }
            }
        }
    });
    openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(points);
    for (const auto& touch : touched)
        for (const Coord& c : touch) acc.setValueOn(c);
}

/// @a points with the explicit voxels @a voxelize asks for.
openvdb::MaskTree::Ptr voxelized(openvdb::MaskTree::Ptr points, Voxelize voxelize)
{
    if (voxelize == Voxelize::All) points->voxelizeActiveTiles();
    else if (voxelize == Voxelize::Boundary) voxelizeTileBorders(*points);
    return points;
}

} // namespace

openvdb::MaskTree::Ptr materialPoints(const Domain& domain, Voxelize voxelize)
{
    auto points = std::make_shared<openvdb::MaskTree>();
    const FloatTree& tree = domain.grid->tree();
    const int s = domain.stride;
    DomainSampler sampler(domain);

    bool sphereBounded = false;
    for (const Term& t : domain.terms) sphereBounded |= t.kind == Term::Kind::Sphere;

    if (sphereBounded) {
        // Exterior: scan the sphere's coarse bounding box.
        const Term* sphere = nullptr;
        for (const Term& t : domain.terms)
            if (t.kind == Term::Kind::Sphere) sphere = &t;
        openvdb::math::BBox<Vec3> worldBox(sphere->center - Vec3(sphere->radius),
                                           sphere->center + Vec3(sphere->radius));
        CoordBBox fine;
        for (int corner = 0; corner < 8; ++corner) {
            const Vec3 w(corner & 1 ? worldBox.max().x() : worldBox.min().x(),
                         corner & 2 ? worldBox.max().y() : worldBox.min().y(),
                         corner & 4 ? worldBox.max().z() : worldBox.min().z());
            const Vec3 i = domain.worldToIndex(w);
            fine.expand(Coord(int(std::floor(i.x())), int(std::floor(i.y())), int(std::floor(i.z()))));
            fine.expand(Coord(int(std::ceil(i.x())), int(std::ceil(i.y())), int(std::ceil(i.z()))));
        }
        collectBox(domain, coarseBoxOf(fine, s), *points);
    } else {
        // The background value stands for all space outside the tree: it must not be material.
        bool backgroundMaterial = true;
        for (const Term& t : domain.terms)
            backgroundMaterial &= t.sign * (double(tree.background()) - t.iso) < 0.0;
        if (backgroundMaterial)
            throw InputError(domain.source,
                             "the material side extends to infinity: the background value " +
                                 std::to_string(tree.background()) +
                                 " is inside (check iso= and inside=below|above)");

        classifyLeafPoints(domain, tree, *points);

        // Tiles: constant regions, material or not as a whole. Grid terms only here, so a
        // tile's verdict depends on its value alone: runs of equal values (most tiles hold the
        // background) are tested once.
        {
            openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(*points);
            bool known = false, material = false;
            float last = 0.0f;
            // The tile's value is the grid's at every point it covers (the position is not
            // used: grid terms only).
            auto isMaterial = [&](float value) {
                if (!known || !(value == last)) {
                    material = sampler.violated(Coord(0), value) < 0;
                    last = value;
                    known = true;
                }
                return material;
            };
            forEachTile(tree, isMaterial, [&](openvdb::Index level, const CoordBBox& tile, float) {
                // At stride 1 the coarse box is the tile itself: the mask gets the same tile
                // (what fill() makes of it), without fill's descent from the root.
                if (s == 1) acc.addTile(level, tile.min(), true, true);
                else if (tile.dim().x() <= s) {
                    // A tile no wider than the stride holds one coarse point or none: set it
                    // through the accessor, without fill's descent from the root.
                    const Coord& o = tile.min();
                    if (onCoarseGrid(o, s)) acc.setValueOn(Coord(o.x() / s, o.y() / s, o.z() / s), true);
                } else {
                    // Wider (both powers of 2): a block of at least 2^3 coarse points.
                    points->fill(coarseBoxOf(tile, s), true, true);
                }
            }, s);
        }
        openvdb::tools::pruneInactive(*points); // leaves that hold no material point
    }

    return voxelized(points, voxelize);
}

bool isCriticalBlock(const bool m[8])
{
    int count = 0;
    for (int i = 0; i < 8; ++i) count += m[i];
    if (count == 0 || count == 8) return false;
    // C1: a 2x2 square of the block (one of 6) holds a diagonal pair against the other diagonal.
    static const int squares[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                      {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
    for (const auto& q : squares)
        if (m[q[0]] == m[q[2]] && m[q[1]] == m[q[3]] && m[q[0]] != m[q[1]]) return true;
    // C2: two opposite corners against the other six.
    if (count == 2 || count == 6) {
        const bool odd = count == 2;
        for (int i = 0; i < 4; ++i)
            if (m[i] == odd && m[7 - i] == odd) return true;
    }
    return false;
}

bool isCriticalBlock(const openvdb::tree::ValueAccessor<const openvdb::MaskTree>& acc, const Coord& c)
{
    bool m[8];
    for (int i = 0; i < 8; ++i) m[i] = acc.isValueOn(c.offsetBy(i & 1, (i >> 1) & 1, (i >> 2) & 1));
    return isCriticalBlock(m);
}

namespace {

using MaskLeaf = openvdb::MaskTree::LeafNodeType;

/// Leaf-local coordinates of voxel offset @a i (x slowest, as OpenVDB stores them).
inline void localOf(openvdb::Index i, int& x, int& y, int& z)
{
    x = int(i >> 6);
    y = int((i >> 3) & 7);
    z = int(i & 7);
}

/// The surface points of the leaf whose rows (and neighbour rows) are @a rows: material with a
/// non-material face neighbour, eight z neighbours at a time.
openvdb::util::NodeMask<3> surfaceBits(const ZRows& rows)
{
    openvdb::util::NodeMask<3> bits;
    for (int x = 0; x < 8; ++x)
        for (int y = 0; y < 8; ++y) {
            const unsigned row = rows(x, y); // bit k: z = k - 1
            const unsigned centre = (row >> 1) & 0xFFu;
            if (!centre) continue;
            const unsigned inner = row & (row >> 2) & (rows(x - 1, y) >> 1) & (rows(x + 1, y) >> 1) &
                                   (rows(x, y - 1) >> 1) & (rows(x, y + 1) >> 1);
            bits.getWord<uint8_t>(openvdb::Index(x * 8 + y)) = uint8_t(centre & ~inner);
        }
    return bits;
}

/// Bit k of the result: the 2x2x2 block with minimum corner (x, y, k - 1) is critical (see
/// isCriticalBlock), for k in 0..8. @a r holds the zRow()s of the block's four point columns,
/// r[dx + 2 dy] for the column (x + dx, y + dy); @a m receives each corner's bits.
unsigned criticalBlocks(const unsigned r[4], unsigned m[8])
{
    for (int i = 0; i < 8; ++i) m[i] = (r[i & 3] >> (i >> 2)) & 0x1FFu;
    unsigned critical = 0;
    // C1: a square of the block holds a diagonal pair against the other diagonal.
    static const int squares[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                      {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
    for (const auto& q : squares)
        critical |= ~(m[q[0]] ^ m[q[2]]) & ~(m[q[1]] ^ m[q[3]]) & (m[q[0]] ^ m[q[1]]);
    // C2: two opposite corners against the other six.
    for (int i = 0; i < 4; ++i) {
        unsigned all = ~0u, any = 0;
        for (int j = 0; j < 8; ++j)
            if (j != i && j != 7 - i) {
                all &= m[j];
                any |= m[j];
            }
        critical |= (m[i] & m[7 - i] & ~any) | (~m[i] & ~m[7 - i] & all);
    }
    return critical & 0x1FFu;
}

/// One pass over the leaves of the set: each leaf's surface points (a new leaf, null when it has
/// none) and, for each critical block with its minimum corner in the leaf or one point before
/// it (every block with a corner in the leaf), the point to add: the non-material corner with
/// the smallest material value (closest to being material).
struct ScanLeaves {
    const Domain* domain;
    const openvdb::MaskTree* points;
    const std::vector<const MaskLeaf*>* leaves;
    std::vector<std::unique_ptr<MaskLeaf>>* surface;
    std::vector<std::vector<Coord>>* repairs;

    void operator()(const tbb::blocked_range<size_t>& range) const
    {
        openvdb::tree::ValueAccessor<const openvdb::MaskTree> acc(*points);
        DomainSampler sampler(*domain);
        LeafBlock<openvdb::MaskTree> block;
        for (size_t n = range.begin(); n != range.end(); ++n) {
            const MaskLeaf& leaf = *(*leaves)[n];
            block.read(acc, leaf.origin());
            const ZRows rows(block);
            const openvdb::util::NodeMask<3> bits = surfaceBits(rows);
            if (bits.isOff()) continue;
            auto out = std::make_unique<MaskLeaf>(leaf.origin());
            out->setValueMask(bits);
            (*surface)[n] = std::move(out);
            auto& list = (*repairs)[n];
            for (int x = -1; x < 8; ++x)
                for (int y = -1; y < 8; ++y) {
                    const unsigned r[4] = {rows(x, y), rows(x + 1, y), rows(x, y + 1), rows(x + 1, y + 1)};
                    // Four columns all material or all not (most): no block of them is mixed.
                    const unsigned any = (r[0] | r[1] | r[2] | r[3]) & 0x3FFu, all = r[0] & r[1] & r[2] & r[3] & 0x3FFu;
                    if (any == 0 || all == 0x3FFu) continue;
                    unsigned m[8];
                    for (unsigned critical = criticalBlocks(r, m); critical; critical &= critical - 1) {
                        const int k = __builtin_ctz(critical);
                        const Coord c = leaf.origin().offsetBy(x, y, k - 1);
                        Coord best;
                        double bestValue = std::numeric_limits<double>::max();
                        for (int i = 0; i < 8; ++i) {
                            if (m[i] >> k & 1u) continue;
                            const Coord q = c.offsetBy(i & 1, (i >> 1) & 1, (i >> 2) & 1);
                            const double v = sampler.materialValue(fine(q, domain->stride));
                            if (v < bestValue) {
                                bestValue = v;
                                best = q;
                            }
                        }
                        list.push_back(best);
                    }
                }
        }
    }
};

/// The leaves of @a points, in tree order.
std::vector<const MaskLeaf*> leavesOf(const openvdb::MaskTree& points)
{
    std::vector<const MaskLeaf*> leaves;
    leaves.reserve(points.leafCount());
    for (auto it = points.cbeginLeaf(); it; ++it) leaves.push_back(&*it);
    return leaves;
}

/// A tree of the leaves of @a parts (in order; null entries skipped), which it takes over.
openvdb::MaskTree::Ptr treeOf(std::vector<std::unique_ptr<MaskLeaf>>& parts)
{
    auto tree = std::make_shared<openvdb::MaskTree>();
    openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(*tree);
    for (auto& leaf : parts)
        if (leaf) acc.addLeaf(leaf.release());
    return tree;
}

/// Scans @a leaves of @a points: into surface[n] leaf n's surface points (null where none),
/// and with a @a domain the repairs of the critical blocks leaf n checks, appended to
/// @a repairs in leaf order.
void scanLeaves(const openvdb::MaskTree& points, const Domain* domain, const std::vector<const MaskLeaf*>& leaves,
                std::vector<std::unique_ptr<MaskLeaf>>& surface, std::vector<Coord>* repairs)
{
    surface.resize(leaves.size());
    std::vector<std::vector<Coord>> perLeaf(domain ? leaves.size() : 0);
    if (domain)
        tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size()),
                          ScanLeaves{domain, &points, &leaves, &surface, &perLeaf});
    else
        tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size()), [&](const tbb::blocked_range<size_t>& r) {
            openvdb::tree::ValueAccessor<const openvdb::MaskTree> acc(points);
            LeafBlock<openvdb::MaskTree> block;
            for (size_t n = r.begin(); n != r.end(); ++n) {
                block.read(acc, leaves[n]->origin());
                const openvdb::util::NodeMask<3> bits = surfaceBits(ZRows(block));
                if (bits.isOff()) continue;
                surface[n] = std::make_unique<MaskLeaf>(leaves[n]->origin());
                surface[n]->setValueMask(bits);
            }
        });
    if (repairs)
        for (const auto& list : perLeaf) repairs->insert(repairs->end(), list.begin(), list.end());
}

/// The leaves of @a points within one voxel of a point of @a added (sorted): the only ones
/// whose surface points or critical blocks adding them can change (a leaf checks the blocks
/// whose lowest corner lies in [-1, 7] of it, and a point's surface status looks at its face
/// neighbours).
std::vector<const MaskLeaf*> leavesAround(const openvdb::MaskTree& points, const std::vector<Coord>& added)
{
    constexpr int kDim = int(MaskLeaf::DIM), kLow = ~(kDim - 1);
    std::vector<Coord> origins;
    origins.reserve(added.size() * 2);
    for (const Coord& q : added) {
        // Per axis, the leaves one voxel either side reaches: its own, and a neighbour only from
        // a leaf's first or last slice (most points lie inside: one leaf).
        int from[3], to[3];
        for (int a = 0; a < 3; ++a) {
            const int slot = q[a] & (kDim - 1);
            from[a] = slot == 0 ? -1 : 0;
            to[a] = slot == kDim - 1 ? 1 : 0;
        }
        const Coord own(q.x() & kLow, q.y() & kLow, q.z() & kLow);
        for (int i = from[0]; i <= to[0]; ++i)
            for (int j = from[1]; j <= to[1]; ++j)
                for (int k = from[2]; k <= to[2]; ++k) origins.push_back(own.offsetBy(i * kDim, j * kDim, k * kDim));
    }
    std::sort(origins.begin(), origins.end());
    origins.erase(std::unique(origins.begin(), origins.end()), origins.end());
    std::vector<const MaskLeaf*> leaves;
    for (const Coord& o : origins)
        if (const MaskLeaf* leaf = points.probeConstLeaf(o)) leaves.push_back(leaf);
    return leaves;
}

} // namespace

openvdb::MaskTree::Ptr surfacePoints(const openvdb::MaskTree& points)
{
    std::vector<std::unique_ptr<MaskLeaf>> surface;
    scanLeaves(points, nullptr, leavesOf(points), surface, nullptr);
    return treeOf(surface);
}

size_t makeWellComposed(openvdb::MaskTree& points, const Domain& domain, openvdb::MaskTree::Ptr* surfaceOut)
{
    // Every mixed block holds a material point with a non-material face neighbour. The first
    // scan reads every leaf; after a repair only the leaves around the added points can change,
    // and only they are read again (the bunny at 400 voxels: 12 points, a second full scan was
    // 6% of its quad surface).
    std::vector<Coord> repairs;
    std::vector<std::unique_ptr<MaskLeaf>> surface;
    const std::vector<const MaskLeaf*> leaves = leavesOf(points);
    scanLeaves(points, &domain, leaves, surface, &repairs);
    std::map<Coord, size_t> slotOf; // leaf origin -> its surface slot, once a repair needs it
    size_t added = 0;
    for (int pass = 0; !repairs.empty(); ++pass) {
        if (pass == 1000)
            throw InputError(domain.source, "could not repair the non-manifold grid-point patterns "
                                            "(try a coarser level=)");
        std::sort(repairs.begin(), repairs.end());
        repairs.erase(std::unique(repairs.begin(), repairs.end()), repairs.end());
        std::vector<Coord> fresh;
        openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(points);
        for (const Coord& c : repairs)
            if (!acc.isValueOn(c)) {
                acc.setValueOn(c);
                fresh.push_back(c);
            }
        added += fresh.size();
        if (slotOf.empty())
            for (size_t n = 0; n < leaves.size(); ++n) slotOf.emplace(leaves[n]->origin(), n);
        const std::vector<const MaskLeaf*> again = leavesAround(points, fresh);
        std::vector<std::unique_ptr<MaskLeaf>> rescanned;
        repairs.clear();
        scanLeaves(points, &domain, again, rescanned, &repairs);
        for (size_t i = 0; i < again.size(); ++i) {
            // A leaf the repair created gets a slot of its own.
            const auto slot = slotOf.emplace(again[i]->origin(), surface.size());
            if (slot.second) surface.emplace_back();
            surface[slot.first->second] = std::move(rescanned[i]);
        }
    }
    if (surfaceOut) *surfaceOut = treeOf(surface);
    return added;
}

namespace {

/// What one lowest internal node of a finer set gives the coarser one (see
/// coarserMaterialPoints): leaves, and the origins of leaf-sized tiles.
struct CoarserPart {
    std::vector<std::unique_ptr<MaskLeaf>> leaves;
    std::vector<Coord> tiles;
};

/// Bits 0, 2, 4, 6 of a byte as bits 0 to 3.
constexpr std::array<uint8_t, 256> evenBitsTable()
{
    std::array<uint8_t, 256> t{};
    for (int b = 0; b < 256; ++b)
        t[b] = uint8_t((b & 1) | ((b >> 1) & 2) | ((b >> 2) & 4) | ((b >> 3) & 8));
    return t;
}
constexpr std::array<uint8_t, 256> kEvenBits = evenBitsTable();

/// The coarser points of the 64^3 coarse points below finer @a node: each coarse leaf halves
/// 2x2x2 of its slots, the one at octant (dx, dy, dz) giving the coarse leaf's voxels
/// (4dx + i, 4dy + j, 4dz + l) from its own (2i, 2j, 2l).
CoarserPart coarserPart(const LowerMaskNode& node)
{
    CoarserPart part;
    const Coord half(node.origin().x() / 2, node.origin().y() / 2, node.origin().z() / 2);
    for (int g = 0; g < 512; ++g) {
        const Coord group(g >> 6, (g >> 3) & 7, g & 7);
        const MaskLeaf* child[8];
        bool tileOn[8], anyChild = false, allOn = true, anyOn = false;
        for (int o = 0; o < 8; ++o) {
            const Coord slot = node.origin().offsetBy(8 * (2 * group.x() + (o >> 2)),
                                                      8 * (2 * group.y() + ((o >> 1) & 1)),
                                                      8 * (2 * group.z() + (o & 1)));
            const openvdb::Index n = LowerMaskNode::coordToOffset(slot);
            child[o] = leafChildAt(node, n);
            tileOn[o] = !child[o] && node.isValueMaskOn(n);
            anyChild |= child[o] != nullptr;
            allOn &= tileOn[o];
            anyOn |= tileOn[o];
        }
        const Coord origin = half.offsetBy(8 * group.x(), 8 * group.y(), 8 * group.z());
        if (!anyChild) {
            if (allOn) part.tiles.push_back(origin);
            if (allOn || !anyOn) continue;
        }
        // A mask word is an x slice, its bytes y rows, their bits z: the even z of an even y
        // row of an even x slice, packed (kEvenBits), make half a coarse row.
        openvdb::util::NodeMask<3> mask;
        for (int o = 0; o < 8; ++o) {
            if (!child[o] && !tileOn[o]) continue;
            const int ox = o >> 2, oy = (o >> 1) & 1, oz = o & 1;
            for (int i = 0; i < 4; ++i) {
                const uint64_t slice = child[o] ? child[o]->getValueMask().getWord<uint64_t>(2 * i) : ~uint64_t(0);
                uint64_t& coarseSlice = mask.getWord<uint64_t>(4 * ox + i);
                for (int j = 0; j < 4; ++j) {
                    const uint64_t half = kEvenBits[(slice >> (16 * j)) & 0xFFu];
                    coarseSlice |= half << (8 * (4 * oy + j) + 4 * oz);
                }
            }
        }
        if (mask.isOff()) continue;
        part.leaves.push_back(std::make_unique<MaskLeaf>(origin));
        part.leaves.back()->setValueMask(mask);
    }
    return part;
}

} // namespace

openvdb::MaskTree::Ptr coarserMaterialPoints(const openvdb::MaskTree& points, Voxelize voxelize)
{
    auto coarse = std::make_shared<openvdb::MaskTree>();
    // Below the tiles of the upper nodes, node by node: the 8 finer nodes that halve into one
    // coarse lowest node make it together, the coarse nodes in parallel (linking each leaf
    // into the tree one at a time through an accessor took half of the radius-1000 sphere's
    // first coarsening); only the coarse nodes are linked serially.
    std::vector<const LowerMaskNode*> nodes;
    points.getNodes(nodes);
    auto coarseOrigin = [](const LowerMaskNode& node) {
        const Coord& o = node.origin();
        constexpr int kMask = ~int(LowerMaskNode::DIM - 1);
        return Coord((o.x() >> 1) & kMask, (o.y() >> 1) & kMask, (o.z() >> 1) & kMask);
    };
    std::sort(nodes.begin(), nodes.end(), [&](const LowerMaskNode* a, const LowerMaskNode* b) {
        return coarseOrigin(*a) < coarseOrigin(*b);
    });
    std::vector<size_t> groupStart;
    for (size_t n = 0; n < nodes.size(); ++n)
        if (n == 0 || coarseOrigin(*nodes[n]) != coarseOrigin(*nodes[n - 1])) groupStart.push_back(n);
    groupStart.push_back(nodes.size());
    std::vector<std::unique_ptr<LowerMaskNode>> made(groupStart.size() - 1);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, made.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t g = r.begin(); g != r.end(); ++g) {
            auto node = std::make_unique<LowerMaskNode>(coarseOrigin(*nodes[groupStart[g]]), false, false);
            bool any = false;
            for (size_t n = groupStart[g]; n < groupStart[g + 1]; ++n) {
                CoarserPart part = coarserPart(*nodes[n]);
                for (const Coord& c : part.tiles) node->addTile(1, c, true, true);
                for (auto& leaf : part.leaves) node->addLeaf(leaf.release());
                any |= !part.tiles.empty() || !part.leaves.empty();
            }
            if (any) made[g] = std::move(node);
        }
    });
    linkLowerNodes(*coarse, made);
    // The tiles above the lowest internal nodes: boxes of 128^3 or more, halved. They cover
    // no finer node, so none of the coarse nodes' points either.
    {
        auto it = points.cbeginValueOn();
        it.setMaxDepth(it.getLeafDepth() - 2);
        for (; it; ++it)
            coarse->fill(coarseBoxOf(it.getBoundingBox(), 2), true, true);
    }
    return voxelized(coarse, voxelize);
}

} // namespace contour
} // namespace vdbmesh
