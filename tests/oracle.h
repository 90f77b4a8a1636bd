/* tests/oracle.h: independent reference integration of Muller's detachment ODE.
 *
 * This is a test oracle, written from MODEL.md sections 2-3 only (not from src/muller.c), so that
 * the library's implicit Bulirsch-Stoer solver can be checked against a second, differently built
 * integration. Everything is dimensionless (a0, delta0, F0 of the contact).
 *
 * Physics. During unloading the approach deltabar decreases and the contact radius follows
 *     d abar / d deltabar = K max(g, 0)^(1/n),
 *     g = abar^3 (1 - deltabar/(3 abar^2))^2 - 4/9 = (3abar^2 - deltabar)^2/(9 abar) - 4/9,
 * with load Fbar = 2 abar (deltabar - abar^2). The path ends when abar reaches 0 (finite deltabar,
 * zero force). A start with g < 0 first "sticks": abar is constant while deltabar falls to the
 * equilibrium value 3abar^2 - 2 sqrt(abar) (g = 0); that straight segment is done in closed form
 * and is part of the path (work and pull-off search).
 *
 * Method. GSL gsl_odeiv2, explicit rk8pd (Dormand-Prince 8(7)) with the y-error control at
 * eps_abs = eps_rel = rel_tol, state (abar, deltabar, W) where W accumulates the work.
 *  - Main phase: arc length s of the path in the (abar, deltabar) plane as independent variable,
 *    so the slope q = K g^(1/n) may be anything from 0 (sticking) to huge without trouble. The
 *    unit tangent (-q, -1)/sqrt(1+q^2) is evaluated from log q, via w = 1/q when q > 1, so it
 *    never overflows.
 *  - Final phase: once q >= 1 the independent variable becomes abar itself (d deltabar/d abar =
 *    w = 1/q, finite and -> 0 as abar -> 0), integrated exactly to abar = 0, so the detachment
 *    approach is where the integrator lands, not an interpolated event. If q falls below 1/4
 *    again the integration returns to arc length (never observed on physical paths, but cheap).
 *  - Pull-off: dFbar/ds is evaluated at every accepted node; when it changes sign from - to +
 *    inside a step, the step is re-integrated from its start with a single rk8pd step of variable
 *    length and Brent's method finds the length where dFbar/ds = 0. The minimum Fbar is the least
 *    of these refined minima and of the nodes (start, end of the sticking segment, ...).
 *  - Work: W = integral of Fbar d(deltabar) from deltabar_detach up to deltabar_start along the
 *    path, i.e. dW/ds = -Fbar d(deltabar)/ds (dW/d abar = -Fbar w in the final phase). It is
 *    negative when the path is mostly tensile. */
#ifndef MFT_TESTS_ORACLE_H
#define MFT_TESTS_ORACLE_H

typedef struct {
    double pull_off_bar;       /* magnitude of the most tensile dimensionless load, -min Fbar > 0 */
    double delta_bar_pull_off; /* dimensionless approach where that minimum occurs */
    double a_bar_pull_off;     /* contact radius there */
    double delta_bar_detach;   /* approach at which abar reaches 0 */
    double work_bar;           /* integral of Fbar d(deltabar) from delta_bar_detach up to the start
                                  approach along the path */
} oracle_muller_result;

/* Integrates one detachment path from (a_bar_start > 0, delta_bar_start) for n in (0, 1], K > 0
 * (finite), rel_tol in [1e-15, 1e-3]. Returns 0 on success, non-zero on failure (bad arguments,
 * integrator failure, too many steps); never aborts (GSL's error handler is switched off for the
 * duration of the call and restored afterwards). On failure *out is zeroed. */
int oracle_muller(double n, double K, double a_bar_start, double delta_bar_start, double rel_tol,
                  oracle_muller_result *out);

#endif
