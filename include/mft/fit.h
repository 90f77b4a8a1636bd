/* mft/fit.h: material parameters fitted to experiments (nonlinear least squares).
 *
 * Three fits, each on (x, y) pairs of measurements, all SI (docs/cli.md, `mft fit`):
 *  - JKR (MODEL.md section 2): contact radius a [m] against load F [N] at equilibrium, for a
 *    sphere of known radius R: a = a0 ā(F/F0), ā(F̄) = {½[1 + (1 + F̄)^(1/2)]}^(2/3),
 *    a0 = 3R (πΔγ0/(6E*R))^(1/3), F0 = 1.5πRΔγ0. Fits E* and Δγ0; residuals a_model − a_data [m].
 *  - Gent–Schultz (MODEL.md section 3): energy release rate G [J/m^2] against contact-line
 *    velocity v [m/s], G = Δγ0 [1 + c v^n]. Fits c and n, and Δγ0 unless it is given;
 *    residuals ln G_model − ln G_data (the data span decades: a relative error is what a
 *    measurement of G has, and a linear residual would let the fastest points decide alone).
 *  - Rate (MODEL.md sections 2, 3 and 6): pull-off force [N] of a smooth sphere against the
 *    imposed unloading velocity V [m/s]. The forward model is the library's own: the lens is
 *    loaded at equilibrium to F_max, then unloaded along Muller's path with
 *    β = mft_beta_from_velocity(c, n, V, velocity_factor) and K = mft_muller_K(R_L, β); the
 *    predicted pull-off is F0 · pull_off_bar. Fits c and n; residuals (model − data)/data.
 *
 * Least squares. GSL's trust-region solver (gsl_multifit_nlinear, Levenberg–Marquardt with
 * Moré scaling) on log E*, log Δγ0, log c (positive by construction) and n; analytic Jacobians
 * for JKR and Gent–Schultz, central finite differences for the rate fit (steps of
 * MFT_FIT_RATE_FD_STEP, far above the noise of the Muller integration). A fit has converged
 * when the residual vector is orthogonal to every column of the Jacobian to a relative
 * tolerance (the cosine test of MINPACK), or when the rms residual is at the model's rounding
 * floor (an exact data set); anything else — the iteration limit, the trust region unable to
 * reduce the residuals, the iterations pressing against the edge of the model's domain — is
 * MFT_ERR_NOCONV with a message saying which, never a result.
 * Domain: a trial point where the model is undefined (JKR: a measured load below −F0, where the
 * stable branch does not exist; rate: n outside (0, 1] or Muller's K outside the solver's
 * validated [1e-8, 1e8]; Gent–Schultz with Δγ0 fitted: a viscous term c v^n below
 * MFT_FIT_VISCOUS_MIN at every velocity, i.e. no rate dependence) is rejected as a failed
 * step; if the best fit lies there, the fit fails and the message names the limit.
 * Results: values and standard errors in SI; the standard errors come from the covariance
 * (JᵀJ)⁻¹ at the solution (gsl_multifit_nlinear_covar) scaled by the residual variance
 * χ²/(points − parameters), propagated to SI by se(p) = p · se(ln p) for the log parameters;
 * the correlation matrix is that of the fitted parameters (the same for p and ln p). A singular
 * Jacobian (the data cannot tell the parameters apart) is MFT_ERR_NUMERIC; a fitted n outside
 * [MFT_FIT_N_MIN, 1] is MFT_ERR_RANGE.
 *
 * All functions are reentrant and keep no state; nothing is printed. Like mft_muller_path_solve
 * they turn GSL's error handler off during a fit and restore it afterwards (GSL's handler is
 * process-wide: the application should turn it off once, as the mft command does). On failure
 * *out is unspecified and err says why. Data arrays are read-only and are not kept. */
#ifndef MFT_FIT_H
#define MFT_FIT_H

#include <stddef.h>

#include "mft/material.h"
#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Most parameters of one fit (Gent–Schultz with Δγ0: c, n, Δγ0). */
#define MFT_FIT_MAX_PARAMETERS 3
/* Smallest accepted fitted n. The model allows (0, 1]; below 0.01 the viscous term changes by
 * less than 12 % over five decades of velocity, so such a fit says "no rate dependence" rather
 * than measuring n (data with a constant G end up there), and it is refused as such. */
#define MFT_FIT_N_MIN 0.01
/* Gent–Schultz with Δγ0 fitted: smallest viscous term c v^n at the fastest point for which the
 * model still has a rate dependence to fit (the domain limit described above). */
#define MFT_FIT_VISCOUS_MIN 1e-6
/* Default relative tolerance of the Muller integrations inside the rate fit; the pull-off
 * comes out to about this, so an exact data set is recovered to roughly this divided by the
 * sensitivity of the pull-off to the parameters (1e-9 relative or better in the tests). */
#define MFT_FIT_RATE_DEFAULT_TOLERANCE 1e-12
/* Central-difference step of the rate fit's Jacobian: this in ln c, this × max(n, 0.1) in n
 * (one-sided at the edge n = 1). */
#define MFT_FIT_RATE_FD_STEP 1e-5

/* Which material parameter a fitted value is. */
typedef enum {
    MFT_FIT_REDUCED_MODULUS = 0, /* E* [Pa] */
    MFT_FIT_WORK_OF_ADHESION,    /* Δγ0 [J/m^2] */
    MFT_FIT_GENT_SCHULTZ_C,      /* c [(m/s)^-n] */
    MFT_FIT_GENT_SCHULTZ_N       /* n [1] */
} mft_fit_parameter;

/* JSON name of a parameter, SI: "reduced_modulus_Pa", "work_of_adhesion_J_m2",
 * "gent_schultz_c", "gent_schultz_n" ("unknown" for other values). */
const char *mft_fit_parameter_name(mft_fit_parameter parameter);

/* The result of a successful fit. */
typedef struct {
    size_t count;                                   /* fitted parameters, 2 or 3 */
    mft_fit_parameter parameter[MFT_FIT_MAX_PARAMETERS];
    double value[MFT_FIT_MAX_PARAMETERS];           /* SI */
    double std_error[MFT_FIT_MAX_PARAMETERS];       /* SI, scaled by χ²/dof (0 for exact data) */
    double correlation[MFT_FIT_MAX_PARAMETERS][MFT_FIT_MAX_PARAMETERS]; /* 1 on the diagonal */
    size_t points;       /* data points */
    size_t dof;          /* points − count >= 1 */
    double residual_norm; /* Euclidean norm of the residuals, in the fit's residual unit
                             (JKR: m; Gent–Schultz: ln G; rate: relative) */
    double rms_residual;  /* residual_norm / sqrt(points) */
    size_t iterations;    /* accepted and rejected trust-region iterations */
    size_t evaluations;   /* model evaluations over the whole data set (rate: Muller paths /
                             points), Jacobians by differences included */
    int converged;        /* 1 (a fit that did not converge returns an error instead) */
    int exact;            /* 1 when it stopped because the residuals reached the rounding floor */
} mft_fit_result;

/* Sets the fields of material that the fit determined (the others are left as they are). */
void mft_fit_result_apply(const mft_fit_result *result, mft_material *material);

/* Value and standard error of a parameter; MFT_ERR_INVALID when the fit did not determine it. */
mft_status mft_fit_result_get(const mft_fit_result *result, mft_fit_parameter parameter,
                              double *value, double *std_error);

/* ---- data files ------------------------------------------------------------------------- */

typedef struct mft_fit_data mft_fit_data;

/* Flags of mft_fit_data_read_csv: which columns must hold values > 0. */
#define MFT_FIT_X_POSITIVE 1u
#define MFT_FIT_Y_POSITIVE 2u

/* Reads a two-column CSV whose header names exactly x_name,y_name in that order (spaces around
 * names and fields, "\r\n" line ends and a UTF-8 byte-order mark are allowed; blank lines are
 * skipped; no line-length limit). Every row is two decimal numbers, read in the "C" locale.
 * Errors name the file, the line and the field: not a number, NaN or infinity, overflow or
 * underflow, a value <= 0 in a column flagged positive, a wrong number of fields, a NUL byte;
 * two rows with the same x (naming both lines); fewer than min_points rows (a fit of p
 * parameters needs p + 1). Returns NULL with err on failure. */
mft_fit_data *mft_fit_data_read_csv(const char *path, const char *x_name, const char *y_name,
                                    unsigned flags, size_t min_points, mft_error *err);
/* Frees a data set; accepts NULL. */
void mft_fit_data_free(mft_fit_data *data);
/* Number of rows, the columns in file order (valid until free), and the file line of row i. */
size_t mft_fit_data_count(const mft_fit_data *data);
const double *mft_fit_data_x(const mft_fit_data *data);
const double *mft_fit_data_y(const mft_fit_data *data);
size_t mft_fit_data_line(const mft_fit_data *data, size_t i);

/* ---- models ----------------------------------------------------------------------------- */

/* JKR contact radius [m] at load force_N for a sphere of radius radius_m; NaN when the load is
 * below −F0 (no stable contact) or an argument is out of range. */
double mft_fit_jkr_contact_radius_m(double radius_m, double reduced_modulus_Pa,
                                    double work_of_adhesion_J_m2, double force_N);

/* Gent–Schultz energy release rate Δγ0 [1 + c v^n] [J/m^2]; NaN for arguments out of range. */
double mft_fit_gent_schultz_G_J_m2(double work_of_adhesion_J_m2, double c, double n,
                                   double velocity_m_s);

/* What the rate fit holds fixed (from a scenario: its material, indenter radius, first
 * max_load and velocity_factor). material.gent_schultz_c and _n are the starting point. */
typedef struct {
    mft_material material;
    double lens_radius_m;   /* R_L */
    double max_load_N;      /* F_max of the equilibrium loading before each pull-off */
    double velocity_factor; /* V_act = velocity_factor · V */
    double tolerance;       /* Muller integration tolerance, 0: MFT_FIT_RATE_DEFAULT_TOLERANCE */
} mft_fit_rate_setup;

/* Pull-off forces [N] of the rate model at count imposed velocities for the setup with c and n
 * in place of its own. */
mft_status mft_fit_rate_pull_off_N(const mft_fit_rate_setup *setup, double c, double n,
                                   const double *velocity_m_s, size_t count, double *pull_off_N,
                                   mft_error *err);

/* ---- fits ------------------------------------------------------------------------------- */

/* Each fit takes count points (>= parameters + 1, finite, no two with the same x, and > 0
 * where the model needs it: contact radii, velocities, G, pull-offs), and writes the final
 * residuals, in the fit's residual unit, to residuals[0..count) when it is not NULL. */

/* JKR: E* and Δγ0 from loads (any sign, above −F0) and contact radii, sphere radius_m.
 * Start: the exact linearisation F/a^(3/2) = (4E* / 3R) a^(3/2) − (8πΔγ0E*)^(1/2) by linear
 * least squares (a negative slope, i.e. radii not growing with the load, is an error). */
mft_status mft_fit_jkr(const double *force_N, const double *contact_radius_m, size_t count,
                       double radius_m, mft_fit_result *out, double *residuals,
                       mft_error *err);

/* Gent–Schultz: c and n (work_of_adhesion_J_m2 > 0 given), or c, n and Δγ0
 * (work_of_adhesion_J_m2 = 0). Start: with Δγ0 given, linear regression of ln(G/Δγ0 − 1) on
 * ln v over the points with G > Δγ0 (at least two are needed); with Δγ0 fitted, the same from
 * Δγ0 = 0.9 min G. The start n is clamped to [MFT_FIT_N_MIN, 1]. */
mft_status mft_fit_gent_schultz(const double *velocity_m_s, const double *G_J_m2, size_t count,
                                double work_of_adhesion_J_m2, mft_fit_result *out,
                                double *residuals, mft_error *err);

/* Rate: c and n from imposed velocities and pull-off forces, starting from the setup's c and n
 * (which must be valid, c > 0 and n in (0, 1], and put every point inside the domain). Data
 * whose pull-offs are all below the elastic JKR value F0 are an error (the model's pull-off
 * exceeds F0 at any rate: E*, Δγ0 or R_L must be wrong). Cost: about a hundred Muller paths per
 * data point (about 0.2 ms each) from a start a factor 3 off. */
mft_status mft_fit_rate(const double *velocity_m_s, const double *pull_off_N, size_t count,
                        const mft_fit_rate_setup *setup, mft_fit_result *out, double *residuals,
                        mft_error *err);

#ifdef __cplusplus
}
#endif

#endif
