/// @file TreeTiles.h
/// @brief Sums over the tiles of a float tree (the values its root and internal nodes hold in
/// place of children), the internal nodes in parallel. A tree-wide value iterator visits each
/// of a large level set's millions of interior tiles one at a time and serially; this reads
/// each node's table directly.
#pragma once

#include <openvdb/openvdb.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <cstdint>
#include <vector>

namespace vdbmesh {

/// The sum of @a term(value, voxels, active) over every tile of @a tree, where @a voxels is
/// the number of voxels the tile stands for.
template <typename Term> std::uint64_t sumOverTiles(const openvdb::FloatTree& tree, const Term& term)
{
    using Upper = openvdb::FloatTree::RootNodeType::ChildNodeType;
    using Lower = Upper::ChildNodeType;
    using Leaf = Lower::ChildNodeType;
    std::uint64_t sum = 0;
    for (auto it = tree.root().cbeginValueAll(); it; ++it) sum += term(*it, Upper::NUM_VOXELS, it.isValueOn());
    const auto tilesOf = [&](const auto& nodes, std::uint64_t voxels) {
        return tbb::parallel_reduce(
            tbb::blocked_range<size_t>(0, nodes.size()), std::uint64_t(0),
            [&](const tbb::blocked_range<size_t>& r, std::uint64_t s) {
                for (size_t n = r.begin(); n != r.end(); ++n) {
                    const auto& node = *nodes[n];
                    const auto* table = node.getTable();
                    const auto& children = node.getChildMask();
                    const auto& active = node.getValueMask();
                    for (openvdb::Index i = 0; i < node.NUM_VALUES; ++i)
                        if (!children.isOn(i)) s += term(table[i].getValue(), voxels, active.isOn(i));
                }
                return s;
            },
            [](std::uint64_t a, std::uint64_t b) { return a + b; });
    };
    std::vector<const Upper*> uppers;
    std::vector<const Lower*> lowers;
    tree.getNodes(uppers);
    tree.getNodes(lowers);
    return sum + tilesOf(uppers, Lower::NUM_VOXELS) + tilesOf(lowers, Leaf::NUM_VOXELS);
}

} // namespace vdbmesh
