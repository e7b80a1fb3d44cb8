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

/// Frees the memory of @a v now (clear() keeps it).
template <typename T, typename A>
void releaseLarge(std::vector<T, A>& v)
{
    std::vector<T, A>().swap(v);
}

} // namespace vdbmesh
