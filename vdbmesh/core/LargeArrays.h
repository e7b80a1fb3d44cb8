/// @file LargeArrays.h
/// @brief Sizing of the large per-vertex and per-element arrays the contouring and refinement
/// stages build. On Linux it asks for transparent huge pages before the memory is first touched:
/// filling 100 MB then costs 50 page faults instead of 25 000, and page faults (taken serially
/// inside std::vector::resize) were the largest single cost of the array-heavy stages (hex
/// meshes above all).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace vdbmesh {

/// std::allocator, except that resize() default-initializes: trivially constructible elements
/// are left unwritten, so a large array is first touched (page-faulted) by the parallel loop
/// that fills it instead of by a serial zero-fill.
template <typename T>
struct DefaultInitAllocator : std::allocator<T> {
    template <typename U> struct rebind { using other = DefaultInitAllocator<U>; };
    DefaultInitAllocator() = default;
    template <typename U> DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
    template <typename U> void construct(U* p) noexcept(std::is_nothrow_default_constructible<U>::value)
    {
        ::new (static_cast<void*>(p)) U;
    }
    template <typename U, typename... Args> void construct(U* p, Args&&... args)
    {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

/// A large array whose elements every filling loop writes (resize() leaves them unset).
template <typename T> using FilledArray = std::vector<T, DefaultInitAllocator<T>>;

/// The huge page size the advice below is about.
constexpr size_t kHugePageBytes = size_t(2) << 20;

#if defined(__linux__)
/// madvise's MADV_COLLAPSE (Linux 6.1), missing from older C library headers.
#ifdef MADV_COLLAPSE
constexpr int kCollapse = MADV_COLLAPSE;
#else
constexpr int kCollapse = 25;
#endif
#endif

/// Advises huge pages for the 2 MB pages of [p, p + bytes): the whole ones inside, and those
/// that begin in the first or end in the last 4 KiB page of the range (the allocator's header
/// and slack: the rest of such a page is the same mapping). No effect elsewhere.
inline void adviseHugePages(const void* p, size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    const uintptr_t huge = kHugePageBytes, page = 4096;
    const uintptr_t first = uintptr_t(p), last = uintptr_t(p) + bytes;
    uintptr_t begin = (first + huge - 1) & ~(huge - 1);
    const bool header = (first & ~(huge - 1)) == (first & ~(page - 1));
    if (header) begin = first & ~(huge - 1);
    uintptr_t end = last & ~(huge - 1);
    if (((last + huge - 1) & ~(huge - 1)) == ((last + page - 1) & ~(page - 1))) end = (last + huge - 1) & ~(huge - 1);
    if (end <= begin) return;
    madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
    // The allocator has written its header, so the first 2 MB page already holds a 4 KiB page
    // and would stay in 4 KiB pages: make it one huge page now (Linux 6.1+, else no effect).
    if (header) madvise(reinterpret_cast<void*>(begin), huge, kCollapse);
#else
    (void)p;
    (void)bytes;
#endif
}

/// The capacity to reserve for at least @a n elements of a large array: rounded up so that the
/// block the C library maps for it spans whole huge pages. glibc maps a large block with a
/// 16-byte header and rounds the mapping to 4 KiB pages, and Linux aligns an anonymous mapping
/// of whole huge pages to a huge page; an array of any other size left up to two partial 2 MB
/// pages at its ends, faulted 4 KiB at a time (~1000 faults an array, ~25 us each on the VM
/// this was measured on, and no faster with more threads). Elsewhere it only over-reserves a
/// little (less than 2 MB).
template <typename T>
size_t hugePageCapacity(size_t n)
{
    constexpr size_t kHeader = 24; // the chunk header, and the allocator's rounding to 16 bytes
    const size_t pages = (n * sizeof(T) + kHeader + kHugePageBytes - 1) / kHugePageBytes;
    const size_t fits = (pages * kHugePageBytes - kHeader) / sizeof(T);
    return fits > n ? fits : n;
}

/// Reserves room for @a n elements of a large array, advising huge pages before the first touch.
template <typename T, typename A>
void reserveLarge(std::vector<T, A>& v, size_t n)
{
    const size_t kLarge = size_t(4) << 20; // smaller arrays fault in a few hundred pages anyway
    if (v.capacity() >= n || n * sizeof(T) < kLarge) return;
    v.reserve(hugePageCapacity<T>(n));
    adviseHugePages(v.data(), v.capacity() * sizeof(T));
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

/// Frees the memory of @a v now (clear() keeps it).
template <typename T, typename A>
void releaseLarge(std::vector<T, A>& v)
{
    std::vector<T, A>().swap(v);
}

} // namespace vdbmesh
