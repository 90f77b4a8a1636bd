/* tests/test_jkr.c: the JKR contact against closed forms and independent computations. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <gsl/gsl_integration.h>

#include "mft/jkr.h"
#include "../src/internal.h" /* the warm-started inversion of the curve sums */
#include "support.h"

/* the compared expression names itself in the message */
#define assert_rel(got, want, tol) support_assert_rel((got), (want), (tol), #got)

#define PI 3.14159265358979323846

/* paper's material and lens (MODEL.md section 8) */
static const double E_STAR = 0.83e6, DGAMMA = 0.037, R_LENS = 0.07;

static void test_scales_match_dimensional_jkr(void **state) {
    (void)state;
    mft_jkr_scales s;
    assert_int_equal(mft_jkr_scales_compute(R_LENS, E_STAR, DGAMMA, &s), MFT_OK);
    /* zero-load radius of the paper's eq. (1): a0³ = 9πΔγR²/(2E*) */
    assert_rel(s.a0_m, cbrt(9.0 * PI * DGAMMA * R_LENS * R_LENS / (2.0 * E_STAR)), 1e-14);
    /* eq. (2) at a0 is δ0 */
    assert_rel(s.delta0_m,
               s.a0_m * s.a0_m / R_LENS - sqrt(2.0 * PI * s.a0_m * DGAMMA / E_STAR), 1e-12);
    assert_rel(s.F0_N, 1.5 * PI * R_LENS * DGAMMA, 1e-15);
    assert_int_equal(mft_jkr_scales_compute(-1.0, E_STAR, DGAMMA, &s), MFT_ERR_RANGE);
    assert_int_equal(mft_jkr_scales_compute(R_LENS, 0.0, DGAMMA, &s), MFT_ERR_RANGE);
    assert_int_equal(mft_jkr_scales_compute(R_LENS, E_STAR, NAN, &s), MFT_ERR_RANGE);
}

static void test_equilibrium_load_matches_paper_eq1(void **state) {
    (void)state;
    mft_jkr_scales s;
    mft_jkr_scales_compute(R_LENS, E_STAR, DGAMMA, &s);
    for (double a_bar = 0.2; a_bar < 20.0; a_bar *= 1.37) {
        const double a = a_bar * s.a0_m;
        const double delta = s.delta0_m * mft_jkr_equilibrium_delta_bar(a_bar);
        const double F_paper =
            4.0 * E_STAR * a * a * a / (3.0 * R_LENS) - sqrt(8.0 * PI * E_STAR * DGAMMA * a * a * a);
        const double d_paper = a * a / R_LENS - sqrt(2.0 * PI * a * DGAMMA / E_STAR);
        assert_rel(delta, d_paper, 1e-12);
        assert_true(fabs(mft_jkr_load_N(&s, a, delta) - F_paper) <= 1e-12 * s.F0_N * (1 + a_bar * a_bar * a_bar));
        assert_rel(mft_jkr_equilibrium_load_bar(a_bar) * s.F0_N, F_paper, 1e-9);
        /* on the branch G = Δγ0 */
        assert_rel(mft_jkr_release_rate_J_m2(&s, DGAMMA, a, delta), DGAMMA, 1e-12);
    }
}

static void test_inversions_round_trip(void **state) {
    (void)state;
    for (double a = 0.31; a < 200.0; a *= 1.05) {
        const double d = mft_jkr_equilibrium_delta_bar(a);
        assert_rel(mft_jkr_a_bar_from_delta_bar(d), a, 1e-12);
    }
    for (double F = -1.0; F < 1e4; F = F < 0 ? F + 0.01 : F * 1.3 + 0.01) {
        const double a = mft_jkr_a_bar_from_load_bar(F);
        assert_true(fabs(mft_jkr_equilibrium_load_bar(a) - F) <= 1e-12 * fmax(1.0, fabs(F)));
        assert_true(a >= MFT_JKR_A_FIXED_LOAD - 1e-12); /* stable branch */
    }
    assert_true(isnan(mft_jkr_a_bar_from_delta_bar(MFT_JKR_D_FIXED_GRIP - 1e-6)));
    assert_true(isnan(mft_jkr_a_bar_from_load_bar(-1.0 - 1e-9)));
    assert_true(isnan(mft_jkr_a_bar_from_delta_bar(NAN)));
    /* the stable branch at the fixed-grip limit itself */
    assert_rel(mft_jkr_a_bar_from_delta_bar(MFT_JKR_D_FIXED_GRIP), MFT_JKR_A_FIXED_GRIP, 1e-7);
}

/* The table inversion that the curve sums use (a cubic Hermite start in t = (δ̄ − δ̄_c)^(1/2)
 * and one Newton step), on 4·10^6 approaches from δ̄_c to 150 (past the table's end, where it
 * inverts cold), denser at the fold: the root of the cold inversion to rounding (to √ε at the
 * fold, where the root is double), on the equation to rounding; NaN below δ̄_c. */
static void test_table_inversion(void **state) {
    (void)state;
    static mft__jkr_table table;
    mft__jkr_table_init(&table);
    double worst = 0.0;
    const int n = 4000000;
    for (int j = 0; j <= n; ++j) {
        const double q = (double)j / n, d = MFT_JKR_D_FIXED_GRIP + q * q * 150.0;
        const double s = mft__jkr_s_from_table(&table, d);
        const double a = s * s, cold = mft_jkr_a_bar_from_delta_bar(d);
        /* both roots are exact to their residual: a relative error of ā of about
         * 2ε(3s⁴ + 2s + |δ̄|)/(s·f'(s)), large only at the fold δ̄_c (a double root) */
        const double cond = 2.0 * (3.0 * s * s * s * s + 2.0 * s + fabs(d)) /
                            (s * fmax(12.0 * s * s * s - 2.0, 1e-300));
        const double eps = 2.220446049250313e-16;
        if (d >= MFT_JKR_D_FIXED_GRIP + 1e-6)
            worst = fmax(worst, fabs(a - cold) / cold / (cond * eps));
        else
            assert_true(fabs(a - cold) <= 1e-7 * cold);
        assert_true(fabs(mft_jkr_equilibrium_delta_bar(a) - d) <= 1e-13 * (1.0 + fabs(d)));
    }
    assert_true(worst <= 8.0);
    assert_true(mft__jkr_s_from_table(&table, MFT_JKR_D_FIXED_GRIP) ==
                sqrt(mft_jkr_a_bar_from_delta_bar(MFT_JKR_D_FIXED_GRIP)));
    assert_true(isnan(mft__jkr_s_from_table(&table, MFT_JKR_D_FIXED_GRIP - 1e-9)));
    assert_true(isnan(mft__jkr_s_from_table(&table, NAN)));
}

static void test_critical_points(void **state) {
    (void)state;
    /* jump-in: zero approach, F̄ = −8/9 */
    assert_true(fabs(mft_jkr_equilibrium_delta_bar(MFT_JKR_A_JUMP_IN)) < 1e-15);
    assert_rel(mft_jkr_equilibrium_load_bar(MFT_JKR_A_JUMP_IN), -8.0 / 9.0, 1e-14);
    assert_rel(mft_jkr_a_bar_from_delta_bar(0.0), MFT_JKR_A_JUMP_IN, 1e-14);
    /* fixed load: F̄ minimal (= −1) where dF̄/dā = 12ā² − 6ā^(1/2) = 0 */
    const double a_fl = MFT_JKR_A_FIXED_LOAD;
    assert_true(fabs(12.0 * a_fl * a_fl - 6.0 * sqrt(a_fl)) < 1e-13);
    assert_rel(mft_jkr_equilibrium_load_bar(a_fl), -1.0, 1e-14);
    assert_rel(mft_jkr_a_bar_from_load_bar(-1.0), a_fl, 1e-14);
    /* fixed grip: dδ̄/dā = 6ā − ā^(−1/2) = 0 */
    const double a_c = MFT_JKR_A_FIXED_GRIP;
    assert_true(fabs(6.0 * a_c - 1.0 / sqrt(a_c)) < 1e-13);
    assert_rel(mft_jkr_equilibrium_delta_bar(a_c), -0.8254818122, 1e-10);
    assert_rel(MFT_JKR_D_FIXED_GRIP, mft_jkr_equilibrium_delta_bar(a_c), 1e-15);
    assert_rel(mft_jkr_equilibrium_load_bar(a_c), -5.0 / 9.0, 1e-14);
    assert_rel(mft_jkr_load_bar(a_c, MFT_JKR_D_FIXED_GRIP), -5.0 / 9.0, 1e-14);
}

/* ∫F̄ dδ̄ along the branch from ā_in down to ā_c by adaptive quadrature (independent of P). */
static double branch_integrand(double a, void *p) {
    (void)p;
    return mft_jkr_equilibrium_load_bar(a) * (6.0 * a - 1.0 / sqrt(a));
}

static void test_eah_closed_form_and_quadrature(void **state) {
    (void)state;
    assert_rel(mft_jkr_eah_bar(), 0.7722405329, 1e-10);
    gsl_integration_workspace *w = gsl_integration_workspace_alloc(1000);
    gsl_function f = {branch_integrand, NULL};
    double result, abserr;
    assert_int_equal(gsl_integration_qags(&f, MFT_JKR_A_FIXED_GRIP, MFT_JKR_A_JUMP_IN, 0.0,
                                          1e-13, 1000, w, &result, &abserr),
                     0);
    gsl_integration_workspace_free(w);
    /* hysteresis = loading work (jump-in → any ā) − unloading work (same ā → release) */
    assert_rel(mft_jkr_eah_bar(), -result, 1e-12);
    mft_jkr_scales s;
    mft_jkr_scales_compute(R_LENS, E_STAR, DGAMMA, &s);
    assert_rel(mft_jkr_eah_J(&s), 0.7722405329 * s.F0_N * s.delta0_m, 1e-10);
    /* P is an antiderivative of F̄ dδ̄/dā */
    for (double a = 0.4; a < 5.0; a += 0.3) {
        const double h = 1e-5 * a;
        const double dP = (mft_jkr_work_potential_bar(a + h) - mft_jkr_work_potential_bar(a - h)) / (2 * h);
        assert_true(fabs(dP - branch_integrand(a, NULL)) <= 1e-7 * fmax(1.0, fabs(dP)));
    }
}

static void test_release_rate_off_equilibrium(void **state) {
    (void)state;
    /* G/Δγ0 = 1 + 9g/4 with g = (3ā² − δ̄)²/(9ā) − 4/9 (Muller's form) */
    for (double a = 0.3; a < 4.0; a += 0.37)
        for (double d = -2.0; d < 3.0 * a * a; d += 0.41) {
            const double g = (3 * a * a - d) * (3 * a * a - d) / (9 * a) - 4.0 / 9.0;
            assert_true(fabs(mft_jkr_release_rate_bar(a, d) - (1.0 + 2.25 * g)) <=
                        1e-12 * fmax(1.0, 2.25 * fabs(g)));
        }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scales_match_dimensional_jkr),
        cmocka_unit_test(test_equilibrium_load_matches_paper_eq1),
        cmocka_unit_test(test_inversions_round_trip),
        cmocka_unit_test(test_table_inversion),
        cmocka_unit_test(test_critical_points),
        cmocka_unit_test(test_eah_closed_form_and_quadrature),
        cmocka_unit_test(test_release_rate_off_equilibrium),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
