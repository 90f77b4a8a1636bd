/* bench/path_merge.c: how much of a Muller path is shared between contacts.
 *
 * For one K and n, paths that start from different JKR equilibria (ā_s) are trajectories of
 * the same planar field dā/dδ̄ = K g^(1/n). This prints, for each K, the detachment approach,
 * pull-off and work of paths from several starts, and the largest |ā − ā_ref| for δ̄ between
 * 0 and just above detachment, against the path from the largest start: it measures how fast the trajectories
 * collapse onto one (the fact that a shared-path table would exploit; docs/performance.md).
 * A second table follows, node by node: from which node a path from each start stays within
 * 1e-11 of the path from ā_s = 3, and how many of its nodes are in the steep final part.
 *
 * Build and run: cmake --build build --target bench_path_merge && build/bench_path_merge */
#include <math.h>
#include <stdio.h>

#include "mft/muller.h"

#define N_EXPONENT 0.25 /* the paper's Gent–Schultz n */
#define TOLERANCE 1e-12

int main(void) {
    /* K for R = 100 µm at the paper's three rates (0.2, 2, 20 µm/s imposed) */
    const double Ks[] = {10.7, 1.07, 0.107};
    const double starts[] = {0.8, 1.0, 1.5, 2.0, 3.0, 4.0};
    enum { N_STARTS = sizeof starts / sizeof starts[0] };
    mft_muller_path *paths[N_STARTS];
    for (int k = 0; k < N_STARTS; ++k) paths[k] = mft_muller_path_create();
    printf("| K | ā_s | δ̄_s | δ̄_detach | F̄_po | δ̄ at F̄_po | work | steps | "
           "max |ā − ā_ref|, δ̄_d + 0.01 < δ̄ < 0 |\n|---|---|---|---|---|---|---|---|---|\n");
    for (size_t q = 0; q < sizeof Ks / sizeof Ks[0]; ++q) {
        for (int k = 0; k < N_STARTS; ++k) {
            const double a = starts[k], d = 3.0 * a * a - 2.0 * sqrt(a);
            if (mft_muller_path_solve(paths[k], N_EXPONENT, Ks[q], a, d, TOLERANCE) != MFT_OK) {
                fprintf(stderr, "path_merge: %s\n", mft_muller_path_error(paths[k]));
                return 1;
            }
        }
        const mft_muller_path *ref = paths[N_STARTS - 1];
        for (int k = 0; k < N_STARTS; ++k) {
            const mft_muller_summary *s = mft_muller_path_summary(paths[k]);
            /* on a fine grid of δ̄ from 0 down to 0.01 above detachment (at detachment itself
             * ā ∝ (δ̄ − δ̄_d)^(n/(n+1)) makes any shift of δ̄_d show at full strength) */
            double dev = 0.0;
            const double lo =
                fmax(s->delta_bar_detach, mft_muller_path_summary(ref)->delta_bar_detach) + 0.01;
            for (int j = 0; j <= 20000; ++j) {
                const double x = lo * j / 20000.0;
                dev = fmax(dev, fabs(mft_muller_path_a_bar(paths[k], x) -
                                     mft_muller_path_a_bar(ref, x)));
            }
            printf("| %g | %g | %.4g | %.12f | %.12f | %.6f | %.10g | %zu | %.1e |\n", Ks[q],
                   starts[k], s->delta_bar_start, s->delta_bar_detach, s->pull_off_bar,
                   s->delta_bar_pull_off, s->work_bar, s->steps, dev);
        }
    }
    /* node by node, at the default tolerance: from which node a path stays within 1e-11 of
     * the path from ā_s = 3 (at tolerance 1e-13), looked for down to δ̄ = −1, and how many of
     * its nodes are in phase A (ā as the variable, near detachment) */
    printf("\n| K | ā_s | nodes | phase A nodes | first node within 1e-11 of the ā_s = 3 path "
           "(δ̄ > −1) |\n|---|---|---|---|---|\n");
    mft_muller_path *top = mft_muller_path_create(), *p = mft_muller_path_create();
    for (size_t q = 0; q < sizeof Ks / sizeof Ks[0]; ++q) {
        const double a3 = 3.0;
        if (mft_muller_path_solve(top, N_EXPONENT, Ks[q], a3, 3.0 * a3 * a3 - 2.0 * sqrt(a3),
                                  1e-13) != MFT_OK)
            return 1;
        for (double a = 0.8; a <= 2.81; a += 0.4) {
            if (mft_muller_path_solve(p, N_EXPONENT, Ks[q], a, 3.0 * a * a - 2.0 * sqrt(a), 0.0) !=
                MFT_OK)
                return 1;
            const double *na, *nd;
            const size_t n = mft_muller_path_nodes(p, &na, &nd);
            size_t first = n, switch_node = n;
            for (size_t j = 0; j < n && nd[j] >= -1.0; ++j)
                if (fabs(na[j] - mft_muller_path_a_bar(top, nd[j])) < 1e-11) {
                    first = j;
                    break;
                }
            for (size_t j = 1; j < n; ++j) /* phase A: the steep part, |dā/dδ̄| > 1 */
                if (switch_node == n && na[j - 1] - na[j] > nd[j - 1] - nd[j]) switch_node = j - 1;
            if (first < n)
                printf("| %g | %.1f | %zu | %zu | %zu (%.0f %%) |\n", Ks[q], a, n,
                       n - switch_node, first, 100.0 * (double)first / (double)n);
            else
                printf("| %g | %.1f | %zu | %zu | none |\n", Ks[q], a, n, n - switch_node);
        }
    }
    mft_muller_path_free(top);
    mft_muller_path_free(p);
    for (int k = 0; k < N_STARTS; ++k) mft_muller_path_free(paths[k]);
    return 0;
}
