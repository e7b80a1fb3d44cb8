/// @file ParallelIndex.h
/// @brief Parallel loops over index ranges whose results do not depend on the thread count:
/// counts, prefix sums (integer scans) and the indices that satisfy a predicate, found on
/// fixed-size chunks. Shared by the contouring and refinement stages.
#pragma once

#include "vdbmesh/core/LargeArrays.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_scan.h>

#include <algorithm>
#include <cstddef>
#include <functional>
#include <vector>

namespace vdbmesh {

/// Calls @a body(i) for every i in [0, n), in parallel.
template <typename Body>
void forEachIndex(size_t n, const Body& body)
{
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) body(i);
    });
}

/// How many i in [0, n) satisfy @a pred.
template <typename Pred>
size_t countWhere(size_t n, const Pred& pred)
{
    return tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, n), size_t(0),
        [&](const tbb::blocked_range<size_t>& r, size_t count) {
            for (size_t i = r.begin(); i != r.end(); ++i) count += pred(i) ? 1 : 0;
            return count;
        },
        std::plus<size_t>());
}

/// offsets[i] = count(0) + ... + count(i - 1) for i in [0, n] (a parallel scan; integer sums,
/// so the same at any thread count).
template <typename Count>
std::vector<size_t> prefixSums(size_t n, const Count& count)
{
    std::vector<size_t> offsets;
    resizeLarge(offsets, n + 1);
    tbb::parallel_scan(
        tbb::blocked_range<size_t>(0, n), size_t(0),
        [&](const tbb::blocked_range<size_t>& r, size_t sum, bool final) {
            for (size_t i = r.begin(); i != r.end(); ++i) {
                sum += count(i);
                if (final) offsets[i + 1] = sum;
            }
            return sum;
        },
        std::plus<size_t>());
    return offsets;
}

/// Chunks of a fixed size, so that what a chunk finds does not depend on the thread count.
constexpr size_t kChunk = size_t(1) << 14;

/// Calls @a body(begin, end, chunk) for the chunks of [0, n), in parallel.
template <typename Body>
void forEachChunk(size_t n, const Body& body)
{
    const size_t chunks = (n + kChunk - 1) / kChunk;
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) { body(c * kChunk, std::min(n, (c + 1) * kChunk), c); });
}

/// For each chunk of [0, n), how many i before it satisfy @a pred; back() is the total.
template <typename Pred>
std::vector<size_t> chunkOffsets(size_t n, const Pred& pred)
{
    std::vector<size_t> offsets((n + kChunk - 1) / kChunk + 1, 0);
    forEachChunk(n, [&](size_t begin, size_t end, size_t c) {
        size_t count = 0;
        for (size_t i = begin; i != end; ++i) count += pred(i) ? 1 : 0;
        offsets[c + 1] = count;
    });
    for (size_t c = 1; c < offsets.size(); ++c) offsets[c] += offsets[c - 1];
    return offsets;
}

/// The i in [0, n) that satisfy @a pred, in increasing order.
template <typename Pred>
std::vector<size_t> indicesWhere(size_t n, const Pred& pred)
{
    const std::vector<size_t> offsets = chunkOffsets(n, pred);
    std::vector<size_t> out;
    resizeLarge(out, offsets.back());
    forEachChunk(n, [&](size_t begin, size_t end, size_t c) {
        size_t o = offsets[c];
        for (size_t i = begin; i != end; ++i)
            if (pred(i)) out[o++] = i;
    });
    return out;
}

/// indicesWhere for a few hits among many: @a pred runs once per index (indicesWhere runs it
/// twice, to count and to write), each chunk keeping its hits apart until they are joined in
/// chunk order. For an expensive predicate that few indices satisfy (the elements touching the
/// vertices a validity pass moved: a few thousand of half a million).
template <typename Pred>
std::vector<size_t> sparseIndicesWhere(size_t n, const Pred& pred)
{
    std::vector<std::vector<size_t>> hits((n + kChunk - 1) / kChunk);
    forEachChunk(n, [&](size_t begin, size_t end, size_t c) {
        for (size_t i = begin; i != end; ++i)
            if (pred(i)) hits[c].push_back(i);
    });
    size_t total = 0;
    for (const auto& h : hits) total += h.size();
    std::vector<size_t> out;
    out.reserve(total);
    for (const auto& h : hits) out.insert(out.end(), h.begin(), h.end());
    return out;
}

} // namespace vdbmesh
