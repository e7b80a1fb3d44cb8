/// @file CellIndex.h
/// @brief Coarse cell -> vertex index, for the cells that have a vertex. A mask tree marks the
/// cells; the vertices are numbered in its leaf order and, inside a leaf, in offset order, so a
/// cell's vertex is the first one of its z row (8 cells, one mask byte) plus the cells before
/// it in the row. The row starts take 256 bytes a leaf where a UInt32 tree's value buffers
/// took 2 KB, written and page-faulted in whole although a surface crosses a few of each
/// leaf's 512 cells (the radius-1000 sphere's quad surface: 0.8 GB and 160,000 page faults).
#pragma once

#include "vdbmesh/contour/LeafBlock.h"
#include "vdbmesh/core/LargeArrays.h"

#include <openvdb/openvdb.h>

#include <cstdint>
#include <limits>

namespace vdbmesh {
namespace contour {

struct CellIndex {
    static constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
    static constexpr int kRows = 64; ///< z rows of a leaf

    /// The cells with a vertex; each leaf's transient data is its position in leaf order.
    openvdb::MaskTree::Ptr cells;
    /// Per leaf (in leaf order) and z row x * 8 + y: the vertex of the row's first cell.
    FilledArray<uint32_t> rowStart;

    /// The vertex of the cell in leaf @a leaf at offset @a offset, kNone if it has none.
    uint32_t vertex(const openvdb::MaskTree::LeafNodeType& leaf, openvdb::Index offset) const
    {
        const unsigned row = leaf.getValueMask().getWord<uint8_t>(offset >> 3);
        const unsigned bit = offset & 7u;
        if (!(row >> bit & 1u)) return kNone;
        return rowStart[size_t(leaf.transientData()) * kRows + (offset >> 3)] + cellsBelow(row & ((1u << bit) - 1u));
    }

    /// The cells of a leaf and its neighbours (LeafBlock), read as vertex indices.
    class Block {
    public:
        explicit Block(const CellIndex& index) : mIndex(&index) {}

        template <typename AccessorT> void read(AccessorT& acc, const openvdb::Coord& origin) { mBlock.read(acc, origin); }

        /// The vertex of the cell at local (x, y, z), each in [-8, 15]; kNone if it has none.
        uint32_t value(int x, int y, int z) const
        {
            const auto* leaf = mBlock.leafAt(x, y, z);
            return leaf ? mIndex->vertex(*leaf, openvdb::Index(((x & 7) << 6) | ((y & 7) << 3) | (z & 7))) : kNone;
        }

    private:
        const CellIndex* mIndex;
        LeafBlock<openvdb::MaskTree> mBlock;
    };

private:
    /// The set bits of a byte, from a table: the baseline x86-64 target has no popcount
    /// instruction, and its library call costs more than the lookup it serves.
    struct BitCounts {
        unsigned char count[256];
        constexpr BitCounts() : count()
        {
            for (int b = 0; b < 256; ++b)
                for (int k = 0; k < 8; ++k) count[b] = static_cast<unsigned char>(count[b] + ((b >> k) & 1));
        }
    };
    static unsigned cellsBelow(unsigned bits)
    {
        static constexpr BitCounts kCounts{};
        return kCounts.count[bits];
    }
};

} // namespace contour
} // namespace vdbmesh
