/* fuzz/fuzz_surface_csv.c: libFuzzer harness for the asperity CSV parser
 * (mft_surface_parse_csv, src/surface.c), the one behind mft_surface_read_csv.
 *
 * The input is handed over as is, in a heap block of exactly its size (not NUL-terminated),
 * so that reading past len is an ASan report. Checked: a success holds at least one asperity,
 * every value finite with 0 < height <= 2 radius (what the reader promises); a failure names
 * the input ("fuzz.csv") in its message; and the file reader (mft_surface_read_csv on an
 * anonymous memfd, /proc/self/fd/N) gives the same outcome: the same asperities bit for bit,
 * or the same message with the path in place of the name. No size cap: the parser is linear
 * in the input. */
#define _GNU_SOURCE /* memfd_create */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "fuzz_common.h"
#include "mft/surface.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define NAME "fuzz.csv"


static int same_doubles(const double *a, const double *b, size_t n) {
    return n == 0 || memcmp(a, b, n * sizeof *a) == 0;
}

/* The file reader on the same bytes: the same surface, or the same message. */
static void check_file_reader(const uint8_t *data, size_t size, const mft_surface *s,
                              const mft_error *err) {
    const char *memfd_path = fuzz_as_file("fuzz_surface_csv", data, size);
    mft_error ferr;
    mft_surface *f = mft_surface_read_csv(memfd_path, &ferr);
    FUZZ_CHECK((f == NULL) == (s == NULL), "buffer %s, file %s", s ? "ok" : err->message,
               f ? "ok" : ferr.message);
    if (f == NULL) {
        FUZZ_CHECK(ferr.status == err->status, "status %d vs %d", (int)ferr.status,
                   (int)err->status);
        const size_t plen = strlen(memfd_path), nlen = strlen(NAME);
        FUZZ_CHECK(strncmp(ferr.message, memfd_path, plen) == 0 &&
                       strcmp(ferr.message + plen, err->message + nlen) == 0,
                   "file '%s', buffer '%s'", ferr.message, err->message);
        return;
    }
    const size_t n = mft_surface_count(s);
    FUZZ_CHECK(mft_surface_count(f) == n, "%zu vs %zu asperities", mft_surface_count(f), n);
    FUZZ_CHECK(same_doubles(mft_surface_x_m(f), mft_surface_x_m(s), n) &&
                   same_doubles(mft_surface_y_m(f), mft_surface_y_m(s), n) &&
                   same_doubles(mft_surface_height_m(f), mft_surface_height_m(s), n) &&
                   same_doubles(mft_surface_radius_m(f), mft_surface_radius_m(s), n),
               "file and buffer asperities differ");
    mft_surface_free(f);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    char *text = fuzz_memdup(data, size);
    mft_error err;
    memset(&err, 0x5a, sizeof err);
    mft_surface *s = mft_surface_parse_csv(text, size, NAME, &err);
    check_file_reader(data, size, s, &err);
    if (s != NULL) {
        FUZZ_CHECK(err.status == MFT_OK && err.message[0] == '\0', "success, err not cleared");
        const size_t n = mft_surface_count(s);
        FUZZ_CHECK(n > 0, "no asperity");
        const double *x = mft_surface_x_m(s), *y = mft_surface_y_m(s);
        const double *h = mft_surface_height_m(s), *r = mft_surface_radius_m(s);
        for (size_t i = 0; i < n; ++i) {
            FUZZ_CHECK(isfinite(x[i]) && isfinite(y[i]), "asperity %zu position", i);
            FUZZ_CHECK(isfinite(h[i]) && h[i] > 0.0, "asperity %zu height %g", i, h[i]);
            FUZZ_CHECK(isfinite(r[i]) && r[i] > 0.0, "asperity %zu radius %g", i, r[i]);
            FUZZ_CHECK(h[i] <= 2.0 * r[i], "asperity %zu height %g > 2 R %g", i, h[i], r[i]);
        }
        mft_surface_free(s);
    } else {
        FUZZ_CHECK(err.status < 0, "failure with status %d", (int)err.status);
        FUZZ_CHECK(fuzz_message_ok(err.message, sizeof err.message), "bad message");
        FUZZ_CHECK(strncmp(err.message, NAME, strlen(NAME)) == 0, "message '%s' lacks the name",
                   err.message);
    }
    free(text);
    return 0;
}
