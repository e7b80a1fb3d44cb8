/// @file HeapTuning.h
/// @brief Keeps freed heap memory mapped between the stages of a run. A pipeline builds and frees
/// many sparse trees, and each tree's top nodes are 256 KiB tables (32^3 entries, zero-filled on
/// construction). With glibc's defaults the heap gives such memory back to the kernel as soon as
/// it is freed, and the next tree faults it in again page by page: on a sphere of radius 100
/// voxels that was ~40% of an adaptive hex run (0.22 -> 0.14 s). Programs call this once at
/// start; a library does not change its host's allocator on its own.
#pragma once

namespace vdbmesh {

/// Asks the C library's allocator (glibc's mallopt) to serve blocks up to 32 MiB from its heaps
/// and to keep up to 128 MiB of freed memory there instead of returning it to the kernel. No
/// effect where the C library has no such settings.
void keepFreedHeapMapped();

} // namespace vdbmesh
