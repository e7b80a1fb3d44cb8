#include "vdbmesh/core/HeapTuning.h"

#if __has_include(<malloc.h>)
#include <malloc.h>
#endif

namespace vdbmesh {

void keepFreedHeapMapped()
{
#if defined(M_MMAP_THRESHOLD) && defined(M_TRIM_THRESHOLD)
    // Blocks up to 32 MiB (glibc's largest mmap threshold) come from the heap rather than from
    // mappings of their own, and the heap keeps up to 128 MiB of free memory at its top instead
    // of trimming it: freed tree nodes are reused by the next tree without page faults. Larger
    // arrays are still mapped on their own and returned when freed.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 128 << 20);
#endif
}

} // namespace vdbmesh
