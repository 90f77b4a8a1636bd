/* mft/muller.h: viscoelastic detachment of one contact (Muller's ODE).
 *
 * MODEL.md section 3. Under a constant pull-off rate the contact radius follows
 *   dā/dδ̄ = K max(g, 0)^(1/n),  g = ā³(1 − δ̄/(3ā²))² − 4/9 = (G/Δγ0 − 1)·4/9,
 * with K = [Δγ0/(R E*)]^(1/3)/β (see mft_muller_K) and n the Gent–Schultz exponent.
 * The path starts at any (ā, δ̄) — in practice the JKR equilibrium at the end of loading — and
 * runs with δ̄ decreasing until ā = 0 (detachment, at zero force and a finite δ̄). A start with
 * G < Δγ0 first sticks (ā constant) until G = Δγ0.
 *
 * The integrator is GSL's explicit rk8pd, or, in the stiff quasi-elastic limit (K^n/n > 200,
 * K → ∞), its implicit Bulirsch–Stoer (bsimp) with the analytic Jacobian, so that limit costs
 * no more than the fast one; the independent variable is δ̄ while dā/dδ̄ <= 1 and ā
 * afterwards, so the divergent slope near ā = 0 is never integrated. The pull-off (the most tensile load on the path) is located by a root search on
 * dF̄ = 0 with re-integration inside the step that brackets it, not read off the nodes; the
 * work ∫F̄ dδ̄ along the path is integrated as a second ODE component.
 *
 * A path object is a reusable work buffer: solve it again for the next contact without
 * reallocating. Not thread-safe per object; use one per thread. */
#ifndef MFT_MULLER_H
#define MFT_MULLER_H

#include <stddef.h>

#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Default relative tolerance of the integration; pull-off and detachment approach come out
 * accurate to about this (measured against an independent rk8pd integration in the tests). */
#define MFT_MULLER_DEFAULT_TOLERANCE 1e-11

typedef struct mft_muller_path mft_muller_path;

/* Scalar results of one detachment path, dimensionless (F0, δ0, a0 of the contact). */
typedef struct {
    double a_bar_start, delta_bar_start;
    double delta_bar_detach;   /* approach at which ā reaches 0 */
    double pull_off_bar;       /* magnitude of the most tensile load, −min F̄ (> 0) */
    double delta_bar_pull_off; /* approach where it occurs */
    double a_bar_pull_off;     /* contact radius there */
    double work_bar;           /* ∫ F̄ dδ̄ from δ̄_detach up to δ̄_start along the path, F0 δ0 */
    size_t steps;              /* accepted integration steps */
} mft_muller_summary;

/* New empty path; NULL when out of memory. */
mft_muller_path *mft_muller_path_create(void);
/* Frees a path; accepts NULL. */
void mft_muller_path_free(mft_muller_path *path);

/* Integrates the path from (a_bar_start > 0, delta_bar_start) for exponent n in (0, 1] and
 * K > 0, to relative tolerance tol (0 selects MFT_MULLER_DEFAULT_TOLERANCE; 1e-14 <= tol <= 1e-3).
 * Validated ranges: n in [0.1, 1], K in [1e-8, 1e8], start on the equilibrium branch at
 * F̄ in [−0.99, 1e4]. On failure the path is empty and mft_muller_path_error says why. */
mft_status mft_muller_path_solve(mft_muller_path *path, double n, double K, double a_bar_start,
                                 double delta_bar_start, double tol);

/* Results of the last successful solve (zeros when none). */
const mft_muller_summary *mft_muller_path_summary(const mft_muller_path *path);

/* Contact radius ā on the path at approach δ̄ (dense output: septic Hermite between the
 * integration nodes, using the ODE's own first to third derivatives; quintic where the third is
 * not available). δ̄ >= δ̄_start gives ā_start; δ̄ <= δ̄_detach
 * gives 0. Thread-safe for concurrent reads. */
double mft_muller_path_a_bar(const mft_muller_path *path, double delta_bar);

/* The integration nodes, ordered from the start (largest δ̄) to detachment (ā = 0); returns
 * their number. Pointers stay valid until the next solve or free. */
size_t mft_muller_path_nodes(const mft_muller_path *path, const double **a_bar,
                             const double **delta_bar);

/* Message of the last failure ("" when none). */
const char *mft_muller_path_error(const mft_muller_path *path);

#ifdef __cplusplus
}
#endif

#endif
