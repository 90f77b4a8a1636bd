/* tests/test_extremes.c: physically valid but extreme inputs give finite results, and the
 * pull-off grows monotonically with the rate β. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "mft/contact.h"
#include "mft/jkr.h"
#include "mft/surface.h"

static const mft_material PAPER = {0.83e6, 0.037, 31.0, 0.25};

static mft_surface *rough(double side_m, double sigma_m, double lens_m, unsigned long seed) {
    const mft_surface_spec spec = {MFT_SURFACE_RANDOM, side_m, 2e7, 40e-6, sigma_m, 100e-6,
                                   110e-6, NULL};
    mft_error err = {0};
    mft_surface *s = mft_surface_generate(&spec, lens_m, seed, &err);
    if (s == NULL) fail_msg("%s", err.message);
    return s;
}

/* One cycle with both unloadings; every result finite and of the right sign. */
static void cycle_is_finite(const mft_surface *s, const mft_material *m, double lens_m,
                            double F_max, double beta, const char *what) {
    mft_error err = {0};
    mft_contact *c = mft_contact_create(s, m, lens_m, 200, &err);
    if (c == NULL) fail_msg("%s: %s", what, err.message);
    mft_loading_result L;
    if (mft_contact_load(c, F_max, &L, &err) != MFT_OK) fail_msg("%s: %s", what, err.message);
    assert_true(isfinite(L.delta_max_m) && L.contacts_at_max >= 1);
    assert_true(fabs(L.load_at_max_N - F_max) <= 1e-9 * F_max);
    for (int k = 0; k < 2; ++k) {
        const unsigned mode = k ? MFT_UNLOADING_VISCOELASTIC : MFT_UNLOADING_ELASTIC;
        mft_unloading_result U;
        if (mft_contact_unload(c, mode, beta, 0.0, &U, &err) != MFT_OK)
            fail_msg("%s: %s", what, err.message);
        if (!(isfinite(U.pull_off_N) && U.pull_off_N > 0.0 && isfinite(U.hysteresis_J) &&
              U.hysteresis_J > 0.0 && isfinite(U.delta_at_release_m)))
            fail_msg("%s (%s): pull-off %g, hysteresis %g", what, k ? "visco" : "elastic",
                     U.pull_off_N, U.hysteresis_J);
        const mft_curve uc = mft_contact_unloading_curve(c);
        for (size_t j = 0; j < uc.count; ++j) assert_true(isfinite(uc.force_N[j]));
    }
    mft_contact_free(c);
}

static void test_exponent_range(void **state) {
    (void)state;
    mft_surface *s = rough(3e-3, 5e-6, 0.07, 1);
    const double ns[] = {0.1, 0.25, 0.5, 0.8, 1.0};
    for (int k = 0; k < 5; ++k) {
        mft_material m = PAPER;
        m.gent_schultz_n = ns[k];
        char what[64];
        snprintf(what, sizeof what, "n = %g", ns[k]);
        cycle_is_finite(s, &m, 0.07, 5e-3, 0.0715, what);
    }
    mft_surface_free(s);
}

/* β from 1e-8 to 1e4 (K from ~1e7 to ~1e-5 on 105 um caps): finite, and the pull-off of the
 * total grows with β, on the smooth lens and on a rough surface. */
static void test_rate_range_and_monotone_pull_off(void **state) {
    (void)state;
    mft_error err = {0};
    mft_surface *surfaces[2] = {mft_surface_create_smooth(0.07, &err), rough(3e-3, 5e-6, 0.07, 2)};
    for (int k = 0; k < 2; ++k) {
        mft_contact *c = mft_contact_create(surfaces[k], &PAPER, 0.07, 200, &err);
        mft_loading_result L;
        assert_int_equal(mft_contact_load(c, 5e-3, &L, &err), MFT_OK);
        mft_unloading_result E;
        assert_int_equal(mft_contact_unload(c, MFT_UNLOADING_ELASTIC, NAN, 0.0, &E, &err), MFT_OK);
        double previous = E.pull_off_N * (1.0 - 1e-6); /* β → 0 is the elastic limit */
        for (double beta = 1e-8; beta <= 1.0001e4; beta *= 10.0) {
            mft_unloading_result U;
            if (mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err) != MFT_OK)
                fail_msg("beta = %g: %s", beta, err.message);
            assert_true(isfinite(U.pull_off_N) && isfinite(U.hysteresis_J));
            if (!(U.pull_off_N > previous))
                fail_msg("%s: pull-off %.12g at beta = %g not above %.12g", k ? "rough" : "smooth",
                         U.pull_off_N, beta, previous);
            previous = U.pull_off_N;
        }
        mft_contact_free(c);
        mft_surface_free(surfaces[k]);
    }
}

static void test_roughness_load_and_lens_ranges(void **state) {
    (void)state;
    const double sigmas[] = {0.0, 1e-6, 5e-6, 10e-6, 20e-6};
    for (int k = 0; k < 5; ++k) {
        mft_surface *s = rough(4e-3, sigmas[k], 0.07, 3);
        char what[64];
        snprintf(what, sizeof what, "sigma = %g m", sigmas[k]);
        cycle_is_finite(s, &PAPER, 0.07, 5e-3, 0.0715, what);
        mft_surface_free(s);
    }
    const double loads[] = {1e-6, 1e-4, 1e-2, 1.0, 10.0};
    mft_surface *s = rough(4e-3, 5e-6, 0.07, 4);
    for (int k = 0; k < 5; ++k) {
        char what[64];
        snprintf(what, sizeof what, "F_max = %g N", loads[k]);
        cycle_is_finite(s, &PAPER, 0.07, loads[k], 0.0715, what);
    }
    mft_surface_free(s);
    const double lenses[] = {1e-3, 1e-2, 0.07, 1.0};
    for (int k = 0; k < 4; ++k) {
        mft_surface *r = rough(4e-3, 5e-6, lenses[k], 5);
        char what[64];
        snprintf(what, sizeof what, "R_L = %g m", lenses[k]);
        cycle_is_finite(r, &PAPER, lenses[k], 2e-3, 0.0715, what);
        mft_surface_free(r);
        mft_error err = {0};
        mft_surface *smooth = mft_surface_create_smooth(lenses[k], &err);
        snprintf(what, sizeof what, "smooth R_L = %g m", lenses[k]);
        cycle_is_finite(smooth, &PAPER, lenses[k], 2e-3, 0.0715, what);
        mft_surface_free(smooth);
    }
}

static void test_one_and_many_asperities(void **state) {
    (void)state;
    mft_error err = {0};
    mft_surface *one = mft_surface_create(1);
    assert_int_equal(mft_surface_add(one, 2e-3, 1e-3, 40e-6, 105e-6, &err), MFT_OK);
    cycle_is_finite(one, &PAPER, 0.07, 1e-4, 0.0715, "one asperity");
    mft_surface_free(one);
    /* 10^5 caps: a 70.7 mm pattern at 2e7 per m^2 */
    mft_surface *many = rough(sqrt(1e5 / 2e7), 5e-6, 0.07, 6);
    assert_true(mft_surface_count(many) == 100000);
    cycle_is_finite(many, &PAPER, 0.07, 0.025, 0.0715, "1e5 asperities");
    mft_surface_free(many);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exponent_range),
        cmocka_unit_test(test_rate_range_and_monotone_pull_off),
        cmocka_unit_test(test_roughness_load_and_lens_ranges),
        cmocka_unit_test(test_one_and_many_asperities),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
