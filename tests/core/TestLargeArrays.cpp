// Sizing of the large arrays (core/LargeArrays.h): the huge-page rounding may over-reserve a
// little, never much, and never loses or changes what an array holds.

#include "vdbmesh/core/LargeArrays.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <numeric>
#include <vector>

namespace vdbmesh {
namespace {

using Hex8 = std::array<std::uint32_t, 8>; // 32 bytes, like a hex

TEST(LargeArrays, HugePageCapacityCoversTheArrayAndWholeHugePages)
{
    for (size_t n : {size_t(1), size_t(1000), size_t(131072), size_t(2621627), size_t(5286336)}) {
        const size_t c = hugePageCapacity<Hex8>(n);
        EXPECT_GE(c, n);
        // The block (with the allocator's 24 bytes) ends within one element of a huge page
        // boundary, and it is less than a huge page larger than the array.
        const size_t block = c * sizeof(Hex8) + 24;
        EXPECT_LT((kHugePageBytes - block % kHugePageBytes) % kHugePageBytes, sizeof(Hex8)) << n;
        EXPECT_LT((c - n) * sizeof(Hex8), kHugePageBytes) << n;
    }
}

TEST(LargeArrays, ResizeLargeKeepsContentsAndReservesLittleMore)
{
    std::vector<double> v(1000);
    std::iota(v.begin(), v.end(), 0.0);
    const size_t n = size_t(3) << 20; // 24 MB of doubles
    resizeLarge(v, n);
    ASSERT_EQ(v.size(), n);
    for (size_t i = 0; i < 1000; ++i) ASSERT_EQ(v[i], double(i));
    for (size_t i = 1000; i < n; i += 4099) ASSERT_EQ(v[i], 0.0); // value-initialized
    EXPECT_LT((v.capacity() - n) * sizeof(double), kHugePageBytes);
}

TEST(LargeArrays, SmallArraysAreNotRounded)
{
    std::vector<Hex8> v;
    reserveLarge(v, 1000); // 32 kB: below the large-array size
    EXPECT_LT(v.capacity(), size_t(2000));
    FilledArray<int> f;
    resizeLarge(f, 100);
    EXPECT_EQ(f.capacity(), size_t(100));
}

} // namespace
} // namespace vdbmesh
