/// @file LargeArrays.h
/// @brief Sizing of the large per-vertex and per-element arrays. On Linux it asks for transparent
/// huge pages before the memory is first touched: filling 100 MB then costs 50 page faults
/// instead of 25 000, and page faults (taken serially inside std::vector::resize) were the
/// largest single cost of the array-heavy stages (hex meshes above all).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace vdbmesh {
namespace contour {

/// Advises huge pages for the whole 2 MB pages inside [p, p + bytes) (no effect elsewhere).
inline void adviseHugePages(const void* p, size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    const uintptr_t huge = uintptr_t(2) << 20;
    const uintptr_t begin = (uintptr_t(p) + huge - 1) & ~(huge - 1);
    const uintptr_t end = (uintptr_t(p) + bytes) & ~(huge - 1);
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

/// Reserves room for @a n elements of a large array, advising huge pages before the first touch.
template <typename T, typename A>
void reserveLarge(std::vector<T, A>& v, size_t n)
{
    const size_t kLarge = size_t(4) << 20; // smaller arrays fault in a few hundred pages anyway
    if (v.capacity() >= n || n * sizeof(T) < kLarge) return;
    v.reserve(n);
    adviseHugePages(v.data(), n * sizeof(T));
}

/// v.resize(n) for a large array.
template <typename T, typename A>
void resizeLarge(std::vector<T, A>& v, size_t n)
{
    reserveLarge(v, n);
    v.resize(n);
}

/// v.assign(n, value) for a large array.
template <typename T, typename A>
void assignLarge(std::vector<T, A>& v, size_t n, const T& value)
{
    reserveLarge(v, n);
    v.assign(n, value);
}

} // namespace contour
} // namespace vdbmesh
