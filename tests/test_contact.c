/* tests/test_contact.c: the loading–unloading cycle, checked on the smooth lens against closed
 * forms (JKR) and the independent Muller oracle, and on small multi-asperity surfaces against
 * exact superposition. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "mft/contact.h"
#include "mft/jkr.h"
#include "mft/muller.h"
#include "oracle.h"

#define PI 3.14159265358979323846
static const mft_material PAPER = {0.83e6, 0.037, 31.0, 0.25};
static const double R_LENS = 0.07, F_MAX = 0.025, V_FACTOR = 0.8;
static const double VELOCITIES[] = {0.2e-6, 2e-6, 20e-6};

static void assert_rel(double got, double want, double tol, const char *what) {
    const double err = fabs(got - want) / fmax(fabs(want), 1e-300);
    if (!(err <= tol))
        fail_msg("%s: got %.17g want %.17g (rel err %.3g > %.3g)", what, got, want, err, tol);
}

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
    assert_rel(L.load_at_max_N, F_MAX, 1e-12, "F(delta_max)");
    const double a_bar = mft_jkr_a_bar_from_load_bar(F_MAX / sc.F0_N);
    assert_rel(L.delta_max_m, sc.delta0_m * mft_jkr_equilibrium_delta_bar(a_bar), 1e-12, "delta_max");
    assert_int_equal(L.contacts_at_max, 1);
    assert_rel(L.area_at_max_m2, PI * pow(a_bar * sc.a0_m, 2), 1e-12, "area");
    assert_rel(L.contact_line_at_max_m, 2 * PI * a_bar * sc.a0_m, 1e-12, "line");
    assert_rel(L.work_J, sc.F0_N * sc.delta0_m * (mft_jkr_work_potential_bar(a_bar) -
                                                  mft_jkr_work_potential_bar(MFT_JKR_A_JUMP_IN)),
               1e-12, "loading work");
    const mft_curve lc = mft_contact_loading_curve(c);
    assert_int_equal(lc.count, 1000);
    assert_true(lc.delta_m[0] == 0.0);
    assert_rel(lc.force_N[0], -8.0 / 9.0 * sc.F0_N, 1e-12, "jump-in load");
    assert_rel(lc.force_N[lc.count - 1], F_MAX, 1e-12, "last loading sample");
    for (size_t k = 1; k < lc.count; ++k) assert_true(lc.force_N[k] > lc.force_N[k - 1]);
    /* probe: the smooth lens is its own smooth reference */
    mft_probe_result pr;
    assert_int_equal(mft_contact_probe(c, 0.020, &pr, &err), MFT_OK);
    assert_rel(pr.area_m2, pr.smooth_area_m2, 1e-12, "probe area");
    assert_rel(pr.contact_line_m, pr.smooth_contact_line_m, 1e-12, "probe line");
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
    assert_rel(U.pull_off_N, sc.F0_N, 1e-12, "elastic pull-off");
    assert_rel(U.delta_at_pull_off_m,
               sc.delta0_m * mft_jkr_equilibrium_delta_bar(MFT_JKR_A_FIXED_LOAD), 1e-6,
               "elastic pull-off approach");
    assert_rel(U.delta_at_release_m, sc.delta0_m * MFT_JKR_D_FIXED_GRIP, 1e-14, "release");
    assert_rel(U.hysteresis_J, mft_jkr_eah_J(&sc), 1e-12, "EAH");
    /* the curve shows the release: two rows at the same approach, before and after */
    const mft_curve uc = mft_contact_unloading_curve(c);
    assert_true(uc.delta_m[uc.count - 1] == uc.delta_m[uc.count - 2]);
    assert_int_equal(uc.contacts[uc.count - 1], 0);
    assert_rel(uc.force_N[uc.count - 2], -5.0 / 9.0 * sc.F0_N, 1e-9, "load at release");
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
        assert_rel(U.pull_off_N, sc.F0_N * o.pull_off_bar, 1e-8, "pull-off");
        assert_rel(U.delta_at_pull_off_m, sc.delta0_m * o.delta_bar_pull_off, 1e-6, "pull-off approach");
        assert_rel(U.delta_at_release_m, sc.delta0_m * o.delta_bar_detach, 1e-8, "detachment");
        const double H = sc.F0_N * sc.delta0_m *
                         (mft_jkr_work_potential_bar(a_bar) -
                          mft_jkr_work_potential_bar(MFT_JKR_A_JUMP_IN) - o.work_bar);
        assert_rel(U.hysteresis_J, H, 1e-8, "hysteresis");
        assert_true(U.pull_off_N > previous); /* faster pulls, stronger adhesion */
        previous = U.pull_off_N;
        /* the sampled total at the pull-off is the pull-off */
        assert_rel(-mft_contact_unloading_load_N(c, U.delta_at_pull_off_m), U.pull_off_N, 1e-12,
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
    assert_rel(La.delta_max_m, Lb.delta_max_m, 1e-15, "delta_max");
    const double beta = mft_beta_from_velocity(&PAPER, 20e-6, V_FACTOR);
    assert_int_equal(mft_contact_unload(a, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &Ua, &err), MFT_OK);
    assert_int_equal(mft_contact_unload(b, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &Ub, &err), MFT_OK);
    assert_rel(Ua.pull_off_N, Ub.pull_off_N, 1e-15, "pull-off");
    assert_rel(Ua.hysteresis_J, Ub.hysteresis_J, 1e-15, "hysteresis");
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
    assert_rel(Lb.delta_max_m, La.delta_max_m, 1e-12, "delta_max");
    assert_int_equal(Lb.contacts_at_max, N);
    assert_rel(Lb.area_at_max_m2, (double)N * La.area_at_max_m2, 1e-12, "area");
    for (unsigned mode = MFT_UNLOADING_ELASTIC; mode <= MFT_UNLOADING_VISCOELASTIC; ++mode) {
        mft_unloading_result Ua, Ub;
        const double beta = mft_beta_from_velocity(&PAPER, 2e-6, V_FACTOR);
        assert_int_equal(mft_contact_unload(a, mode, beta, 0.0, &Ua, &err), MFT_OK);
        assert_int_equal(mft_contact_unload(b, mode, beta, 0.0, &Ub, &err), MFT_OK);
        assert_rel(Ub.pull_off_N, (double)N * Ua.pull_off_N, 1e-10, "pull-off");
        assert_rel(Ub.hysteresis_J, (double)N * Ua.hysteresis_J, 1e-10, "hysteresis");
    }
    mft_contact_free(a);
    mft_contact_free(b);
    mft_surface_free(one);
    mft_surface_free(many);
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

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_smooth_loading_closed_form),
        cmocka_unit_test(test_smooth_elastic_unloading_is_jkr),
        cmocka_unit_test(test_smooth_viscoelastic_against_oracle),
        cmocka_unit_test(test_loop_area_converges_to_hysteresis),
        cmocka_unit_test(test_single_asperity_equals_smooth),
        cmocka_unit_test(test_identical_asperities_superpose),
        cmocka_unit_test(test_bad_calls),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
