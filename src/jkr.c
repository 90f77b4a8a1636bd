/* src/jkr.c: JKR contact of a sphere on a half-space in Muller's dimensionless variables.
 *
 * MODEL.md section 2 (paper eqs. (1), (2), (5)-(7)). Scales: k = πΔγ0/(6E*R), a0 = 3Rk^(1/3),
 * δ0 = a0²/(3R), F0 = 1.5πRΔγ0. The stable-branch inversion δ̄ -> ā solves 3s⁴ − 2s − δ̄ = 0 for
 * s = ā^(1/2) >= s_c = 6^(-1/3); start_above gives the first iterate. */
#include <float.h>
#include <math.h>

#include "internal.h"
#include "mft/jkr.h"

mft_status mft_jkr_scales_compute(double radius_m, double reduced_modulus_Pa,
                                  double work_of_adhesion_J_m2, mft_jkr_scales *out) {
    if (out == NULL) return MFT_ERR_INVALID;
    if (!mft__is_positive(radius_m) || !mft__is_positive(reduced_modulus_Pa) ||
        !mft__is_positive(work_of_adhesion_J_m2))
        return MFT_ERR_RANGE;
    const double k = MFT__PI * work_of_adhesion_J_m2 / (6.0 * reduced_modulus_Pa * radius_m);
    out->a0_m = 3.0 * radius_m * cbrt(k);
    out->delta0_m = out->a0_m * out->a0_m / (3.0 * radius_m);
    out->F0_N = 1.5 * MFT__PI * radius_m * work_of_adhesion_J_m2;
    return MFT_OK;
}

double mft_jkr_load_bar(double a_bar, double delta_bar) {
    return 2.0 * a_bar * (delta_bar - a_bar * a_bar);
}

double mft_jkr_release_rate_bar(double a_bar, double delta_bar) {
    const double t = 1.0 - delta_bar / (3.0 * a_bar * a_bar);
    return 2.25 * a_bar * a_bar * a_bar * t * t;
}

double mft_jkr_equilibrium_delta_bar(double a_bar) { return 3.0 * a_bar * a_bar - 2.0 * sqrt(a_bar); }

double mft_jkr_equilibrium_load_bar(double a_bar) {
    return 4.0 * a_bar * a_bar * a_bar - 4.0 * a_bar * sqrt(a_bar);
}

/* s_c = ā_c^(1/2) = 6^(-1/3): where d(3s⁴ − 2s)/ds = 12s³ − 2 vanishes; δ̄_c = 3s_c⁴ − 2s_c. */
#define FIXED_GRIP_S 0.5503212081491045

/* Newton on f(s) = 3s⁴ − 2s − δ̄ from s above the root: f is increasing and convex on
 * [s_c, ∞), so the iterates decrease monotonically onto the root without overshoot. Returns
 * the root s (ā = s²). */
static double newton_from_above(double s, double delta_bar, double s_c) {
    for (int it = 0; it < 200; ++it) {
        const double s2 = s * s;
        const double f = 3.0 * s2 * s2 - 2.0 * s - delta_bar;
        const double df = 12.0 * s2 * s - 2.0;
        if (!(f > 0.0) || !(df > 0.0)) break; /* reached the root to rounding */
        const double step = f / df;
        const double next = s - step;
        if (!(next < s) || next < s_c) {
            s = fmax(next, s_c);
            break;
        }
        s = next;
        /* Newton's next error is at most (f''/2f')·step² = (18s²/f')·step² (f'' grows with s
         * and the iterates decrease): once that is below rounding, stop without the extra
         * iteration that would only confirm it */
        if (18.0 * s2 * step * step <= 0.25 * DBL_EPSILON * s * df) break;
    }
    return s;
}

/* A starting point above the root of 3s⁴ − 2s = δ̄. For δ̄ >= 1 the asymptotic root
 * s0 + 1/(6s0²), s0 = (δ̄/3)^(1/4), is above it: with 3s0⁴ = δ̄, f(s0 + ε) = ε + 12s0ε³ + 3ε⁴ > 0
 * for ε = 1/(6s0²), and it is within 3 % of the root (a few Newton steps). Below, s = 1 is
 * above the root since f(1) = 1 − δ̄ > 0. */
static double start_above(double delta_bar) {
    if (delta_bar < 1.0) return 1.0;
    const double s0 = sqrt(sqrt(delta_bar / 3.0));
    return s0 + 1.0 / (6.0 * s0 * s0);
}

static double s_from_delta_bar(double delta_bar) {
    if (!isfinite(delta_bar) || delta_bar < MFT_JKR_D_FIXED_GRIP) return NAN;
    return newton_from_above(start_above(delta_bar), delta_bar, FIXED_GRIP_S);
}

double mft_jkr_a_bar_from_delta_bar(double delta_bar) {
    const double s = s_from_delta_bar(delta_bar);
    return s * s;
}

/* Below this f' = 12s³ − 2 the table's start is not refined by Newton (see below). */
#define TABLE_NEWTON_SLOPE 1e-8

void mft__jkr_table_init(mft__jkr_table *table) {
    const double h = MFT__JKR_TABLE_T_MAX / MFT__JKR_TABLE_STEPS;
    /* at the fold δ̄ − δ̄_c = f''(s_c)(s − s_c)²/2, f'' = 36 s²: ds/dt = (2/f''(s_c))^(1/2) */
    table->s[0] = FIXED_GRIP_S;
    table->ds_dt[0] = sqrt(2.0 / (36.0 * FIXED_GRIP_S * FIXED_GRIP_S));
    for (int k = 1; k <= MFT__JKR_TABLE_STEPS; ++k) {
        const double t = h * k, s = s_from_delta_bar(MFT_JKR_D_FIXED_GRIP + t * t);
        table->s[k] = s;
        table->ds_dt[k] = 2.0 * t / (12.0 * s * s * s - 2.0); /* dδ̄/dt = 2t, dδ̄/ds = f'(s) */
    }
}

double mft__jkr_s_from_table(const mft__jkr_table *table, double delta_bar) {
    const double h = MFT__JKR_TABLE_T_MAX / MFT__JKR_TABLE_STEPS;
    const double u = delta_bar - MFT_JKR_D_FIXED_GRIP;
    if (!(u >= 0.0)) return s_from_delta_bar(delta_bar); /* NaN below δ̄_c */
    const double x = sqrt(u) / h;
    if (!(x < MFT__JKR_TABLE_STEPS)) return s_from_delta_bar(delta_bar);
    if (x == 0.0) return table->s[0];
    const int k = (int)x;
    const double r = x - k, r2 = r * r, r3 = r2 * r;
    double s = (2.0 * r3 - 3.0 * r2 + 1.0) * table->s[k] +
               (r3 - 2.0 * r2 + r) * h * table->ds_dt[k] + (3.0 * r2 - 2.0 * r3) * table->s[k + 1] +
               (r3 - r2) * h * table->ds_dt[k + 1];
    /* the start is within ~6e-12 (measured over the table's range), so one Newton step
     * (error ~ (f''/2f')·e²) is at rounding; within ~1e-9 of the fold f' is itself rounding
     * (the double root) and the table's value is kept */
    const double s2 = s * s, df = 12.0 * s2 * s - 2.0;
    if (df > TABLE_NEWTON_SLOPE) s -= (3.0 * s2 * s2 - 2.0 * s - delta_bar) / df;
    return s > FIXED_GRIP_S ? s : FIXED_GRIP_S;
}

double mft_jkr_a_bar_from_load_bar(double load_bar) {
    if (!isfinite(load_bar) || load_bar < -1.0) return NAN;
    const double half = 0.5 * (1.0 + sqrt(1.0 + load_bar));
    return cbrt(half * half);
}

double mft_jkr_work_potential_bar(double a_bar) {
    const double a2 = a_bar * a_bar;
    return 4.8 * a2 * a2 * a_bar - 8.0 * a2 * a_bar * sqrt(a_bar) + 2.0 * a2;
}

double mft_jkr_eah_bar(void) {
    const double a_c = cbrt(1.0 / 36.0);        /* fixed-grip instability */
    const double a_in = cbrt(4.0 / 9.0);        /* jump-in, (2/3)^(2/3) */
    return mft_jkr_work_potential_bar(a_c) - mft_jkr_work_potential_bar(a_in);
}

double mft_jkr_load_N(const mft_jkr_scales *s, double a_m, double delta_m) {
    return s->F0_N * mft_jkr_load_bar(a_m / s->a0_m, delta_m / s->delta0_m);
}

double mft_jkr_release_rate_J_m2(const mft_jkr_scales *s, double work_of_adhesion_J_m2,
                                 double a_m, double delta_m) {
    return work_of_adhesion_J_m2 * mft_jkr_release_rate_bar(a_m / s->a0_m, delta_m / s->delta0_m);
}

double mft_jkr_eah_J(const mft_jkr_scales *s) { return mft_jkr_eah_bar() * s->F0_N * s->delta0_m; }
