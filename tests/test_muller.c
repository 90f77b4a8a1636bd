/* tests/test_muller.c: Muller detachment paths against the independent rk8pd oracle
 * (tests/oracle.c), the elastic limit β → 0, and robustness over the validated ranges. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <gsl/gsl_integration.h>

#include "mft/jkr.h"
#include "mft/material.h"
#include "mft/muller.h"
#include "../src/internal.h" /* the compact path view that src/contact.c stores paths with */
#include "oracle.h"
#include "support.h"

static void start_at_load(double F_bar, double *a, double *d) {
    *a = mft_jkr_a_bar_from_load_bar(F_bar);
    *d = mft_jkr_equilibrium_delta_bar(*a);
}

static int setup(void **state) {
    *state = mft_muller_path_create();
    return *state ? 0 : -1;
}
static int teardown(void **state) {
    mft_muller_path_free(*state);
    return 0;
}

/* The library at its default tolerance against rk8pd at 1e-13: pull-off, detachment approach
 * and work to 1e-8 relative (the bar), the pull-off's location to 1e-7. */
static void test_against_oracle(void **state) {
    mft_muller_path *p = *state;
    const double ns[] = {0.1, 0.25, 0.5, 1.0};
    const double Ks[] = {0.012, 0.12, 1.2, 10.0, 100.0};
    const double Fs[] = {-0.99, 0.0, 2.05, 100.0};
    int cases = 0;
    for (size_t i = 0; i < 4; ++i)
        for (size_t j = 0; j < 5; ++j)
            for (size_t k = 0; k < 4; ++k) {
                double a, d;
                start_at_load(Fs[k], &a, &d);
                oracle_muller_result o;
                assert_int_equal(oracle_muller(ns[i], Ks[j], a, d, 1e-13, &o), 0);
                assert_int_equal(mft_muller_path_solve(p, ns[i], Ks[j], a, d, 0.0), MFT_OK);
                const mft_muller_summary *s = mft_muller_path_summary(p);
                char what[96];
                snprintf(what, sizeof what, "n=%g K=%g F=%g pull-off", ns[i], Ks[j], Fs[k]);
                support_assert_rel(s->pull_off_bar, o.pull_off_bar, 1e-8, what);
                snprintf(what, sizeof what, "n=%g K=%g F=%g detach", ns[i], Ks[j], Fs[k]);
                support_assert_rel(s->delta_bar_detach, o.delta_bar_detach, 1e-8, what);
                snprintf(what, sizeof what, "n=%g K=%g F=%g work", ns[i], Ks[j], Fs[k]);
                assert_true(fabs(s->work_bar - o.work_bar) <= 1e-8 * fmax(1.0, fabs(o.work_bar)));
                snprintf(what, sizeof what, "n=%g K=%g F=%g pull-off approach", ns[i], Ks[j], Fs[k]);
                assert_true(fabs(s->delta_bar_pull_off - o.delta_bar_pull_off) <=
                            1e-7 * fmax(1.0, fabs(o.delta_bar_pull_off)));
                ++cases;
            }
    assert_int_equal(cases, 80);
}

/* Tightening the library's tolerance brings it closer still (1e-11 relative at 1e-13). */
static void test_tight_tolerance_converges(void **state) {
    mft_muller_path *p = *state;
    double a, d;
    start_at_load(2.05, &a, &d);
    oracle_muller_result o;
    assert_int_equal(oracle_muller(0.25, 1.2, a, d, 1e-14, &o), 0);
    assert_int_equal(mft_muller_path_solve(p, 0.25, 1.2, a, d, 1e-13), MFT_OK);
    const mft_muller_summary *s = mft_muller_path_summary(p);
    support_assert_rel(s->pull_off_bar, o.pull_off_bar, 1e-11, "pull-off");
    support_assert_rel(s->delta_bar_detach, o.delta_bar_detach, 1e-11, "detach");
    support_assert_rel(s->delta_bar_pull_off, o.delta_bar_pull_off, 1e-9, "pull-off approach");
}

/* A start off the equilibrium branch (G < Δγ0) first sticks, then detaches; and one with
 * G > Δγ0 recedes at once. Both against the oracle. */
static void test_off_equilibrium_starts(void **state) {
    mft_muller_path *p = *state;
    const double starts[][2] = {{1.0, 1.5}, {1.0, 0.5}, {0.8, -0.5}};
    for (size_t k = 0; k < 3; ++k) {
        oracle_muller_result o;
        assert_int_equal(oracle_muller(0.25, 1.0, starts[k][0], starts[k][1], 1e-13, &o), 0);
        assert_int_equal(mft_muller_path_solve(p, 0.25, 1.0, starts[k][0], starts[k][1], 0.0),
                         MFT_OK);
        const mft_muller_summary *s = mft_muller_path_summary(p);
        support_assert_rel(s->pull_off_bar, o.pull_off_bar, 1e-8, "pull-off");
        support_assert_rel(s->delta_bar_detach, o.delta_bar_detach, 1e-8, "detach");
        assert_true(fabs(s->work_bar - o.work_bar) <= 1e-8 * fmax(1.0, fabs(o.work_bar)));
    }
}

/* β → 0 (K → ∞): the pull-off decreases monotonically towards F0 and the detachment approach
 * towards δ̄_c, for every n; the work towards the elastic P(ā_s) − P(ā_c). */
static void test_elastic_limit(void **state) {
    mft_muller_path *p = *state;
    const double ns[] = {0.1, 0.25, 0.5, 1.0};
    double a, d;
    start_at_load(2.05, &a, &d);
    for (size_t i = 0; i < 4; ++i) {
        double prev_po = INFINITY, prev_det = -INFINITY, prev_dW = INFINITY;
        const double W_el = mft_jkr_work_potential_bar(a) -
                            mft_jkr_work_potential_bar(MFT_JKR_A_FIXED_GRIP);
        for (double K = 1e-2; K <= 1.001e8; K *= 10.0) {
            assert_int_equal(mft_muller_path_solve(p, ns[i], K, a, d, 0.0), MFT_OK);
            const mft_muller_summary *s = mft_muller_path_summary(p);
            /* viscous dissipation vanishes: the work rises to the elastic one */
            assert_true(W_el - s->work_bar > 0.0 && W_el - s->work_bar < prev_dW);
            prev_dW = W_el - s->work_bar;
            assert_true(s->pull_off_bar < prev_po);
            assert_true(s->delta_bar_detach > prev_det);
            assert_true(s->pull_off_bar > 1.0 - 1e-9);
            assert_true(s->delta_bar_detach < MFT_JKR_D_FIXED_GRIP + 1e-9);
            prev_po = s->pull_off_bar;
            prev_det = s->delta_bar_detach;
        }
        if (ns[i] == 1.0) { /* pull-off − 1 ≈ 0.0089/K for n = 1 */
            assert_true(prev_po - 1.0 < 2e-8); /* 1e-8 noise in the stiff limit */
            assert_true(prev_det - MFT_JKR_D_FIXED_GRIP < 1e-6);
            assert_true(prev_dW < 1e-5); /* slow: the fold at ā_c dissipates ~K^(-2/3) */
        } else {
            assert_true(prev_po - 1.0 < 0.35); /* n = 0.1 converges slowly: K^(−n) */
        }
    }
}

/* No NaN, no stall over the validated box: n in [0.1, 1], K in [1e-8, 1e8], F̄ in [−0.99, 1e4].
 * Every path satisfies G >= Δγ0 (g >= 0) at its nodes and between them. */
static void test_robust_over_validated_ranges(void **state) {
    mft_muller_path *p = *state;
    const double ns[] = {0.1, 0.25, 0.5, 0.8, 1.0};
    const double Fs[] = {-0.99, 0.0, 2.05, 1e2, 1e4};
    for (size_t i = 0; i < 5; ++i)
        for (double K = 1e-8; K <= 1.001e8; K *= 100.0)
            for (size_t k = 0; k < 5; ++k) {
                double a, d;
                start_at_load(Fs[k], &a, &d);
                const mft_status st = mft_muller_path_solve(p, ns[i], K, a, d, 0.0);
                if (st != MFT_OK)
                    fail_msg("n=%g K=%g F=%g: %s", ns[i], K, Fs[k], mft_muller_path_error(p));
                const mft_muller_summary *s = mft_muller_path_summary(p);
                assert_true(isfinite(s->pull_off_bar) && s->pull_off_bar >= 1.0 - 1e-9);
                assert_true(isfinite(s->delta_bar_detach) && s->delta_bar_detach < d);
                assert_true(isfinite(s->work_bar));
                const double *A, *D;
                const size_t m = mft_muller_path_nodes(p, &A, &D);
                assert_true(m >= 3);
                assert_true(A[m - 1] == 0.0);
                for (size_t j = 0; j + 1 < m; ++j) {
                    assert_true(D[j + 1] <= D[j] && A[j + 1] <= A[j] * (1.0 + 1e-9));
                    const double dm = 0.5 * (D[j] + D[j + 1]);
                    const double am = mft_muller_path_a_bar(p, dm);
                    for (int e = 0; e < 2; ++e) {
                        const double aa = e ? am : A[j], dd = e ? dm : D[j];
                        if (!(aa > 0.0)) continue;
                        const double G = mft_jkr_release_rate_bar(aa, dd);
                        if (!(G >= 1.0 - 1e-6))
                            fail_msg("n=%g K=%g F=%g node %zu: G/dg0 = %.12g", ns[i], K, Fs[k],
                                     j, G);
                    }
                }
            }
}

/* The dense output is consistent with the integrated work: ∫F̄(ā(δ̄), δ̄) dδ̄ by adaptive
 * quadrature over the interpolant equals work_bar. */
typedef struct {
    const mft_muller_path *p;
} dense_ctx;
static double dense_load(double d, void *vp) {
    const dense_ctx *c = vp;
    return mft_jkr_load_bar(mft_muller_path_a_bar(c->p, d), d);
}
static void test_dense_output_matches_work(void **state) {
    mft_muller_path *p = *state;
    const double Ks[] = {0.12, 1.2, 10.0};
    for (size_t j = 0; j < 3; ++j) {
        double a, d;
        start_at_load(2.05, &a, &d);
        assert_int_equal(mft_muller_path_solve(p, 0.25, Ks[j], a, d, 0.0), MFT_OK);
        const mft_muller_summary *s = mft_muller_path_summary(p);
        gsl_integration_workspace *w = gsl_integration_workspace_alloc(2000);
        dense_ctx ctx = {p};
        gsl_function f = {dense_load, &ctx};
        double result, abserr;
        gsl_integration_qags(&f, s->delta_bar_detach, s->delta_bar_start, 0.0, 1e-12, 2000, w,
                             &result, &abserr);
        gsl_integration_workspace_free(w);
        support_assert_rel(result, s->work_bar, 1e-9, "dense work");
        /* and the dense path reaches the pull-off value at its location */
        support_assert_rel(-dense_load(s->delta_bar_pull_off, &ctx), s->pull_off_bar, 1e-8, "dense po");
    }
}

/* A stored path keeps only its nodes (ā, δ̄) and its law; its dense output recomputes the
 * nodes' derivatives. Walked with a cursor (as the curve sums do, reusing a node's derivatives
 * from one interval to the next) it equals the path's own dense output bit for bit, on both
 * phases, across the switch, and for the stiff derivative formula (large K). */
static void test_compact_view_is_the_path(void **state) {
    mft_muller_path *p = *state;
    const double Ks[] = {0.12, 1.2, 10.0, 3e4};
    const double tols[] = {0.0, 1e-9, 1e-13};
    for (size_t j = 0; j < 4; ++j) {
        for (size_t t = 0; t < 3; ++t) {
            double a, d;
            start_at_load(3.0, &a, &d);
            assert_int_equal(mft_muller_path_solve(p, j == 1 ? 0.3 : 0.25, Ks[j], a, d, tols[t]),
                             MFT_OK);
            const mft_muller_summary *s = mft_muller_path_summary(p);
            const double *na, *nd;
            const size_t n = mft_muller_path_nodes(p, &na, &nd);
            double *ca = malloc(n * sizeof *ca), *cd = malloc(n * sizeof *cd);
            assert_non_null(ca);
            assert_non_null(cd);
            memcpy(ca, na, n * sizeof *ca);
            memcpy(cd, nd, n * sizeof *cd);
            mft__path_view own;
            mft__muller_path_view(p, &own);
            const mft__path_view copy = {n, own.switch_index, ca, cd,
                                         mft__muller_law_make(j == 1 ? 0.3 : 0.25, Ks[j], tols[t]),
                                         0};
            mft__path_cursor cursor = {0};
            size_t mismatches = 0, phase_a = 0;
            const int m = 5000;
            for (int q = 0; q <= m; ++q) {
                const double x = s->delta_bar_start + (s->delta_bar_detach - s->delta_bar_start) *
                                                          (double)q / m;
                const double walked = mft__path_view_a_bar_at(&copy, x, &cursor);
                mismatches += walked != mft_muller_path_a_bar(p, x);
                phase_a += cursor.valid && cursor.k >= own.switch_index;
            }
            free(ca);
            free(cd);
            assert_int_equal(mismatches, 0);
            assert_true(phase_a > 0); /* the walk did cross into phase A */
        }
    }
}

/* The derivatives a path view computes at a node (those of the trajectory through it) for
 * three nodes on a tightly solved path at x − ε, x, x + ε (x = δ̄ in phase D, ā in phase A).
 * base and switch_index put every interval in one phase with no switch node. */
static void derivatives_at_three(const mft_muller_path *r, mft__muller_law law, int phase_a,
                                 double x, double eps, double y2[3], double *y3_mid) {
    double na[3], nd[3];
    for (int q = 0; q < 3; ++q) { /* descending along the path */
        const double xq = x + eps * (1 - q);
        if (phase_a) {
            na[q] = xq;
            /* δ̄ at ā = xq: invert the dense output by bisection */
            double lo = mft_muller_path_summary(r)->delta_bar_detach, hi = 10.0;
            for (int it = 0; it < 200; ++it) {
                const double mid = 0.5 * (lo + hi);
                if (mft_muller_path_a_bar(r, mid) < xq) lo = mid; else hi = mid;
            }
            nd[q] = 0.5 * (lo + hi);
        } else {
            nd[q] = xq;
            na[q] = mft_muller_path_a_bar(r, xq);
        }
    }
    const mft__path_view v = {3, phase_a ? 0 : 100, na, nd, law, phase_a ? 1 : 0};
    mft__path_cursor c = {0};
    (void)mft__path_view_a_bar_at(&v, 0.5 * (nd[0] + nd[1]), &c);
    assert_true(c.valid && c.k == 0);
    y2[0] = c.y2[0];
    y2[1] = c.y2[1];
    *y3_mid = c.y3[1];
    (void)mft__path_view_a_bar_at(&v, 0.5 * (nd[1] + nd[2]), &c);
    assert_true(c.valid && c.k == 1);
    y2[2] = c.y2[1];
}

/* The third derivatives at the nodes (of the septic dense output) against the central
 * difference of the second derivatives along a tightly solved path: both phases, an integer
 * and a non-integer 1/n, three rates; and the switch node's phase A values (converted from
 * phase D ones) against phase A's own formula at the same point. */
static void test_node_third_derivatives(void **state) {
    mft_muller_path *r = *state;
    const double Ks[] = {0.12, 1.2, 10.0};
    const double ns[] = {0.25, 0.3};
    for (size_t i = 0; i < 2; ++i) {
        for (size_t j = 0; j < 3; ++j) {
            double a, d;
            start_at_load(3.0, &a, &d);
            assert_int_equal(mft_muller_path_solve(r, ns[i], Ks[j], a, d, 1e-14), MFT_OK);
            const mft_muller_summary *s = mft_muller_path_summary(r);
            const mft__muller_law law = mft__muller_law_make(ns[i], Ks[j], 0.0);
            size_t checked = 0;
            for (int q = 1; q <= 9; ++q) {
                /* phase D: δ̄ over the receding part (q = dā/dδ̄ small there); phase A: ā */
                const double xd = s->delta_bar_start + (s->delta_bar_detach - s->delta_bar_start) *
                                                           (0.05 + 0.06 * q);
                const double xa = mft_muller_path_a_bar(r, s->delta_bar_detach) + 0.05 * q * 0.2;
                for (int ph = 0; ph < 2; ++ph) {
                    double y2[3], y3;
                    const double xx = ph ? xa + 0.02 : xd, eps = 1e-3 * fmax(fabs(xx), 0.1);
                    derivatives_at_three(r, law, ph, xx, eps, y2, &y3);
                    if (!isfinite(y3) || !isfinite(y2[0]) || !isfinite(y2[2])) continue;
                    const double fd = (y2[0] - y2[2]) / (2.0 * eps);
                    if (fabs(fd - y3) > 1e-4 * (fabs(y3) + fabs(y2[1])) + 1e-9)
                        fail_msg("n %g K %g phase %c at %g: d3 %.9g, difference %.9g", ns[i], Ks[j],
                                 ph ? 'A' : 'D', xx, y3, fd);
                    ++checked;
                }
            }
            assert_true(checked >= 12);
        }
    }
    /* the switch node: phase A's derivatives from phase D's, against phase A's formula */
    double a, d;
    start_at_load(3.0, &a, &d);
    assert_int_equal(mft_muller_path_solve(r, 0.25, 1.2, a, d, 1e-14), MFT_OK);
    const mft__muller_law law = mft__muller_law_make(0.25, 1.2, 0.0);
    const double x = mft_muller_path_summary(r)->delta_bar_detach + 0.3;
    double na[3] = {mft_muller_path_a_bar(r, x + 0.01), mft_muller_path_a_bar(r, x), 0.0};
    double nd[3] = {x + 0.01, x, 0.0};
    na[2] = 0.5 * na[1];
    nd[2] = x - 0.2;
    const mft__path_view as_switch = {3, 1, na, nd, law, 0}; /* node 1 is the switch */
    const mft__path_view plain = {3, 0, na, nd, law, 1};     /* every interval phase A */
    mft__path_cursor c1 = {0}, c2 = {0};
    (void)mft__path_view_a_bar_at(&as_switch, 0.5 * (nd[1] + nd[2]), &c1);
    (void)mft__path_view_a_bar_at(&plain, 0.5 * (nd[1] + nd[2]), &c2);
    assert_true(c1.k == 1 && c2.k == 1);
    support_assert_rel(c1.y1[0], c2.y1[0], 1e-9, "switch d1");
    support_assert_rel(c1.y2[0], c2.y2[0], 1e-8, "switch d2");
    support_assert_rel(c1.y3[0], c2.y3[0], 1e-7, "switch d3");
}

/* The dense output at the default tolerance against a solve at 1e-14, from a deep start: the
 * load within 2e-9 over the branch before its last 5 % (the steep end, ā ∝ u^(n/(n+1)), is
 * excluded). The quintic interpolant of the previous sessions was 4.6e-9 off here. */
static void test_dense_output_against_tight_solve(void **state) {
    mft_muller_path *p = *state;
    mft_muller_path *r = mft_muller_path_create();
    assert_non_null(r);
    const double Ks[] = {0.105, 1.05, 10.5};
    for (size_t j = 0; j < 3; ++j) {
        const double a = 4.0, d = mft_jkr_equilibrium_delta_bar(a);
        assert_int_equal(mft_muller_path_solve(p, 0.25, Ks[j], a, d, 0.0), MFT_OK);
        assert_int_equal(mft_muller_path_solve(r, 0.25, Ks[j], a, d, 1e-14), MFT_OK);
        const double end = mft_muller_path_summary(r)->delta_bar_detach;
        double worst = 0.0;
        for (int k = 1; k < 7600; ++k) {
            const double x = d + (end - d) * k / 8000.0;
            worst = fmax(worst, fabs(mft_jkr_load_bar(mft_muller_path_a_bar(p, x), x) -
                                     mft_jkr_load_bar(mft_muller_path_a_bar(r, x), x)));
        }
        printf("K %g: dense load within %.2e of the tight solve\n", Ks[j], worst);
        assert_true(worst < 2e-9);
    }
    mft_muller_path_free(r);
}

/* Near detachment (phase A) the dense output is δ̄(ā), and ā at a given δ̄ is its inverse, by
 * Newton from a guess (src/muller.c). Against an independent inversion, bisection of the same
 * interpolant δ̄(ā) (mft__path_view_delta_bar_at_a) over the interval's nodes to adjacent
 * doubles: the same ā to 1e-13 of the interval's width plus rounding, at seven points of every
 * phase A interval (their inner 90 %, where the inverse is well conditioned), for four n, three
 * rates and two starts, each point with a fresh cursor and on a walk down the path; and the
 * walks' Newton iterations within a budget that only a good guess and slope meet. */
static void test_phase_a_inversion(void **state) {
    mft_muller_path *p = *state;
    const double ns[] = {0.1, 0.25, 0.5, 1.0}, Ks[] = {0.12, 1.2, 10.0}, Fs[] = {0.5, 5.0};
    size_t checked = 0, inversions = 0, evaluations = 0;
    for (size_t i = 0; i < 4; ++i)
        for (size_t j = 0; j < 3; ++j)
            for (size_t f = 0; f < 2; ++f) {
                double a, d;
                start_at_load(Fs[f], &a, &d);
                assert_int_equal(mft_muller_path_solve(p, ns[i], Ks[j], a, d, 0.0), MFT_OK);
                mft__path_view v;
                mft__muller_path_view(p, &v);
                mft__path_cursor walk = {0};
                for (size_t k = v.switch_index; k + 1 < v.count; ++k)
                    for (int q = 0; q < 7; ++q) {
                        const double x = v.d[k] + (0.05 + 0.15 * q) * (v.d[k + 1] - v.d[k]);
                        mft__path_cursor fresh = {0}, c = {0};
                        const double got = mft__path_view_a_bar_at(&v, x, &fresh);
                        assert_true(mft__path_view_a_bar_at(&v, x, &walk) == got);
                        double lo = v.a[k + 1], hi = v.a[k];
                        for (int it = 0; it < 200; ++it) {
                            const double mid = 0.5 * (lo + hi);
                            if (mid == lo || mid == hi) break;
                            if (mft__path_view_delta_bar_at_a(&v, mid, &c) < x)
                                lo = mid;
                            else
                                hi = mid;
                        }
                        const double want = 0.5 * (lo + hi), w = v.a[k] - v.a[k + 1];
                        /* Newton stops at a residual of 1e-15 (1 + |δ̄|) */
                        const double res = fabs(mft__path_view_delta_bar_at_a(&v, got, &c) - x);
                        if (!(got >= v.a[k + 1] && got <= v.a[k] &&
                              res <= 4e-15 * (1.0 + fabs(x))))
                            fail_msg("n=%g K=%g F=%g interval %zu: a = %.17g, residual %.2g",
                                     ns[i], Ks[j], Fs[f], k, got, res);
                        /* where the interval's rise is above rounding, the same ā to that
                         * residual over the slope (a secant over 1e-4 of the interval) */
                        if (v.d[k] - v.d[k + 1] < 1e-10 * (1.0 + fabs(x))) continue;
                        const double e = 1e-4 * w,
                                     slope = (mft__path_view_delta_bar_at_a(&v, want + e, &c) -
                                              mft__path_view_delta_bar_at_a(&v, want - e, &c)) /
                                             (2.0 * e);
                        const double allowed = 4e-15 * (1.0 + fabs(x)) / slope + 1e-13 * w;
                        if (!(slope > 0.0 && fabs(got - want) <= allowed))
                            fail_msg("n=%g K=%g F=%g interval %zu: a = %.17g, bisection %.17g, "
                                     "allowed %.2g", ns[i], Ks[j], Fs[f], k, got, want, allowed);
                        ++checked;
                    }
                inversions += walk.inversions;
                evaluations += walk.evaluations;
            }
    assert_true(checked > 1000);
    /* and the guess does its work: 3.30 septic evaluations an inversion on these walks (4.29
     * from the straight line, 4.04 with the curvatures' sign flipped, 25 with the slope twice
     * what it is; the bisection safeguard keeps those right but slow) */
    const double each = (double)evaluations / (double)inversions;
    printf("phase A: %zu inversions, %.3f septic evaluations each\n", inversions, each);
    assert_true(inversions > 1000);
    assert_true(each <= 3.6);
}

/* A solve stopped at δ̄_stop has the full solve's first nodes, bit for bit, down to the first
 * one below δ̄_stop; a view of a stretch of them (base k0) answers as the whole path there. */
static void test_partial_solve_is_a_prefix(void **state) {
    mft_muller_path *full = *state, *part = mft_muller_path_create();
    assert_non_null(part);
    double a, d;
    start_at_load(3.0, &a, &d);
    assert_int_equal(mft_muller_path_solve(full, 0.25, 1.2, a, d, 0.0), MFT_OK);
    const mft_muller_summary *s = mft_muller_path_summary(full);
    const double *fa, *fd, *pa, *pd;
    const size_t n = mft_muller_path_nodes(full, &fa, &fd);
    for (int q = 1; q <= 9; ++q) {
        const double stop = s->delta_bar_start + (s->delta_bar_detach - s->delta_bar_start) * q / 10.0;
        assert_int_equal(mft__muller_path_solve_until(part, 0.25, 1.2, a, d, 0.0, stop), MFT_OK);
        const size_t m = mft_muller_path_nodes(part, &pa, &pd);
        assert_true(m >= 2 && m <= n);
        assert_memory_equal(pa, fa, m * sizeof *pa);
        assert_memory_equal(pd, fd, m * sizeof *pd);
        assert_true(pd[m - 1] < stop && pd[m - 2] >= stop);
        assert_true(isnan(mft_muller_path_summary(part)->work_bar));
        /* the stretch from the last node above the midpoint between start and stop */
        const double top = 0.5 * (s->delta_bar_start + stop);
        size_t k0 = 0;
        while (k0 + 1 < m && pd[k0 + 1] >= top) ++k0;
        mft__path_view whole, stretch;
        mft__muller_path_view(part, &whole);
        stretch = whole;
        stretch.a += k0;
        stretch.d += k0;
        stretch.count -= k0;
        stretch.base = k0;
        mft__path_cursor cursor = {0};
        for (int j = 0; j <= 200; ++j) {
            const double x = top + (stop - top) * j / 200.0;
            assert_true(mft__path_view_a_bar_at(&stretch, x, &cursor) ==
                        mft_muller_path_a_bar(full, x));
        }
    }
    /* a stop below detachment is the full solve */
    assert_int_equal(mft__muller_path_solve_until(part, 0.25, 1.2, a, d, 0.0, -1e9), MFT_OK);
    assert_true(mft_muller_path_summary(part)->work_bar == s->work_bar);
    assert_int_equal(mft_muller_path_nodes(part, &pa, &pd), n);
    mft_muller_path_free(part);
}

static void test_bad_arguments(void **state) {
    mft_muller_path *p = *state;
    assert_int_equal(mft_muller_path_solve(p, 0.0, 1.0, 1.0, 1.0, 0.0), MFT_ERR_RANGE);
    assert_non_null(strstr(mft_muller_path_error(p), "n = 0"));
    assert_int_equal(mft_muller_path_solve(p, 1.5, 1.0, 1.0, 1.0, 0.0), MFT_ERR_RANGE);
    assert_int_equal(mft_muller_path_solve(p, 0.25, 0.0, 1.0, 1.0, 0.0), MFT_ERR_RANGE);
    assert_int_equal(mft_muller_path_solve(p, 0.25, NAN, 1.0, 1.0, 0.0), MFT_ERR_RANGE);
    assert_int_equal(mft_muller_path_solve(p, 0.25, 1.0, -1.0, 1.0, 0.0), MFT_ERR_RANGE);
    assert_int_equal(mft_muller_path_solve(p, 0.25, 1.0, 1.0, INFINITY, 0.0), MFT_ERR_RANGE);
    assert_int_equal(mft_muller_path_solve(p, 0.25, 1.0, 1.0, 1.0, 1e-20), MFT_ERR_RANGE);
    assert_int_equal(mft_muller_path_nodes(p, NULL, NULL), 0);
}

/* β = (6/π)^(1/3)(4c/9)^(1/n) V_act (MODEL.md section 3): the paper's three rates give
 * 0.00715, 0.0715, 0.715 (not the "mm/s" values printed in the paper). */
static void test_beta_from_velocity(void **state) {
    (void)state;
    const mft_material m = {0.83e6, 0.037, 31.0, 0.25};
    const double V[] = {0.2e-6, 2e-6, 20e-6}, want[] = {0.00715, 0.0715, 0.715};
    for (int k = 0; k < 3; ++k) {
        const double beta = mft_beta_from_velocity(&m, V[k], 0.8);
        const double direct = pow(6.0 / 3.14159265358979323846, 1.0 / 3.0) *
                              pow(4.0 * 31.0 / 9.0, 4.0) * 0.8 * V[k];
        support_assert_rel(beta, direct, 1e-14, "beta formula");
        support_assert_rel(beta, want[k], 1e-3, "paper's beta");
    }
    assert_true(isnan(mft_beta_from_velocity(&m, -1.0, 0.8)));
    assert_true(isnan(mft_beta_from_velocity(&m, 1e-6, 0.0)));
    const mft_material bad_n = {0.83e6, 0.037, 31.0, 1.5};
    assert_true(isnan(mft_beta_from_velocity(&bad_n, 1e-6, 1.0)));
    /* K for an asperity of 105 um at the slowest rate */
    const double K = mft_muller_K(&m, 105e-6, mft_beta_from_velocity(&m, 0.2e-6, 0.8));
    support_assert_rel(K, cbrt(0.037 / (105e-6 * 0.83e6)) / mft_beta_from_velocity(&m, 0.2e-6, 0.8),
               1e-15, "K");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_against_oracle, setup, teardown),
        cmocka_unit_test_setup_teardown(test_tight_tolerance_converges, setup, teardown),
        cmocka_unit_test_setup_teardown(test_off_equilibrium_starts, setup, teardown),
        cmocka_unit_test_setup_teardown(test_elastic_limit, setup, teardown),
        cmocka_unit_test_setup_teardown(test_robust_over_validated_ranges, setup, teardown),
        cmocka_unit_test_setup_teardown(test_dense_output_matches_work, setup, teardown),
        cmocka_unit_test_setup_teardown(test_compact_view_is_the_path, setup, teardown),
        cmocka_unit_test_setup_teardown(test_node_third_derivatives, setup, teardown),
        cmocka_unit_test_setup_teardown(test_dense_output_against_tight_solve, setup, teardown),
        cmocka_unit_test_setup_teardown(test_phase_a_inversion, setup, teardown),
        cmocka_unit_test_setup_teardown(test_partial_solve_is_a_prefix, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bad_arguments, setup, teardown),
        cmocka_unit_test(test_beta_from_velocity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
