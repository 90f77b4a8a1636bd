/* tests/test_fit.c: material fits (src/fit.c) and the scenario writer (src/scenario.c).
 *
 * Synthetic data from known parameters: exact data are recovered to 1e-8 (JKR, Gent–Schultz)
 * and 1e-8 (rate, through the Muller model); noisy data (GSL's mt19937, fixed seeds) within
 * three reported standard errors, and over many seeds the standard errors are calibrated
 * (mean squared z-score near 1). Then the data reader's and the fits' refusals, each with its
 * message, and the scenario writer's round trip. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "mft/mft.h"
#include "support.h"

#define PI 3.14159265358979323846

/* The paper's material and lens (MODEL.md section 8). */
#define E_PAPER 0.83e6
#define DG_PAPER 0.037
#define C_PAPER 31.0
#define N_PAPER 0.25
#define R_LENS 0.07

static char tmp_dir[256];

static int temp_setup(void **state) {
    (void)state;
    snprintf(tmp_dir, sizeof tmp_dir, "/tmp/mft_test_fit_XXXXXX");
    return mkdtemp(tmp_dir) ? 0 : -1;
}

static int temp_teardown(void **state) {
    (void)state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp_dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* |got − want| <= k standard errors, and the standard error is positive. */
static void assert_within_se(double got, double se, double want, double k, const char *what) {
    if (!(se > 0.0) || !(fabs(got - want) <= k * se))
        fail_msg("%s: got %.10g ± %.3g, want %.10g (%.2f standard errors)", what, got, se, want,
                 fabs(got - want) / se);
}

static double value_of(const mft_fit_result *r, mft_fit_parameter p, double *se) {
    double v = NAN;
    assert_int_equal(mft_fit_result_get(r, p, &v, se), MFT_OK);
    return v;
}

/* ---- JKR -------------------------------------------------------------------------------- */

/* n loads from −0.85 F0 to 3 F0 and the exact JKR radii. */
static void jkr_data(double R, double E, double dg, size_t n, double *F, double *a) {
    const double F0 = 1.5 * PI * R * dg;
    for (size_t i = 0; i < n; ++i) {
        F[i] = F0 * (-0.85 + 3.85 * (double)i / (double)(n - 1));
        a[i] = mft_fit_jkr_contact_radius_m(R, E, dg, F[i]);
    }
}

static void test_names(void **state) {
    (void)state;
    assert_string_equal(mft_fit_parameter_name(MFT_FIT_REDUCED_MODULUS), "reduced_modulus_Pa");
    assert_string_equal(mft_fit_parameter_name(MFT_FIT_WORK_OF_ADHESION),
                        "work_of_adhesion_J_m2");
    assert_string_equal(mft_fit_parameter_name(MFT_FIT_GENT_SCHULTZ_C), "gent_schultz_c");
    assert_string_equal(mft_fit_parameter_name(MFT_FIT_GENT_SCHULTZ_N), "gent_schultz_n");
}

/* The model against the closed form a³ = (3R/4E*)(F + 3πRΔγ0 + (6πRΔγ0F + (3πRΔγ0)²)^(1/2)). */
static void test_jkr_model(void **state) {
    (void)state;
    const double R = R_LENS, E = E_PAPER, dg = DG_PAPER, F0 = 1.5 * PI * R * dg;
    const double loads[] = {-0.99 * F0, -0.5 * F0, 0.0, 0.01, 0.035};
    for (size_t i = 0; i < sizeof loads / sizeof loads[0]; ++i) {
        const double F = loads[i], p = 3.0 * PI * R * dg;
        const double a3 = 3.0 * R / (4.0 * E) * (F + p + sqrt(2.0 * p * F + p * p));
        support_assert_rel(mft_fit_jkr_contact_radius_m(R, E, dg, F), cbrt(a3), 1e-13, "JKR radius");
    }
    assert_true(isnan(mft_fit_jkr_contact_radius_m(R, E, dg, -1.01 * F0)));
    assert_true(isnan(mft_fit_jkr_contact_radius_m(R, -E, dg, 0.0)));
}

static void test_jkr_exact(void **state) {
    (void)state;
    /* the paper's lens, and a small stiff sphere: parameters four decades apart */
    const double cases[][3] = {{R_LENS, E_PAPER, DG_PAPER}, {2e-3, 3.5e6, 0.12}};
    for (size_t k = 0; k < 2; ++k) {
        double F[12], a[12], res[12];
        jkr_data(cases[k][0], cases[k][1], cases[k][2], 12, F, a);
        mft_fit_result r;
        mft_error err;
        const mft_status st = mft_fit_jkr(F, a, 12, cases[k][0], &r, res, &err);
        if (st != MFT_OK) fail_msg("%s", err.message);
        assert_int_equal(r.count, 2);
        assert_int_equal(r.points, 12);
        assert_int_equal(r.dof, 10);
        assert_true(r.converged);
        support_assert_rel(value_of(&r, MFT_FIT_REDUCED_MODULUS, NULL), cases[k][1], 1e-8, "E* exact");
        support_assert_rel(value_of(&r, MFT_FIT_WORK_OF_ADHESION, NULL), cases[k][2], 1e-8,
                   "work of adhesion exact");
        for (size_t i = 0; i < 12; ++i) assert_true(fabs(res[i]) < 1e-12 * a[i]);
        assert_true(r.residual_norm < 1e-12 * a[11]);
        support_assert_rel(r.correlation[0][1], r.correlation[1][0], 1e-15, "symmetric correlation");
        assert_true(fabs(r.correlation[0][1]) < 1.0);
    }
}

/* Gaussian noise on the radii: recovered within 3 standard errors for each of five seeds, and
 * over 200 seeds the mean squared z-score is that of a calibrated error (about 1). */
static void test_jkr_noisy(void **state) {
    (void)state;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    double F[15], a[15], an[15];
    jkr_data(R_LENS, E_PAPER, DG_PAPER, 15, F, a);
    double z2[2] = {0.0, 0.0};
    const int seeds = 200;
    for (int seed = 1; seed <= seeds; ++seed) {
        gsl_rng_set(rng, (unsigned long)seed);
        for (size_t i = 0; i < 15; ++i) an[i] = a[i] + gsl_ran_gaussian(rng, 2e-6);
        mft_fit_result r;
        mft_error err;
        if (mft_fit_jkr(F, an, 15, R_LENS, &r, NULL, &err) != MFT_OK) fail_msg("%s", err.message);
        double seE, seg;
        const double E = value_of(&r, MFT_FIT_REDUCED_MODULUS, &seE);
        const double g = value_of(&r, MFT_FIT_WORK_OF_ADHESION, &seg);
        if (seed <= 5) {
            assert_within_se(E, seE, E_PAPER, 3.0, "E* noisy");
            assert_within_se(g, seg, DG_PAPER, 3.0, "work of adhesion noisy");
            /* the rms residual estimates the noise */
            assert_true(r.rms_residual > 1e-6 && r.rms_residual < 3e-6);
        }
        z2[0] += (E - E_PAPER) * (E - E_PAPER) / (seE * seE);
        z2[1] += (g - DG_PAPER) * (g - DG_PAPER) / (seg * seg);
    }
    gsl_rng_free(rng);
    for (int j = 0; j < 2; ++j) {
        const double m = z2[j] / seeds;
        /* Student-t with 13 degrees of freedom: variance 13/11 ≈ 1.18 */
        if (!(m > 0.7 && m < 1.5)) fail_msg("parameter %d: mean z^2 = %.3f, not ~1", j, m);
    }
}

/* ---- Gent–Schultz ----------------------------------------------------------------------- */

/* n velocities over `decades` decades from 1e-9 m/s and G = Δγ0 (1 + c v^n). */
static void gs_data(size_t count, double decades, double *v, double *G) {
    for (size_t i = 0; i < count; ++i) {
        v[i] = 1e-9 * pow(10.0, decades * (double)i / (double)(count - 1));
        G[i] = mft_fit_gent_schultz_G_J_m2(DG_PAPER, C_PAPER, N_PAPER, v[i]);
    }
}

static void test_gs_model(void **state) {
    (void)state;
    support_assert_rel(mft_fit_gent_schultz_G_J_m2(0.037, 31.0, 0.25, 1e-4), 0.037 * (1.0 + 31.0 * 0.1),
               1e-15, "G at 1e-4 m/s");
    assert_true(isnan(mft_fit_gent_schultz_G_J_m2(0.037, 31.0, 0.25, 0.0)));
    assert_true(isnan(mft_fit_gent_schultz_G_J_m2(0.037, -1.0, 0.25, 1e-4)));
}

static void test_gs_exact(void **state) {
    (void)state;
    const double decades[] = {4.0, 5.0};
    for (size_t k = 0; k < 2; ++k) {
        double v[16], G[16], res[16];
        gs_data(16, decades[k], v, G);
        for (int fit_dg = 0; fit_dg <= 1; ++fit_dg) {
            mft_fit_result r;
            mft_error err;
            const mft_status st =
                mft_fit_gent_schultz(v, G, 16, fit_dg ? 0.0 : DG_PAPER, &r, res, &err);
            if (st != MFT_OK) fail_msg("%s", err.message);
            assert_int_equal(r.count, fit_dg ? 3 : 2);
            support_assert_rel(value_of(&r, MFT_FIT_GENT_SCHULTZ_C, NULL), C_PAPER, 1e-8, "c exact");
            support_assert_rel(value_of(&r, MFT_FIT_GENT_SCHULTZ_N, NULL), N_PAPER, 1e-8, "n exact");
            if (fit_dg)
                support_assert_rel(value_of(&r, MFT_FIT_WORK_OF_ADHESION, NULL), DG_PAPER, 1e-8,
                           "work of adhesion exact");
            else
                assert_int_equal(mft_fit_result_get(&r, MFT_FIT_WORK_OF_ADHESION, NULL, NULL),
                                 MFT_ERR_INVALID);
            for (size_t i = 0; i < 16; ++i) assert_true(fabs(res[i]) < 1e-11);
        }
    }
}

/* 2 % log-normal noise on G over five decades; Δγ0 given and fitted. */
static void test_gs_noisy(void **state) {
    (void)state;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    double v[20], G[20], Gn[20];
    gs_data(20, 5.0, v, G);
    for (int fit_dg = 0; fit_dg <= 1; ++fit_dg) {
        double z2[3] = {0.0, 0.0, 0.0};
        const int seeds = 200;
        for (int seed = 1; seed <= seeds; ++seed) {
            gsl_rng_set(rng, (unsigned long)seed);
            for (size_t i = 0; i < 20; ++i) Gn[i] = G[i] * exp(gsl_ran_gaussian(rng, 0.02));
            mft_fit_result r;
            mft_error err;
            if (mft_fit_gent_schultz(v, Gn, 20, fit_dg ? 0.0 : DG_PAPER, &r, NULL, &err) !=
                MFT_OK)
                fail_msg("seed %d: %s", seed, err.message);
            const double want[3] = {C_PAPER, N_PAPER, DG_PAPER};
            for (size_t j = 0; j < r.count; ++j) {
                if (seed <= 5)
                    assert_within_se(r.value[j], r.std_error[j], want[j], 3.0,
                                     mft_fit_parameter_name(r.parameter[j]));
                z2[j] += pow((r.value[j] - want[j]) / r.std_error[j], 2.0);
            }
        }
        for (size_t j = 0; j < (fit_dg ? 3u : 2u); ++j) {
            const double m = z2[j] / seeds;
            /* with σ estimated from 17-18 degrees of freedom the z-score is Student-t
             * distributed, variance dof/(dof − 2) ≈ 1.13; measured 1.07-1.14 */
            if (!(m > 0.7 && m < 1.5))
                fail_msg("fit_dg %d parameter %zu: mean z^2 = %.3f, not ~1", fit_dg, j, m);
        }
    }
    gsl_rng_free(rng);
}

/* ---- rate ------------------------------------------------------------------------------- */

static mft_fit_rate_setup paper_setup(double c, double n) {
    const mft_fit_rate_setup s = {{E_PAPER, DG_PAPER, c, n}, R_LENS, 0.025, 0.8, 0.0};
    return s;
}

/* V from 0.02 to 200 µm/s, 9 points. */
static void rate_velocities(double *V) {
    for (size_t i = 0; i < 9; ++i) V[i] = 2e-8 * pow(10.0, 4.0 * (double)i / 8.0);
}

/* The rate model is the contact module's smooth-lens cycle (an independent path through
 * src/contact.c): the same pull-off to 1e-12. */
static void test_rate_model_matches_contact(void **state) {
    (void)state;
    const mft_material m = {E_PAPER, DG_PAPER, C_PAPER, N_PAPER};
    mft_error err;
    const mft_surface_spec spec = {MFT_SURFACE_SMOOTH, 0, 0, 0, 0, 0, 0, NULL};
    mft_surface *s = mft_surface_generate(&spec, R_LENS, 1, &err);
    assert_non_null(s);
    mft_contact *c = mft_contact_create(s, &m, R_LENS, 100, &err);
    assert_non_null(c);
    mft_loading_result lr;
    assert_int_equal(mft_contact_load(c, 0.025, &lr, &err), MFT_OK);
    const double V[3] = {2e-7, 2e-6, 2e-5};
    double P[3];
    const mft_fit_rate_setup setup = paper_setup(C_PAPER, N_PAPER);
    assert_int_equal(mft_fit_rate_pull_off_N(&setup, C_PAPER, N_PAPER, V, 3, P, &err), MFT_OK);
    for (size_t i = 0; i < 3; ++i) {
        mft_unloading_result ur;
        const double beta = mft_beta_from_velocity(&m, V[i], 0.8);
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 1e-12, &ur, &err),
                         MFT_OK);
        support_assert_rel(P[i], ur.pull_off_N, 1e-10, "rate model vs contact pull-off");
    }
    /* and the pull-off grows with the rate, above the elastic F0 */
    assert_true(P[0] > 1.5 * PI * R_LENS * DG_PAPER && P[1] > P[0] && P[2] > P[1]);
    mft_contact_free(c);
    mft_surface_free(s);
}

/* Exact pull-offs from c = 31, n = 0.25, fitted from c = 10, n = 0.4: recovered to 1e-8 (the
 * Muller integrations run at 1e-12; measured about 1e-11). */
static void test_rate_exact(void **state) {
    (void)state;
    double V[9], P[9], res[9];
    rate_velocities(V);
    mft_fit_rate_setup setup = paper_setup(C_PAPER, N_PAPER);
    mft_error err;
    assert_int_equal(mft_fit_rate_pull_off_N(&setup, C_PAPER, N_PAPER, V, 9, P, &err), MFT_OK);
    setup = paper_setup(10.0, 0.4);
    mft_fit_result r;
    if (mft_fit_rate(V, P, 9, &setup, &r, res, &err) != MFT_OK) fail_msg("%s", err.message);
    support_assert_rel(value_of(&r, MFT_FIT_GENT_SCHULTZ_C, NULL), C_PAPER, 1e-8, "c from pull-offs");
    support_assert_rel(value_of(&r, MFT_FIT_GENT_SCHULTZ_N, NULL), N_PAPER, 1e-8, "n from pull-offs");
    for (size_t i = 0; i < 9; ++i) assert_true(fabs(res[i]) < 1e-9);
    assert_true(r.iterations > 0 && r.evaluations > r.iterations);
}

/* 1 % noise on the pull-offs, two seeds: within 3 standard errors. */
static void test_rate_noisy(void **state) {
    (void)state;
    double V[9], P[9], Pn[9];
    rate_velocities(V);
    mft_fit_rate_setup setup = paper_setup(C_PAPER, N_PAPER);
    mft_error err;
    assert_int_equal(mft_fit_rate_pull_off_N(&setup, C_PAPER, N_PAPER, V, 9, P, &err), MFT_OK);
    setup = paper_setup(10.0, 0.4);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    for (unsigned long seed = 1; seed <= 2; ++seed) {
        gsl_rng_set(rng, seed);
        for (size_t i = 0; i < 9; ++i) Pn[i] = P[i] * (1.0 + gsl_ran_gaussian(rng, 0.01));
        mft_fit_result r;
        if (mft_fit_rate(V, Pn, 9, &setup, &r, NULL, &err) != MFT_OK) fail_msg("%s", err.message);
        double se_c, se_n;
        const double c = value_of(&r, MFT_FIT_GENT_SCHULTZ_C, &se_c);
        const double n = value_of(&r, MFT_FIT_GENT_SCHULTZ_N, &se_n);
        assert_within_se(c, se_c, C_PAPER, 3.0, "c noisy");
        assert_within_se(n, se_n, N_PAPER, 3.0, "n noisy");
        assert_true(r.rms_residual > 0.003 && r.rms_residual < 0.02);
        assert_true(r.correlation[0][1] > 0.5); /* c and n trade off along the pull-off curve */
    }
    gsl_rng_free(rng);
}

/* ---- refusals of the fits --------------------------------------------------------------- */

static void test_fit_refusals(void **state) {
    (void)state;
    double F[12], a[12];
    jkr_data(R_LENS, E_PAPER, DG_PAPER, 12, F, a);
    mft_fit_result r;
    mft_error err;
    /* too few points: parameters + 1 */
    assert_int_equal(mft_fit_jkr(F, a, 2, R_LENS, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "2 data points, but fitting 2 parameters needs at least 3");
    /* non-positive, NaN */
    double bad[12];
    memcpy(bad, a, sizeof a);
    bad[4] = -1e-4;
    assert_int_equal(mft_fit_jkr(F, bad, 12, R_LENS, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "point 5: contact_radius_m = -0.0001 must be finite and > 0");
    bad[4] = NAN;
    assert_int_equal(mft_fit_jkr(F, bad, 12, R_LENS, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "point 5: contact_radius_m = nan");
    /* duplicate x */
    double Fd[12];
    memcpy(Fd, F, sizeof F);
    Fd[7] = Fd[2];
    assert_int_equal(mft_fit_jkr(Fd, a, 12, R_LENS, &r, NULL, &err), MFT_ERR_INVALID);
    support_check_contains(err.message, "points 3 and 8 have the same force_N");
    /* radii shrinking as the load grows: not JKR */
    double rev[12];
    for (size_t i = 0; i < 12; ++i) rev[i] = a[11 - i];
    assert_int_equal(mft_fit_jkr(F, rev, 12, R_LENS, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "does not grow with the load");
    assert_int_equal(mft_fit_jkr(F, a, 12, 0.0, &r, NULL, &err), MFT_ERR_RANGE);

    /* Gent–Schultz: n out of range (data with n = 1.5; with G decreasing, n < 0) */
    double v[12], G[12];
    for (size_t i = 0; i < 12; ++i) {
        v[i] = 1e-8 * pow(10.0, 4.0 * (double)i / 11.0);
        G[i] = DG_PAPER * (1.0 + 1e5 * pow(v[i], 1.5));
    }
    for (int fit_dg = 0; fit_dg <= 1; ++fit_dg) {
        assert_int_equal(mft_fit_gent_schultz(v, G, 12, fit_dg ? 0.0 : DG_PAPER, &r, NULL, &err),
                         MFT_ERR_RANGE);
        support_check_contains(err.message, "the fitted n = 1.5 is outside [0.01, 1]");
    }
    for (size_t i = 0; i < 12; ++i) G[i] = DG_PAPER * (1.0 + 31.0 * pow(v[11 - i], 0.25));
    assert_int_equal(mft_fit_gent_schultz(v, G, 12, DG_PAPER, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "n < 0: the dissipation decreases with the velocity");
    /* G constant: no rate dependence, with Δγ0 given or fitted */
    for (size_t i = 0; i < 12; ++i) G[i] = 0.05;
    for (int fit_dg = 0; fit_dg <= 1; ++fit_dg) {
        const mft_status st =
            mft_fit_gent_schultz(v, G, 12, fit_dg ? 0.0 : DG_PAPER, &r, NULL, &err);
        assert_int_not_equal(st, MFT_OK);
        support_check_contains(err.message, "no rate dependence");
    }
    /* every G at or below the given Δγ0 */
    for (size_t i = 0; i < 12; ++i) G[i] = 0.03;
    assert_int_equal(mft_fit_gent_schultz(v, G, 12, DG_PAPER, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "0 points with G above the work of adhesion");
    /* Δγ0 fitted needs 4 points */
    assert_int_equal(mft_fit_gent_schultz(v, G, 3, 0.0, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "needs at least 4");
}

/* Pull-offs decreasing with the rate: no c, n fit them; the fit does not converge and says so. */
static void test_rate_refusals(void **state) {
    (void)state;
    double V[9], P[9], Pd[9];
    rate_velocities(V);
    mft_fit_rate_setup setup = paper_setup(C_PAPER, N_PAPER);
    mft_error err;
    assert_int_equal(mft_fit_rate_pull_off_N(&setup, C_PAPER, N_PAPER, V, 9, P, &err), MFT_OK);
    for (size_t i = 0; i < 9; ++i) Pd[i] = P[8 - i];
    mft_fit_result r;
    assert_int_equal(mft_fit_rate(V, Pd, 9, &setup, &r, NULL, &err), MFT_ERR_NOCONV);
    support_check_contains(err.message, "fit rate: did not converge after");
    support_check_contains(err.message, "the measured ones must too");
    /* every pull-off below the elastic F0 */
    for (size_t i = 0; i < 9; ++i) Pd[i] = 0.005;
    assert_int_equal(mft_fit_rate(V, Pd, 9, &setup, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "every pull-off is below the elastic JKR pull-off");
    /* a start outside the Muller solver's range */
    setup = paper_setup(0.1, 0.5);
    assert_int_equal(mft_fit_rate(V, P, 9, &setup, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "the starting point (c = 0.1, n = 0.5) is outside the model's "
                                "domain: Muller's K =");
    setup = paper_setup(31.0, 1.5);
    assert_int_equal(mft_fit_rate(V, P, 9, &setup, &r, NULL, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "needs c > 0 and n in (0, 1]");
    /* a duplicate velocity */
    double Vd[9];
    memcpy(Vd, V, sizeof V);
    Vd[8] = Vd[0];
    setup = paper_setup(10.0, 0.4);
    assert_int_equal(mft_fit_rate(Vd, P, 9, &setup, &r, NULL, &err), MFT_ERR_INVALID);
    support_check_contains(err.message, "points 1 and 9 have the same velocity_m_s");
}

/* ---- the data reader -------------------------------------------------------------------- */

static const char *write_temp(const char *name, const char *text) {
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", tmp_dir, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fwrite(text, 1, strlen(text), f);
    fclose(f);
    return path;
}

static void test_read_ok(void **state) {
    (void)state;
    /* BOM, CRLF, spaces around names and fields, a blank line, exponents */
    const char *path = write_temp("ok.csv", "\xEF\xBB\xBF force_N , contact_radius_m \r\n"
                                            "-0.005, 1.2e-3\r\n"
                                            "\r\n"
                                            " 1E-2 ,\t0.0016 \r\n"
                                            "+0.02,.0018\r\n");
    mft_error err;
    mft_fit_data *d = mft_fit_data_read_csv(path, "force_N", "contact_radius_m",
                                            MFT_FIT_Y_POSITIVE, 3, &err);
    if (d == NULL) fail_msg("%s", err.message);
    assert_int_equal(mft_fit_data_count(d), 3);
    assert_true(mft_fit_data_x(d)[0] == -0.005 && mft_fit_data_y(d)[0] == 1.2e-3);
    assert_true(mft_fit_data_x(d)[1] == 1e-2 && mft_fit_data_y(d)[1] == 0.0016);
    assert_true(mft_fit_data_x(d)[2] == 0.02 && mft_fit_data_y(d)[2] == 0.0018);
    assert_int_equal(mft_fit_data_line(d, 0), 2);
    assert_int_equal(mft_fit_data_line(d, 1), 4);
    assert_int_equal(mft_fit_data_line(d, 2), 5);
    mft_fit_data_free(d);
    mft_fit_data_free(NULL);

    /* no line-length limit: a field padded with 100000 spaces */
    const size_t pad = 100000;
    char *text = malloc(pad + 128);
    assert_non_null(text);
    int n = sprintf(text, "velocity_m_s,pull_off_N\n1e-6,");
    memset(text + n, ' ', pad);
    sprintf(text + (size_t)n + pad, "0.03\n2e-6,0.04\n3e-6,0.05\n");
    path = write_temp("long.csv", text);
    free(text);
    d = mft_fit_data_read_csv(path, "velocity_m_s", "pull_off_N",
                              MFT_FIT_X_POSITIVE | MFT_FIT_Y_POSITIVE, 3, &err);
    if (d == NULL) fail_msg("%s", err.message);
    assert_true(mft_fit_data_y(d)[0] == 0.03);
    mft_fit_data_free(d);
}

/* Numbers are read in the C locale whatever LC_NUMERIC the application set. */
static void test_read_locale(void **state) {
    (void)state;
    static const char *const candidates[] = {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8",
                                             "fr_FR.utf8"};
    const char *set = NULL;
    for (size_t i = 0; i < sizeof candidates / sizeof candidates[0] && set == NULL; i++)
        set = setlocale(LC_NUMERIC, candidates[i]);
    if (set == NULL) skip(); /* no locale with a decimal comma installed */
    const char *path = write_temp("loc.csv", "velocity_m_s,pull_off_N\n1.5e-6,0.03\n2e-6,0.04\n"
                                             "3e-6,0.05\n");
    mft_error err;
    mft_fit_data *d = mft_fit_data_read_csv(path, "velocity_m_s", "pull_off_N", 0, 3, &err);
    setlocale(LC_NUMERIC, "C");
    assert_non_null(d);
    assert_true(mft_fit_data_x(d)[0] == 1.5e-6);
    mft_fit_data_free(d);
}

typedef struct {
    const char *name, *text, *fragment;
    mft_status status;
    size_t len; /* bytes of text, 0 for strlen (a text with a NUL byte needs it) */
} bad_csv;

static const bad_csv bad_csvs[] = {
    {"wrong header", "force,contact_radius_m\n1,1\n", "bad.csv:1: header 'force,contact_radius_m'"
     " must name the two columns force_N,contact_radius_m", MFT_ERR_PARSE, 0},
    {"swapped header", "contact_radius_m,force_N\n1,1\n", "bad.csv:1: header", MFT_ERR_PARSE, 0},
    {"three-column header", "force_N,contact_radius_m,x\n", "bad.csv:1: header", MFT_ERR_PARSE, 0},
    {"empty file", "", "bad.csv: empty file (expected the header force_N,contact_radius_m)",
     MFT_ERR_PARSE, 0},
    {"too few points", "force_N,contact_radius_m\n0.01,1e-3\n0.02,1.1e-3\n",
     "bad.csv: 2 data points, but this fit needs at least 3", MFT_ERR_RANGE, 0},
    {"non-positive", "force_N,contact_radius_m\n0.01,1e-3\n0.02,0\n",
     "bad.csv:3: contact_radius_m = 0 must be > 0", MFT_ERR_PARSE, 0},
    {"negative", "force_N,contact_radius_m\n0.01,1e-3\n0.02,-1e-3\n",
     "bad.csv:3: contact_radius_m = -1e-3 must be > 0", MFT_ERR_PARSE, 0},
    {"NaN", "force_N,contact_radius_m\n0.01,1e-3\nNaN,1e-3\n",
     "bad.csv:3: force_N = 'NaN' is not a finite number", MFT_ERR_PARSE, 0},
    {"infinity", "force_N,contact_radius_m\n0.01,-inf\n",
     "bad.csv:2: contact_radius_m = '-inf' is not a finite number", MFT_ERR_PARSE, 0},
    {"not a number", "force_N,contact_radius_m\n0.01,1 mm\n",
     "bad.csv:2: contact_radius_m = '1 mm' is not a number", MFT_ERR_PARSE, 0},
    {"hex", "force_N,contact_radius_m\n0x10,1e-3\n", "bad.csv:2: force_N = '0x10' is not a number",
     MFT_ERR_PARSE, 0},
    {"overflow", "force_N,contact_radius_m\n1e999,1e-3\n",
     "bad.csv:2: force_N = '1e999' is out of range of a double (overflow)", MFT_ERR_PARSE, 0},
    {"underflow", "force_N,contact_radius_m\n1e-999,1e-3\n",
     "bad.csv:2: force_N = '1e-999' is too small for a double (underflow)", MFT_ERR_PARSE, 0},
    {"empty field", "force_N,contact_radius_m\n,1e-3\n", "bad.csv:2: force_N is empty",
     MFT_ERR_PARSE, 0},
    {"one field", "force_N,contact_radius_m\n0.01\n",
     "bad.csv:2: expected 2 fields (force_N,contact_radius_m), found 1", MFT_ERR_PARSE, 0},
    {"three fields", "force_N,contact_radius_m\n0.01,1e-3,7\n",
     "bad.csv:2: expected 2 fields (force_N,contact_radius_m), found 3", MFT_ERR_PARSE, 0},
    {"duplicate row",
     "force_N,contact_radius_m\n0.01,1e-3\n0.02,1.1e-3\n0.03,1.2e-3\n0.01,1.3e-3\n",
     "bad.csv:5: duplicate row: force_N = 0.01 is also at line 2", MFT_ERR_PARSE, 0},
    {"NUL byte", "force_N,contact_radius_m\n0.01,1e-3\n0.0\0002,1e-3\n",
     "bad.csv:3: line contains a NUL byte", MFT_ERR_PARSE, 46},
};

static void test_read_bad(void **state) {
    const bad_csv *c = *state;
    char path[512];
    snprintf(path, sizeof path, "%s/bad.csv", tmp_dir);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fwrite(c->text, 1, c->len ? c->len : strlen(c->text), f);
    fclose(f);
    mft_error err;
    mft_fit_data *d =
        mft_fit_data_read_csv(path, "force_N", "contact_radius_m", MFT_FIT_Y_POSITIVE, 3, &err);
    if (d != NULL) fail_msg("%s: accepted", c->name);
    assert_int_equal(err.status, c->status);
    support_check_contains(err.message, c->fragment);
    support_check_contains(err.message, tmp_dir); /* the file is named */
}

static void test_read_missing(void **state) {
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/none.csv", tmp_dir);
    mft_error err;
    assert_null(mft_fit_data_read_csv(path, "a", "b", 0, 3, &err));
    assert_int_equal(err.status, MFT_ERR_IO);
    support_check_contains(err.message, "none.csv: cannot open");
}

/* ---- results and the scenario writer ---------------------------------------------------- */

static void test_result_apply(void **state) {
    (void)state;
    mft_fit_result r = {0};
    r.count = 2;
    r.parameter[0] = MFT_FIT_GENT_SCHULTZ_C;
    r.parameter[1] = MFT_FIT_GENT_SCHULTZ_N;
    r.value[0] = 12.5;
    r.value[1] = 0.3;
    mft_material m = {1e6, 0.04, 31.0, 0.25};
    mft_fit_result_apply(&r, &m);
    assert_true(m.reduced_modulus_Pa == 1e6 && m.work_of_adhesion_J_m2 == 0.04);
    assert_true(m.gent_schultz_c == 12.5 && m.gent_schultz_n == 0.3);
}

static const char round_trip_text[] =
    "[material]\n"
    "reduced_modulus = 0.83 MPa\n"
    "work_of_adhesion = 0.037 J/m^2\n"
    "gent_schultz_c = 31.123456789012345\n"
    "gent_schultz_n = 0.25\n"
    "[indenter]\n"
    "radius = 70 mm\n"
    "[surface]\n"
    "kind = random\n"
    "side = 2 mm\n"
    "density = 2e7 1/m^2\n"
    "height_mean = 40 um\n"
    "height_sigma = 5 um\n"
    "radius_min = 100 um\n"
    "radius_max = 110 um\n"
    "seed = 18446744073709551615\n"
    "realizations = 5\n"
    "[protocol]\n"
    "max_load = 12 mN, 25 mN, 35 mN\n"
    "velocity = 0.2 um/s, 2 um/s, 20 um/s\n"
    "velocity_factor = 0.8\n"
    "beta = 0.1, 1e-3\n"
    "unloading = viscoelastic\n"
    "[output]\n"
    "probe_load = 10 mN\n"
    "curve_points = 321\n";

static void assert_same_scenario(const mft_scenario *a, const mft_scenario *b) {
    assert_memory_equal(&a->material, &b->material, sizeof a->material);
    assert_true(a->indenter_radius_m == b->indenter_radius_m);
    assert_memory_equal(&a->surface, &b->surface, sizeof a->surface);
    assert_memory_equal(&a->protocol, &b->protocol, sizeof a->protocol);
    assert_int_equal(a->output.has_probe_load, b->output.has_probe_load);
    assert_true(a->output.probe_load_N == b->output.probe_load_N);
    assert_int_equal(a->output.curve_points, b->output.curve_points);
}

/* Every key written and read back to the same doubles, for a rough scenario with every list and
 * a smooth one without probe, with a surface file, and under a fitted (long-digit) material. */
static void test_scenario_round_trip(void **state) {
    (void)state;
    const char *variants[][2] = {
        {"", ""},
        {"kind = random", "kind = file\nfile = /abs/path/surf.csv"},
        {"probe_load = 10 mN\n", ""},
    };
    for (size_t k = 0; k < 3; ++k) {
        char text[2048];
        const char *hit = strstr(round_trip_text, variants[k][0]);
        const size_t pre = (size_t)(hit - round_trip_text);
        snprintf(text, sizeof text, "%.*s%s%s", (int)pre, round_trip_text, variants[k][1],
                 hit + strlen(variants[k][0]));
        mft_scenario *a = malloc(sizeof *a), *b = malloc(sizeof *b);
        assert_non_null(a);
        assert_non_null(b);
        mft_error err;
        if (mft_scenario_parse(text, strlen(text), "rt.ini", NULL, NULL, 0, a, &err) != MFT_OK)
            fail_msg("variant %zu: %s", k, err.message);
        a->material.reduced_modulus_Pa = 834006.72444054313; /* a fitted value, 17 digits */
        a->material.work_of_adhesion_J_m2 = 0.1 + 0.2;       /* 0.30000000000000004 */
        char path[512];
        snprintf(path, sizeof path, "%s/rt%zu.ini", tmp_dir, k);
        if (mft_scenario_write_ini(a, path, &err) != MFT_OK) fail_msg("%s", err.message);
        if (mft_scenario_load(path, NULL, 0, b, &err) != MFT_OK)
            fail_msg("variant %zu reads back: %s", k, err.message);
        assert_same_scenario(a, b);
        assert_string_equal(b->source, path);
        free(a);
        free(b);
    }
}

/* What the INI syntax cannot carry is refused, and nothing is written. */
static void test_scenario_write_refusals(void **state) {
    (void)state;
    mft_scenario *s = malloc(sizeof *s);
    assert_non_null(s);
    mft_error err;
    assert_int_equal(mft_scenario_parse(round_trip_text, strlen(round_trip_text), "rt.ini", NULL,
                                        NULL, 0, s, &err),
                     MFT_OK);
    char path[512];
    snprintf(path, sizeof path, "%s/refused.ini", tmp_dir);
    /* 20 values of 17 digits: a line longer than the reader takes */
    s->protocol.max_load_count = 20;
    for (size_t i = 0; i < 20; ++i) s->protocol.max_load_N[i] = 0.01 + 1e-3 * (double)i / 3.0;
    assert_int_equal(mft_scenario_write_ini(s, path, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "[protocol] max_load would be a line of");
    assert_int_equal(access(path, F_OK), -1);
    s->protocol.max_load_count = 1;
    s->surface.kind = MFT_SURFACE_FILE;
    snprintf(s->surface.file, sizeof s->surface.file, "/a b ;c.csv");
    assert_int_equal(mft_scenario_write_ini(s, path, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "[surface] file '/a b ;c.csv' cannot be written");
    s->surface.file[0] = '\0';
    s->material.gent_schultz_n = 1.5;
    assert_int_equal(mft_scenario_write_ini(s, path, &err), MFT_ERR_RANGE);
    support_check_contains(err.message, "gent_schultz_n = 1.5 must be in (0, 1]");
    assert_int_equal(access(path, F_OK), -1);
    free(s);
}

int main(void) {
    static const struct CMUnitTest fixed[] = {
        cmocka_unit_test(test_names),
        cmocka_unit_test(test_jkr_model),
        cmocka_unit_test(test_jkr_exact),
        cmocka_unit_test(test_jkr_noisy),
        cmocka_unit_test(test_gs_model),
        cmocka_unit_test(test_gs_exact),
        cmocka_unit_test(test_gs_noisy),
        cmocka_unit_test(test_rate_model_matches_contact),
        cmocka_unit_test(test_rate_exact),
        cmocka_unit_test(test_rate_noisy),
        cmocka_unit_test(test_fit_refusals),
        cmocka_unit_test(test_rate_refusals),
        cmocka_unit_test(test_read_ok),
        cmocka_unit_test(test_read_locale),
        cmocka_unit_test(test_read_missing),
        cmocka_unit_test(test_result_apply),
        cmocka_unit_test(test_scenario_round_trip),
        cmocka_unit_test(test_scenario_write_refusals),
    };
    enum { FIXED_COUNT = sizeof fixed / sizeof fixed[0] };
    enum { BAD_COUNT = sizeof bad_csvs / sizeof bad_csvs[0] };
    /* one named test per malformed file, so a failure says which */
    struct CMUnitTest tests[FIXED_COUNT + BAD_COUNT];
    memcpy(tests, fixed, sizeof fixed);
    for (size_t i = 0; i < BAD_COUNT; ++i) {
        const struct CMUnitTest t = {bad_csvs[i].name, test_read_bad, NULL, NULL,
                                     (void *)(uintptr_t)&bad_csvs[i]};
        tests[FIXED_COUNT + i] = t;
    }
    return cmocka_run_group_tests(tests, temp_setup, temp_teardown);
}
