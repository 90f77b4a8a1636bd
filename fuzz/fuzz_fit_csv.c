/* fuzz/fuzz_fit_csv.c: libFuzzer harness for the fit data CSV reader (mft_fit_data_read_csv,
 * src/fit.c).
 *
 * The reader takes a path only, so the input is written to an anonymous in-memory file
 * (memfd_create, created once per process, truncated and rewritten per input: no disk, nothing
 * left behind) and read through /proc/self/fd/N. Each input is read with the column names,
 * flags and minimum point counts of every `mft fit` model (JKR, Gent–Schultz with and without
 * Δγ0, rate): the header decides which of them can succeed. Checked: a success has at least
 * min_points rows, finite values, > 0 where flagged, no two equal x, increasing line numbers;
 * a failure names the file. No size cap: the reader is linear (plus a sort for duplicates). */
#define _GNU_SOURCE
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "fuzz_common.h"
#include "mft/fit.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct {
    const char *x, *y;
    unsigned flags;
    size_t min_points;
} read_mode;

/* app/cmd_fit.c: the columns each fit reads, and points = parameters + 1. */
static const read_mode modes[] = {
    {"force_N", "contact_radius_m", MFT_FIT_Y_POSITIVE, 3},
    {"velocity_m_s", "energy_release_rate_J_m2", MFT_FIT_X_POSITIVE | MFT_FIT_Y_POSITIVE, 3},
    {"velocity_m_s", "energy_release_rate_J_m2", MFT_FIT_X_POSITIVE | MFT_FIT_Y_POSITIVE, 4},
    {"velocity_m_s", "pull_off_N", MFT_FIT_X_POSITIVE | MFT_FIT_Y_POSITIVE, 3},
    {"x", "y", 0, 0}, /* no flag, no minimum: every row that parses is kept */
};


static void check_data(const mft_fit_data *d, const read_mode *m) {
    const size_t n = mft_fit_data_count(d);
    FUZZ_CHECK(n >= m->min_points, "%zu rows < %zu", n, m->min_points);
    const double *x = mft_fit_data_x(d), *y = mft_fit_data_y(d);
    for (size_t i = 0; i < n; ++i) {
        FUZZ_CHECK(isfinite(x[i]) && isfinite(y[i]), "row %zu not finite", i);
        FUZZ_CHECK(!(m->flags & MFT_FIT_X_POSITIVE) || x[i] > 0.0, "x[%zu] = %g", i, x[i]);
        FUZZ_CHECK(!(m->flags & MFT_FIT_Y_POSITIVE) || y[i] > 0.0, "y[%zu] = %g", i, y[i]);
        FUZZ_CHECK(mft_fit_data_line(d, i) >= 2, "row %zu at line %zu", i,
                   mft_fit_data_line(d, i));
        if (i > 0)
            FUZZ_CHECK(mft_fit_data_line(d, i) > mft_fit_data_line(d, i - 1), "line order");
        /* duplicates: quadratic, but the inputs are a few kB */
        for (size_t j = 0; j < i; ++j)
            FUZZ_CHECK(x[j] != x[i], "rows %zu and %zu have the same x %g", j, i, x[i]);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *memfd_path = fuzz_as_file("fuzz_fit_csv", data, size);
    for (size_t k = 0; k < sizeof modes / sizeof modes[0]; ++k) {
        const read_mode *m = &modes[k];
        mft_error err;
        memset(&err, 0x5a, sizeof err);
        mft_fit_data *d =
            mft_fit_data_read_csv(memfd_path, m->x, m->y, m->flags, m->min_points, &err);
        if (d != NULL) {
            check_data(d, m);
            mft_fit_data_free(d);
        } else {
            FUZZ_CHECK(err.status < 0, "failure with status %d", (int)err.status);
            FUZZ_CHECK(fuzz_message_ok(err.message, sizeof err.message), "bad message");
            FUZZ_CHECK(strncmp(err.message, memfd_path, strlen(memfd_path)) == 0,
                       "message '%s' does not name the file", err.message);
        }
    }
    return 0;
}
