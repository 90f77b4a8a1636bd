/* bench/dense_output.c: the cost of one evaluation of a Muller path's dense output, ā at δ̄
 * (mft__path_view_a_bar_at), in its two phases (docs/performance.md).
 *
 * A rough cycle's viscoelastic curve evaluates each contact's path at the curve samples it is
 * attached at, in decreasing δ̄ with one cursor: a sample in phase D (ā as a function of δ̄) is
 * a septic's value; one in phase A (near detachment, δ̄ as a function of ā) inverts a septic by
 * Newton. This integrates 20 paths (n = 0.25, the benchmark's range of K and of starts) and
 * walks each one's phases with PER samples an interval (default 2: a 10^6-cap curve has one
 * or two; a large PER leaves the cost of an evaluation without that of entering an interval),
 * REPEATS times on one thread. It prints the fastest walk's nanoseconds an evaluation in each
 * phase (the fastest: the machine is shared, the others met more interference) and the sum of
 * the ā it computed, so that versions can be compared value for value.
 *
 * Usage: bench_dense_output [PER]
 * Build and run: cmake --build build --target bench_dense_output && build/bench_dense_output */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "../src/internal.h"
#include "mft/jkr.h"
#include "mft/muller.h"

#define N_EXPONENT 0.25
#define TOLERANCE 1e-11 /* mft's default */
#define REPEATS 200

static double seconds(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The samples of nodes [first, last) of the view: SAMPLES_PER_INTERVAL in each interval, at
 * fixed fractions of it, decreasing. */
static size_t samples_of(const mft__path_view *v, size_t first, size_t last, int per,
                         double *x) {
    size_t m = 0;
    for (size_t k = first; k + 1 < last; ++k)
        for (int j = 0; j < per; ++j) {
            const double f = (j + 0.37) / per;
            x[m++] = v->d[k] + f * (v->d[k + 1] - v->d[k]);
        }
    return m;
}

int main(int argc, char **argv) {
    const int per = argc > 1 ? atoi(argv[1]) : 2;
    if (per < 1 || per > 64) {
        fprintf(stderr, "usage: bench_dense_output [PER, samples an interval, 1 to 64]\n");
        return 2;
    }
    /* K of 100–110 µm caps at the benchmark's 2 µm/s (×0.8) and a decade either side; starts
     * as its contacts' (ā_s from 1.0 to 2.5) */
    const double Ks[] = {0.1, 0.3, 1.0, 3.0, 10.0};
    const double starts[] = {1.0, 1.5, 2.0, 2.5};
    enum { PATHS = (sizeof Ks / sizeof Ks[0]) * (sizeof starts / sizeof starts[0]) };
    static mft_muller_path *paths[PATHS];
    static mft__path_view views[PATHS];
    static double xs[2][PATHS][2048 * 64];
    static size_t counts[2][PATHS];
    size_t p = 0, total[2] = {0, 0};
    for (size_t q = 0; q < sizeof Ks / sizeof Ks[0]; ++q)
        for (size_t s = 0; s < sizeof starts / sizeof starts[0]; ++s, ++p) {
            const double a = starts[s], d = mft_jkr_equilibrium_delta_bar(a);
            paths[p] = mft_muller_path_create();
            if (paths[p] == NULL ||
                mft_muller_path_solve(paths[p], N_EXPONENT, Ks[q], a, d, TOLERANCE) != MFT_OK) {
                fprintf(stderr, "dense_output: K = %g, a_s = %g: %s\n", Ks[q], a,
                        paths[p] ? mft_muller_path_error(paths[p]) : "out of memory");
                return 1;
            }
            mft__muller_path_view(paths[p], &views[p]);
            const mft__path_view *v = &views[p];
            if (v->count > 2048) {
                fprintf(stderr, "dense_output: %zu nodes, more than 2048\n", v->count);
                return 1;
            }
            counts[0][p] = samples_of(v, 0, v->switch_index + 1, per, xs[0][p]);
            counts[1][p] = samples_of(v, v->switch_index, v->count, per, xs[1][p]);
            total[0] += counts[0][p];
            total[1] += counts[1][p];
        }
    printf("| phase | paths | evaluations a walk | ns an evaluation (fastest of %d walks) | "
           "sum of ā |\n|---|---|---|---|---|\n", REPEATS);
    for (int ph = 0; ph < 2; ++ph) {
        double best = INFINITY, sum = 0.0;
        for (int r = 0; r < REPEATS; ++r) {
            double acc = 0.0;
            const double t0 = seconds();
            for (size_t i = 0; i < PATHS; ++i) {
                mft__path_cursor cursor = {0};
                for (size_t j = 0; j < counts[ph][i]; ++j)
                    acc += mft__path_view_a_bar_at(&views[i], xs[ph][i][j], &cursor);
            }
            const double t = seconds() - t0;
            if (t < best) best = t;
            sum = acc;
        }
        printf("| %s | %d | %zu | %.1f | %.17g |\n", ph == 0 ? "D (ā of δ̄)" : "A (δ̄ of ā, inverted)",
               PATHS, total[ph], 1e9 * best / (double)total[ph], sum);
    }
    for (size_t i = 0; i < PATHS; ++i) mft_muller_path_free(paths[i]);
    return 0;
}
