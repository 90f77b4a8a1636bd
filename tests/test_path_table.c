/* tests/test_path_table.c: Muller paths interpolated from a table (src/path_table.c) against
 * paths integrated directly at a tighter tolerance, at starts and K between the table's
 * interpolation points; partial paths; the laws and ranges a table refuses. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "mft/jkr.h"
#include "mft/muller.h"
#include "../src/internal.h" /* the table is internal to the library */
#include "support.h"

enum { THREADS = 2 };

typedef struct {
    mft_muller_path *solvers[THREADS];
    mft_muller_path *table_path, *direct;
} fixture;

static int setup(void **state) {
    fixture *f = calloc(1, sizeof *f);
    for (int t = 0; t < THREADS; ++t) f->solvers[t] = mft_muller_path_create();
    f->table_path = mft_muller_path_create();
    f->direct = mft_muller_path_create();
    *state = f;
    return 0;
}

static int teardown(void **state) {
    fixture *f = *state;
    for (int t = 0; t < THREADS; ++t) mft_muller_path_free(f->solvers[t]);
    mft_muller_path_free(f->table_path);
    mft_muller_path_free(f->direct);
    free(f);
    return 0;
}

/* A point in [lo, hi] from a fixed sequence (golden-ratio steps: spread, between the table's
 * Chebyshev points rather than on them). */
static double spread(double lo, double hi, int k, double phase) {
    const double x = fmod(phase + 0.6180339887498949 * k, 1.0);
    return lo + (hi - lo) * x;
}

/* The tabulated path of (K, ā_s) against the direct one at tolerance 1e-13: ā at 400 approaches
 * down to 0.01 above detachment (at detachment ā ∝ (δ̄ − δ̄_d)^(n/(n+1)) magnifies any shift
 * of δ̄_d, which is compared on its own), δ̄_d, the work. Returns the largest ā error. */
static double compare_with_direct(fixture *f, const mft__path_table *t, double n, double K,
                                  double a_s, double tol) {
    const double d_s = mft_jkr_equilibrium_delta_bar(a_s);
    assert_int_equal(mft__path_table_path(t, f->table_path, K, a_s, d_s, -INFINITY), MFT_OK);
    assert_int_equal(mft_muller_path_solve(f->direct, n, K, a_s, d_s, 1e-13), MFT_OK);
    const mft_muller_summary *st = mft_muller_path_summary(f->table_path);
    const mft_muller_summary *sd = mft_muller_path_summary(f->direct);
    assert_int_equal(st->steps, 0);
    if (fabs(st->delta_bar_detach - sd->delta_bar_detach) > tol)
        fail_msg("K %g, a_s %g: detachment %.15g tabulated, %.15g direct", K, a_s,
                 st->delta_bar_detach, sd->delta_bar_detach);
    support_assert_rel(st->work_bar, sd->work_bar, tol, "work");
    double worst = 0.0;
    const double lo = sd->delta_bar_detach + 0.01;
    for (int j = 0; j <= 400; ++j) {
        const double x = d_s + (lo - d_s) * j / 400.0;
        const double e =
            fabs(mft_muller_path_a_bar(f->table_path, x) - mft_muller_path_a_bar(f->direct, x));
        if (e > tol) fail_msg("K %g, a_s %g, delta_bar %.12g: a_bar off by %.3g", K, a_s, x, e);
        worst = fmax(worst, e);
    }
    return worst;
}

/* A table for the law, ranges and tolerance, or the test fails saying why. */
static mft__path_table *table_at(fixture *f, double n, double K_lo, double K_hi, double a_lo,
                                 double a_hi, double tol, mft__path_table_info *info) {
    const char *why = NULL;
    mft__path_table *t =
        mft__path_table_build(n, K_lo, K_hi, a_lo, a_hi, tol, f->solvers, THREADS, info, &why);
    if (t == NULL) fail_msg("no table at tolerance %g: %s", tol, why);
    return t;
}

/* ... at the default tolerance. */
static mft__path_table *table_of(fixture *f, double n, double K_lo, double K_hi, double a_lo,
                                 double a_hi, mft__path_table_info *info) {
    return table_at(f, n, K_lo, K_hi, a_lo, a_hi, 0.0, info);
}

/* The paper's n = 0.25 at the benchmark's K (radii 100-110 um at 2 um/s) and starts from the
 * jump-in to ā_s = 2.2, at the default tolerance: within 2e-9 everywhere. */
static void test_paper_law_against_direct(void **state) {
    fixture *f = *state;
    const double n = 0.25, K_lo = 1.03, K_hi = 1.07, a_lo = 0.7632, a_hi = 2.2;
    mft__path_table_info info;
    mft__path_table *t = table_of(f, n, K_lo, K_hi, a_lo, a_hi, &info);
    assert_true(info.panels >= 8);
    assert_true(info.reference_paths >= 37 * info.panels);
    /* built at the first widths: what the estimate that auto weighs says */
    assert_int_equal(mft__path_table_paths(K_lo, K_hi, a_lo, a_hi),
                     info.reference_paths + info.checked_paths);
    assert_true(info.max_node_error <= 1e-9 && info.max_dense_error <= 1e-8);
    double worst = 0.0;
    for (int k = 0; k < 24; ++k)
        worst = fmax(worst, compare_with_direct(f, t, n, spread(K_lo, K_hi, k, 0.1),
                                                spread(a_lo, a_hi, k, 0.37), 2e-9));
    /* the corners of the ranges */
    worst = fmax(worst, compare_with_direct(f, t, n, K_lo, a_lo, 2e-9));
    worst = fmax(worst, compare_with_direct(f, t, n, K_hi, a_hi, 2e-9));
    assert_true(worst > 0.0); /* interpolated, not the direct path itself */
    /* a start off the equilibrium (it would first stick): not tabulated */
    assert_int_equal(mft__path_table_path(t, f->table_path, K_lo, 1.5,
                                          mft_jkr_equilibrium_delta_bar(1.5) + 1e-3, -INFINITY),
                     MFT_ERR_RANGE);
    /* outside the ranges: refused, not extrapolated */
    const double a = 2.3, d = mft_jkr_equilibrium_delta_bar(a);
    assert_int_equal(mft__path_table_path(t, f->table_path, K_lo, a, d, -INFINITY), MFT_ERR_RANGE);
    assert_int_equal(mft__path_table_path(t, f->table_path, 1.2, 1.0, 1.0, -INFINITY),
                     MFT_ERR_RANGE);
    mft__path_table_free(t);
}

/* A non-integer 1/n (the rate through pow), a wider K range (several panels in ln K), the
 * fastest of the paper's rates. */
static void test_other_law_against_direct(void **state) {
    fixture *f = *state;
    const double n = 0.3, K_lo = 0.09, K_hi = 0.12, a_lo = 0.8, a_hi = 1.6;
    mft__path_table_info info;
    mft__path_table *t = table_of(f, n, K_lo, K_hi, a_lo, a_hi, &info);
    assert_true(info.panels >= 2 * 7); /* ln K spans 0.29: panels in K too */
    for (int k = 0; k < 12; ++k)
        compare_with_direct(f, t, n, spread(K_lo, K_hi, k, 0.2), spread(a_lo, a_hi, k, 0.71),
                            2e-9);
    mft__path_table_free(t);
}

/* Looser tolerances, where the last grid node of phase A (~1e-3 above ā = 0, where δ̄ is flat
 * in ā) was interpolated to or below the detachment's δ̄ by the interpolation's own error: at
 * 1e-7 a check path of the 10^6-cap benchmark's table (its ranges below), so the table was
 * refused and every path integrated (7 times slower); at 1e-10 two of the 10^5-cap benchmark's
 * contacts (below), integrated instead. Now tables and paths, their nodes in order, within the
 * tolerance's bounds of the direct paths. */
static void test_loose_tolerances(void **state) {
    fixture *f = *state;
    mft__path_table_info info;
    mft__path_table *t =
        table_at(f, 0.25, 1.0345222782190333, 1.0679167277688275, 0.76314301019037734,
                 2.5507634962507915, 1e-7, &info);
    for (int k = 0; k < 8; ++k)
        compare_with_direct(f, t, 0.25, spread(1.035, 1.067, k, 0.4), spread(0.77, 2.5, k, 0.1),
                            2e-5);
    mft__path_table_free(t);
    t = table_at(f, 0.25, 1.03452255862662, 1.0679167277688275, 0.76332477996976467,
                 2.3505928372772393, 1e-10, &info);
    const double K[2] = {1.0481777266345123, 1.0482838573638424},
                 a_s[2] = {2.0632389031755025, 2.063268091977827};
    for (int k = 0; k < 2; ++k) {
        compare_with_direct(f, t, 0.25, K[k], a_s[k], 2e-8);
        const double *a, *d;
        const size_t count = mft_muller_path_nodes(f->table_path, &a, &d);
        for (size_t j = 0; j + 1 < count; ++j) assert_true(d[j + 1] < d[j] && a[j + 1] <= a[j]);
    }
    mft__path_table_free(t);
}

/* A path stopped below δ̄_stop: the first nodes of the whole one, the same bits, and no
 * summary beyond its start; the threads that build a table do not change it. */
static void test_stopped_path_and_threads(void **state) {
    fixture *f = *state;
    mft__path_table_info info;
    const char *why = NULL;
    mft__path_table *t2 =
        mft__path_table_build(0.25, 1.0, 1.1, 0.9, 1.4, 0.0, f->solvers, THREADS, &info, &why);
    mft__path_table *t1 =
        mft__path_table_build(0.25, 1.0, 1.1, 0.9, 1.4, 0.0, f->solvers, 1, &info, &why);
    assert_non_null(t1);
    assert_non_null(t2);
    const double a_s = 1.234, d_s = mft_jkr_equilibrium_delta_bar(a_s), K = 1.05;
    assert_int_equal(mft__path_table_path(t2, f->table_path, K, a_s, d_s, -INFINITY), MFT_OK);
    assert_int_equal(mft__path_table_path(t1, f->direct, K, a_s, d_s, -INFINITY), MFT_OK);
    const double *a, *d, *a1, *d1;
    const size_t count = mft_muller_path_nodes(f->table_path, &a, &d);
    assert_int_equal(mft_muller_path_nodes(f->direct, &a1, &d1), count);
    assert_memory_equal(a, a1, count * sizeof(double));
    assert_memory_equal(d, d1, count * sizeof(double));
    double *whole_a = malloc(count * sizeof(double)), *whole_d = malloc(count * sizeof(double));
    memcpy(whole_a, a, count * sizeof(double));
    memcpy(whole_d, d, count * sizeof(double));
    const double stop = 0.5 * (d_s + mft_muller_path_summary(f->table_path)->delta_bar_detach);
    assert_int_equal(mft__path_table_path(t2, f->table_path, K, a_s, d_s, stop), MFT_OK);
    const size_t part = mft_muller_path_nodes(f->table_path, &a, &d);
    assert_true(part > 1 && part < count);
    assert_true(d[part - 1] < stop && d[part - 2] >= stop);
    assert_memory_equal(a, whole_a, part * sizeof(double));
    assert_memory_equal(d, whole_d, part * sizeof(double));
    assert_true(isnan(mft_muller_path_summary(f->table_path)->delta_bar_detach));
    assert_true(isnan(mft_muller_path_summary(f->table_path)->work_bar));
    /* a window of the path (mft__path_table_fill, as the stores of src/contact.c make it):
     * from the last node at or above its top (in phase D or A), the same bits as the whole
     * path's, nothing made before it; a top above the start, the whole path */
    assert_int_equal(mft__path_table_path(t2, f->table_path, K, a_s, d_s, -INFINITY), MFT_OK);
    mft__path_view view;
    mft__muller_path_view(f->table_path, &view);
    const size_t sw = view.switch_index;
    const mft_muller_summary whole_sum = *mft_muller_path_summary(f->table_path);
    assert_true(sw > 2 && sw + 4 < count);
    /* the stop above is in phase D: the nodes after it, and phase A's, are not made */
    assert_true(part <= sw);
    mft__path_spot spot;
    assert_int_equal(mft__path_table_locate(t2, K, a_s, d_s, &spot), count);
    double *wa = malloc(count * sizeof(double)), *wd = malloc(count * sizeof(double));
    assert_non_null(wa);
    assert_non_null(wd);
    for (int w = 0; w < 5; ++w) {
        /* above the start (the whole path), in phase D, in phase A, at its last nodes (these
         * three to detachment), and from phase D to a stop in phase A */
        const double top = w == 0   ? whole_d[0] + 1.0
                           : w == 1 ? 0.5 * (whole_d[1] + whole_d[2])
                           : w == 2 ? 0.5 * (whole_d[sw + 2] + whole_d[sw + 3])
                           : w == 3 ? whole_d[count - 3]
                                    : 0.5 * (whole_d[1] + whole_d[2]);
        const double bottom = w == 4   ? 0.5 * (whole_d[sw + 2] + whole_d[sw + 3])
                              : w >= 2 ? -INFINITY
                                       : stop;
        size_t first = SIZE_MAX, got = 0, w_sw = 0;
        mft_muller_summary w_sum;
        assert_int_equal(mft__path_table_fill(t2, &spot, a_s, d_s, top, bottom, wa, wd, &first,
                                              &got, &w_sw, &w_sum),
                         MFT_OK);
        assert_int_equal(w_sw, sw);
        if (w == 0) {
            assert_int_equal(first, 0);
        } else {
            assert_true(first > 0 && first < got);
            assert_true(whole_d[first] >= top && whole_d[first + 1] < top);
            assert_true(isnan(wa[first - 1]) && isnan(wd[first - 1]));
        }
        const size_t upto = w == 4 ? sw + 4 : w >= 2 ? count : part;
        assert_int_equal(got, upto);
        assert_memory_equal(wa + first, whole_a + first, (upto - first) * sizeof(double));
        assert_memory_equal(wd + first, whole_d + first, (upto - first) * sizeof(double));
        if (upto == count) { /* to detachment: the whole path's summary */
            assert_memory_equal(&w_sum.delta_bar_detach, &whole_sum.delta_bar_detach,
                                sizeof(double));
            assert_memory_equal(&w_sum.work_bar, &whole_sum.work_bar, sizeof(double));
        } else {
            assert_true(isnan(w_sum.delta_bar_detach) && isnan(w_sum.work_bar));
        }
    }
    free(wa);
    free(wd);
    free(whole_a);
    free(whole_d);
    mft__path_table_free(t1);
    mft__path_table_free(t2);
}

/* Ranges that are points (equal radii, equal starts): one node in that direction, the
 * direct path's values there, and nothing beside it. */
static void test_point_ranges(void **state) {
    fixture *f = *state;
    mft__path_table_info info;
    mft__path_table *t = table_of(f, 0.25, 1.05, 1.05, 1.2, 1.2, &info);
    assert_int_equal(info.panels, 1);
    assert_int_equal(info.reference_paths, 2); /* the grid's path and the one reference */
    compare_with_direct(f, t, 0.25, 1.05, 1.2, 2e-9);
    const double d = mft_jkr_equilibrium_delta_bar(1.3);
    assert_int_equal(mft__path_table_path(t, f->table_path, 1.05, 1.3, d, -INFINITY), MFT_ERR_RANGE);
    mft__path_table_free(t);
    /* equal radii only: panels in ā_s, one node in K */
    t = table_of(f, 0.25, 1.05, 1.05, 0.9, 1.5, &info);
    assert_true(info.panels >= 4);
    for (int k = 0; k < 6; ++k) compare_with_direct(f, t, 0.25, 1.05, spread(0.9, 1.5, k, 0.3), 2e-9);
    mft__path_table_free(t);
}

/* What is not tabulated: the stiff quasi-elastic limit, tolerances the reference paths cannot
 * beat by 100, ranges that are not ranges. */
static void test_refused(void **state) {
    fixture *f = *state;
    mft__path_table_info info;
    const char *why = NULL;
    assert_null(mft__path_table_build(0.25, 1e8, 1.1e8, 0.9, 1.4, 0.0, f->solvers, THREADS, &info,
                                      &why));
    support_check_contains(why, "stiff");
    assert_null(mft__path_table_build(0.25, 1.0, 1.1, 0.9, 1.4, 1e-13, f->solvers, THREADS, &info,
                                      &why));
    support_check_contains(why, "tolerance");
    assert_null(mft__path_table_build(0.25, 1.1, 1.0, 0.9, 1.4, 0.0, f->solvers, THREADS, &info,
                                      &why));
    support_check_contains(why, "ranges");
    assert_null(mft__path_table_build(0.25, 1.0, 1.1, 0.9, NAN, 0.0, f->solvers, THREADS, &info,
                                      &why));
}

/* The Lagrange basis on Chebyshev–Lobatto points (the table's and the clusters' interpolation)
 * against two independent computations: the barycentric formula by divisions,
 * w_j = c_j/(x − p_j) / Σ_k c_k/(x − p_k), to rounding; and the product form
 * L_j(x) = Π_{k≠j} (x − p_k)/(p_j − p_k), to the conditioning of the rounded points (the
 * barycentric weights c_j are those of the exact points: the two differ by about
 * eps·|offset|/span). For the point counts in use and others, both orders, spans from 1e-30
 * and a micrometre (gaps) to one (ln R, s), x inside, outside by a tenth of the span, and at
 * the points themselves. */
static void test_lobatto_basis(void **state) {
    (void)state;
    const int counts[] = {2, 4, 9, 12, 13};
    /* the last span: unscaled, the products of 12 differences would underflow */
    const double offsets[] = {2e-5, -9.2, 0.3, 1e-29}, spans[] = {1.5e-6, 0.095, 1.0, 1e-30};
    for (size_t ic = 0; ic < sizeof counts / sizeof *counts; ++ic)
        for (size_t is = 0; is < sizeof spans / sizeof *spans; ++is)
            for (int order = 0; order < 2; ++order) {
                const int q = counts[ic];
                double p[13], w[13];
                for (int j = 0; j < q; ++j) {
                    const double u = 0.5 * (1.0 - cos(3.14159265358979323846 * j / (q - 1)));
                    p[j] = offsets[is] + spans[is] * (order ? 1.0 - u : u);
                }
                for (int k = 0; k < 40 + q; ++k) {
                    /* 40 points in and around the span, then each point itself */
                    const double x = k < 40 ? offsets[is] + spans[is] * spread(-0.1, 1.1, k, 0.2)
                                            : p[k - 40];
                    mft__lobatto_basis(p, q, x, w);
                    double bary[13], bary_sum = 0.0;
                    for (int j = 0; j < q; ++j) {
                        bary[j] = (j & 1 ? -1.0 : 1.0) * (j == 0 || j == q - 1 ? 0.5 : 1.0) /
                                  (x - p[j]);
                        bary_sum += bary[j];
                    }
                    /* rounding, relative to the sizes the sum of the weights cancels */
                    double size = 0.0;
                    for (int j = 0; j < q; ++j) size += fabs(w[j]);
                    const double cond = 1.0 + fabs(offsets[is]) / spans[is];
                    double sum = 0.0;
                    for (int j = 0; j < q; ++j) {
                        double l = 1.0;
                        for (int m = 0; m < q; ++m)
                            if (m != j) l *= (x - p[m]) / (p[j] - p[m]);
                        const double b = k < 40 ? bary[j] / bary_sum : l;
                        if (!(fabs(w[j] - b) <= 1e-15 * q * size) ||
                            !(fabs(w[j] - l) <= 1e-13 * cond * size))
                            fail_msg("%d points, span %g, x %.17g: w[%d] = %.17g, by divisions "
                                     "%.17g, product form %.17g", q, spans[is], x, j, w[j], b,
                                     l);
                        if (k >= 40) assert_true(w[j] == (j == k - 40 ? 1.0 : 0.0));
                        sum += w[j];
                    }
                    assert_true(fabs(sum - 1.0) <= 1e-15 * q * size);
                }
            }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paper_law_against_direct),
        cmocka_unit_test(test_other_law_against_direct),
        cmocka_unit_test(test_loose_tolerances),
        cmocka_unit_test(test_stopped_path_and_threads),
        cmocka_unit_test(test_point_ranges),
        cmocka_unit_test(test_refused),
        cmocka_unit_test(test_lobatto_basis),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
