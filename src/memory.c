/* src/memory.c: large arrays, backed by huge pages where the system has them.
 *
 * A million asperities take a few hundred megabytes in arrays that are read at random (the
 * placement's grid, the Muller paths' nodes, the per-contact arrays gathered by sorted index).
 * With 4 KiB pages each first touch is a page fault and each random read risks a TLB miss; on
 * Linux the kernel backs a range it was told of (madvise MADV_HUGEPAGE, in its "madvise" mode of
 * transparent huge pages, Debian's default) with 2 MiB pages instead. Only whole 2 MiB pages
 * inside an array are told of, so no byte is touched that the array does not touch itself; a
 * large array starts on such a page, so that none of it is lost at its start. Every array
 * starts on a cache line. Elsewhere the pages stay small. */
#define _DEFAULT_SOURCE /* madvise (glibc hides it under _POSIX_C_SOURCE alone) */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "internal.h"

#define HUGE_PAGE ((size_t)2 << 20) /* a transparent huge page on x86-64 (and arm64, 4 KiB) */
#define LARGE_BYTES (2 * HUGE_PAGE) /* smaller arrays: small pages */
#define ARRAY_ALIGN 64              /* every array starts on a cache line */

#if defined(__linux__) && defined(MADV_HUGEPAGE)
#define HUGE_PAGES 1
#else
#define HUGE_PAGES 0
#endif

void *mft__alloc_large(size_t bytes) {
    const int large = HUGE_PAGES && bytes >= LARGE_BYTES;
    void *p = NULL;
    if (posix_memalign(&p, large ? HUGE_PAGE : ARRAY_ALIGN, bytes ? bytes : 1) != 0) return NULL;
#if HUGE_PAGES
    /* advice only: without transparent huge pages it fails, and the pages stay small */
    if (large) (void)madvise(p, bytes / HUGE_PAGE * HUGE_PAGE, MADV_HUGEPAGE);
#endif
    return p;
}

void *mft__alloc_arrays(size_t n, size_t count, const size_t size[], size_t offset[]) {
    size_t total = 0;
    for (size_t k = 0; k < count; ++k) {
        if (size[k] > 0 && n > (SIZE_MAX - total - ARRAY_ALIGN) / size[k]) return NULL;
        offset[k] = total;
        total += (n * size[k] + ARRAY_ALIGN - 1) / ARRAY_ALIGN * ARRAY_ALIGN;
    }
    return mft__alloc_large(total);
}
