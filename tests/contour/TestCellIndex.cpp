// The cell index: every marked cell reads back its rank in leaf order and offset order, an
// unmarked one reads kNone, and a block reads the neighbour leaves' cells (the -1 offsets the
// quads and hexes take) as the index itself does.
#include "vdbmesh/contour/CellIndex.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

using namespace vdbmesh;
using namespace vdbmesh::contour;
using openvdb::Coord;

namespace {

/// An index over @a cells numbered as buildCellVertices numbers them: leaf by leaf, each
/// leaf's cells in offset order. Returns each cell's expected vertex.
std::map<Coord, uint32_t> numberCells(CellIndex& index, const std::vector<Coord>& cells)
{
    index.cells = std::make_shared<openvdb::MaskTree>(false);
    for (const Coord& c : cells) index.cells->setValueOn(c);
    std::map<Coord, uint32_t> expected;
    resizeLarge(index.rowStart, index.cells->leafCount() * CellIndex::kRows);
    uint32_t next = 0, leafNumber = 0;
    for (auto leaf = index.cells->beginLeaf(); leaf; ++leaf, ++leafNumber) {
        leaf->setTransientData(leafNumber);
        for (int row = 0; row < CellIndex::kRows; ++row) {
            index.rowStart[leafNumber * CellIndex::kRows + row] = next;
            for (int z = 0; z < 8; ++z) {
                const openvdb::Index offset = openvdb::Index(row * 8 + z);
                if (leaf->isValueOn(offset)) expected[leaf->offsetToGlobalCoord(offset)] = next++;
            }
        }
    }
    return expected;
}

/// numberCells() on @a count random cells in [lo, hi]^3.
std::map<Coord, uint32_t> randomCells(CellIndex& index, unsigned seed, int lo, int hi, int count)
{
    std::mt19937 random(seed);
    std::uniform_int_distribution<int> at(lo, hi);
    std::vector<Coord> cells;
    for (int k = 0; k < count; ++k) cells.emplace_back(at(random), at(random), at(random));
    return numberCells(index, cells);
}

} // namespace

TEST(CellIndex, MarkedCellsReadTheirVertexOthersNone)
{
    CellIndex index;
    const auto expected = randomCells(index, 7, -12, 19, 600);
    ASSERT_GT(index.cells->leafCount(), 8u);
    size_t marked = 0, unmarked = 0;
    for (auto leaf = index.cells->cbeginLeaf(); leaf; ++leaf)
        for (openvdb::Index offset = 0; offset < 512; ++offset) {
            const auto it = expected.find(leaf->offsetToGlobalCoord(offset));
            const uint32_t vertex = index.vertex(*leaf, offset);
            if (it == expected.end()) {
                EXPECT_EQ(vertex, CellIndex::kNone);
                ++unmarked;
            } else {
                EXPECT_EQ(vertex, it->second);
                ++marked;
            }
        }
    EXPECT_EQ(marked, expected.size());
    EXPECT_GT(unmarked, 0u);
}

TEST(CellIndex, BlockReadsNeighbourLeaves)
{
    CellIndex index;
    const auto expected = randomCells(index, 11, -9, 16, 3000);
    openvdb::tree::ValueAccessor<const openvdb::MaskTree> acc(*index.cells);
    CellIndex::Block block(index);
    block.read(acc, Coord(0, 0, 0));
    for (int x = -8; x < 16; ++x)
        for (int y = -8; y < 16; ++y)
            for (int z = -8; z < 16; ++z) {
                const auto it = expected.find(Coord(x, y, z));
                EXPECT_EQ(block.value(x, y, z), it == expected.end() ? CellIndex::kNone : it->second)
                    << x << " " << y << " " << z;
            }
}
