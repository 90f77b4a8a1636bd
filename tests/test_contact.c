/* tests/test_contact.c: the loading–unloading cycle, checked on the smooth lens against closed
 * forms (JKR) and the independent Muller oracle, and on small multi-asperity surfaces against
 * exact superposition. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <pthread.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <cmocka.h>

#include "mft/contact.h"
#include "mft/jkr.h"
#include "mft/muller.h"
#include "../src/internal.h" /* mft__contact_shift_last_release */
#include "oracle.h"
#include "support.h"

#define PI 3.14159265358979323846
static const mft_material PAPER = {0.83e6, 0.037, 31.0, 0.25};
static const double R_LENS = 0.07, F_MAX = 0.025, V_FACTOR = 0.8;
static const double VELOCITIES[] = {0.2e-6, 2e-6, 20e-6};

static mft_contact *smooth_contact(size_t points) {
    mft_error err = {0};
    mft_surface *s = mft_surface_create_smooth(R_LENS, &err);
    assert_non_null(s);
    mft_contact *c = mft_contact_create(s, &PAPER, R_LENS, points, &err);
    mft_surface_free(s); /* the contact keeps its own copy */
    if (c == NULL) fail_msg("%s", err.message);
    return c;
}

static void test_smooth_loading_closed_form(void **state) {
    (void)state;
    mft_contact *c = smooth_contact(1000);
    mft_jkr_scales sc;
    mft_jkr_scales_compute(R_LENS, PAPER.reduced_modulus_Pa, PAPER.work_of_adhesion_J_m2, &sc);
    mft_loading_result L;
    mft_error err = {0};
    assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
    support_assert_rel(L.load_at_max_N, F_MAX, 1e-12, "F(delta_max)");
    const double a_bar = mft_jkr_a_bar_from_load_bar(F_MAX / sc.F0_N);
    support_assert_rel(L.delta_max_m, sc.delta0_m * mft_jkr_equilibrium_delta_bar(a_bar), 1e-12, "delta_max");
    assert_int_equal(L.contacts_at_max, 1);
    support_assert_rel(L.area_at_max_m2, PI * pow(a_bar * sc.a0_m, 2), 1e-12, "area");
    support_assert_rel(L.contact_line_at_max_m, 2 * PI * a_bar * sc.a0_m, 1e-12, "line");
    support_assert_rel(L.work_J, sc.F0_N * sc.delta0_m * (mft_jkr_work_potential_bar(a_bar) -
                                                  mft_jkr_work_potential_bar(MFT_JKR_A_JUMP_IN)),
               1e-12, "loading work");
    const mft_curve lc = mft_contact_loading_curve(c);
    assert_int_equal(lc.count, 1000);
    assert_true(lc.delta_m[0] == 0.0);
    support_assert_rel(lc.force_N[0], -8.0 / 9.0 * sc.F0_N, 1e-12, "jump-in load");
    support_assert_rel(lc.force_N[lc.count - 1], F_MAX, 1e-12, "last loading sample");
    for (size_t k = 1; k < lc.count; ++k) assert_true(lc.force_N[k] > lc.force_N[k - 1]);
    /* probe: the smooth lens is its own smooth reference */
    mft_probe_result pr;
    assert_int_equal(mft_contact_probe(c, 0.020, &pr, &err), MFT_OK);
    support_assert_rel(pr.area_m2, pr.smooth_area_m2, 1e-12, "probe area");
    support_assert_rel(pr.contact_line_m, pr.smooth_contact_line_m, 1e-12, "probe line");
    assert_int_equal(mft_contact_probe(c, 0.030, &pr, &err), MFT_ERR_RANGE);
    mft_contact_free(c);
}

static void test_smooth_elastic_unloading_is_jkr(void **state) {
    (void)state;
    mft_contact *c = smooth_contact(1000);
    mft_jkr_scales sc;
    mft_jkr_scales_compute(R_LENS, PAPER.reduced_modulus_Pa, PAPER.work_of_adhesion_J_m2, &sc);
    mft_loading_result L;
    mft_unloading_result U;
    mft_error err = {0};
    assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
    assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_ELASTIC, NAN, 0.0, &U, &err), MFT_OK);
    /* fixed grip: the most tensile point of the branch is F̄ = −1 at ā = 2^(−2/3) */
    support_assert_rel(U.pull_off_N, sc.F0_N, 1e-12, "elastic pull-off");
    support_assert_rel(U.delta_at_pull_off_m,
               sc.delta0_m * mft_jkr_equilibrium_delta_bar(MFT_JKR_A_FIXED_LOAD), 1e-6,
               "elastic pull-off approach");
    support_assert_rel(U.delta_at_release_m, sc.delta0_m * MFT_JKR_D_FIXED_GRIP, 1e-14, "release");
    support_assert_rel(U.hysteresis_J, mft_jkr_eah_J(&sc), 1e-12, "EAH");
    /* the curve shows the release: two rows at the same approach, before and after */
    const mft_curve uc = mft_contact_unloading_curve(c);
    assert_true(uc.delta_m[uc.count - 1] == uc.delta_m[uc.count - 2]);
    assert_int_equal(uc.contacts[uc.count - 1], 0);
    support_assert_rel(uc.force_N[uc.count - 2], -5.0 / 9.0 * sc.F0_N, 1e-9, "load at release");
    assert_true(uc.force_N[uc.count - 1] == 0.0);
    mft_contact_free(c);
}

/* Viscoelastic unloading of the smooth lens at the paper's three rates against the
 * independent rk8pd integration of the same single-contact path. */
static void test_smooth_viscoelastic_against_oracle(void **state) {
    (void)state;
    mft_contact *c = smooth_contact(1000);
    mft_jkr_scales sc;
    mft_jkr_scales_compute(R_LENS, PAPER.reduced_modulus_Pa, PAPER.work_of_adhesion_J_m2, &sc);
    mft_loading_result L;
    mft_error err = {0};
    assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
    const double a_bar = mft_jkr_a_bar_from_load_bar(F_MAX / sc.F0_N);
    const double d_bar = mft_jkr_equilibrium_delta_bar(a_bar);
    double previous = 0.0;
    for (int k = 0; k < 3; ++k) {
        const double beta = mft_beta_from_velocity(&PAPER, VELOCITIES[k], V_FACTOR);
        mft_unloading_result U;
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err),
                         MFT_OK);
        oracle_muller_result o;
        assert_int_equal(oracle_muller(PAPER.gent_schultz_n, mft_muller_K(&PAPER, R_LENS, beta),
                                       a_bar, d_bar, 1e-13, &o),
                         0);
        support_assert_rel(U.pull_off_N, sc.F0_N * o.pull_off_bar, 1e-8, "pull-off");
        support_assert_rel(U.delta_at_pull_off_m, sc.delta0_m * o.delta_bar_pull_off, 1e-6, "pull-off approach");
        support_assert_rel(U.delta_at_release_m, sc.delta0_m * o.delta_bar_detach, 1e-8, "detachment");
        const double H = sc.F0_N * sc.delta0_m *
                         (mft_jkr_work_potential_bar(a_bar) -
                          mft_jkr_work_potential_bar(MFT_JKR_A_JUMP_IN) - o.work_bar);
        support_assert_rel(U.hysteresis_J, H, 1e-8, "hysteresis");
        assert_true(U.pull_off_N > previous); /* faster pulls, stronger adhesion */
        previous = U.pull_off_N;
        /* the sampled total at the pull-off is the pull-off */
        support_assert_rel(-mft_contact_unloading_load_N(c, U.delta_at_pull_off_m), U.pull_off_N, 1e-12,
                   "load at pull-off");
    }
    mft_contact_free(c);
}

/* Trapezoidal loop area of the sampled curves converges to the exact hysteresis (slowly, about
 * first order: the load has a vertical tangent where the contact detaches). */
static double trapezoid(const double *x, const double *y, size_t n) {
    double s = 0.0;
    for (size_t k = 1; k < n; ++k) s += 0.5 * (y[k] + y[k - 1]) * (x[k] - x[k - 1]);
    return s;
}
static void test_loop_area_converges_to_hysteresis(void **state) {
    (void)state;
    const size_t points[] = {250, 1000, 4000};
    double prev_err = INFINITY;
    for (int m = 0; m < 3; ++m) {
        mft_contact *c = smooth_contact(points[m]);
        mft_loading_result L;
        mft_unloading_result U;
        mft_error err = {0};
        assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
        const double beta = mft_beta_from_velocity(&PAPER, 2e-6, V_FACTOR);
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err),
                         MFT_OK);
        const mft_curve lc = mft_contact_loading_curve(c), uc = mft_contact_unloading_curve(c);
        const double area = trapezoid(lc.delta_m, lc.force_N, lc.count) +
                            trapezoid(uc.delta_m, uc.force_N, uc.count); /* uc runs backwards */
        const double e = fabs(area - U.hysteresis_J) / U.hysteresis_J;
        print_message("points %zu: loop area %.12g, exact %.12g, rel err %.3g\n", points[m], area, U.hysteresis_J, e);
        assert_true(e < 0.5 * prev_err);
        prev_err = e;
        mft_contact_free(c);
    }
    assert_true(prev_err < 1e-4);
}

/* A surface of one asperity of radius R_L anywhere is the smooth lens (gaps are relative). */
static void test_single_asperity_equals_smooth(void **state) {
    (void)state;
    mft_error err = {0};
    mft_surface *s = mft_surface_create(1);
    assert_int_equal(mft_surface_add(s, 1e-3, -2e-3, 40e-6, R_LENS, &err), MFT_OK);
    mft_contact *a = mft_contact_create(s, &PAPER, R_LENS, 500, &err);
    mft_contact *b = smooth_contact(500);
    mft_loading_result La, Lb;
    mft_unloading_result Ua, Ub;
    assert_int_equal(mft_contact_load(a, F_MAX, &La, &err), MFT_OK);
    assert_int_equal(mft_contact_load(b, F_MAX, &Lb, &err), MFT_OK);
    support_assert_rel(La.delta_max_m, Lb.delta_max_m, 1e-15, "delta_max");
    const double beta = mft_beta_from_velocity(&PAPER, 20e-6, V_FACTOR);
    assert_int_equal(mft_contact_unload(a, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &Ua, &err), MFT_OK);
    assert_int_equal(mft_contact_unload(b, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &Ub, &err), MFT_OK);
    support_assert_rel(Ua.pull_off_N, Ub.pull_off_N, 1e-15, "pull-off");
    support_assert_rel(Ua.hysteresis_J, Ub.hysteresis_J, 1e-15, "hysteresis");
    mft_contact_free(a);
    mft_contact_free(b);
    mft_surface_free(s);
}

/* N identical asperities at identical gaps carry N times the load of one: same approach at
 * N·F_max, N times the pull-off and the hysteresis. */
static void test_identical_asperities_superpose(void **state) {
    (void)state;
    const size_t N = 7;
    const double R = 105e-6, F1 = 1e-4;
    mft_error err = {0};
    mft_surface *one = mft_surface_create(1), *many = mft_surface_create(N);
    mft_surface_add(one, 0.0, 0.0, 40e-6, R, &err);
    for (size_t i = 0; i < N; ++i) mft_surface_add(many, 0.0, 0.0, 40e-6, R, &err);
    mft_contact *a = mft_contact_create(one, &PAPER, R_LENS, 300, &err);
    mft_contact *b = mft_contact_create(many, &PAPER, R_LENS, 300, &err);
    mft_loading_result La, Lb;
    assert_int_equal(mft_contact_load(a, F1, &La, &err), MFT_OK);
    assert_int_equal(mft_contact_load(b, (double)N * F1, &Lb, &err), MFT_OK);
    support_assert_rel(Lb.delta_max_m, La.delta_max_m, 1e-12, "delta_max");
    assert_int_equal(Lb.contacts_at_max, N);
    support_assert_rel(Lb.area_at_max_m2, (double)N * La.area_at_max_m2, 1e-12, "area");
    for (unsigned mode = MFT_UNLOADING_ELASTIC; mode <= MFT_UNLOADING_VISCOELASTIC; ++mode) {
        mft_unloading_result Ua, Ub;
        const double beta = mft_beta_from_velocity(&PAPER, 2e-6, V_FACTOR);
        assert_int_equal(mft_contact_unload(a, mode, beta, 0.0, &Ua, &err), MFT_OK);
        assert_int_equal(mft_contact_unload(b, mode, beta, 0.0, &Ub, &err), MFT_OK);
        support_assert_rel(Ub.pull_off_N, (double)N * Ua.pull_off_N, 1e-10, "pull-off");
        support_assert_rel(Ub.hysteresis_J, (double)N * Ua.hysteresis_J, 1e-10, "hysteresis");
    }
    mft_contact_free(a);
    mft_contact_free(b);
    mft_surface_free(one);
    mft_surface_free(many);
}

/* ---- rough surfaces ---- */

static mft_surface *paper_random(double side_m, unsigned long seed) {
    const mft_surface_spec spec = {MFT_SURFACE_RANDOM, side_m, 2e7, 40e-6, 5e-6, 100e-6, 110e-6,
                                   NULL};
    mft_error err = {0};
    mft_surface *s = mft_surface_generate(&spec, R_LENS, seed, &err);
    if (s == NULL) fail_msg("%s", err.message);
    return s;
}

/* 5118 caps of radii [radius_min_m, radius_max_m] (16 mm square, 2 µm height spread) under a
 * nearly flat lens (FLAT_LENS): most caps touch (bench/bench.sh), dense on the scale of 200
 * samples. */
static const double FLAT_LENS = 1000.0;
static mft_surface *flat_lens_random(double radius_min_m, double radius_max_m) {
    const mft_surface_spec spec = {MFT_SURFACE_RANDOM, 1.6e-2, 2e7, 40e-6, 2e-6, radius_min_m,
                                   radius_max_m, NULL};
    mft_error err = {0};
    mft_surface *s = mft_surface_generate(&spec, FLAT_LENS, 5, &err);
    if (s == NULL) fail_msg("%s", err.message);
    return s;
}

/* The gaps of MODEL.md section 5, computed here from the surface independently of the
 * library's sorted arrays. */
static void gaps_of(const mft_surface *s, double lens_radius, double *gap) {
    const size_t n = mft_surface_count(s);
    const double *x = mft_surface_x_m(s), *y = mft_surface_y_m(s), *h = mft_surface_height_m(s);
    double h_max = -INFINITY, g_min = INFINITY;
    for (size_t i = 0; i < n; ++i) h_max = fmax(h_max, h[i]);
    for (size_t i = 0; i < n; ++i) {
        gap[i] = (h_max - h[i]) + (x[i] * x[i] + y[i] * y[i]) / (2 * lens_radius);
        g_min = fmin(g_min, gap[i]);
    }
    for (size_t i = 0; i < n; ++i) gap[i] -= g_min;
}

/* A square lattice of identical caps under a lens so large that its curvature vanishes at the
 * pattern's size is N copies of one cap. */
static void test_lattice_of_identical_caps_is_n_times_one(void **state) {
    (void)state;
    const double R = 105e-6, huge_lens = 1e12, F1 = 2e-4;
    const mft_surface_spec spec = {MFT_SURFACE_LATTICE, 1e-3, 2e7, 40e-6, 0.0, R, R, NULL};
    mft_error err = {0};
    mft_surface *lat = mft_surface_generate(&spec, huge_lens, 1, &err);
    assert_non_null(lat);
    const size_t N = mft_surface_count(lat);
    assert_int_equal(N, 16); /* 4 x 4 at 0.2236 mm spacing in 1 mm */
    mft_surface *one = mft_surface_create(1);
    mft_surface_add(one, 0, 0, 40e-6, R, &err);
    mft_contact *a = mft_contact_create(one, &PAPER, huge_lens, 400, &err);
    mft_contact *b = mft_contact_create(lat, &PAPER, huge_lens, 400, &err);
    mft_loading_result La, Lb;
    assert_int_equal(mft_contact_load(a, F1, &La, &err), MFT_OK);
    assert_int_equal(mft_contact_load(b, (double)N * F1, &Lb, &err), MFT_OK);
    assert_int_equal(Lb.contacts_at_max, N);
    support_assert_rel(Lb.delta_max_m, La.delta_max_m, 1e-9, "delta_max");
    support_assert_rel(Lb.contact_line_at_max_m, (double)N * La.contact_line_at_max_m, 1e-9, "line");
    for (int k = 0; k < 2; ++k) {
        const unsigned mode = k ? MFT_UNLOADING_VISCOELASTIC : MFT_UNLOADING_ELASTIC;
        const double beta = mft_beta_from_velocity(&PAPER, 20e-6, V_FACTOR);
        mft_unloading_result Ua, Ub;
        assert_int_equal(mft_contact_unload(a, mode, beta, 0.0, &Ua, &err), MFT_OK);
        assert_int_equal(mft_contact_unload(b, mode, beta, 0.0, &Ub, &err), MFT_OK);
        support_assert_rel(Ub.pull_off_N, (double)N * Ua.pull_off_N, 1e-9, "pull-off");
        support_assert_rel(Ub.hysteresis_J, (double)N * Ua.hysteresis_J, 1e-9, "hysteresis");
        support_assert_rel(Ub.delta_at_release_m, Ua.delta_at_release_m, 1e-9, "release");
    }
    mft_contact_free(a);
    mft_contact_free(b);
    mft_surface_free(one);
    mft_surface_free(lat);
}

/* Rough loading: F(Δ_max) = F_max, the contacts are exactly the caps with g_i <= Δ_max, and the
 * elastic hysteresis is the sum of their own EAH (each contact jumps in and off once). */
static void test_rough_loading_and_elastic_hysteresis(void **state) {
    (void)state;
    mft_surface *s = paper_random(6e-3, 7);
    const size_t n = mft_surface_count(s);
    double *gap = malloc(n * sizeof *gap);
    gaps_of(s, R_LENS, gap);
    mft_error err = {0};
    mft_contact *c = mft_contact_create(s, &PAPER, R_LENS, 1000, &err);
    const double loads[] = {0.005, 0.012, 0.025};
    for (int l = 0; l < 3; ++l) {
        mft_loading_result L;
        assert_int_equal(mft_contact_load(c, loads[l], &L, &err), MFT_OK);
        support_assert_rel(L.load_at_max_N, loads[l], 1e-9, "F(delta_max)");
        size_t touching = 0;
        double eah = 0.0, area = 0.0;
        const double *R = mft_surface_radius_m(s);
        for (size_t i = 0; i < n; ++i) {
            if (gap[i] > L.delta_max_m) continue;
            ++touching;
            mft_jkr_scales sc;
            mft_jkr_scales_compute(R[i], PAPER.reduced_modulus_Pa, PAPER.work_of_adhesion_J_m2, &sc);
            eah += mft_jkr_eah_J(&sc);
            const double a = sc.a0_m * mft_jkr_a_bar_from_delta_bar((L.delta_max_m - gap[i]) / sc.delta0_m);
            area += PI * a * a;
        }
        assert_true(touching > 10);
        assert_int_equal(L.contacts_at_max, touching);
        support_assert_rel(L.area_at_max_m2, area, 1e-10, "area at max");
        mft_unloading_result U;
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_ELASTIC, NAN, 0.0, &U, &err), MFT_OK);
        support_assert_rel(U.hysteresis_J, eah, 1e-10, "elastic hysteresis = sum of EAH");
    }
    free(gap);
    mft_contact_free(c);
    mft_surface_free(s);
}

/* The located pull-off of the total is at least as tensile as the total anywhere on a much
 * finer grid, and no more than the grid's resolution beyond it. */
static void test_rough_pull_off_is_the_minimum(void **state) {
    (void)state;
    mft_surface *s = paper_random(6e-3, 3);
    mft_error err = {0};
    mft_contact *c = mft_contact_create(s, &PAPER, R_LENS, 300, &err);
    mft_loading_result L;
    assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
    for (int k = 0; k < 4; ++k) {
        const unsigned mode = k ? MFT_UNLOADING_VISCOELASTIC : MFT_UNLOADING_ELASTIC;
        const double beta = k ? mft_beta_from_velocity(&PAPER, VELOCITIES[k - 1], V_FACTOR) : NAN;
        mft_unloading_result U;
        assert_int_equal(mft_contact_unload(c, mode, beta, 0.0, &U, &err), MFT_OK);
        const size_t fine = 200000;
        double F_grid = INFINITY;
        for (size_t j = 0; j <= fine; ++j) {
            const double x = U.delta_at_release_m +
                             (L.delta_max_m - U.delta_at_release_m) * (double)j / (double)fine;
            F_grid = fmin(F_grid, mft_contact_unloading_load_N(c, x));
        }
        assert_true(U.pull_off_N >= -F_grid * (1.0 - 1e-12));
        support_assert_rel(U.pull_off_N, -F_grid, 1e-4, "pull-off against a 2e5-point grid");
        support_assert_rel(-mft_contact_unloading_load_N(c, U.delta_at_pull_off_m), U.pull_off_N, 1e-12,
                   "load at the pull-off approach");
    }
    mft_contact_free(c);
    mft_surface_free(s);
}

/* Δ_max is the *first* approach where F reaches F_max: checked against a brute-force walk over
 * every contact interval, written here from the gaps and the closed-form equilibrium load
 * (F(Δ) rises between jump-ins and steps down by 8/9 F0 at each). Loads are chosen just
 * above a local maximum of F, where a crossing search that is not careful finds a later one. */
static double load_of(const mft_surface *s, const double *gap, double delta, size_t limit) {
    const double *R = mft_surface_radius_m(s);
    double F = 0.0;
    for (size_t i = 0; i < mft_surface_count(s); ++i) {
        if (gap[i] > delta || i >= limit) continue;
        mft_jkr_scales sc;
        mft_jkr_scales_compute(R[i], PAPER.reduced_modulus_Pa, PAPER.work_of_adhesion_J_m2, &sc);
        const double a = mft_jkr_a_bar_from_delta_bar((delta - gap[i]) / sc.delta0_m);
        F += sc.F0_N * (4 * a * a * a - 4 * a * sqrt(a));
    }
    return F;
}

static int by_gap(const void *x, const void *y) {
    const double a = **(const double *const *)x, b = **(const double *const *)y;
    return (a > b) - (a < b);
}

/* Between samples the viscoelastic total is a sawtooth (each contact's load vanishes at its
 * release with an infinite slope): on this nearly flat lens with 3000 caps the teeth are ~1e-5
 * of the pull-off, a few per nm, and the samples ~18 nm apart. The located pull-off must be at
 * least as tensile as the total anywhere on fine grids around it (Brent alone settled in a
 * shallower tooth, 7e-5 less tensile). */
static void test_viscoelastic_pull_off_in_the_sawtooth(void **state) {
    (void)state;
    const mft_surface_spec spec = {MFT_SURFACE_RANDOM, sqrt(3000 / 2e7), 2e7, 40e-6, 2e-6,
                                   100e-6, 110e-6, NULL};
    mft_error err = {0};
    mft_surface *s = mft_surface_generate(&spec, 1000.0, 1, &err);
    assert_non_null(s);
    mft_contact *c = mft_contact_create(s, &PAPER, 1000.0, 1000, &err);
    mft_loading_result L;
    assert_int_equal(mft_contact_load(c, 0.6, &L, &err), MFT_OK);
    const double beta = mft_beta_from_velocity(&PAPER, 2e-6, V_FACTOR);
    mft_unloading_result U;
    assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err),
                     MFT_OK);
    const double widths[] = {4e-8, 1e-6};
    for (int w = 0; w < 2; ++w) {
        double F_grid = INFINITY;
        for (int j = 0; j <= 4000; ++j) {
            const double x = U.delta_at_pull_off_m + widths[w] * (2.0 * j / 4000.0 - 1.0);
            F_grid = fmin(F_grid, mft_contact_unloading_load_N(c, x));
        }
        assert_true(U.pull_off_N >= -F_grid * (1.0 - 1e-12));
    }
    support_assert_rel(-mft_contact_unloading_load_N(c, U.delta_at_pull_off_m), U.pull_off_N,
                       1e-12, "load at the pull-off approach");
    mft_contact_free(c);
    mft_surface_free(s);
}

/* Elastic unloading without release samples (5118 caps, 200 samples): just above its release a
 * contact's load still falls (its branch's vertical tangent at δ̄_c), so the deepest point of
 * the tooth above a release is a hair above it. Evaluated at the releases only, the pull-off
 * was 8e-7 less tensile with blocks of 1024 than with 64 or 256 (where Brent's refinement found
 * the tooth's minimum, 1 pm above the release, to 8e-11). Now the blocks agree to 1e-12
 * (measured 4e-16), and no point of a 6000-point scan from 2 pm below to 4 pm above is more
 * tensile (1e-12; before: 8e-7). */
static void test_elastic_pull_off_in_the_teeth(void **state) {
    (void)state;
    mft_surface *s = flat_lens_random(100e-6, 110e-6);
    mft_error err = {0};
    const size_t blocks[] = {64, 256, 1024};
    double po[3];
    for (int k = 0; k < 3; ++k) {
        const mft_contact_split split = {0, 1, blocks[k], NULL, NULL};
        mft_contact *c = mft_contact_create_split(s, &PAPER, FLAT_LENS, 200, &split, &err);
        assert_non_null(c);
        mft_loading_result L;
        mft_unloading_result U;
        assert_int_equal(mft_contact_load(c, 1.0, &L, &err), MFT_OK);
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_ELASTIC, NAN, 0.0, &U, &err),
                         MFT_OK);
        po[k] = U.pull_off_N;
        double F_scan = INFINITY;
        for (int j = 0; j <= 6000; ++j)
            F_scan = fmin(F_scan, mft_contact_unloading_load_N(
                                      c, U.delta_at_pull_off_m + (j - 2000) * 1e-15));
        assert_true(U.pull_off_N >= -F_scan * (1.0 - 1e-12));
        mft_contact_free(c);
    }
    support_assert_rel(po[2], po[0], 1e-12, "pull-off, blocks of 1024 and 64");
    support_assert_rel(po[1], po[0], 1e-12, "pull-off, blocks of 256 and 64");
    mft_surface_free(s);
}

static void test_first_crossing_of_max_load(void **state) {
    (void)state;
    /* a small lens so the contacts come one by one with visible jumps */
    const double lens = 5e-3;
    const mft_surface_spec spec = {MFT_SURFACE_RANDOM, 3e-3, 2e7, 40e-6, 1e-6, 100e-6, 110e-6, NULL};
    mft_error err = {0};
    mft_surface *s = mft_surface_generate(&spec, lens, 9, &err);
    const size_t n = mft_surface_count(s);
    double *gap = malloc(n * sizeof *gap);
    gaps_of(s, lens, gap);
    const double **order = malloc(n * sizeof *order);
    for (size_t i = 0; i < n; ++i) order[i] = &gap[i];
    qsort(order, n, sizeof *order, by_gap);
    /* local maxima of F: the left limits just before the 2nd .. 30th jump-in */
    mft_contact *c = mft_contact_create(s, &PAPER, lens, 50, &err);
    int checked = 0;
    for (size_t k = 1; k < 30 && k < n; ++k) {
        const double g_next = *order[k];
        if (!(g_next > *order[k - 1])) continue;
        const double peak = load_of(s, gap, nextafter(g_next, 0.0), n);
        if (!(peak > 0.0)) continue;
        const double target = peak * (1.0 - 1e-9); /* reached just before the jump */
        mft_loading_result L;
        assert_int_equal(mft_contact_load(c, target, &L, &err), MFT_OK);
        /* brute force: first interval whose right end reaches the target */
        double first = NAN;
        for (size_t j = 0; j < n && isnan(first); ++j) {
            const double lo = *order[j], hi = j + 1 < n ? *order[j + 1] : INFINITY;
            if (isfinite(hi) && load_of(s, gap, nextafter(hi, 0.0), n) < target) continue;
            first = lo; /* the crossing is in [lo, hi) */
            (void)hi;
        }
        assert_true(L.delta_max_m >= first);
        if (!(L.delta_max_m < g_next)) fail_msg("k=%zu: delta_max %.17g, next jump-in %.17g, first interval starts %.17g; target %.17g, F(delta_max) %.17g, F(first) %.17g", k, L.delta_max_m, g_next, first, target, L.load_at_max_N, load_of(s, gap, first, n));
        assert_true(fabs(L.load_at_max_N - target) <= 1e-9 * target);
        /* Newton's method from a bracket, no bisections after a landing at the crossing
         * (measured: 7 to 12 passes; when a step below an ulp fell back to bisecting the
         * bracket, 11 to 63) */
        assert_true(mft__contact_search_passes(c) <= 16);
        ++checked;
    }
    assert_true(checked >= 10);
    mft_contact_free(c);
    free(order);
    free(gap);
    mft_surface_free(s);
}

/* A sawtooth with many crossings: under one wide cap (R = 0.5 m, 60 um deep) small ones jump
 * in 1.8 nm apart, so that each jump-in's drop (8/9 F0) nearly cancels the rise between
 * jump-ins and a target just under one peak is reached again in 9 to 36 intervals after it.
 * Δ_max must be in the first interval that reaches the target, however far right the search's
 * first crossing lands (brute force as in the test above). Searching the candidate ranges
 * right to left fails it. */
static void test_first_crossing_in_a_long_sawtooth(void **state) {
    (void)state;
    enum { N = 121 };
    const double lens = 1e3, dh = 1.8e-9; /* the small caps' spacing in height */
    mft_error err = {0};
    mft_surface *s = mft_surface_create(N);
    mft_surface_add(s, 0.0, 0.0, 100e-6, 0.5, &err);
    for (size_t j = 1; j < N; ++j)
        mft_surface_add(s, 0.0, 0.0, 40e-6 - (double)(j - 1) * dh, 105e-6, &err);
    double gap[N];
    gaps_of(s, lens, gap); /* increasing with the index */
    mft_contact *c = mft_contact_create(s, &PAPER, lens, 50, &err);
    int multiple = 0;
    for (size_t k = 2; k < N; ++k) {
        const double peak = load_of(s, gap, nextafter(gap[k], 0.0), N);
        const double target = peak * (1.0 - 1e-9);
        /* the intervals [g_j, g_j+1) whose load reaches the target (at their right end) */
        size_t first = SIZE_MAX, crossings = 0;
        for (size_t j = 0; j + 1 < N; ++j)
            if (load_of(s, gap, nextafter(gap[j + 1], 0.0), N) >= target) {
                if (first == SIZE_MAX) first = j;
                crossings += j == 0 || load_of(s, gap, gap[j], N) < target;
            }
        multiple += crossings >= 3;
        mft_loading_result L;
        assert_int_equal(mft_contact_load(c, target, &L, &err), MFT_OK);
        /* (the sawtooth's bisections: measured 7 to 44 passes, and up to 95 when a step
         * below an ulp fell back to bisecting the bracket) */
        assert_true(mft__contact_search_passes(c) <= 50);
        if (!(L.delta_max_m >= gap[first] && L.delta_max_m < gap[first + 1]))
            fail_msg("k = %zu (%zu crossings): delta_max %.17g, the first interval [%.17g, %.17g)",
                     k, crossings, L.delta_max_m, gap[first], gap[first + 1]);
    }
    assert_true(multiple >= 10);
    mft_contact_free(c);
    mft_surface_free(s);
}

/* With more contacts than curve points the releases are not samples; the elastic pull-off
 * (just before some release) must come out the same as when every release is sampled. */
static void test_elastic_pull_off_without_release_samples(void **state) {
    (void)state;
    mft_surface *s = paper_random(6e-3, 11);
    mft_error err = {0};
    double po[2];
    const size_t points[] = {20, 2000};
    for (int k = 0; k < 2; ++k) {
        mft_contact *c = mft_contact_create(s, &PAPER, R_LENS, points[k], &err);
        mft_loading_result L;
        mft_unloading_result U;
        assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
        assert_true(k == 1 || L.contacts_at_max > points[k]);
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_ELASTIC, NAN, 0.0, &U, &err), MFT_OK);
        po[k] = U.pull_off_N;
        mft_contact_free(c);
    }
    support_assert_rel(po[0], po[1], 1e-9, "elastic pull-off, releases sampled or not");
    mft_surface_free(s);
}

/* Pull-off and hysteresis do not move when the curves are sampled more finely, and converge
 * as the integration tolerance is tightened. */
static void test_rough_results_converge(void **state) {
    (void)state;
    mft_surface *s = paper_random(6e-3, 5);
    mft_error err = {0};
    const double beta = mft_beta_from_velocity(&PAPER, 2e-6, V_FACTOR);
    double po[3], H[3];
    const size_t points[] = {250, 1000, 4000};
    for (int m = 0; m < 3; ++m) {
        mft_contact *c = mft_contact_create(s, &PAPER, R_LENS, points[m], &err);
        mft_loading_result L;
        mft_unloading_result U;
        assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err),
                         MFT_OK);
        po[m] = U.pull_off_N;
        H[m] = U.hysteresis_J;
        mft_contact_free(c);
    }
    support_assert_rel(po[1], po[2], 1e-9, "pull-off vs curve points");
    support_assert_rel(po[0], po[2], 1e-9, "pull-off vs curve points (coarse)");
    assert_true(H[0] == H[2] && H[1] == H[2]); /* exact works: the sampling plays no part */
    const double tols[] = {1e-7, 1e-9, 1e-11, 1e-13};
    double prev_po = NAN, prev_dpo = INFINITY, prev_dH = INFINITY, prev_H = NAN;
    mft_contact *c = mft_contact_create(s, &PAPER, R_LENS, 1000, &err);
    mft_loading_result L;
    assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
    for (int t = 0; t < 4; ++t) {
        mft_unloading_result U;
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, tols[t], &U, &err),
                         MFT_OK);
        if (t > 0) {
            const double dpo = fabs(U.pull_off_N - prev_po) / U.pull_off_N;
            const double dH = fabs(U.hysteresis_J - prev_H) / U.hysteresis_J;
            print_message("tol %.0e: pull-off change %.2e, hysteresis change %.2e\n", tols[t], dpo, dH);
            assert_true(dpo <= fmax(prev_dpo, 1e-13));
            assert_true(dH <= fmax(prev_dH, 1e-13));
            prev_dpo = dpo;
            prev_dH = dH;
        }
        prev_po = U.pull_off_N;
        prev_H = U.hysteresis_J;
    }
    assert_true(prev_dpo < 1e-9 && prev_dH < 1e-9);
    mft_contact_free(c);
    mft_surface_free(s);
}

static void test_bad_calls(void **state) {
    (void)state;
    mft_error err = {0};
    mft_contact *c = smooth_contact(100);
    mft_unloading_result U;
    mft_loading_result L;
    assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_ELASTIC, 0, 0, &U, &err), MFT_ERR_INVALID);
    assert_int_equal(mft_contact_load(c, -1.0, &L, &err), MFT_ERR_RANGE);
    assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
    assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, 0.0, 0, &U, &err), MFT_ERR_RANGE);
    assert_int_equal(mft_contact_unload(c, 7u, 1.0, 0, &U, &err), MFT_ERR_INVALID);
    mft_contact_free(c);
    mft_surface *s = mft_surface_create(1);
    assert_null(mft_contact_create(s, &PAPER, R_LENS, 100, &err)); /* no asperity */
    assert_int_equal(mft_surface_add(s, 0, 0, 0, -1.0, &err), MFT_ERR_RANGE);
    const mft_material bad = {-1.0, 0.037, 31, 0.25};
    assert_int_equal(mft_surface_add(s, 0, 0, 0, 1e-4, &err), MFT_OK);
    assert_null(mft_contact_create(s, &bad, R_LENS, 100, &err));
    assert_int_equal(err.status, MFT_ERR_RANGE);
    mft_surface_free(s);
    mft_contact_free(NULL);
}

/* ---- progress and interruption of a long unloading ---- */

typedef struct {
    size_t calls, last_done, total, stop_at;
    int increasing;
} progress_log;

static int log_progress(size_t done, size_t total, void *user) {
    progress_log *p = user;
    if (p->calls > 0 && done <= p->last_done) p->increasing = 0;
    ++p->calls;
    p->last_done = done;
    p->total = total;
    return p->stop_at > 0 && done >= p->stop_at;
}

/* The viscoelastic unloading reports its paths (increasing, about every 1 %, the last call at
 * the total: the contacts, twice them when the paths are streamed and integrated again near the
 * pull-off); a non-zero return stops it with MFT_ERR_INTERRUPTED, and the loaded state stays:
 * the next unloading gives the uninterrupted result. */
static void test_unloading_progress_and_stop(void **state) {
    (void)state;
    mft_surface *s = paper_random(6e-3, 5);
    mft_error err = {0};
    const double beta = mft_beta_from_velocity(&PAPER, 2e-6, V_FACTOR);
    for (int streamed = 0; streamed < 2; ++streamed) {
        mft_contact *c = mft_contact_create(s, &PAPER, R_LENS, 300, &err);
        if (streamed) mft_contact_set_path_budget(c, 0);
        mft_loading_result L;
        assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
        mft_unloading_result ref, U;
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &ref, &err),
                         MFT_OK);
        progress_log log = {.increasing = 1};
        mft_contact_set_progress(c, log_progress, &log);
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err),
                         MFT_OK);
        assert_true(log.increasing);
        assert_int_equal(log.total, (streamed ? 2 : 1) * L.contacts_at_max);
        assert_int_equal(log.last_done, log.total);
        assert_true(log.calls >= 50 && log.calls <= 102);
        assert_true(U.pull_off_N == ref.pull_off_N && U.hysteresis_J == ref.hysteresis_J);
        /* stop at a third */
        log = (progress_log){.increasing = 1, .stop_at = L.contacts_at_max / 3};
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err),
                         MFT_ERR_INTERRUPTED);
        support_check_contains(err.message, "interrupted after");
        assert_true(log.last_done < log.total);
        assert_int_equal(mft_contact_unloading_curve(c).count, 0);
        mft_contact_set_progress(c, NULL, NULL);
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err),
                         MFT_OK);
        assert_true(U.pull_off_N == ref.pull_off_N && U.hysteresis_J == ref.hysteresis_J);
        mft_contact_free(c);
    }
    mft_surface_free(s);
}

/* ---- a cycle split into parts ---- */

/* In-process stand-in for MPI: the parts are threads that meet at a barrier in every block
 * sum; each then adds all parts' vectors in part (= block) order. */
enum { MAX_PARTS = 4 };
typedef struct {
    pthread_barrier_t barrier;
    size_t parts;
    const double *vectors[MAX_PARTS];
    size_t counts[MAX_PARTS];
} part_bus;

typedef struct {
    part_bus *bus;
    size_t part, block;
    int streamed; /* Muller paths streamed (budget 0), not kept */
    mft_paths_mode paths;
    const mft_surface *surface;
    double lens_m, max_load_N; /* 0: R_LENS, 4e-3 N */
    size_t points;             /* 0: 300 */
    size_t far_evaluations;    /* the viscoelastic pull-off's interpolated totals */
    double group_span;         /* > 0: release groups forced (mft__contact_visco_groups) */
    size_t group_min, group_samples;
    mft_status status;
    mft_loading_result L;
    mft_probe_result probe;
    mft_unloading_result U[2];
    double *curves[3]; /* loading, elastic and viscoelastic unloading: delta, F, A, L, N rows */
    size_t rows[3];
} part_run;

static void bus_sum(const double *vectors, size_t count, size_t width, double *out, void *user) {
    part_run *run = user;
    part_bus *bus = run->bus;
    bus->vectors[run->part] = vectors;
    bus->counts[run->part] = count;
    pthread_barrier_wait(&bus->barrier);
    for (size_t k = 0; k < width; ++k) out[k] = 0.0;
    for (size_t p = 0; p < bus->parts; ++p)
        for (size_t v = 0; v < bus->counts[p]; ++v)
            for (size_t k = 0; k < width; ++k) out[k] += bus->vectors[p][v * width + k];
    pthread_barrier_wait(&bus->barrier); /* nobody reuses its vectors before all have read */
}

static void keep_curve(part_run *run, int which, mft_curve c) {
    double *rows = malloc(5 * c.count * sizeof(double));
    for (size_t k = 0; rows && k < c.count; ++k) {
        rows[5 * k] = c.delta_m[k];
        rows[5 * k + 1] = c.force_N[k];
        rows[5 * k + 2] = c.area_m2[k];
        rows[5 * k + 3] = c.contact_line_m[k];
        rows[5 * k + 4] = (double)c.contacts[k];
    }
    run->curves[which] = rows;
    run->rows[which] = rows ? c.count : 0;
}

static void *run_part(void *arg) {
    part_run *run = arg;
    mft_error err = {0};
    const mft_contact_split split = {run->part, run->bus->parts, run->block, bus_sum, run};
    mft_contact *c = mft_contact_create_split(run->surface, &PAPER,
                                              run->lens_m > 0.0 ? run->lens_m : R_LENS,
                                              run->points ? run->points : 300, &split, &err);
    run->status = c ? MFT_OK : err.status;
    if (c == NULL) return NULL;
    if (run->streamed) mft_contact_set_path_budget(c, 0);
    mft_contact_set_paths(c, run->paths);
    if (run->group_span > 0.0) mft__contact_visco_groups(c, run->group_span, run->group_min);
    const double beta = mft_beta_from_velocity(&PAPER, 2e-6, V_FACTOR);
    const double max_load_N = run->max_load_N > 0.0 ? run->max_load_N : 4e-3;
    if ((run->status = mft_contact_load(c, max_load_N, &run->L, &err)) == MFT_OK &&
        (run->status = mft_contact_probe(c, 2e-3, &run->probe, &err)) == MFT_OK) {
        keep_curve(run, 0, mft_contact_loading_curve(c));
        run->status = mft_contact_unload(c, MFT_UNLOADING_ELASTIC, NAN, 0.0, &run->U[0], &err);
        if (run->status == MFT_OK) keep_curve(run, 1, mft_contact_unloading_curve(c));
        if (run->status == MFT_OK)
            run->status =
                mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &run->U[1], &err);
        if (run->status == MFT_OK) keep_curve(run, 2, mft_contact_unloading_curve(c));
        run->far_evaluations = mft__contact_far_evaluations(c);
        run->group_samples = mft__contact_visco_group_samples(c);
    }
    mft_contact_free(c);
    return NULL;
}

/* Runs the cycle in `parts` lockstep parts with blocks of `block` asperities (a lens, a load
 * and points as in `like`'s, when not NULL). */
static void run_split_like(const mft_surface *s, size_t parts, size_t block, int streamed,
                           mft_paths_mode paths, const part_run *like, part_run *runs) {
    part_bus bus = {.parts = parts};
    assert_int_equal(pthread_barrier_init(&bus.barrier, NULL, (unsigned)parts), 0);
    pthread_t threads[MAX_PARTS];
    for (size_t p = 0; p < parts; ++p) {
        runs[p] = (part_run){
            .bus = &bus, .part = p, .block = block, .streamed = streamed, .paths = paths,
            .surface = s};
        if (like != NULL) {
            runs[p].lens_m = like->lens_m;
            runs[p].max_load_N = like->max_load_N;
            runs[p].points = like->points;
            runs[p].group_span = like->group_span;
            runs[p].group_min = like->group_min;
        }
        assert_int_equal(pthread_create(&threads[p], NULL, run_part, &runs[p]), 0);
    }
    for (size_t p = 0; p < parts; ++p) pthread_join(threads[p], NULL);
    pthread_barrier_destroy(&bus.barrier);
    for (size_t p = 0; p < parts; ++p) assert_int_equal(runs[p].status, MFT_OK);
}

static void run_split_mode(const mft_surface *s, size_t parts, size_t block, int streamed,
                           mft_paths_mode paths, part_run *runs) {
    run_split_like(s, parts, block, streamed, paths, NULL, runs);
}

static void run_split_paths(const mft_surface *s, size_t parts, size_t block, int streamed,
                            part_run *runs) {
    run_split_mode(s, parts, block, streamed, MFT_PATHS_AUTO, runs);
}

static void run_split(const mft_surface *s, size_t parts, size_t block, part_run *runs) {
    run_split_paths(s, parts, block, 0, runs);
}

static void free_runs(part_run *runs, size_t parts) {
    for (size_t p = 0; p < parts; ++p)
        for (int k = 0; k < 3; ++k) free(runs[p].curves[k]);
}

static void assert_same_run(const part_run *a, const part_run *b) {
    assert_memory_equal(&a->L, &b->L, sizeof a->L);
    assert_memory_equal(&a->probe, &b->probe, sizeof a->probe);
    for (int u = 0; u < 2; ++u) {
        assert_true(a->U[u].pull_off_N == b->U[u].pull_off_N);
        assert_true(a->U[u].delta_at_pull_off_m == b->U[u].delta_at_pull_off_m);
        assert_true(a->U[u].delta_at_release_m == b->U[u].delta_at_release_m);
        assert_true(a->U[u].work_J == b->U[u].work_J);
        assert_true(a->U[u].hysteresis_J == b->U[u].hysteresis_J);
        assert_int_equal(a->U[u].integration_steps, b->U[u].integration_steps);
    }
    for (int k = 0; k < 3; ++k) {
        assert_int_equal(a->rows[k], b->rows[k]);
        assert_memory_equal(a->curves[k], b->curves[k], 5 * a->rows[k] * sizeof(double));
    }
}

/* Split into 2 and 3 parts (blocks of 64 asperities, so that ~500 caps make 8 blocks and a part
 * owns several), every part gets the unsplit result with the same blocks to the last bit; and
 * that result agrees with the default one-block sums to rounding. */
static void test_split_cycle_equals_unsplit(void **state) {
    (void)state;
    mft_surface *s = paper_random(5e-3, 11);
    assert_true(mft_surface_count(s) > 6 * 64);
    part_run whole[1], two[2], three[3], single[1];
    run_split(s, 1, 64, whole);
    run_split(s, 2, 64, two);
    run_split(s, 3, 64, three);
    for (size_t p = 0; p < 2; ++p) assert_same_run(&two[p], &whole[0]);
    for (size_t p = 0; p < 3; ++p) assert_same_run(&three[p], &whole[0]);
    /* more parts than blocks: some parts own nothing and still follow along */
    mft_surface *small = paper_random(1.5e-3, 3);
    assert_true(mft_surface_count(small) < 64);
    part_run tiny_whole[1], tiny[3];
    run_split(small, 1, 64, tiny_whole);
    run_split(small, 3, 64, tiny);
    for (size_t p = 0; p < 3; ++p) assert_same_run(&tiny[p], &tiny_whole[0]);
    /* against the default blocks (the whole surface is one block) */
    run_split(s, 1, 0, single);
    support_assert_rel(single[0].U[1].pull_off_N, whole[0].U[1].pull_off_N, 1e-12, "pull-off");
    support_assert_rel(single[0].U[1].hysteresis_J, whole[0].U[1].hysteresis_J, 1e-12, "H");
    support_assert_rel(single[0].L.delta_max_m, whole[0].L.delta_max_m, 1e-12, "delta_max");
    free_runs(whole, 1);
    free_runs(two, 2);
    free_runs(three, 3);
    free_runs(single, 1);
    free_runs(tiny_whole, 1);
    free_runs(tiny, 3);
    mft_surface_free(small);
    mft_surface_free(s);
}

/* Streamed Muller paths (a block's paths at a time, then the pull-off's neighbourhood again)
 * give the kept paths' results to the last bit: unsplit and split into 2 and 3 parts, with
 * blocks of 64 so that a part streams several blocks; and the load anywhere on the branch
 * (inside the kept neighbourhood and outside, where the paths are integrated again). */
/* Unloads both viscoelastically at beta: the same result and curves, bit for bit (*U: a's). */
static void assert_same_unloading(mft_contact *a, mft_contact *b, double beta,
                                  mft_unloading_result *U) {
    mft_error err = {0};
    mft_unloading_result Ub;
    assert_int_equal(mft_contact_unload(a, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, U, &err),
                     MFT_OK);
    assert_int_equal(mft_contact_unload(b, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &Ub, &err),
                     MFT_OK);
    assert_memory_equal(U, &Ub, sizeof Ub);
    const mft_curve ca = mft_contact_unloading_curve(a), cb = mft_contact_unloading_curve(b);
    assert_int_equal(ca.count, cb.count);
    assert_memory_equal(ca.delta_m, cb.delta_m, ca.count * sizeof(double));
    assert_memory_equal(ca.force_N, cb.force_N, ca.count * sizeof(double));
    assert_memory_equal(ca.area_m2, cb.area_m2, ca.count * sizeof(double));
}

static void test_streamed_paths_equal_kept(void **state) {
    (void)state;
    mft_surface *s = paper_random(5e-3, 11);
    part_run kept[1], whole[1], two[2], three[3];
    run_split_paths(s, 1, 64, 0, kept);
    run_split_paths(s, 1, 64, 1, whole);
    run_split_paths(s, 2, 64, 1, two);
    run_split_paths(s, 3, 64, 1, three);
    assert_same_run(&whole[0], &kept[0]);
    for (size_t p = 0; p < 2; ++p) assert_same_run(&two[p], &kept[0]);
    for (size_t p = 0; p < 3; ++p) assert_same_run(&three[p], &kept[0]);
    free_runs(kept, 1);
    free_runs(whole, 1);
    free_runs(two, 2);
    free_runs(three, 3);
    /* more parts than blocks: the parts that own nothing follow the streamed collectives too */
    mft_surface *small = paper_random(1.5e-3, 3);
    part_run tiny_kept[1], tiny[3];
    run_split_paths(small, 1, 64, 0, tiny_kept);
    run_split_paths(small, 3, 64, 1, tiny);
    for (size_t p = 0; p < 3; ++p) assert_same_run(&tiny[p], &tiny_kept[0]);
    free_runs(tiny_kept, 1);
    free_runs(tiny, 3);
    mft_surface_free(small);
    /* default blocks, three rates, and the load at points of the caller's choice */
    mft_error err = {0};
    mft_contact *k = mft_contact_create(s, &PAPER, R_LENS, 300, &err);
    mft_contact *st = mft_contact_create(s, &PAPER, R_LENS, 300, &err);
    mft_contact_set_path_budget(st, 0);
    mft_loading_result Lk, Ls;
    assert_int_equal(mft_contact_load(k, F_MAX, &Lk, &err), MFT_OK);
    assert_int_equal(mft_contact_load(st, F_MAX, &Ls, &err), MFT_OK);
    for (int v = 0; v < 3; ++v) {
        const double beta = mft_beta_from_velocity(&PAPER, VELOCITIES[v], V_FACTOR);
        mft_unloading_result Uk;
        assert_same_unloading(k, st, beta, &Uk);
        size_t outside = 0;
        for (int q = 0; q <= 40; ++q) {
            const double x = Uk.delta_at_release_m +
                             (Lk.delta_max_m - Uk.delta_at_release_m) * (q + 0.37) / 41.0;
            const double Fk = mft_contact_unloading_load_N(k, x);
            assert_true(Fk == mft_contact_unloading_load_N(st, x));
            outside += fabs(x - Uk.delta_at_pull_off_m) > 0.1 * Lk.delta_max_m;
        }
        assert_true(outside > 20);
        assert_true(mft_contact_unloading_load_N(k, Uk.delta_at_pull_off_m) ==
                    mft_contact_unloading_load_N(st, Uk.delta_at_pull_off_m));
    }
    /* a last release found first that is off either way: the grid is sampled again, to the
     * same bits, and the progress still ends at its total */
    for (int side = -1; side <= 1; side += 2) {
        mft_contact *off = mft_contact_create(s, &PAPER, R_LENS, 300, &err);
        mft_contact_set_path_budget(off, 0);
        mft__contact_shift_last_release(off, side * 5e-9);
        assert_int_equal(mft_contact_load(off, F_MAX, &Ls, &err), MFT_OK);
        progress_log log = {.increasing = 1};
        mft_contact_set_progress(off, log_progress, &log);
        mft_unloading_result U;
        assert_same_unloading(k, off, mft_beta_from_velocity(&PAPER, VELOCITIES[2], V_FACTOR), &U);
        /* three rounds: the blocks, the blocks again on the right grid, the pull-off's window */
        assert_true(log.increasing);
        assert_int_equal(log.total, 3 * Ls.contacts_at_max);
        assert_int_equal(log.last_done, log.total);
        mft_contact_free(off);
    }
    mft_contact_free(k);
    mft_contact_free(st);
    mft_surface_free(s);
}

/* What the stores hold after a viscoelastic unloading, streamed (the pull-off's windows,
 * tabulated or integrated, moved to the front of their room) and kept (whole integrated
 * paths), against each path made whole again: the same nodes, switch and stretch. */
static void test_stored_paths_are_the_paths(void **state) {
    (void)state;
    mft_surface *s = paper_random(5e-3, 11);
    const double beta = mft_beta_from_velocity(&PAPER, VELOCITIES[1], V_FACTOR);
    const mft_paths_mode modes[3] = {MFT_PATHS_TABULATED, MFT_PATHS_DIRECT, MFT_PATHS_DIRECT};
    for (int k = 0; k < 3; ++k) {
        mft_error err = {0};
        mft_contact *c = mft_contact_create(s, &PAPER, R_LENS, 300, &err);
        assert_non_null(c);
        mft_contact_set_paths(c, modes[k]);
        if (k < 2) mft_contact_set_path_budget(c, 0);
        mft_loading_result L;
        mft_unloading_result U;
        assert_int_equal(mft_contact_load(c, F_MAX, &L, &err), MFT_OK);
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err),
                         MFT_OK);
        assert_int_equal(U.paths_tabulated, k == 0);
        size_t windows = 0;
        assert_int_equal(mft__contact_stored_paths_differ(c, &windows), 0);
        if (k < 2)
            assert_true(windows > 10); /* the windows, most from a node after the first */
        else
            assert_int_equal(windows, 0);
        mft_contact_free(c);
    }
    mft_surface_free(s);
}

/* Tabulated Muller paths (src/path_table.c) against integrated ones (the ~40 contacts of ~500
 * caps at 4 mN, with starts from the jump-in to ā_s ≈ 1.5): the
 * viscoelastic results and curve within 1e-9 (the tolerance is 1e-11), the elastic ones the
 * same bits; and tabulated, split into parts and streamed, the unsplit kept result to the bit. */
static void test_tabulated_paths_against_direct(void **state) {
    (void)state;
    mft_surface *s = paper_random(5e-3, 11);
    part_run direct[1], table[1], two[2], three[3];
    run_split_mode(s, 1, 64, 0, MFT_PATHS_DIRECT, direct);
    run_split_mode(s, 1, 64, 0, MFT_PATHS_TABULATED, table);
    run_split_mode(s, 2, 64, 1, MFT_PATHS_TABULATED, two);
    run_split_mode(s, 3, 64, 1, MFT_PATHS_TABULATED, three);
    assert_true(table[0].L.contacts_at_max > 30);
    assert_false(direct[0].U[1].paths_tabulated);
    assert_int_equal(direct[0].U[1].reference_paths, 0);
    assert_true(table[0].U[1].paths_tabulated);
    assert_true(table[0].U[1].reference_paths > 0);
    assert_memory_equal(&table[0].U[0], &direct[0].U[0], sizeof table[0].U[0]);
    const mft_unloading_result *d = &direct[0].U[1], *t = &table[0].U[1];
    support_assert_rel(t->pull_off_N, d->pull_off_N, 1e-9, "pull-off");
    support_assert_rel(t->delta_at_pull_off_m, d->delta_at_pull_off_m, 1e-9, "its approach");
    support_assert_rel(t->delta_at_release_m, d->delta_at_release_m, 1e-9, "last release");
    support_assert_rel(t->work_J, d->work_J, 1e-9, "unloading work");
    support_assert_rel(t->hysteresis_J, d->hysteresis_J, 1e-9, "hysteresis");
    assert_true(d->pull_off_N != t->pull_off_N); /* the table was used */
    /* the curves: the same samples but at the last release's own grid */
    assert_int_equal(table[0].rows[2], direct[0].rows[2]);
    double F_max = 0.0;
    for (size_t k = 0; k < direct[0].rows[2]; ++k)
        F_max = fmax(F_max, fabs(direct[0].curves[2][5 * k + 1]));
    for (size_t k = 0; k < direct[0].rows[2]; ++k) {
        const double *a = &table[0].curves[2][5 * k], *b = &direct[0].curves[2][5 * k];
        support_assert_rel(a[0], b[0], 1e-9, "sample approach");
        if (fabs(a[1] - b[1]) > 1e-9 * F_max)
            fail_msg("row %zu: load %.17g N tabulated, %.17g N direct", k, a[1], b[1]);
        support_assert_rel(a[2], b[2], 1e-9, "area");
    }
    for (size_t p = 0; p < 2; ++p) assert_same_run(&two[p], &table[0]);
    for (size_t p = 0; p < 3; ++p) assert_same_run(&three[p], &table[0]);
    free_runs(direct, 1);
    free_runs(table, 1);
    free_runs(two, 2);
    free_runs(three, 3);
    mft_surface_free(s);
}

/* The aggregated curve sums (Chebyshev proxies of the contributions, src/contact.c) against
 * the same sums taken contact by contact: every curve row within 1e-11 of the curve's largest
 * value on the JKR branches, 1e-10 on the viscoelastic ones (the proxies' targets: 1e-12 of
 * each contribution, 10 tol of a Muller path's, whose dense output is good to ~100 tol), the
 * contacts exactly, the loading result and the hysteresis the same bits, the pull-off (located
 * on the exact total from the samples' bracket) within 1e-12; and the proxies were used (some
 * row differs). */
static void assert_curves_close(mft_curve a, mft_curve b, double tol, int *differs) {
    assert_int_equal(a.count, b.count);
    double F = 0.0, A = 0.0, L = 0.0;
    size_t moved = 0; /* rows at different approaches: the pull-off's only */
    for (size_t k = 0; k < b.count; ++k) {
        F = fmax(F, fabs(b.force_N[k]));
        A = fmax(A, b.area_m2[k]);
        L = fmax(L, b.contact_line_m[k]);
    }
    for (size_t k = 0; k < a.count; ++k) {
        /* the same samples; the pull-off's row where each located it, and there (a release
         * for an elastic pull-off, where the area's slope is infinite) nothing more to compare */
        support_assert_rel(a.delta_m[k], b.delta_m[k], 1e-6, "approach");
        if (a.delta_m[k] != b.delta_m[k]) {
            ++moved;
            continue;
        }
        assert_int_equal(a.contacts[k], b.contacts[k]);
        if (fabs(a.force_N[k] - b.force_N[k]) > tol * F ||
            fabs(a.area_m2[k] - b.area_m2[k]) > tol * A ||
            fabs(a.contact_line_m[k] - b.contact_line_m[k]) > tol * L)
            fail_msg("row %zu at %.17g m: load %.17g / %.17g N, area %.17g / %.17g m^2", k,
                     a.delta_m[k], a.force_N[k], b.force_N[k], a.area_m2[k], b.area_m2[k]);
        *differs |= a.force_N[k] != b.force_N[k] || a.area_m2[k] != b.area_m2[k];
    }
    assert_true(moved <= 1);
}

static void test_aggregated_sums_against_direct(void **state) {
    (void)state;
    mft_surface *s = paper_random(5e-3, 11);
    mft_error err = {0};
    mft_contact *fast = mft_contact_create(s, &PAPER, R_LENS, 1000, &err);
    mft_contact *direct = mft_contact_create(s, &PAPER, R_LENS, 1000, &err);
    assert_non_null(fast);
    assert_non_null(direct);
    mft__contact_sample_directly(direct, 1);
    mft_loading_result Lf, Ld;
    assert_int_equal(mft_contact_load(fast, F_MAX, &Lf, &err), MFT_OK);
    assert_int_equal(mft_contact_load(direct, F_MAX, &Ld, &err), MFT_OK);
    assert_memory_equal(&Lf, &Ld, sizeof Lf);
    assert_true(Lf.contacts_at_max > 50);
    int differs[3] = {0, 0, 0};
    assert_curves_close(mft_contact_loading_curve(fast), mft_contact_loading_curve(direct), 1e-11,
                        &differs[0]);
    size_t far_total = 0; /* Brent's probes with the far contacts interpolated */
    for (int v = -1; v < 3; ++v) {
        const unsigned mode = v < 0 ? MFT_UNLOADING_ELASTIC : MFT_UNLOADING_VISCOELASTIC;
        const double beta = v < 0 ? NAN : mft_beta_from_velocity(&PAPER, VELOCITIES[v], V_FACTOR);
        mft_unloading_result Uf, Ud;
        assert_int_equal(mft_contact_unload(fast, mode, beta, 0.0, &Uf, &err), MFT_OK);
        const size_t far_evaluations = mft__contact_far_evaluations(fast);
        assert_int_equal(mft_contact_unload(direct, mode, beta, 0.0, &Ud, &err), MFT_OK);
        far_total += far_evaluations;
        assert_true(mft__contact_far_evaluations(direct) == 0);
        /* the pull-off is located on the exact total, from the bracket the samples give */
        support_assert_rel(Uf.pull_off_N, Ud.pull_off_N, 1e-12, "pull-off");
        /* a smooth minimum: its place is known to about the square root of its value's */
        support_assert_rel(Uf.delta_at_pull_off_m, Ud.delta_at_pull_off_m, 1e-6, "its approach");
        assert_true(Uf.delta_at_release_m == Ud.delta_at_release_m);
        assert_true(Uf.hysteresis_J == Ud.hysteresis_J);
        assert_curves_close(mft_contact_unloading_curve(fast), mft_contact_unloading_curve(direct),
                            v < 0 ? 1e-11 : 1e-10, &differs[v < 0 ? 1 : 2]);
    }
    assert_true(differs[0] && differs[1] && differs[2]);
    assert_true(far_total > 0);
    mft_contact_free(fast);
    mft_contact_free(direct);
    mft_surface_free(s);
}

/* Clustered sums (src/contact.c): on a pattern dense on the scale of the samples, the loading
 * and elastic curves summed by clusters of contacts match the direct sums to 1e-12 of the
 * curve's size, and the viscoelastic curve (tabulated paths, a block as one cluster where far
 * above its releases: used here with blocks of 256) to 1e-12 too (measured: 6e-16); with radii
 * spread as in the paper (100–110 µm), all equal (one radius: the weights in ln R collapse to
 * one point), in blocks of 1024 and 256, and not clustered at all when the radii spread too far
 * for the interpolation in ln R (60–120 µm). The viscoelastic pull-off's zoom there takes the
 * far contacts' totals interpolated (src/contact.c, locate_viscoelastic): on its levels they
 * match exact sums to 1e-13, and the pull-off's place the direct sums' to 1e-9. */
static void clustered_case(double radius_min_m, double radius_max_m, size_t block,
                           int clustered, int visco_clustered) {
    const double lens_m = FLAT_LENS;
    mft_surface *s = flat_lens_random(radius_min_m, radius_max_m);
    mft_error err = {0};
    const mft_contact_split split = {0, 1, block, NULL, NULL};
    mft_contact *fast = mft_contact_create_split(s, &PAPER, lens_m, 200, &split, &err);
    mft_contact *direct = mft_contact_create_split(s, &PAPER, lens_m, 200, &split, &err);
    assert_non_null(fast);
    assert_non_null(direct);
    mft__contact_sample_directly(direct, 1);
    mft__contact_verify_far(fast, 1);
    mft_contact_set_paths(fast, MFT_PATHS_TABULATED);
    mft_contact_set_paths(direct, MFT_PATHS_TABULATED);
    mft_loading_result Lf, Ld;
    assert_int_equal(mft_contact_load(fast, 1.0, &Lf, &err), MFT_OK);
    assert_int_equal(mft_contact_load(direct, 1.0, &Ld, &err), MFT_OK);
    assert_memory_equal(&Lf, &Ld, sizeof Lf);
    assert_true(Lf.contacts_at_max > 3000);
    const size_t loading_clusters = mft__contact_clustered_blocks(fast);
    int differs[3] = {0, 0, 0};
    assert_curves_close(mft_contact_loading_curve(fast), mft_contact_loading_curve(direct), 1e-12,
                        &differs[0]);
    mft_unloading_result Uf, Ud;
    assert_int_equal(mft_contact_unload(fast, MFT_UNLOADING_ELASTIC, NAN, 0.0, &Uf, &err), MFT_OK);
    assert_int_equal(mft_contact_unload(direct, MFT_UNLOADING_ELASTIC, NAN, 0.0, &Ud, &err), MFT_OK);
    const size_t elastic_clusters = mft__contact_clustered_blocks(fast);
    /* the elastic pull-off's zoom, too, took totals with the far contacts interpolated, within
     * 1e-13 of the exact sums (measured: 1e-15 to 5e-15) */
    assert_true(mft__contact_far_evaluations(fast) > 0);
    assert_true(mft__contact_far_evaluations(direct) == 0);
    /* (> 0: a zoom level was compared with exact sums; with none it stays 0) */
    assert_true(mft__contact_far_deviation(fast) > 0.0 &&
                mft__contact_far_deviation(fast) <= 1e-13);
    support_assert_rel(Uf.pull_off_N, Ud.pull_off_N, 1e-12, "pull-off");
    assert_curves_close(mft_contact_unloading_curve(fast), mft_contact_unloading_curve(direct),
                        1e-12, &differs[1]);
    /* the viscoelastic branch, tabulated paths: its blocks as clusters where far above
     * their releases */
    const double beta = mft_beta_from_velocity(&PAPER, VELOCITIES[1], V_FACTOR);
    assert_int_equal(mft_contact_unload(fast, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &Uf, &err),
                     MFT_OK);
    const size_t visco_clusters = mft__contact_visco_cluster_proxies(fast);
    const size_t far_evaluations = mft__contact_far_evaluations(fast);
    assert_int_equal(mft_contact_unload(direct, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &Ud, &err),
                     MFT_OK);
    /* the pull-off's zoom: a level of its grid (PULL_OFF_ZOOM + 1 points at least) and Brent's
     * probes took the far contacts interpolated, the near ones summed; the direct sums none */
    assert_true(far_evaluations >= 33);
    /* those levels against exact sums at each point (measured: 2e-15 to 2e-14; with no margin
     * below the stencil for the near releases, 3e-11 to 9e-11) */
    assert_true(mft__contact_far_deviation(fast) > 0.0 &&
                mft__contact_far_deviation(fast) <= 1e-13);
    assert_true(mft__contact_far_evaluations(direct) == 0);
    assert_true(Uf.paths_tabulated && Ud.paths_tabulated);
    support_assert_rel(Uf.delta_at_pull_off_m, Ud.delta_at_pull_off_m, 1e-9, "its approach");
    support_assert_rel(Uf.pull_off_N, Ud.pull_off_N, 1e-12, "viscoelastic pull-off");
    assert_true(Uf.hysteresis_J == Ud.hysteresis_J);
    assert_curves_close(mft_contact_unloading_curve(fast), mft_contact_unloading_curve(direct),
                        1e-12, &differs[2]); /* measured: 6e-16 */
    if (clustered) {
        assert_true(loading_clusters > 0 && elastic_clusters > 0);
        assert_true(differs[0] && differs[1] && differs[2]); /* not the direct sums' bits */
        /* far above a block's releases only: blocks narrow in gap, 256 contacts of 5118 */
        assert_true(visco_clustered ? visco_clusters > 0 : visco_clusters == 0);
    } else {
        assert_true(loading_clusters == 0 && elastic_clusters == 0 && visco_clusters == 0);
    }
    mft_contact_free(fast);
    mft_contact_free(direct);
    mft_surface_free(s);
}

/* Release groups (src/contact.c, visco_groups_make): just above a block's releases its
 * contacts sum, in narrow ranges of u = g + b ln R, like the block's cluster far above them. On
 * 5118 caps and 200 samples a group of the default span (a sample's spacing) would hold a few
 * dozen contacts, too few (none is made); forced (a span of a few samples, 109–110 contacts at
 * least) they stand for hundreds of samples, with blocks of 512 for stretches by their proxies
 * too, with a span of 2 samples beside contacts left out of every group, and with one radius
 * (its points in ln R coincide). The viscoelastic curve then matches the direct sums to 1e-12
 * of its size (measured: 1e-14 to 1e-13) and differs from the curve without groups, the
 * pull-off within 1e-12, the hysteresis the same bits; one thread gives the bits of two, and a
 * cycle split in 2 and 3 parts the unsplit one's. */
static mft_contact *grouped_cycle(const mft_surface *s, int direct, double span, size_t min,
                                  size_t block, int threads, mft_unloading_result *U) {
    mft_error err = {0};
    const mft_contact_split split = {0, 1, block, NULL, NULL};
#ifdef _OPENMP
    const int before = omp_get_max_threads();
    omp_set_num_threads(threads);
#else
    (void)threads;
#endif
    mft_contact *c = mft_contact_create_split(s, &PAPER, FLAT_LENS, 200, &split, &err);
    assert_non_null(c);
    mft__contact_sample_directly(c, direct);
    mft__contact_visco_groups(c, span, min);
    mft_contact_set_paths(c, MFT_PATHS_TABULATED);
    mft_loading_result L;
    assert_int_equal(mft_contact_load(c, 1.0, &L, &err), MFT_OK);
    const double beta = mft_beta_from_velocity(&PAPER, VELOCITIES[1], V_FACTOR);
    assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, U, &err),
                     MFT_OK);
#ifdef _OPENMP
    omp_set_num_threads(before);
#endif
    return c;
}

/* full: also against the curve without groups, and one thread against two */
static void grouped_case(double radius_min_m, double radius_max_m, double span, size_t min,
                         size_t block, int proxied, int full) {
    mft_surface *s = flat_lens_random(radius_min_m, radius_max_m);
    mft_unloading_result Ud, Ug, U0, U1;
    mft_contact *direct = grouped_cycle(s, 1, span, min, block, 2, &Ud);
    mft_contact *grouped = grouped_cycle(s, 0, span, min, block, 2, &Ug);
    assert_true(mft__contact_visco_group_samples(direct) == 0);
    assert_true(mft__contact_visco_group_samples(grouped) > 0);
    assert_true(proxied ? mft__contact_visco_group_proxies(grouped) > 0 : 1);
    int differs[2] = {0, 0};
    assert_curves_close(mft_contact_unloading_curve(grouped), mft_contact_unloading_curve(direct),
                        1e-12, &differs[0]);
    assert_true(differs[0]);
    support_assert_rel(Ug.pull_off_N, Ud.pull_off_N, 1e-12, "viscoelastic pull-off");
    assert_true(Ug.hysteresis_J == Ud.hysteresis_J);
    if (full) {
        mft_contact *plain = grouped_cycle(s, 0, 1.0, 3 * 108, block, 2, &U0);
        assert_true(mft__contact_visco_group_samples(plain) == 0);
        assert_curves_close(mft_contact_unloading_curve(grouped),
                            mft_contact_unloading_curve(plain), 1e-12, &differs[1]);
        assert_true(differs[1]); /* the groups' sums, not the blocks' bits */
        mft_contact *one = grouped_cycle(s, 0, span, min, block, 1, &U1);
        assert_memory_equal(&U1, &Ug, sizeof U1);
        const mft_curve a = mft_contact_unloading_curve(one),
                        b = mft_contact_unloading_curve(grouped);
        assert_int_equal(a.count, b.count);
        assert_memory_equal(a.force_N, b.force_N, a.count * sizeof(double));
        assert_memory_equal(a.area_m2, b.area_m2, a.count * sizeof(double));
        assert_memory_equal(a.contact_line_m, b.contact_line_m, a.count * sizeof(double));
        mft_contact_free(one);
        mft_contact_free(plain);
    }
    mft_contact_free(direct);
    mft_contact_free(grouped);
    mft_surface_free(s);
}

static void test_release_groups_against_direct(void **state) {
    (void)state;
    grouped_case(100e-6, 110e-6, 5.0, 110, 1024, 0, 1);
    grouped_case(100e-6, 110e-6, 5.0, 110, 512, 1, 0);
    grouped_case(100e-6, 110e-6, 2.0, 109, 1024, 0, 0);
    grouped_case(105e-6, 105e-6, 5.0, 110, 1024, 0, 0);
}

static void test_clustered_sums_against_direct(void **state) {
    (void)state;
    clustered_case(100e-6, 110e-6, 0, 1, 0);
    clustered_case(105e-6, 105e-6, 0, 1, 0);
    clustered_case(100e-6, 110e-6, 1024, 1, 0);
    clustered_case(100e-6, 110e-6, 256, 1, 1);
    clustered_case(60e-6, 120e-6, 0, 0, 0);
}

static int by_value_then_index(const void *pa, const void *pb) {
    const mft__sort_key *a = pa, *b = pb;
    if (a->value != b->value) return a->value < b->value ? -1 : 1;
    return a->index < b->index ? -1 : a->index > b->index;
}

/* The keys' sort (mft__sort_keys: a radix sort of the values' ordered bit patterns, 16-bit
 * digits for the gaps of a surface, 8-bit ones below 2^16 keys, as a cluster tree's releases;
 * from 2^18 keys on in a chunk a thread) gives qsort's order, ties in index order: many ties,
 * zeros of both signs, subnormals, 1e300; negative values (releases below the first gap), and
 * an infinity (qsort itself); values that share all their 16-bit digits but one; the chunked
 * sort with 1, 2 and 3 threads. */
static void test_sort_keys_like_qsort(void **state) {
    (void)state;
    const size_t sizes[3] = {300000, 200000, 4096};
    mft__sort_key *a = malloc(sizes[0] * sizeof *a), *b = malloc(sizes[0] * sizeof *b);
    assert_non_null(a);
    assert_non_null(b);
#ifdef _OPENMP
    const int threads = omp_get_max_threads();
#endif
    for (int z = 0; z < 3; ++z)
        for (int kind_of_set = 0; kind_of_set < 4; ++kind_of_set)
            for (int team = 1; team <= (z == 0 ? 3 : 1); ++team) {
#ifdef _OPENMP
                omp_set_num_threads(z == 0 ? team : threads);
#endif
                const size_t n = sizes[z];
                unsigned long r = 12345;
                for (size_t i = 0; i < n; ++i) {
                    r = r * 6364136223846793005UL + 1442695040888963407UL;
                    const unsigned kind = (unsigned)(r >> 60);
                    const double u = (double)(r >> 11) * 0x1p-53;
                    double v = kind < 4    ? (double)((r >> 20) % 50) * 1e-6 /* ties */
                               : kind < 5  ? ((r >> 8) & 1 ? -0.0 : 0.0)
                               : kind < 6  ? u * 1e-310 /* subnormal */
                               : kind < 7  ? u * 1e300
                                           : u * 3e-5;
                    if (kind_of_set == 1 && (r >> 7) & 1) v = -v; /* half of them negative */
                    if (kind_of_set == 2 && i == n / 2) v = INFINITY;
                    /* 16-bit digits shared by every key but the second (the skipped passes) */
                    if (kind_of_set == 3) v = 1.0 + (double)((r >> 20) & 0xffff) * 0x1p-36;
                    a[i] = (mft__sort_key){v, i};
                }
                memcpy(b, a, n * sizeof *a);
                mft__sort_keys(a, n);
                qsort(b, n, sizeof *b, by_value_then_index);
                for (size_t i = 0; i < n; ++i) {
                    assert_true(a[i].value == b[i].value);
                    assert_int_equal(a[i].index, b[i].index);
                }
            }
#ifdef _OPENMP
    omp_set_num_threads(threads);
#endif
    free(a);
    free(b);
}

/* The cycle unsplit and in 2 and 3 parts (blocks of `block`, tabulated paths, as `like`'s): the
 * parts' results the unsplit one's to the last bit; the unsplit run (its counts; its curves
 * freed) into *whole. */
static void assert_splits_agree(const mft_surface *s, size_t block, int streamed,
                                const part_run *like, part_run *whole) {
    part_run one[1], two[2], three[3];
    run_split_like(s, 1, block, streamed, MFT_PATHS_TABULATED, like, one);
    run_split_like(s, 2, block, streamed, MFT_PATHS_TABULATED, like, two);
    run_split_like(s, 3, block, streamed, MFT_PATHS_TABULATED, like, three);
    for (size_t p = 0; p < 2; ++p) assert_same_run(&two[p], &one[0]);
    for (size_t p = 0; p < 3; ++p) assert_same_run(&three[p], &one[0]);
    free_runs(one, 1);
    free_runs(two, 2);
    free_runs(three, 3);
    *whole = one[0];
}

/* The pull-off searches' interpolated totals (near_totals) split too: on 5118 caps under a flat
 * lens, where the viscoelastic zoom takes a level with its far contacts interpolated, 2 and 3
 * parts (blocks of 256) get the unsplit result to the last bit, kept and streamed. */
static void test_split_pull_off_zoom(void **state) {
    (void)state;
    mft_surface *s = flat_lens_random(100e-6, 110e-6);
    const part_run like = {.lens_m = FLAT_LENS, .max_load_N = 1.0, .points = 200};
    for (int streamed = 0; streamed < 2; ++streamed) {
        part_run whole;
        assert_splits_agree(s, 256, streamed, &like, &whole);
        assert_true(whole.far_evaluations >= 33); /* a zoom level at least */
    }
    mft_surface_free(s);
}

/* Release groups split too: forced on the same caps (blocks of 512), 2 and 3 parts get the
 * unsplit result to the last bit (tabulated paths, which are streamed). */
static void test_split_release_groups(void **state) {
    (void)state;
    mft_surface *s = flat_lens_random(100e-6, 110e-6);
    const part_run like = {.lens_m = FLAT_LENS, .max_load_N = 1.0, .points = 200,
                           .group_span = 5.0, .group_min = 110};
    part_run whole;
    assert_splits_agree(s, 512, 1, &like, &whole);
    assert_true(whole.group_samples > 0);
    mft_surface_free(s);
}

static void test_split_bad_arguments(void **state) {
    (void)state;
    mft_surface *s = paper_random(1.5e-3, 3);
    mft_error err = {0};
    const mft_contact_split bad_part = {2, 2, 0, bus_sum, NULL};
    assert_null(mft_contact_create_split(s, &PAPER, R_LENS, 100, &bad_part, &err));
    assert_int_equal(err.status, MFT_ERR_INVALID);
    const mft_contact_split no_sum = {0, 2, 0, NULL, NULL};
    assert_null(mft_contact_create_split(s, &PAPER, R_LENS, 100, &no_sum, &err));
    assert_null(mft_contact_create_split(s, &PAPER, R_LENS, 100, NULL, &err));
    mft_surface_free(s);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_smooth_loading_closed_form),
        cmocka_unit_test(test_smooth_elastic_unloading_is_jkr),
        cmocka_unit_test(test_smooth_viscoelastic_against_oracle),
        cmocka_unit_test(test_loop_area_converges_to_hysteresis),
        cmocka_unit_test(test_single_asperity_equals_smooth),
        cmocka_unit_test(test_identical_asperities_superpose),
        cmocka_unit_test(test_lattice_of_identical_caps_is_n_times_one),
        cmocka_unit_test(test_rough_loading_and_elastic_hysteresis),
        cmocka_unit_test(test_rough_pull_off_is_the_minimum),
        cmocka_unit_test(test_rough_results_converge),
        cmocka_unit_test(test_elastic_pull_off_without_release_samples),
        cmocka_unit_test(test_first_crossing_of_max_load),
        cmocka_unit_test(test_first_crossing_in_a_long_sawtooth),
        cmocka_unit_test(test_viscoelastic_pull_off_in_the_sawtooth),
        cmocka_unit_test(test_elastic_pull_off_in_the_teeth),
        cmocka_unit_test(test_bad_calls),
        cmocka_unit_test(test_unloading_progress_and_stop),
        cmocka_unit_test(test_split_cycle_equals_unsplit),
        cmocka_unit_test(test_streamed_paths_equal_kept),
        cmocka_unit_test(test_stored_paths_are_the_paths),
        cmocka_unit_test(test_tabulated_paths_against_direct),
        cmocka_unit_test(test_aggregated_sums_against_direct),
        cmocka_unit_test(test_clustered_sums_against_direct),
        cmocka_unit_test(test_release_groups_against_direct),
        cmocka_unit_test(test_sort_keys_like_qsort),
        cmocka_unit_test(test_split_pull_off_zoom),
        cmocka_unit_test(test_split_release_groups),
        cmocka_unit_test(test_split_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
