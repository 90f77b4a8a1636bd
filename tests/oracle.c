/* tests/oracle.c: independent reference integration of Muller's detachment ODE (see oracle.h).
 *
 * Written from MODEL.md only; it deliberately shares no code or structure with src/muller.c.
 * Accuracy is the goal, not speed: explicit 8th-order steps at tight tolerance, an arc-length
 * parametrisation so that no slope is ever infinite, an exact landing on abar = 0, and a root
 * search (Brent) on re-integrated sub-steps for the pull-off. */
#include "oracle.h"

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <gsl/gsl_roots.h>

/* State: y[0] = abar, y[1] = deltabar, y[2] = W (work accumulated from the start). */
enum { ORACLE_DIM = 3 };

/* Independent variable of the current phase. */
enum { MODE_ARC = 0, MODE_RADIUS = 1 };

/* Switch to abar as independent variable once |d abar / d deltabar| = q >= 1, back to arc length
 * if q drops below 1/4 (hysteresis, so that the phase cannot flip at every step). */
#define SWITCH_TO_RADIUS_W 1.0
#define SWITCH_TO_ARC_W 4.0

/* The arc-length phase has no natural end; its target is simply out of reach. */
#define ARC_LENGTH_TARGET 1e12
#define MAX_STEPS 5000000UL
#define BRENT_MAX_ITER 200

typedef struct {
    double inv_n; /* 1/n */
    double log_K; /* log K: q is formed as exp(log K + log(g)/n), so it never overflows */
} muller_params;

/* Unit tangent of the path in the direction of travel is (-sin_t, -cos_t) in (abar, deltabar);
 * w = 1/q = d deltabar / d abar (may be +inf when sticking). */
typedef struct {
    double sin_t, cos_t, w;
} path_tangent;

static double load_bar(double a, double d) { return 2.0 * a * (d - a * a); }

/* g = (u - 2 sqrt(a)) (u + 2 sqrt(a)) / (9a), u = 3a^2 - d: the factored form keeps the relative
 * accuracy of g near the equilibrium branch (g -> 0) better than u^2/(9a) - 4/9. */
static double excess_g(double a, double d)
{
    const double u = 3.0 * a * a - d;
    const double r = 2.0 * sqrt(a);
    return (u - r) * (u + r) / (9.0 * a);
}

static path_tangent tangent_at(const muller_params *p, double a, double d)
{
    path_tangent t;
    const double g = excess_g(a, d);
    if (!(g > 0.0)) { /* G <= dgamma0: the radius does not move */
        t.sin_t = 0.0;
        t.cos_t = 1.0;
        t.w = HUGE_VAL;
        return t;
    }
    const double log_q = p->log_K + p->inv_n * log(g); /* +inf at a = 0 is fine below */
    if (log_q <= 0.0) {
        const double q = exp(log_q);
        const double r = sqrt(1.0 + q * q);
        t.sin_t = q / r;
        t.cos_t = 1.0 / r;
        t.w = exp(-log_q);
    } else {
        const double w = exp(-log_q);
        const double r = sqrt(1.0 + w * w);
        t.sin_t = 1.0 / r;
        t.cos_t = w / r;
        t.w = w;
    }
    return t;
}

/* Half of dFbar/ds along the direction of travel: dF = 2(d - 3a^2) da + 2a dd with
 * (da, dd) = -(sin, cos) ds. Bounded and smooth in both phases, so its sign change is a clean
 * root for Brent. */
static double load_slope(const muller_params *p, double a, double d)
{
    if (a <= 0.0) { /* at detachment the tangent is (-1, 0) */
        return -d;
    }
    const path_tangent t = tangent_at(p, a, d);
    return (3.0 * a * a - d) * t.sin_t - a * t.cos_t;
}

/* Arc-length phase, independent variable s. GSL_EDOM (not GSL_EBADFUNC) for a trial stage at
 * abar <= 0 makes gsl_odeiv2_evolve_apply halve the step instead of aborting. */
static int rhs_arc(double s, const double y[], double f[], void *params)
{
    (void)s;
    const muller_params *p = params;
    const double a = y[0], d = y[1];
    if (!(a > 0.0) || !isfinite(d)) {
        return GSL_EDOM;
    }
    const path_tangent t = tangent_at(p, a, d);
    f[0] = -t.sin_t;
    f[1] = -t.cos_t;
    f[2] = load_bar(a, d) * t.cos_t; /* dW/ds = -F d(deltabar)/ds */
    return GSL_SUCCESS;
}

/* Final phase, independent variable abar (decreasing); y[0] just shadows it. */
static int rhs_radius(double a, const double y[], double f[], void *params)
{
    const muller_params *p = params;
    const double d = y[1];
    if (a < 0.0 || !isfinite(d)) {
        return GSL_EDOM;
    }
    const double w = a > 0.0 ? tangent_at(p, a, d).w : 0.0; /* g -> inf as abar -> 0 */
    if (!isfinite(w)) {
        return GSL_EDOM;
    }
    f[0] = 1.0;
    f[1] = w;
    f[2] = -load_bar(a, d) * w; /* dW = -F d(deltabar), d(deltabar) = w d(abar) */
    return GSL_SUCCESS;
}

typedef struct {
    muller_params p;
    gsl_odeiv2_system sys[2];
    gsl_odeiv2_step *step;
    gsl_odeiv2_control *control;
    gsl_odeiv2_evolve *evolve;
    gsl_root_fsolver *root;
    double min_F, min_a, min_d; /* most tensile point found so far */
} solver;

static void consider_point(solver *sv, double a, double d)
{
    const double F = load_bar(a, d);
    if (F < sv->min_F) {
        sv->min_F = F;
        sv->min_a = a;
        sv->min_d = d;
    }
}

/* One accepted step, re-integrated from its start over a variable length x in [0, length]. */
typedef struct {
    solver *sv;
    int mode;
    double t0, dir, length;
    double y0[ORACLE_DIM], dydt0[ORACLE_DIM];
    double y[ORACLE_DIM], yerr[ORACLE_DIM];
} sub_step;

/* A single rk8pd step of length x from the step start: at most as long as the accepted step,
 * hence at least as accurate, and an 8th-order smooth function of x. */
static int sub_step_eval(sub_step *ss, double x)
{
    memcpy(ss->y, ss->y0, sizeof ss->y);
    if (x <= 0.0) {
        return GSL_SUCCESS;
    }
    const double h = ss->dir * x;
    const int st = gsl_odeiv2_step_apply(ss->sv->step, ss->t0, h, ss->y, ss->yerr, ss->dydt0, NULL,
                                         &ss->sv->sys[ss->mode]);
    if (st == GSL_SUCCESS && ss->mode == MODE_RADIUS) {
        ss->y[0] = ss->t0 + h;
    }
    return st;
}

static double sub_step_slope(double x, void *params)
{
    sub_step *ss = params;
    if (sub_step_eval(ss, x) != GSL_SUCCESS) {
        return NAN; /* makes Brent stop; the nodes remain as candidates */
    }
    return load_slope(&ss->sv->p, ss->y[0], ss->y[1]);
}

/* Called when dF/ds goes from < 0 at the step start to > 0 at its end: a minimum of F inside. */
static void refine_minimum(sub_step *ss)
{
    const double f_lo = sub_step_slope(0.0, ss);
    const double f_hi = sub_step_slope(ss->length, ss);
    if (!(f_lo < 0.0 && f_hi > 0.0)) { /* rounding moved the sign change onto a node */
        return;
    }
    gsl_function fn = {sub_step_slope, ss};
    if (gsl_root_fsolver_set(ss->sv->root, &fn, 0.0, ss->length) != GSL_SUCCESS) {
        return;
    }
    for (int it = 0; it < BRENT_MAX_ITER; it++) {
        if (gsl_root_fsolver_iterate(ss->sv->root) != GSL_SUCCESS) {
            break;
        }
        const double lo = gsl_root_fsolver_x_lower(ss->sv->root);
        const double hi = gsl_root_fsolver_x_upper(ss->sv->root);
        if (gsl_root_test_interval(lo, hi, 4.0 * DBL_EPSILON * ss->length, 0.0) == GSL_SUCCESS) {
            break;
        }
    }
    const double x = gsl_root_fsolver_root(ss->sv->root);
    if (sub_step_eval(ss, x) == GSL_SUCCESS) {
        consider_point(ss->sv, ss->y[0], ss->y[1]);
    }
}

static int integrate_path(solver *sv, double a, double d, oracle_muller_result *out)
{
    double W = 0.0;
    consider_point(sv, a, d);

    /* Sticking start (G < dgamma0): abar fixed, F linear in deltabar, so the segment's work is
     * exact in closed form and its most tensile point is its end, which is the next node. */
    if (excess_g(a, d) < 0.0) {
        const double d_eq = 3.0 * a * a - 2.0 * sqrt(a);
        const double x0 = d - a * a, x1 = d_eq - a * a;
        W = a * (x0 * x0 - x1 * x1);
        d = d_eq;
        consider_point(sv, a, d);
    }

    double y[ORACLE_DIM] = {a, d, W};
    int mode = MODE_ARC;
    double t = 0.0;
    double h = 1e-4;
    gsl_odeiv2_evolve_reset(sv->evolve);

    for (unsigned long steps = 0;; steps++) {
        if (steps >= MAX_STEPS) {
            return GSL_EMAXITER;
        }
        sub_step ss;
        ss.sv = sv;
        ss.mode = mode;
        ss.t0 = t;
        memcpy(ss.y0, y, sizeof ss.y0);
        const double slope0 = load_slope(&sv->p, y[0], y[1]);

        const double target = mode == MODE_ARC ? ARC_LENGTH_TARGET : 0.0;
        int st = gsl_odeiv2_evolve_apply(sv->evolve, sv->control, sv->step, &sv->sys[mode], &t,
                                         target, &h, y);
        if (st != GSL_SUCCESS) {
            return st;
        }
        if (mode == MODE_RADIUS) {
            y[0] = t;
        }
        consider_point(sv, y[0], y[1]);

        const double slope1 = load_slope(&sv->p, y[0], y[1]);
        if (slope0 < 0.0 && slope1 > 0.0) {
            ss.dir = mode == MODE_ARC ? 1.0 : -1.0;
            ss.length = fabs(t - ss.t0);
            st = sv->sys[mode].function(ss.t0, ss.y0, ss.dydt0, sv->sys[mode].params);
            if (st == GSL_SUCCESS) {
                refine_minimum(&ss);
            }
        }

        if (mode == MODE_RADIUS && t == 0.0) { /* landed exactly on abar = 0 */
            break;
        }

        const double w = tangent_at(&sv->p, y[0], y[1]).w;
        if (mode == MODE_ARC && w <= SWITCH_TO_RADIUS_W) {
            mode = MODE_RADIUS;
            t = y[0];
            h = -1e-3 * t;
            gsl_odeiv2_evolve_reset(sv->evolve);
        } else if (mode == MODE_RADIUS && w > SWITCH_TO_ARC_W) {
            mode = MODE_ARC;
            t = 0.0;
            h = 1e-4;
            gsl_odeiv2_evolve_reset(sv->evolve);
        }
    }

    out->pull_off_bar = 0.0 - sv->min_F; /* 0 - x, not -x: no -0 when the path never pulls */
    out->delta_bar_pull_off = sv->min_d;
    out->a_bar_pull_off = sv->min_a;
    out->delta_bar_detach = y[1];
    out->work_bar = y[2];
    return GSL_SUCCESS;
}

int oracle_muller(double n, double K, double a_bar_start, double delta_bar_start, double rel_tol,
                  oracle_muller_result *out)
{
    if (out == NULL) {
        return GSL_EINVAL;
    }
    memset(out, 0, sizeof *out);
    if (!(n > 0.0 && n <= 1.0) || !(K > 0.0) || !isfinite(K) || !(a_bar_start > 0.0) ||
        !isfinite(a_bar_start) || !isfinite(delta_bar_start) ||
        !(rel_tol >= 1e-15 && rel_tol <= 1e-3)) {
        return GSL_EINVAL;
    }

    gsl_error_handler_t *previous = gsl_set_error_handler_off();

    solver sv;
    sv.p.inv_n = 1.0 / n;
    sv.p.log_K = log(K);
    sv.sys[MODE_ARC] = (gsl_odeiv2_system){rhs_arc, NULL, ORACLE_DIM, &sv.p};
    sv.sys[MODE_RADIUS] = (gsl_odeiv2_system){rhs_radius, NULL, ORACLE_DIM, &sv.p};
    sv.step = gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, ORACLE_DIM);
    sv.control = gsl_odeiv2_control_y_new(rel_tol, rel_tol);
    sv.evolve = gsl_odeiv2_evolve_alloc(ORACLE_DIM);
    sv.root = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    sv.min_F = HUGE_VAL;
    sv.min_a = a_bar_start;
    sv.min_d = delta_bar_start;

    int status = GSL_ENOMEM;
    if (sv.step != NULL && sv.control != NULL && sv.evolve != NULL && sv.root != NULL) {
        status = integrate_path(&sv, a_bar_start, delta_bar_start, out);
    }

    gsl_root_fsolver_free(sv.root);
    gsl_odeiv2_evolve_free(sv.evolve);
    gsl_odeiv2_control_free(sv.control);
    gsl_odeiv2_step_free(sv.step);
    gsl_set_error_handler(previous);

    if (status != GSL_SUCCESS) {
        memset(out, 0, sizeof *out);
        return status == 0 ? GSL_FAILURE : status;
    }
    return 0;
}
