/* tests/test_memory.c: the large arrays of src/memory.c: their alignment, their layout in one
 * allocation, their refusal of sizes that overflow, and (on Linux with transparent huge pages)
 * the kernel's huge-page flag on the whole 2 MiB pages inside a large one. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "../src/internal.h" /* mft__alloc_large, mft__alloc_arrays */

#define HUGE_PAGE ((uintptr_t)2 << 20)

/* Small and large allocations start on a cache line, and every byte of them can be written. */
static void test_alignment(void **state) {
    (void)state;
    const size_t sizes[] = {0, 1, 24, 4096, 100000, ((size_t)4 << 20) + 8, (size_t)9 << 20};
    for (size_t k = 0; k < sizeof sizes / sizeof *sizes; ++k) {
        unsigned char *p = mft__alloc_large(sizes[k]);
        assert_non_null(p);
        assert_int_equal((uintptr_t)p % 64, 0);
        memset(p, 0xA5, sizes[k]);
        if (sizes[k] > 0) assert_int_equal(p[sizes[k] - 1], 0xA5);
        free(p);
    }
}

/* Arrays of different element sizes in one block: each on a 64-byte boundary, inside the
 * block's bytes, disjoint from the next (filled one after the other, then each read back). */
static void test_arrays_layout(void **state) {
    (void)state;
    const size_t ns[] = {1, 3, 1000, 300001};
    const size_t size[] = {sizeof(double), sizeof(int), 1, sizeof(size_t), 24};
    enum { ARRAYS = sizeof size / sizeof *size };
    for (size_t q = 0; q < sizeof ns / sizeof *ns; ++q) {
        const size_t n = ns[q];
        size_t at[ARRAYS];
        unsigned char *block = mft__alloc_arrays(n, ARRAYS, size, at);
        assert_non_null(block);
        for (int k = 0; k < ARRAYS; ++k) {
            assert_int_equal(((uintptr_t)block + at[k]) % 64, 0);
            if (k > 0) assert_true(at[k] >= at[k - 1] + n * size[k - 1]);
            memset(block + at[k], 'a' + k, n * size[k]);
        }
        for (int k = 0; k < ARRAYS; ++k) {
            const unsigned char *a = block + at[k];
            for (size_t b = 0; b < n * size[k]; ++b)
                if (a[b] != 'a' + k) fail_msg("n = %zu: array %d byte %zu overwritten", n, k, b);
        }
        free(block);
    }
}

/* Sizes whose total overflows are refused, not wrapped round. */
static void test_arrays_overflow(void **state) {
    (void)state;
    size_t at[2] = {7, 7};
    const size_t size[2] = {sizeof(double), sizeof(double)};
    assert_null(mft__alloc_arrays(SIZE_MAX / 8, 2, size, at));
    assert_null(mft__alloc_arrays(SIZE_MAX / 16 + 1, 2, size, at));
}

/* The flags of the mapping holding address p (its "VmFlags:" line in /proc/self/smaps) into
 * flags; 0 when there is no such file or mapping. */
static int mapping_flags(uintptr_t p, char *flags, size_t cap) {
    FILE *f = fopen("/proc/self/smaps", "r");
    if (f == NULL) return 0;
    char line[512];
    int inside = 0, found = 0;
    while (!found && fgets(line, sizeof line, f) != NULL) {
        unsigned long lo, hi;
        if (sscanf(line, "%lx-%lx ", &lo, &hi) == 2 && strchr(line, '-') < strchr(line, ' '))
            inside = p >= lo && p < hi;
        else if (inside && strncmp(line, "VmFlags:", 8) == 0) {
            const size_t len = strlen(line + 8) < cap ? strlen(line + 8) : cap - 1;
            memcpy(flags, line + 8, len);
            flags[len] = '\0';
            found = 1;
        }
    }
    fclose(f);
    return found;
}

/* Where the kernel has transparent huge pages, a large allocation starts on a 2 MiB page and
 * its whole pages are marked for huge pages ("hg"): the advice was given, to the right range. */
static void test_huge_page_advice(void **state) {
    (void)state;
#if defined(__linux__)
    FILE *thp = fopen("/sys/kernel/mm/transparent_hugepage/enabled", "r");
    char mode[128] = "";
    if (thp != NULL) {
        if (fgets(mode, sizeof mode, thp) == NULL) mode[0] = '\0';
        fclose(thp);
    }
    if (strstr(mode, "[never]") != NULL || mode[0] == '\0') {
        print_message("no transparent huge pages here (%s): skipped\n", thp ? "never" : "none");
        skip();
    }
    const size_t bytes = (size_t)8 << 20;
    unsigned char *p = mft__alloc_large(bytes);
    assert_non_null(p);
    assert_int_equal((uintptr_t)p % HUGE_PAGE, 0);
    char flags[512];
    for (uintptr_t at = (uintptr_t)p; at < (uintptr_t)p + bytes; at += HUGE_PAGE) {
        assert_true(mapping_flags(at, flags, sizeof flags));
        if (strstr(flags, " hg") == NULL)
            fail_msg("page at offset %zu MiB not marked for huge pages: %s",
                     (size_t)((at - (uintptr_t)p) >> 20), flags);
    }
    free(p);
#else
    skip();
#endif
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_alignment),
        cmocka_unit_test(test_arrays_layout),
        cmocka_unit_test(test_arrays_overflow),
        cmocka_unit_test(test_huge_page_advice),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
