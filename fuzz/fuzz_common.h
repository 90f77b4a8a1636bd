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
