// The parallel index helpers (core/ParallelIndex.h): sparseIndicesWhere finds what indicesWhere
// finds, in the same order, at any thread count, calling its predicate once per index.

#include "vdbmesh/core/ParallelIndex.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <atomic>
#include <cstdint>
#include <vector>

namespace vdbmesh {
namespace {

/// A pseudo-random hit pattern: dense runs, sparse stretches and chunk borders alike.
bool hit(size_t i, unsigned density)
{
    uint64_t x = uint64_t(i) * 0x9E3779B97F4A7C15ull;
    x ^= x >> 29;
    return (x % 1000) < density;
}

TEST(ParallelIndex, SparseIndicesWhereMatchesIndicesWhereOnceAnIndex)
{
    // Sizes around the chunk (kChunk) and far beyond it; densities from none to all.
    for (size_t n : {size_t(0), size_t(1), kChunk - 1, kChunk, kChunk + 1, 5 * kChunk + 123}) {
        for (unsigned density : {0u, 3u, 500u, 1000u}) {
            const auto pred = [&](size_t i) { return hit(i, density); };
            const std::vector<size_t> dense = indicesWhere(n, pred);
            for (int threads : {1, 2}) {
                tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
                std::vector<std::atomic<int>> calls(n);
                for (auto& c : calls) c.store(0);
                const std::vector<size_t> sparse = sparseIndicesWhere(n, [&](size_t i) {
                    calls[i].fetch_add(1);
                    return pred(i);
                });
                EXPECT_EQ(sparse, dense) << "n " << n << " density " << density << " threads " << threads;
                for (size_t i = 0; i < n; ++i) ASSERT_EQ(calls[i].load(), 1) << "index " << i;
            }
        }
    }
}

} // namespace
} // namespace vdbmesh
