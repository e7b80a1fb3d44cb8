/// @file LeafBlock.h
/// @brief A leaf of a tree and its 26 neighbours, probed once, so that the per-voxel neighbour
/// reads of a pass (3x3x3 stencils, cell corners, edge ends) are direct buffer reads instead
/// of accessor lookups that miss whenever the stencil crosses into the next leaf.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <type_traits>

namespace vdbmesh {
namespace contour {

/// The internal nodes of @a TreeT whose children are leaves.
template <typename TreeT> using LowerNodeOf = typename TreeT::RootNodeType::ChildNodeType::ChildNodeType;

/// The leaf at table offset @a n of such a node, or null (a tile there).
template <typename NodeT>
const typename NodeT::ChildNodeType* leafChildAt(const NodeT& node, openvdb::Index n)
{
    return node.isChildMaskOn(n) ? node.getTable()[n].getChild() : nullptr;
}

/// f(n) for the table offsets n of internal node @a node whose entries start on the grid of
/// @a stride (a power of 2): with a stride wider than the entries, a coarse level's points lie
/// only in those (at stride 32 one lower-node entry in 64); else for every offset.
template <typename NodeT, typename F>
void forEachSlotOnGrid(const NodeT& node, int stride, F&& f)
{
    constexpr int kChild = int(NodeT::ChildNodeType::DIM);
    constexpr int kSlots = int(NodeT::DIM) / kChild; // per axis
    if (stride <= kChild) {
        for (openvdb::Index n = 0; n < NodeT::NUM_VALUES; ++n) f(n);
        return;
    }
    const openvdb::Coord o = node.origin();
    const int step = stride / kChild;
    auto onGrid = [&](int c, int i) { return (c + kChild * i) % stride == 0; };
    for (int i = 0; i < kSlots; i += step) {
        if (!onGrid(o.x(), i)) continue;
        for (int j = 0; j < kSlots; j += step) {
            if (!onGrid(o.y(), j)) continue;
            for (int l = 0; l < kSlots; l += step)
                if (onGrid(o.z(), l)) f(openvdb::Index((i * kSlots + j) * kSlots + l));
        }
    }
}

/// The non-child entries (tiles) of internal node @a node as visit(level, box, value), read
/// straight from its table: their box is only worked out for the values @a wanted accepts.
/// With a @a stride wider than the tiles, only those that start on its grid (forEachSlotOnGrid:
/// a tile narrower than the stride holds a coarse point only if it starts on it).
template <typename NodeT, typename Wanted, typename Visit>
void forEachNodeTile(const NodeT& node, Wanted&& wanted, Visit&& visit, int stride = 1)
{
    const auto* table = node.getTable();
    forEachSlotOnGrid(node, stride, [&](openvdb::Index n) {
        if (node.isChildMaskOn(n)) return;
        const auto value = table[n].getValue();
        if (!wanted(value)) return;
        visit(NodeT::LEVEL, openvdb::CoordBBox::createCube(node.offsetToGlobalCoord(n), NodeT::ChildNodeType::DIM),
              value);
    });
}

/// Every tile of @a tree (root, upper and lower internal nodes; active or not) whose value
/// @a wanted accepts, as visit(level, box, value); with a @a stride, of the internal nodes'
/// tiles narrower than it only those that start on its grid (forEachNodeTile). A level set's
/// internal nodes are mostly tiles (32^3 entries in each upper one): the tree-wide value
/// iterator's generic descent cost ~100 instructions a tile, a table read a few.
template <typename TreeT, typename Wanted, typename Visit>
void forEachTile(const TreeT& tree, Wanted&& wanted, Visit&& visit, int stride = 1)
{
    using Root = typename TreeT::RootNodeType;
    using Upper = typename Root::ChildNodeType;
    static_assert(std::is_same<typename Upper::ChildNodeType, LowerNodeOf<TreeT>>::value, "a 4-level tree");
    const Root& root = tree.root();
    for (auto t = root.cbeginValueAll(); t; ++t)
        if (wanted(*t)) visit(Root::LEVEL, openvdb::CoordBBox::createCube(t.getCoord(), Upper::DIM), *t);
    for (auto upper = root.cbeginChildOn(); upper; ++upper) {
        forEachNodeTile(*upper, wanted, visit, stride);
        for (auto lower = upper->cbeginChildOn(); lower; ++lower) forEachNodeTile(*lower, wanted, visit, stride);
    }
}

/// The 3x3x3 leaves around the leaf holding @a origin of a tree with 8^3 leaves; reads any voxel
/// whose leaf-local coordinates (relative to the block's origin) lie in [-8, 15].
template <typename TreeT>
class LeafBlock {
public:
    using LeafT = typename TreeT::LeafNodeType;
    using ValueT = typename TreeT::ValueType;
    /// The internal nodes whose children are leaves.
    using LowerNodeT = LowerNodeOf<TreeT>;
    static_assert(LeafT::DIM == 8, "LeafBlock assumes 8^3 leaves");
    /// Mask leaves have no value buffer to point into.
    static constexpr bool kMask = std::is_same<ValueT, bool>::value;

    /// Probes the neighbours of the leaf at (leaf-aligned) @a origin through @a acc. Those in
    /// the same lowest internal node as the centre (all but the leaves on its faces) are read
    /// from that node's table, one accessor probe for the node instead of one or three each.
    template <typename AccessorT>
    void read(AccessorT& acc, const openvdb::Coord& origin)
    {
        mOrigin = origin;
        const LowerNodeT* node = acc.template probeConstNode<LowerNodeT>(origin);
        const openvdb::Coord nodeOrigin = node ? node->origin() : openvdb::Coord();
        for (int s = 0; s < 27; ++s) {
            const openvdb::Coord o = origin.offsetBy(8 * (s / 9 - 1), 8 * ((s / 3) % 3 - 1), 8 * (s % 3 - 1));
            const bool inNode = node && ((o.x() & ~(LowerNodeT::DIM - 1)) == nodeOrigin.x()) &&
                                ((o.y() & ~(LowerNodeT::DIM - 1)) == nodeOrigin.y()) &&
                                ((o.z() & ~(LowerNodeT::DIM - 1)) == nodeOrigin.z());
            if (inNode) {
                const openvdb::Index n = LowerNodeT::coordToOffset(o);
                mLeaf[s] = leafChildAt(*node, n);
                if (!mLeaf[s]) {
                    mTileOn[s] = node->isValueMaskOn(n);
                    mTile[s] = node->getTable()[n].getValue();
                }
            } else {
                mLeaf[s] = acc.probeConstLeaf(o);
                if (!mLeaf[s]) {
                    mTileOn[s] = acc.isValueOn(o);
                    mTile[s] = acc.getValue(o);
                }
            }
            if constexpr (!kMask) mData[s] = mLeaf[s] ? mLeaf[s]->buffer().data() : nullptr;
        }
    }

    const openvdb::Coord& origin() const { return mOrigin; }

    /// The value buffer of the centre leaf (null when it is a tile, and for mask trees): reads
    /// that stay inside it index it directly, with no neighbour selection.
    const ValueT* centreData() const
    {
        if constexpr (kMask) return nullptr;
        else return mData[13];
    }

    /// True when global point @a c lies within the block's reach.
    bool covers(const openvdb::Coord& c) const
    {
        const int x = c.x() - mOrigin.x(), y = c.y() - mOrigin.y(), z = c.z() - mOrigin.z();
        return x >= -8 && x < 16 && y >= -8 && y < 16 && z >= -8 && z < 16;
    }

    /// The leaf holding local (x, y, z), each in [-8, 15]; null where a tile is.
    const LeafT* leafAt(int x, int y, int z) const { return mLeaf[slot(x, y, z)]; }

    /// Active state at local (x, y, z), each in [-8, 15].
    bool isOn(int x, int y, int z) const
    {
        const int s = slot(x, y, z);
        return mLeaf[s] ? mLeaf[s]->getValueMask().isOn(offset(x, y, z)) : mTileOn[s];
    }

    /// Value at local (x, y, z), each in [-8, 15].
    ValueT value(int x, int y, int z) const
    {
        const int s = slot(x, y, z);
        if constexpr (kMask) return mLeaf[s] ? mLeaf[s]->getValue(offset(x, y, z)) : mTile[s];
        else return mData[s] ? mData[s][offset(x, y, z)] : mTile[s];
    }

    /// Active states of the 8 voxels (x, y, z0..z0+7) as bit k for z0 + k; z0 is -8, 0 or 8.
    /// A mask word holds a leaf's z rows as bytes, so this is one byte read.
    unsigned zByte(int x, int y, int z0) const
    {
        const int s = slot(x, y, z0);
        if (mLeaf[s]) return mLeaf[s]->getValueMask().template getWord<uint8_t>(((x & 7) << 3) | (y & 7));
        return mTileOn[s] ? 0xFFu : 0u;
    }

    /// Active states of (x, y, -1..8) as bit k for z = k - 1: a leaf row and its two ends.
    unsigned zRow(int x, int y) const
    {
        return (zByte(x, y, -8) >> 7) | (zByte(x, y, 0) << 1) | ((zByte(x, y, 8) & 1u) << 9);
    }

    bool isOn(const openvdb::Coord& c) const
    {
        return isOn(c.x() - mOrigin.x(), c.y() - mOrigin.y(), c.z() - mOrigin.z());
    }
    ValueT value(const openvdb::Coord& c) const
    {
        return value(c.x() - mOrigin.x(), c.y() - mOrigin.y(), c.z() - mOrigin.z());
    }

private:
    // Local coordinate l in [-8, 15] is in neighbour (l >> 3) + 1 (arithmetic shift), at l & 7.
    static int slot(int x, int y, int z) { return ((x >> 3) + 1) * 9 + ((y >> 3) + 1) * 3 + ((z >> 3) + 1); }
    static openvdb::Index offset(int x, int y, int z)
    {
        return openvdb::Index(((x & 7) << 6) | ((y & 7) << 3) | (z & 7));
    }

    openvdb::Coord mOrigin;
    const LeafT* mLeaf[27];
    const ValueT* mData[27]; ///< value buffers (non-mask trees)
    bool mTileOn[27];
    ValueT mTile[27];
};

/// A block's zRow(x, y) for x, y in -1..8, each read once: a sweep over a whole leaf asks for
/// every row several times (as its own and as a neighbour), and a table read is one load
/// where zRow selects three neighbours and shifts their bytes.
class ZRows {
public:
    template <typename TreeT> explicit ZRows(const LeafBlock<TreeT>& block)
    {
        for (int x = -1; x < 9; ++x)
            for (int y = -1; y < 9; ++y) mRows[x + 1][y + 1] = block.zRow(x, y);
    }
    unsigned operator()(int x, int y) const { return mRows[x + 1][y + 1]; }

private:
    unsigned mRows[10][10];
};

} // namespace contour
} // namespace vdbmesh
