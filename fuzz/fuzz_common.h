/* fuzz/fuzz_common.h: small helpers shared by the libFuzzer harnesses (not part of the library).
 *
 * Inputs are cut into parts, each copied into its own heap block of exactly its size (plus the
 * NUL a C string needs), so that AddressSanitizer sees a parser read one byte too far. A broken
 * invariant is reported with FUZZ_CHECK, which prints the condition and traps: libFuzzer saves
 * the input as a crash. */
#ifndef MFT_FUZZ_COMMON_H
#define MFT_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _GNU_SOURCE
#include <sys/mman.h>
#include <unistd.h>

/* The input as a file, for the readers that take a path: an anonymous in-memory file
 * (memfd_create) made once per process and rewritten for every input, so nothing is left on
 * disk; returns its path, /proc/self/fd/N. (Harnesses using it define _GNU_SOURCE first.) */
static inline const char *fuzz_as_file(const char *name, const uint8_t *data, size_t size) {
    static int fd = -1;
    static char path[64];
    if (fd < 0) {
        fd = memfd_create(name, 0);
        if (fd < 0) __builtin_trap();
        snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
    }
    if (ftruncate(fd, 0) != 0) __builtin_trap();
    for (size_t done = 0; done < size;) {
        const ssize_t w = pwrite(fd, data + done, size - done, (off_t)done);
        if (w <= 0) __builtin_trap();
        done += (size_t)w;
    }
    return path;
}
#endif

#define FUZZ_CHECK(cond, ...)                                                        \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "%s:%d: invariant broken: %s: ", __FILE__, __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__);                                            \
            fputc('\n', stderr);                                                     \
            __builtin_trap();                                                        \
        }                                                                            \
    } while (0)

/* A malloc'ed copy of len bytes, NUL-terminated (never NULL: traps when out of memory, which
 * cannot happen below libFuzzer's -rss_limit_mb for these sizes). */
static inline char *fuzz_strndup(const uint8_t *data, size_t len) {
    char *s = malloc(len + 1);
    if (s == NULL) __builtin_trap();
    if (len > 0) memcpy(s, data, len);
    s[len] = '\0';
    return s;
}

/* A malloc'ed copy of exactly len bytes, not NUL-terminated (NULL for len 0). */
static inline char *fuzz_memdup(const uint8_t *data, size_t len) {
    if (len == 0) return NULL;
    char *s = malloc(len);
    if (s == NULL) __builtin_trap();
    memcpy(s, data, len);
    return s;
}

/* True when the message of a failure is a proper, NUL-terminated, non-empty string. */
static inline int fuzz_message_ok(const char *message, size_t capacity) {
    return message[0] != '\0' && memchr(message, '\0', capacity) != NULL;
}

#endif
