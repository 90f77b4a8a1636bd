/* src/muller.c: viscoelastic detachment path of one contact (Muller's ODE).
 *
 * MODEL.md section 3 (paper eq. (3)). With D = (3ā² − δ̄)² − 4ā = 9ā·g the ODE reads
 *   dā/dδ̄ = q = K (D / 9ā)^(1/n)          (phase D: independent variable δ̄, while q <= 1)
 *   dδ̄/dā = p = (1/K) (9ā / D)^(1/n)      (phase A: independent variable ā, down to ā = 0)
 * Phase A never meets the ā^(-1/n) divergence of q: p -> 0 smoothly as ā -> 0, so the
 * detachment (ā = 0) is reached exactly as the end point of the integration. q > 0 only while
 * the crack tip is tensile (3ā² > δ̄) and G > Δγ0 (D > 0); otherwise the contact line sticks.
 *
 * Both phases integrate t = −δ̄ or t = −ā forwards. Where the ODE is not stiff (K^n/n <=
 * STIFF_RATE, which covers the paper's rates) the stepper is GSL's explicit rk8pd; for K -> ∞
 * (β -> 0, the elastic limit) the ODE is stiff (ā relaxes onto the JKR branch at a rate ∝ K^n)
 * and an explicit method would stall, so there it is the implicit Bulirsch–Stoer stepper
 * (bsimp) with the analytic Jacobian.
 * The second component W carries ∫F̄ dδ̄ so the energy of the path is exact, not a quadrature of
 * samples. Nodes store value and first, second and third derivatives, so the dense output is a
 * septic Hermite interpolant (quintic where a node has no third derivative: on the slow
 * manifold of stiff paths, at detachment). The pull-off is where dF̄/dt changes sign from − to
 * +, refined by Brent's method on the length of a re-integrated sub-step. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <gsl/gsl_min.h>
#include <gsl/gsl_roots.h>

#include "internal.h"
#include "mft/jkr.h"
#include "mft/muller.h"

/* The switch from phase D to phase A happens at the first node with q >= 1; a step ending at
 * q > Q_OVERSHOOT is redone shorter so that the switch node is well inside both formulations. */
#define Q_SWITCH 1.0
#define Q_OVERSHOOT 4.0
/* Upper bound of accepted steps of one path: far above what any validated case needs
 * (a few hundred), so hitting it means the integration stalled. */
#define MAX_STEPS 200000
#define MAX_RETRIES 200
/* Steps are also shortened until the dense output's error estimate (quintic against cubic
 * Hermite at the midpoint) is below DENSE_FACTOR × tol; the quintic's own error is then far
 * smaller (measured in tests/test_muller.c against the integrated work). */
#ifndef DENSE_FACTOR
#define DENSE_FACTOR 1e3
#endif
/* Where the dense output is septic (third derivatives at both nodes), steps are shortened until
 * the septic and quintic interpolants differ by at most SEPTIC_FACTOR × tol at the midpoint:
 * measured over 15 paths (K 0.105-10.5, starts 0.9-4), 24 % fewer steps than the quintic's
 * criterion above, and a dense output 5 times more accurate in the load. */
#ifndef SEPTIC_FACTOR
#define SEPTIC_FACTOR 1e2
#endif
#define BRENT_MAX_ITER 200
/* Above this relaxation rate (|∂q/∂ā| in units of 1/δ̄) the implicit stepper is used. */
#define STIFF_RATE 200.0

enum phase { PHASE_D = 0, PHASE_A = 1 };

typedef mft__muller_law rate_params; /* n, 1/n, K, integer exponent, tolerance */

/* x^e for e = 1/n or 1/n − 1: repeated multiplication when 1/n is a small integer (the paper's
 * n = 0.25), else pow — the power is most of the cost of a right-hand side. Same value either
 * way to rounding; the choice depends only on n, so results do not depend on anything else. */
static double rate_power(const rate_params *p, double x, int minus_one) {
    if (p->int_exponent > 0) {
        const int e = p->int_exponent - minus_one;
        double r = 1.0;
        for (int k = 0; k < e; ++k) r *= x;
        return r;
    }
    return pow(x, minus_one ? p->inv_n - 1.0 : p->inv_n);
}

struct mft_muller_path {
    /* nodes, from the start to detachment */
    size_t count, capacity;
    double *a, *d;       /* ā, δ̄ */
    double *da, *d2a;    /* dā/dδ̄ and d²ā/dδ̄² (phase D nodes and the switch node) */
    double *dd, *d2d;    /* dδ̄/dā and d²δ̄/dā² (switch node and phase A nodes) */
    double *d3a, *d3d;   /* third derivatives (NaN where the direct formula does not hold) */
    size_t switch_index; /* first node of phase A; intervals before it are phase D */
    double stop_d;       /* a partial solve ends at the first node with δ̄ < stop_d */
    int stopped;         /* ... and did */
    mft_muller_summary summary;
    char error[MFT_ERROR_MESSAGE_MAX];

    /* GSL work objects, allocated once per path object */
    rate_params params;
    gsl_odeiv2_system sys[2];
    gsl_odeiv2_step *step; /* the one in use: */
    gsl_odeiv2_step *explicit_step, *implicit_step;
    int stiff;
    gsl_odeiv2_control *control;
    gsl_odeiv2_evolve *evolve;
    gsl_min_fminimizer *brent;
    gsl_root_fsolver *root;
};

/* ---- the ODE in both formulations ------------------------------------------------------ */

/* q = dā/dδ̄ and its partial derivatives (phase D formula). On the path g >= 0 always (g starts
 * at 0 and dg/dδ̄ < 0 while q = 0); below g = 0 the rate is continued as an odd function,
 * q = −K|g|^(1/n), which no exact solution visits but which keeps the right-hand side smooth
 * for the implicit stepper's trial points: with max(g, 0) the kink at g = 0 (for n = 1 a jump
 * of K in ∂q/∂ā) sits a distance O(1/K) from the stiff slow manifold and corrupts the step
 * error estimates. */
/* q = K g^(1/n), continued as an odd function below g = 0. */
static double rate_of_g(const rate_params *p, double g) {
    const double magnitude = p->K * rate_power(p, fabs(g), 0);
    return g >= 0.0 ? magnitude : -magnitude;
}

static double rate_q_value(const rate_params *p, double a, double d) {
    const double t = 3.0 * a * a - d;
    if (!(a > 0.0) || !(t > 0.0)) return 0.0; /* compressive crack tip: on no unloading path */
    return rate_of_g(p, (t * t - 4.0 * a) / (9.0 * a));
}

/* The same with the partial derivatives (the Jacobian, the dense output's second derivatives);
 * the right-hand side needs only the value. */
static void rate_q(const rate_params *p, double a, double d, double *q, double *q_a, double *q_d) {
    const double t = 3.0 * a * a - d;
    *q = rate_q_value(p, a, d);
    if (!(a > 0.0) || !(t > 0.0)) {
        *q_a = 0.0;
        *q_d = 0.0;
        return;
    }
    const double D = t * t - 4.0 * a;
    const double g = D / (9.0 * a), abs_g = fabs(g);
    const double dq_dg = p->K * p->inv_n * rate_power(p, abs_g, 1); /* finite for n <= 1 */
    const double g_a = (12.0 * a * t - 4.0) / (9.0 * a) - g / a;
    const double g_d = -2.0 * t / (9.0 * a);
    *q_a = dq_dg * g_a;
    *q_d = dq_dg * g_d;
}

/* p = dδ̄/dā (phase A formula) into *pv; returns 0 where D <= 0. */
static int rate_p_value(const rate_params *p, double a, double d, double *pv) {
    const double t = 3.0 * a * a - d;
    const double D = t * t - 4.0 * a;
    if (!(D > 0.0) || !(t > 0.0) || a < 0.0) return 0;
    *pv = rate_power(p, 9.0 * a / D, 0) / p->K;
    return 1;
}

/* The same with its partial derivatives. */
static int rate_p(const rate_params *p, double a, double d, double *pv, double *p_a, double *p_d) {
    if (!rate_p_value(p, a, d, pv)) return 0;
    const double t = 3.0 * a * a - d;
    const double D = t * t - 4.0 * a;
    const double D_a = 12.0 * a * t - 4.0;
    const double D_d = -2.0 * t;
    /* p/ā = (1/K)(9/D)^(1/n) ā^(1/n − 1): finite at ā = 0 */
    const double p_over_a = rate_power(p, 9.0 / D, 0) * rate_power(p, a, 1) / p->K;
    *p_a = p->inv_n * (p_over_a - *pv * D_a / D);
    *p_d = -p->inv_n * *pv * D_d / D;
    return 1;
}

/* Phase D: t = −δ̄, y = (ā, W). */
static int rhs_d(double t, const double y[], double f[], void *vp) {
    const rate_params *p = vp;
    if (!(y[0] > 0.0)) return GSL_FAILURE; /* stage left the domain: GSL retries shorter */
    f[0] = -rate_q_value(p, y[0], -t);
    f[1] = mft_jkr_load_bar(y[0], -t);
    return GSL_SUCCESS;
}

static int jac_d(double t, const double y[], double *J, double dfdt[], void *vp) {
    const rate_params *p = vp;
    const double a = y[0], d = -t;
    double q, q_a, q_d;
    if (!(a > 0.0)) return GSL_FAILURE;
    rate_q(p, a, d, &q, &q_a, &q_d);
    J[0] = -q_a;
    J[1] = 0.0;
    J[2] = 2.0 * d - 6.0 * a * a;
    J[3] = 0.0;
    dfdt[0] = q_d;
    dfdt[1] = -2.0 * a;
    return GSL_SUCCESS;
}

/* Phase A: t = −ā, y = (δ̄, W). The stepper may probe t a rounding error past t1 = 0, hence
 * ā = max(−t, 0). */
static int rhs_a(double t, const double y[], double f[], void *vp) {
    const rate_params *p = vp;
    const double a = fmax(-t, 0.0);
    double pv;
    if (!rate_p_value(p, a, y[0], &pv)) return GSL_FAILURE;
    f[0] = -pv;
    f[1] = mft_jkr_load_bar(a, y[0]) * pv;
    return GSL_SUCCESS;
}

static int jac_a(double t, const double y[], double *J, double dfdt[], void *vp) {
    const rate_params *p = vp;
    const double a = fmax(-t, 0.0), d = y[0];
    double pv, p_a, p_d;
    if (!rate_p(p, a, d, &pv, &p_a, &p_d)) return GSL_FAILURE;
    const double F = mft_jkr_load_bar(a, d);
    J[0] = -p_d;
    J[1] = 0.0;
    J[2] = 2.0 * a * pv + F * p_d;
    J[3] = 0.0;
    dfdt[0] = p_a;
    dfdt[1] = -((2.0 * d - 6.0 * a * a) * pv + F * p_a);
    return GSL_SUCCESS;
}

/* Sign of dF̄/dt along the unloading direction, in the phase's own scaling: negative while the
 * load grows more tensile, positive after the pull-off. In the stiff limit q carries the
 * integration error of ā amplified, so this only brackets the pull-off; the load itself is
 * then minimised. */
static double load_trend(const rate_params *p, enum phase ph, double a, double d) {
    if (ph == PHASE_D) {
        double q, q_a, q_d;
        rate_q(p, a, d, &q, &q_a, &q_d);
        return 2.0 * (3.0 * a * a - d) * q - 2.0 * a;
    }
    double pv, p_a, p_d;
    if (!rate_p(p, a, d, &pv, &p_a, &p_d)) return NAN;
    return 2.0 * (3.0 * a * a - d) - 2.0 * a * pv;
}

/* ---- object ---------------------------------------------------------------------------- */

mft_muller_path *mft_muller_path_create(void) {
    mft_muller_path *path = calloc(1, sizeof *path);
    if (path == NULL) return NULL;
    path->explicit_step = gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, 2);
    path->implicit_step = gsl_odeiv2_step_alloc(gsl_odeiv2_step_bsimp, 2);
    path->step = path->explicit_step;
    path->control = gsl_odeiv2_control_standard_new(MFT_MULLER_DEFAULT_TOLERANCE,
                                                    MFT_MULLER_DEFAULT_TOLERANCE, 1.0, 0.0);
    path->evolve = gsl_odeiv2_evolve_alloc(2);
    path->brent = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
    path->root = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    if (path->explicit_step == NULL || path->implicit_step == NULL || path->control == NULL || path->evolve == NULL ||
        path->brent == NULL || path->root == NULL) {
        mft_muller_path_free(path);
        return NULL;
    }
    path->sys[PHASE_D] = (gsl_odeiv2_system){rhs_d, jac_d, 2, &path->params};
    path->sys[PHASE_A] = (gsl_odeiv2_system){rhs_a, jac_a, 2, &path->params};
    return path;
}

void mft_muller_path_free(mft_muller_path *path) {
    if (path == NULL) return;
    free(path->a);
    free(path->d);
    free(path->da);
    free(path->d2a);
    free(path->dd);
    free(path->d2d);
    free(path->d3a);
    free(path->d3d);
    if (path->explicit_step) gsl_odeiv2_step_free(path->explicit_step);
    if (path->implicit_step) gsl_odeiv2_step_free(path->implicit_step);
    if (path->control) gsl_odeiv2_control_free(path->control);
    if (path->evolve) gsl_odeiv2_evolve_free(path->evolve);
    if (path->brent) gsl_min_fminimizer_free(path->brent);
    if (path->root) gsl_root_fsolver_free(path->root);
    free(path);
}

const mft_muller_summary *mft_muller_path_summary(const mft_muller_path *path) {
    return &path->summary;
}

const char *mft_muller_path_error(const mft_muller_path *path) { return path->error; }

size_t mft_muller_path_nodes(const mft_muller_path *path, const double **a_bar,
                             const double **delta_bar) {
    if (a_bar) *a_bar = path->a;
    if (delta_bar) *delta_bar = path->d;
    return path->count;
}

static mft_status path_fail(mft_muller_path *path, mft_status status, const char *fmt, ...)
    MFT__PRINTF(3, 4);
static mft_status path_fail(mft_muller_path *path, mft_status status, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(path->error, sizeof path->error, fmt, ap);
    va_end(ap);
    path->count = 0;
    memset(&path->summary, 0, sizeof path->summary);
    return status;
}

/* Grows the node arrays (amortised doubling; the buffers are kept across solves). */
static int reserve(mft_muller_path *path, size_t need) {
    if (need <= path->capacity) return 1;
    size_t cap = path->capacity ? path->capacity : 256;
    while (cap < need) cap *= 2;
    double **arrays[] = {&path->a,  &path->d,   &path->da,  &path->d2a,
                         &path->dd, &path->d2d, &path->d3a, &path->d3d};
    for (size_t i = 0; i < sizeof arrays / sizeof arrays[0]; ++i) {
        double *grown = realloc(*arrays[i], cap * sizeof(double));
        if (grown == NULL) return 0;
        *arrays[i] = grown;
    }
    path->capacity = cap;
    return 1;
}

/* Septic Hermite interpolant on [x0, x1] from values and three derivatives at both ends:
 * p(s) = Σ c_j s^j, s = (x − x0)/h, with c0..c3 from the start and c4..c7 solving the four
 * conditions at s = 1 (the residues R0..R3 of the start's cubic). */
static void hermite7_coefficients(double h, double y0, double d1, double d2, double d3,
                                  double y1, double e1, double e2, double e3, double c[8]) {
    c[0] = y0;
    c[1] = h * d1;
    c[2] = h * h * d2 / 2.0;
    c[3] = h * h * h * d3 / 6.0;
    const double R0 = y1 - (c[0] + c[1] + c[2] + c[3]);
    const double R1 = h * e1 - (c[1] + 2.0 * c[2] + 3.0 * c[3]);
    const double R2 = h * h * e2 - (2.0 * c[2] + 6.0 * c[3]);
    const double R3 = h * h * h * e3 - 6.0 * c[3];
    c[4] = 35.0 * R0 - 15.0 * R1 + 2.5 * R2 - R3 / 6.0;
    c[5] = -84.0 * R0 + 39.0 * R1 - 7.0 * R2 + R3 / 2.0;
    c[6] = 70.0 * R0 - 34.0 * R1 + 6.5 * R2 - R3 / 2.0;
    c[7] = -20.0 * R0 + 10.0 * R1 - 2.0 * R2 + R3 / 6.0;
}

/* The septic at s = (x − x0)/h from its coefficients, and its slope d/ds. */
/* Estrin's scheme: three dependent multiply-add levels instead of Horner's seven, so that the
 * evaluations at consecutive curve samples overlap (the dense output's cost per sample). */
static double septic_at(const double c[8], double s) {
    const double s2 = s * s, s4 = s2 * s2;
    const double p01 = c[0] + s * c[1], p23 = c[2] + s * c[3];
    const double p45 = c[4] + s * c[5], p67 = c[6] + s * c[7];
    return (p01 + s2 * p23) + s4 * (p45 + s2 * p67);
}

static double septic_slope_at(const double c[8], double s) {
    const double s2 = s * s, s4 = s2 * s2;
    const double p12 = c[1] + s * (2.0 * c[2]), p34 = 3.0 * c[3] + s * (4.0 * c[4]);
    const double p56 = 5.0 * c[5] + s * (6.0 * c[6]);
    return (p12 + s2 * p34) + s4 * (p56 + s2 * (7.0 * c[7]));
}

static double hermite7(double x0, double x1, double y0, double d1, double d2, double d3,
                       double y1, double e1, double e2, double e3, double x) {
    double c[8];
    const double h = x1 - x0;
    hermite7_coefficients(h, y0, d1, d2, d3, y1, e1, e2, e3, c);
    return septic_at(c, (x - x0) / h);
}

/* Quintic Hermite interpolant on [0, 1] at s from values, first and second derivatives. */
static double hermite5_unit(double y0, double dy0, double ddy0, double y1, double dy1,
                            double ddy1, double s) {
    const double s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
    const double h0 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5;
    const double h1 = s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5;
    const double h2 = 0.5 * (s2 - 3.0 * s3 + 3.0 * s4 - s5);
    const double h3 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5;
    const double h4 = -4.0 * s3 + 7.0 * s4 - 3.0 * s5;
    const double h5 = 0.5 * (s3 - 2.0 * s4 + s5);
    return y0 * h0 + dy0 * h1 + ddy0 * h2 + y1 * h3 + dy1 * h4 + ddy1 * h5;
}

/* The same on [x0, x1]. */
static double hermite5(double x0, double x1, double y0, double dy0, double ddy0, double y1,
                       double dy1, double ddy1, double x) {
    const double h = x1 - x0;
    return hermite5_unit(y0, h * dy0, h * h * ddy0, y1, h * dy1, h * h * ddy1, (x - x0) / h);
}

/* Its derivative d/dx. */
static double hermite5_slope(double x0, double x1, double y0, double dy0, double ddy0, double y1,
                             double dy1, double ddy1, double x) {
    const double h = x1 - x0, s = (x - x0) / h;
    const double s2 = s * s, s3 = s2 * s, s4 = s3 * s;
    const double d0 = -30.0 * s2 + 60.0 * s3 - 30.0 * s4;
    const double d1 = 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4;
    const double d2 = 0.5 * (2.0 * s - 9.0 * s2 + 12.0 * s3 - 5.0 * s4);
    const double d4 = -12.0 * s2 + 28.0 * s3 - 15.0 * s4;
    const double d5 = 0.5 * (3.0 * s2 - 8.0 * s3 + 5.0 * s4);
    return (y0 * d0 + h * dy0 * d1 + h * h * ddy0 * d2 - y1 * d0 + h * dy1 * d4 +
            h * h * ddy1 * d5) /
           h;
}

/* The dense output on an interval: septic where both nodes have a third derivative, else
 * quintic (stiff paths, the start of a path with n > 1/2, detachment). y = (value, three
 * derivatives) at x0 and x1. */
static double interpolate(double x0, double x1, const double y0[4], const double y1[4],
                          double x) {
    if (isfinite(y0[3]) && isfinite(y1[3]))
        return hermite7(x0, x1, y0[0], y0[1], y0[2], y0[3], y1[0], y1[1], y1[2], y1[3], x);
    return hermite5(x0, x1, y0[0], y0[1], y0[2], y1[0], y1[1], y1[2], x);
}


/* How well the interval ending at the last node is interpolated, relative to the scale of the
 * dependent variable: where the dense output is septic, the septic interpolant against the
 * quintic one at the midpoint (*order = 6: an estimate of the quintic's error, conservative
 * for the septic's); else the quintic against the cubic (*order = 4). */
static double interval_interpolation_error(const mft_muller_path *path, enum phase ph,
                                           int *order) {
    const size_t k = path->count - 1;
    double x0, x1, y0, y1, dy0, dy1, ddy0, ddy1, t0, t1;
    if (ph == PHASE_D) {
        x0 = path->d[k - 1], x1 = path->d[k], y0 = path->a[k - 1], y1 = path->a[k];
        dy0 = path->da[k - 1], dy1 = path->da[k], ddy0 = path->d2a[k - 1], ddy1 = path->d2a[k];
        t0 = path->d3a[k - 1], t1 = path->d3a[k];
    } else {
        x0 = path->a[k - 1], x1 = path->a[k], y0 = path->d[k - 1], y1 = path->d[k];
        dy0 = path->dd[k - 1], dy1 = path->dd[k], ddy0 = path->d2d[k - 1], ddy1 = path->d2d[k];
        t0 = path->d3d[k - 1], t1 = path->d3d[k];
    }
    const double h = x1 - x0, mid = 0.5 * (x0 + x1);
    const double quintic = hermite5(x0, x1, y0, dy0, ddy0, y1, dy1, ddy1, mid);
    if (isfinite(t0) && isfinite(t1)) {
        *order = 6;
        const double septic = hermite7(x0, x1, y0, dy0, ddy0, t0, y1, dy1, ddy1, t1, mid);
        return fabs(septic - quintic) / (1.0 + fabs(y1));
    }
    *order = 4;
    const double cubic = 0.5 * (y0 + y1) + 0.125 * h * (dy0 - dy1);
    return fabs(quintic - cubic) / (1.0 + fabs(y1));
}

/* Partial derivatives of g = (3ā² − δ̄)²/(9ā) − 4/9 up to second order, from t = 3ā² − δ̄,
 * ia = 1/ā and ia9 = 1/(9ā) (ā > 0): products instead of a division each (the dense output
 * computes a node's derivatives at every interval it enters: 26.6 million times in a 10^6-cap
 * cycle's viscoelastic unloading). */
typedef struct {
    double a, d, aa, ad, dd;
} g_partials;

static g_partials g_derivatives(double a, double t, double ia, double ia9) {
    const double t_ia9 = t * ia9;
    return (g_partials){(4.0 / 3.0) * t - t * t_ia9 * ia, -2.0 * t_ia9,
                        8.0 * a - (4.0 / 3.0) * t * ia + 2.0 * t * t_ia9 * ia * ia,
                        -4.0 / 3.0 + 2.0 * t_ia9 * ia, 2.0 * ia9};
}

/* First and second derivatives of the path at a node, for the dense output. Where the ODE is
 * stiff the rate computed from the state, q(ā, δ̄), carries the state's integration error
 * amplified by |∂q/∂ā|, so the slope and curvature are taken from the slow manifold instead:
 * along the path q = K g^(1/n) varies slowly, so g_a ā' + g_d = q'/(dq/dg) gives
 *   ā' = −g_d/g_a + ā''/q_a,   ā'' = −(g_aa ā'² + 2 g_ad ā' + g_dd)/g_a   (to O(1/q_a)),
 * well conditioned exactly where the direct formula is not. Phase A is the same with the roles
 * of ā and δ̄ exchanged. The switch is where both estimates have equal error, |∂q/∂ā|² tol ≈ 1.
 * The rate and its partials are rate_q's and rate_p's, with g and its partials computed once
 * (g_derivatives). */
static void node_derivatives(const rate_params *law, enum phase ph, double a, double d,
                             double *y1, double *y2, double *y3) {
    *y3 = NAN;
    const double m = law->inv_n;
    const double t = 3.0 * a * a - d;
    if (ph == PHASE_D) {
        if (!(a > 0.0) || !(t > 0.0)) { /* compressive crack tip: q = 0 (rate_q) */
            *y1 = 0.0;
            *y2 = 0.0;
            return;
        }
        const double ia = 1.0 / a, ia9 = ia * (1.0 / 9.0);
        const double g0 = (t * t - 4.0 * a) * ia9;
        const double q = rate_of_g(law, g0);
        const double G1 = law->K * m * rate_power(law, fabs(g0), 1); /* dq/dg, finite for n <= 1 */
        const g_partials g = g_derivatives(a, t, ia, ia9);
        const double q_a = G1 * g.a, q_d = G1 * g.d;
        if (q_a * q_a * law->tol * (1.0 + a) <= 1.0) {
            *y1 = q;
            *y2 = q_a * q + q_d; /* d²ā/dδ̄² along the path */
            /* d³ā/dδ̄³ = q_aa q² + 2 q_ad q + q_dd + q_a ā'', from q = K g^m:
             * q_xy = G2 g_x g_y + G1 g_xy, G1 = dq/dg, G2 = d²q/dg² */
            if (!(g0 >= 0.0)) return;
            const double G2 = g0 > 0.0 ? G1 * (m - 1.0) / g0
                              : m > 2.0 ? 0.0 : m == 2.0 ? 2.0 * law->K : NAN;
            const double q_aa = G2 * g.a * g.a + G1 * g.aa, q_ad = G2 * g.a * g.d + G1 * g.ad,
                         q_dd = G2 * g.d * g.d + G1 * g.dd;
            *y3 = q_aa * q * q + 2.0 * q_ad * q + q_dd + q_a * *y2;
            return;
        }
        const double s = -g.d / g.a;
        const double c = -(g.aa * s * s + 2.0 * g.ad * s + g.dd) / g.a;
        *y1 = s + c / q_a;
        *y2 = c;
        return;
    }
    double pv, p_a, p_d;
    if (!rate_p(law, a, d, &pv, &p_a, &p_d)) {
        *y1 = *y2 = NAN;
        return;
    }
    if (p_d * p_d * law->tol * (1.0 + fabs(d)) <= 1.0) {
        *y1 = pv;
        *y2 = p_a + p_d * pv; /* d²δ̄/dā² along the path */
        /* d³δ̄/dā³ = p_aa + 2 p_ad p + p_dd p² + p_d δ̄'', from p = g^(−m)/K:
         * P1 = dp/dg = −m p/g, P2 = d²p/dg² = m(m + 1) p/g²; none at ā = 0 */
        if (!(a > 0.0)) return;
        const double ia = 1.0 / a, ia9 = ia * (1.0 / 9.0);
        const double ig = 1.0 / ((t * t - 4.0 * a) * ia9);
        const double P1 = -m * pv * ig, P2 = m * (m + 1.0) * pv * ig * ig;
        const g_partials g = g_derivatives(a, t, ia, ia9);
        const double p_aa = P2 * g.a * g.a + P1 * g.aa, p_ad = P2 * g.a * g.d + P1 * g.ad,
                     p_dd = P2 * g.d * g.d + P1 * g.dd;
        *y3 = p_aa + 2.0 * p_ad * pv + p_dd * pv * pv + p_d * *y2;
        return;
    }
    const double ia = 1.0 / a;
    const g_partials g = g_derivatives(a, t, ia, ia * (1.0 / 9.0));
    const double s = -g.a / g.d;
    const double c = -(g.dd * s * s + 2.0 * g.ad * s + g.aa) / g.d;
    *y1 = s + c / p_d;
    *y2 = c;
}

/* The derivatives of node k for the intervals of phase ph: the switch node's phase A values
 * follow from its phase D ones (dδ̄/dā = 1/q, d²δ̄/dā² = −q'/q³, d³δ̄/dā³ = 3q'²/q⁵ − q''/q⁴).
 * The dense output of a stored path (mft__path_view) recomputes them from its (ā, δ̄) by this
 * same function: the same bits. */
static void node_phase_derivatives(const rate_params *law, enum phase ph, int switch_node,
                                   double a, double d, double *y1, double *y2, double *y3) {
    if (ph == PHASE_A && switch_node) {
        double q, q2, q3;
        node_derivatives(law, PHASE_D, a, d, &q, &q2, &q3);
        const double q4 = q * q * q * q;
        *y1 = 1.0 / q;
        *y2 = -q2 / (q * q * q);
        *y3 = 3.0 * q2 * q2 / (q4 * q) - q3 / q4;
        return;
    }
    node_derivatives(law, ph, a, d, y1, y2, y3);
}

/* Appends a node with the derivatives of its phase (both at the switch node). */
static int push_node(mft_muller_path *path, double a, double d, enum phase ph, int both) {
    if (!reserve(path, path->count + 1)) return 0;
    const size_t k = path->count++;
    path->a[k] = a;
    path->d[k] = d;
    path->da[k] = path->d2a[k] = path->d3a[k] = NAN;
    path->dd[k] = path->d2d[k] = path->d3d[k] = NAN;
    if (ph == PHASE_D || both)
        node_phase_derivatives(&path->params, PHASE_D, 0, a, d, &path->da[k], &path->d2a[k],
                               &path->d3a[k]);
    if (ph == PHASE_A || both)
        node_phase_derivatives(&path->params, PHASE_A, both, a, d, &path->dd[k], &path->d2d[k],
                               &path->d3d[k]);
    return 1;
}

/* ---- integration helpers --------------------------------------------------------------- */

static void reset_stepper(mft_muller_path *path) {
    gsl_odeiv2_step_reset(path->step);
    gsl_odeiv2_evolve_reset(path->evolve);
}

/* Integrates phase ph from (t0, y0) exactly to t1 >= t0 into y. */
static int integrate_to(mft_muller_path *path, enum phase ph, double t0, const double y0[2],
                        double t1, double y[2]) {
    double t = t0, h = t1 - t0;
    y[0] = y0[0];
    y[1] = y0[1];
    if (!(t1 > t0)) return t1 == t0;
    reset_stepper(path);
    for (int it = 0; t < t1 && it < MAX_STEPS; ++it) {
        if (gsl_odeiv2_evolve_apply(path->evolve, path->control, path->step, &path->sys[ph], &t,
                                    t1, &h, y) != GSL_SUCCESS)
            return 0;
    }
    return t >= t1;
}

static void phase_point(enum phase ph, double t, const double y[2], double *a, double *d) {
    if (ph == PHASE_D) {
        *a = y[0];
        *d = -t;
    } else {
        *a = -t;
        *d = y[0];
    }
}

/* Integrates one phase from (t, y): phase D until q >= Q_SWITCH, phase A exactly to t = 0.
 * A step is redone shorter when it fails, leaves the domain, overshoots the switch (q >
 * Q_OVERSHOOT) or is accurate at its nodes but not between them (dense output). */
static mft_status integrate_phase(mft_muller_path *path, enum phase ph, double t, double y[2],
                                  size_t *steps) {
    const double t_end = ph == PHASE_D ? 1e300 : 0.0; /* phase D: the controller limits steps */
    const double dense_tol = DENSE_FACTOR * path->params.tol;
    const double septic_tol = SEPTIC_FACTOR * path->params.tol;
    double h = ph == PHASE_D ? 1e-3 * (1.0 + fabs(t)) : 1e-2 * fabs(t);
    double h_dense = INFINITY; /* longest step the dense output allows, from the last one */
    int retries = 0;
    reset_stepper(path);
    while (ph == PHASE_D || t < 0.0) {
        if (++*steps > MAX_STEPS) return MFT_ERR_NOCONV;
        const double t_prev = t, y_prev[2] = {y[0], y[1]};
        if (h > h_dense) h = h_dense;
        const int st = gsl_odeiv2_evolve_apply(path->evolve, path->control, path->step,
                                               &path->sys[ph], &t, t_end, &h, y);
        double a, d;
        phase_point(ph, t, y, &a, &d);
        int ok = st == GSL_SUCCESS && isfinite(y[0]) && isfinite(y[1]) && a >= 0.0;
        int switching = 0;
        if (ok && ph == PHASE_D) {
            double q = NAN, q_a, q_d;
            if (a > 0.0) rate_q(&path->params, a, d, &q, &q_a, &q_d);
            ok = q <= Q_OVERSHOOT;
            switching = q >= Q_SWITCH;
        }
        double shrink = 0.5;
        if (ok) {
            if (!push_node(path, a, d, ph, switching)) return MFT_ERR_NOMEM;
            /* the estimate scales as the fourth power of the step (cubic Hermite's error) or
             * the sixth (quintic's); the roots by square and cube roots, cheaper than pow */
            int order;
            const double e = interval_interpolation_error(path, ph, &order);
            const double limit = order == 6 ? septic_tol : dense_tol;
            const double ratio = limit / e;
            const double factor =
                e > 0.0 ? 0.9 * (order == 6 ? cbrt(sqrt(ratio)) : sqrt(sqrt(ratio))) : 4.0;
            h_dense = (t - t_prev) * fmin(4.0, factor);
            if (e > limit) {
                path->count--;
                ok = 0;
                shrink = fmax(0.1, fmin(0.9, factor));
            }
        }
        if (!ok) {
            if (++retries > MAX_RETRIES) return MFT_ERR_NOCONV;
            h = (t > t_prev ? shrink * (t - t_prev) : 0.25 * fabs(h));
            t = t_prev;
            y[0] = y_prev[0];
            y[1] = y_prev[1];
            reset_stepper(path);
            continue;
        }
        retries = 0;
        if (switching) break;
        if (d < path->stop_d) {
            path->stopped = 1;
            break;
        }
    }
    return MFT_OK;
}

/* ---- pull-off ---------------------------------------------------------------------------- */

/* δ̄(ā) on a phase A interval k (nodes k, k+1) from the quintic Hermite interpolant. */
static double dense_delta_of_a(const mft_muller_path *path, size_t k, double a) {
    const double y0[4] = {path->d[k + 1], path->dd[k + 1], path->d2d[k + 1], path->d3d[k + 1]};
    const double y1[4] = {path->d[k], path->dd[k], path->d2d[k], path->d3d[k]};
    return interpolate(path->a[k + 1], path->a[k], y0, y1, a);
}

typedef struct {
    const mft_muller_path *path;
    size_t k; /* interval */
} interval_fn;

/* Trend of the load (phase D interval: as a function of δ̄; phase A: of ā). */
static double dense_trend(double x, void *vp) {
    const interval_fn *f = vp;
    if (f->k < f->path->switch_index) {
        const double a = mft_muller_path_a_bar(f->path, x);
        return load_trend(&f->path->params, PHASE_D, a, x);
    }
    return load_trend(&f->path->params, PHASE_A, x, dense_delta_of_a(f->path, f->k, x));
}

static double dense_load(double d, void *vp) {
    const interval_fn *f = vp;
    return mft_jkr_load_bar(mft_muller_path_a_bar(f->path, d), d);
}

/* The exact load at a point of interval k, re-integrated from the interval's start node;
 * x is δ̄ on a phase D interval and ā on a phase A one. */
static int exact_point(mft_muller_path *path, size_t k, double x, double *a, double *d) {
    double y0[2], y[2];
    if (k < path->switch_index) {
        y0[0] = path->a[k];
        y0[1] = 0.0;
        if (!integrate_to(path, PHASE_D, -path->d[k], y0, -x, y)) return 0;
        phase_point(PHASE_D, -x, y, a, d);
    } else {
        y0[0] = path->d[k];
        y0[1] = 0.0;
        if (!integrate_to(path, PHASE_A, -path->a[k], y0, -x, y)) return 0;
        phase_point(PHASE_A, -x, y, a, d);
    }
    return 1;
}

static void pull_off_candidate(mft_muller_path *path, double a, double d, int prefer) {
    mft_muller_summary *s = &path->summary;
    const double F = mft_jkr_load_bar(a, d);
    /* a root of the trend places the minimum better than any comparison of flat values: it
     * wins ties to rounding */
    const double slack = prefer ? 1e-13 * fabs(F) : 0.0;
    if (-F > s->pull_off_bar - slack) {
        s->pull_off_bar = fmax(-F, s->pull_off_bar);
        s->delta_bar_pull_off = d;
        s->a_bar_pull_off = a;
    }
}

/* The most tensile load of the solved path. Where the ODE is not stiff the minimum is the root
 * of the load's trend, bracketed by a sign change between nodes and solved on the dense output
 * (Brent); in the stiff limit the trend is noisy and the load itself is minimised around a
 * node lower than its neighbours. Either way the load is then re-integrated exactly at the
 * point found, so the value does not depend on the interpolant. */
static int locate_pull_off(mft_muller_path *path) {
    const size_t m = path->count;
    int roots = 0;
    for (size_t k = 0; k < m; ++k) pull_off_candidate(path, path->a[k], path->d[k], 0);
    for (size_t k = 0; !path->stiff && k + 1 < m; ++k) {
        interval_fn f = {path, k};
        const int phase_a = k >= path->switch_index;
        const double lo = phase_a ? path->a[k + 1] : path->d[k + 1];
        const double hi = phase_a ? path->a[k] : path->d[k];
        /* the unloading runs from hi to lo: the trend goes − to + along it */
        const double s_hi = dense_trend(hi, &f), s_lo = dense_trend(lo, &f);
        if (s_hi < 0.0 && s_lo >= 0.0) {
            gsl_function fn = {dense_trend, &f};
            if (gsl_root_fsolver_set(path->root, &fn, lo, hi) != GSL_SUCCESS) return 0;
            for (int it = 0; it < BRENT_MAX_ITER; ++it) {
                if (gsl_root_fsolver_iterate(path->root) != GSL_SUCCESS) return 0;
                if (gsl_root_test_interval(gsl_root_fsolver_x_lower(path->root),
                                           gsl_root_fsolver_x_upper(path->root), 1e-15,
                                           1e-15) == GSL_SUCCESS)
                    break;
            }
            double a, d;
            if (!exact_point(path, k, gsl_root_fsolver_root(path->root), &a, &d)) return 0;
            pull_off_candidate(path, a, d, 1);
            ++roots;
        }
    }
    for (size_t k = 1; roots == 0 && k + 1 < m; ++k) {
        interval_fn f = {path, k};
        /* node k lower than both neighbours: minimise over [d[k+1], d[k−1]] */
        const double F0 = mft_jkr_load_bar(path->a[k - 1], path->d[k - 1]);
        const double F1 = mft_jkr_load_bar(path->a[k], path->d[k]);
        const double F2 = mft_jkr_load_bar(path->a[k + 1], path->d[k + 1]);
        if (!(F1 < F0 && F1 < F2)) continue;
        gsl_function fn = {dense_load, &f};
        if (gsl_min_fminimizer_set_with_values(path->brent, &fn, path->d[k], F1, path->d[k + 1],
                                               F2, path->d[k - 1], F0) != GSL_SUCCESS)
            return 0;
        for (int it = 0; it < BRENT_MAX_ITER; ++it) {
            if (gsl_min_fminimizer_iterate(path->brent) != GSL_SUCCESS) return 0;
            if (gsl_min_test_interval(gsl_min_fminimizer_x_lower(path->brent),
                                      gsl_min_fminimizer_x_upper(path->brent), 1e-12, 1e-12) ==
                GSL_SUCCESS)
                break;
        }
        const double d_min = gsl_min_fminimizer_x_minimum(path->brent);
        /* re-integrate exactly in the interval that holds d_min */
        const size_t j = d_min >= path->d[k] ? k - 1 : k;
        const double x = j >= path->switch_index ? mft_muller_path_a_bar(path, d_min) : d_min;
        double a, d;
        if (!exact_point(path, j, x, &a, &d)) return 0;
        pull_off_candidate(path, a, d, 0);
    }
    return 1;
}

/* ---- solve ----------------------------------------------------------------------------- */

mft_status mft_muller_path_solve(mft_muller_path *path, double n, double K, double a_bar_start,
                                 double delta_bar_start, double tol) {
    const mft_status st =
        mft__muller_path_solve_until(path, n, K, a_bar_start, delta_bar_start, tol, -INFINITY);
    if (st != MFT_OK) return st;
    gsl_error_handler_t *old_handler = gsl_set_error_handler_off();
    path->summary.pull_off_bar = path->summary.delta_bar_pull_off = 0.0;
    path->summary.a_bar_pull_off = 0.0;
    const int located = locate_pull_off(path);
    gsl_set_error_handler(old_handler);
    if (!located) /* a failed solve: no nodes, the summary zeroed */
        return path_fail(path, MFT_ERR_NUMERIC,
                         "muller: the pull-off could not be located (n = %g, K = %g, start "
                         "a_bar = %g, delta_bar = %g)",
                         n, K, a_bar_start, delta_bar_start);
    return MFT_OK;
}

mft_status mft__muller_path_solve_until(mft_muller_path *path, double n, double K,
                                        double a_bar_start, double delta_bar_start, double tol,
                                        double delta_bar_stop) {
    if (path == NULL) return MFT_ERR_INVALID;
    path->error[0] = '\0';
    path->count = 0;
    path->switch_index = 0;
    path->stop_d = delta_bar_stop;
    path->stopped = 0;
    memset(&path->summary, 0, sizeof path->summary);
    if (tol == 0.0) tol = MFT_MULLER_DEFAULT_TOLERANCE;
    if (!(n > 0.0 && n <= 1.0))
        return path_fail(path, MFT_ERR_RANGE, "muller: exponent n = %g must be in (0, 1]", n);
    if (!mft__is_positive(K))
        return path_fail(path, MFT_ERR_RANGE, "muller: K = %g must be finite and > 0", K);
    if (!mft__is_positive(a_bar_start) || !isfinite(delta_bar_start))
        return path_fail(path, MFT_ERR_RANGE,
                         "muller: start (a_bar = %g, delta_bar = %g) must have a_bar > 0",
                         a_bar_start, delta_bar_start);
    if (!(tol >= 1e-14 && tol <= 1e-3))
        return path_fail(path, MFT_ERR_RANGE, "muller: tolerance %g must be in [1e-14, 1e-3]",
                         tol);

    gsl_error_handler_t *old_handler = gsl_set_error_handler_off();
    path->params = mft__muller_law_make(n, K, tol);
    /* Relaxation rate onto the JKR branch, |∂q/∂ā| ~ K^n/n on the slow manifold: beyond
     * STIFF_RATE an explicit stepper would be limited by stability, not accuracy. */
    path->stiff = mft__muller_is_stiff(n, K);
    path->step = path->stiff ? path->implicit_step : path->explicit_step;
    gsl_odeiv2_control_init(path->control, 1e-3 * tol, tol, 1.0, 0.0);
    mft_muller_summary *sum = &path->summary;
    sum->a_bar_start = a_bar_start;
    sum->delta_bar_start = delta_bar_start;
    mft_status st = MFT_OK;
    size_t steps = 0;
    double t = -delta_bar_start, y[2] = {a_bar_start, 0.0};
    if (!push_node(path, a_bar_start, delta_bar_start, PHASE_D, 0)) goto out_of_memory;

    /* Sticking: with G < Δγ0 (or a compressive crack tip) ā stays put until G = Δγ0. The load
     * is linear in δ̄ there, so the work is exact. */
    const double d_eq = mft_jkr_equilibrium_delta_bar(a_bar_start);
    if (delta_bar_start > d_eq) {
        const double a = a_bar_start, u0 = delta_bar_start - a * a, u1 = d_eq - a * a;
        y[1] = a * (u0 * u0 - u1 * u1);
        t = -d_eq;
        if (!push_node(path, a, d_eq, PHASE_D, 0)) goto out_of_memory;
    }
    if (path->d[path->count - 1] < delta_bar_stop) {
        path->switch_index = path->count - 1;
        goto stopped;
    }

    /* Phase D: t = −δ̄ until q >= Q_SWITCH; phase A: t = −ā from the switch node exactly to
     * t = 0 (detachment). */
    st = integrate_phase(path, PHASE_D, t, y, &steps);
    if (st != MFT_OK) goto failed;
    path->switch_index = path->count - 1;
    if (path->stopped) goto stopped;
    const size_t k = path->switch_index;
    double ya[2] = {path->d[k], y[1]};
    st = integrate_phase(path, PHASE_A, -path->a[k], ya, &steps);
    if (st != MFT_OK) goto failed;
    if (path->stopped && path->a[path->count - 1] != 0.0) goto stopped;
    path->stopped = 0; /* reached detachment: complete */
    path->a[path->count - 1] = 0.0; /* t = 0 exactly, written as such */
    sum->delta_bar_detach = ya[0];
    sum->work_bar = ya[1];
    sum->steps = steps;
    sum->pull_off_bar = sum->delta_bar_pull_off = sum->a_bar_pull_off = NAN; /* by the caller */
    gsl_set_error_handler(old_handler);
    return MFT_OK;

stopped: /* the nodes so far are those of the full solve; no summary beyond the start */
    path->stopped = 1;
    sum->delta_bar_detach = sum->work_bar = sum->pull_off_bar = NAN;
    sum->delta_bar_pull_off = NAN;
    sum->steps = steps;
    gsl_set_error_handler(old_handler);
    return MFT_OK;

out_of_memory:
    st = MFT_ERR_NOMEM;
failed:
    gsl_set_error_handler(old_handler);
    if (st == MFT_ERR_NOMEM)
        return path_fail(path, st, "muller: out of memory storing %zu path nodes", path->count);
    if (st == MFT_ERR_NOCONV)
        return path_fail(path, st,
                         "muller: integration stalled after %zu steps (n = %g, K = %g, start "
                         "a_bar = %g, delta_bar = %g)",
                         steps, n, K, a_bar_start, delta_bar_start);
    return path_fail(path, MFT_ERR_NUMERIC,
                     "muller: integration failed near a_bar = %g, delta_bar = %g (n = %g, K = %g, "
                     "start a_bar = %g, delta_bar = %g)",
                     path->a[path->count - 1], path->d[path->count - 1], n, K, a_bar_start,
                     delta_bar_start);
}

/* ---- dense output ---------------------------------------------------------------------- */

int mft__muller_is_stiff(double n, double K) { return pow(K, n) / n > STIFF_RATE; }

mft__muller_law mft__muller_law_make(double n, double K, double tol) {
    const double inv_n = 1.0 / n;
    const int int_exponent = inv_n == floor(inv_n) && inv_n <= 16.0 ? (int)inv_n : 0;
    return (mft__muller_law){n, inv_n, K, int_exponent,
                             tol == 0.0 ? MFT_MULLER_DEFAULT_TOLERANCE : tol};
}

void mft__muller_path_view(const mft_muller_path *path, mft__path_view *view) {
    *view = (mft__path_view){path->count, path->switch_index, path->a, path->d, path->params, 0};
}

double mft_muller_path_a_bar(const mft_muller_path *path, double delta_bar) {
    mft__path_view v;
    mft__muller_path_view(path, &v);
    return mft__path_view_a_bar(&v, delta_bar);
}

double mft__path_view_a_bar(const mft__path_view *path, double delta_bar) {
    mft__path_cursor cursor = {0};
    return mft__path_view_a_bar_at(path, delta_bar, &cursor);
}

/* The last k < n − 1 with x[k] >= v in a non-increasing x[0 .. n) with x[0] >= v > x[n − 1]
 * (bisection). */
static size_t last_at_least(const double *x, size_t n, double v) {
    size_t lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        const size_t mid = lo + (hi - lo) / 2;
        if (x[mid] >= v)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* Interval k with d[k] >= δ̄ > d[k+1] (δ̄ decreases along the nodes), from a hint: a caller
 * walking monotone samples finds it in a step or two instead of a bisection. */
static size_t find_interval(const mft__path_view *path, double delta_bar, size_t hint) {
    const size_t n = path->count;
    size_t k = hint < n - 1 ? hint : 0;
    for (int walk = 0; walk < 4; ++walk) {
        if (path->d[k] >= delta_bar && delta_bar > path->d[k + 1]) return k;
        if (path->d[k] < delta_bar) {
            if (k == 0) break;
            --k;
        } else {
            if (k + 2 >= n) break;
            ++k;
        }
    }
    return last_at_least(path->d, n, delta_bar);
}

/* The cursor onto interval k, with the derivatives at both its nodes for the interval's phase;
 * moving on to the next interval of the same phase reuses the shared node's. */
static void cursor_move(const mft__path_view *path, size_t k, mft__path_cursor *c) {
    if (c->valid && c->k == k) return;
    const size_t b = path->base, sw = path->switch_index;
    const enum phase ph = b + k + 1 <= sw ? PHASE_D : PHASE_A;
    if (c->valid && c->k + 1 == k && (b + c->k + 1 <= sw ? PHASE_D : PHASE_A) == ph) {
        c->y1[0] = c->y1[1];
        c->y2[0] = c->y2[1];
        c->y3[0] = c->y3[1];
    } else {
        node_phase_derivatives(&path->law, ph, b + k == sw, path->a[k], path->d[k], &c->y1[0],
                               &c->y2[0], &c->y3[0]);
    }
    node_phase_derivatives(&path->law, ph, b + k + 1 == sw, path->a[k + 1], path->d[k + 1],
                           &c->y1[1], &c->y2[1], &c->y3[1]);
    /* a septic interval's coefficients, once for every sample that falls in it (hermite7's
     * arithmetic), and the reciprocals that place a sample in the interval (phase D) or give
     * Newton's first guess (phase A): a multiplication a sample instead of a division */
    c->septic = isfinite(c->y3[0]) && isfinite(c->y3[1]);
    c->inv_h = ph == PHASE_D ? 1.0 / (path->d[k + 1] - path->d[k])
                             : 1.0 / (path->a[k] - path->a[k + 1]);
    c->inv_dy = ph == PHASE_D ? 0.0 : 1.0 / (path->d[k] - path->d[k + 1]);
    if (c->septic && ph == PHASE_D)
        hermite7_coefficients(path->d[k + 1] - path->d[k], path->a[k], c->y1[0], c->y2[0],
                              c->y3[0], path->a[k + 1], c->y1[1], c->y2[1], c->y3[1], c->c);
    else if (c->septic) {
        const double h = path->a[k] - path->a[k + 1], rise = path->d[k] - path->d[k + 1];
        hermite7_coefficients(h, path->d[k + 1], c->y1[1], c->y2[1], c->y3[1], path->d[k],
                              c->y1[0], c->y2[0], c->y3[0], c->c);
        /* the inverse s(t) of t(s) = (δ̄(s) − δ̄[k+1])/rise, from 0 to 1: its slope 1/t' and
         * curvature −t''/t'³ at both ends, for the quintic through them (Newton's guess) */
        const double m0 = rise / c->c[1], m1 = rise / (h * c->y1[0]);
        const double k0 = -2.0 * c->c[2] / rise * m0 * m0 * m0;
        const double k1 = -h * h * c->y2[0] / rise * m1 * m1 * m1;
        const int usable = m0 > 0.0 && m1 > 0.0 && isfinite(m0 + m1 + k0 + k1);
        c->guess[0] = usable ? m0 : 1.0; /* else the straight line */
        c->guess[1] = usable ? k0 : 0.0;
        c->guess[2] = usable ? m1 : 1.0;
        c->guess[3] = usable ? k1 : 0.0;
    }
    c->k = k;
    c->valid = 1;
}

double mft__path_view_a_bar_at(const mft__path_view *path, double delta_bar,
                               mft__path_cursor *cursor) {
    const size_t n = path->count;
    if (n == 0 || !isfinite(delta_bar)) return NAN;
    if (delta_bar >= path->d[0]) return path->a[0];
    if (delta_bar <= path->d[n - 1]) return 0.0;
    const size_t k = find_interval(path, delta_bar, cursor->k); /* (a fresh one's: its hint) */
    cursor_move(path, k, cursor);
    const double *y1 = cursor->y1, *y2 = cursor->y2;
    if (path->base + k + 1 <= path->switch_index) {
        if (cursor->septic) return septic_at(cursor->c, (delta_bar - path->d[k]) * cursor->inv_h);
        return hermite5(path->d[k], path->d[k + 1], path->a[k], y1[0], y2[0], path->a[k + 1],
                        y1[1], y2[1], delta_bar);
    }
    /* phase A interval: δ̄(ā) is the interpolant, increasing in ā on [a[k+1], a[k]]; invert it
     * by Newton, safeguarded by bisection on the bracket: a septic in s = (ā − a[k+1])/h itself
     * from the quintic Hermite interpolant of its inverse (cursor_move: two or three
     * evaluations where the straight line took four), a quintic in ā from the linear guess */
    const double x0 = path->a[k + 1], x1 = path->a[k];
    const double y0 = path->d[k + 1], y1v = path->d[k], h = x1 - x0;
    const double f_tol = 1e-15 * (1.0 + fabs(delta_bar));
    if (cursor->septic) {
        const double *g = cursor->guess, t = (delta_bar - y0) * cursor->inv_dy;
        double s_lo = 0.0, s_hi = 1.0, s = hermite5_unit(0.0, g[0], g[1], 1.0, g[2], g[3], t);
        if (!(s > 0.0 && s < 1.0)) s = t;
        ++cursor->inversions;
        for (int it = 0; it < 60; ++it) {
            ++cursor->evaluations;
            const double f = septic_at(cursor->c, s) - delta_bar;
            if (fabs(f) <= f_tol) break;
            if (f < 0.0)
                s_lo = s;
            else
                s_hi = s;
            const double df = septic_slope_at(cursor->c, s);
            double next = df > 0.0 ? s - f / df : 0.5 * (s_lo + s_hi);
            if (!(next > s_lo && next < s_hi)) next = 0.5 * (s_lo + s_hi);
            if (fabs(next - s) * h <= 1e-15 * fabs(x0 + s * h) ||
                (s_hi - s_lo) * h <= 1e-15 * (x0 + s_hi * h)) {
                s = next;
                break;
            }
            s = next;
        }
        return x0 + s * h;
    }
    double a_lo = x0, a_hi = x1;
    double a = x0 + (x1 - x0) * (delta_bar - y0) / (y1v - y0);
    for (int it = 0; it < 60; ++it) {
        const double f = hermite5(x0, x1, y0, y1[1], y2[1], y1v, y1[0], y2[0], a) - delta_bar;
        if (fabs(f) <= f_tol) break;
        if (f < 0.0)
            a_lo = a;
        else
            a_hi = a;
        const double df = hermite5_slope(x0, x1, y0, y1[1], y2[1], y1v, y1[0], y2[0], a);
        double next = df > 0.0 ? a - f / df : 0.5 * (a_lo + a_hi);
        if (!(next > a_lo && next < a_hi)) next = 0.5 * (a_lo + a_hi);
        if (fabs(next - a) <= 1e-15 * fabs(a) || a_hi - a_lo <= 1e-15 * a_hi) {
            a = next;
            break;
        }
        a = next;
    }
    return a;
}

/* ---- for tabulated paths (src/path_table.c) ------------------------------------------- */

/* δ̄ where the path's ā is a_bar (ā is non-increasing along the nodes): the interpolant δ̄(ā)
 * on a phase A interval, and on a phase D interval the root of its ā(δ̄) by bisection. */
double mft__path_view_delta_bar_at_a(const mft__path_view *path, double a_bar,
                                     mft__path_cursor *cursor) {
    const size_t n = path->count;
    if (n < 2 || !(a_bar >= 0.0) || a_bar > path->a[0]) return NAN;
    if (a_bar == 0.0) return path->d[n - 1];
    const size_t k = last_at_least(path->a, n, a_bar); /* a[k] >= ā > a[k + 1] */
    if (path->base + k + 1 > path->switch_index) { /* phase A: δ̄(ā) itself */
        cursor_move(path, k, cursor);
        const double x0 = path->a[k + 1], x1 = path->a[k];
        if (cursor->septic) return septic_at(cursor->c, (a_bar - x0) / (x1 - x0));
        return hermite5(x0, x1, path->d[k + 1], cursor->y1[1], cursor->y2[1], path->d[k],
                        cursor->y1[0], cursor->y2[0], a_bar);
    }
    double d_lo = path->d[k + 1], d_hi = path->d[k]; /* ā(d_lo) <= ā <= ā(d_hi) */
    for (int it = 0; it < 200 && d_hi - d_lo > 1e-16 * (1.0 + fabs(d_hi)); ++it) {
        const double mid = 0.5 * (d_lo + d_hi);
        if (mid == d_lo || mid == d_hi) break; /* adjacent doubles */
        if (mft__path_view_a_bar_at(path, mid, cursor) >= a_bar)
            d_hi = mid;
        else
            d_lo = mid;
    }
    return 0.5 * (d_lo + d_hi);
}

int mft__muller_path_exact_switch(const mft_muller_path *path, double *a_bar,
                                  double *delta_bar) {
    const size_t sw = path->switch_index;
    if (path->stopped || sw == 0 || sw + 1 >= path->count) return 0;
    mft__path_view v;
    mft__muller_path_view(path, &v);
    mft__path_cursor cursor = {0};
    double d_lo = path->d[sw], d_hi = path->d[sw - 1]; /* q >= 1 at d_lo, q < 1 at d_hi */
    for (int it = 0; it < 200 && d_hi - d_lo > 1e-16 * (1.0 + fabs(d_hi)); ++it) {
        const double mid = 0.5 * (d_lo + d_hi);
        if (mid == d_lo || mid == d_hi) break; /* adjacent doubles */
        const double a = mft__path_view_a_bar_at(&v, mid, &cursor);
        if (rate_q_value(&path->params, a, mid) >= Q_SWITCH)
            d_lo = mid;
        else
            d_hi = mid;
    }
    *delta_bar = 0.5 * (d_lo + d_hi);
    *a_bar = mft__path_view_a_bar_at(&v, *delta_bar, &cursor);
    return isfinite(*a_bar) && *a_bar > path->a[sw];
}

int mft__muller_path_prepare(mft_muller_path *path, double n, double K, double tol,
                             size_t count, double **a_bar, double **delta_bar) {
    path->error[0] = '\0';
    path->count = 0;
    path->switch_index = 0;
    path->stopped = 0;
    memset(&path->summary, 0, sizeof path->summary);
    if (!reserve(path, count)) return 0;
    path->params = mft__muller_law_make(n, K, tol);
    *a_bar = path->a;
    *delta_bar = path->d;
    return 1;
}

void mft__muller_path_finish(mft_muller_path *path, size_t count, size_t switch_index,
                             int stopped, const mft_muller_summary *summary) {
    path->count = count;
    path->switch_index = switch_index;
    path->stopped = stopped;
    path->stop_d = -INFINITY;
    path->summary = *summary;
}
