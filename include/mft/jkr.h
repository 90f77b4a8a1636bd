/* mft/jkr.h: one adhesive elastic contact (JKR) in Muller's dimensionless variables.
 *
 * MODEL.md section 2. A sphere of radius R on a half-space of reduced modulus E* with work of
 * adhesion Δγ0 has the scales
 *   k = π Δγ0 / (6 E* R),  a0 = 3 R k^(1/3),  δ0 = a0² / (3R),  F0 = 1.5 π R Δγ0,
 * and the dimensionless contact radius ā = a/a0, approach δ̄ = δ/δ0 and load F̄ = F/F0
 * (positive F compressive, positive δ penetration). Functions named *_bar take and return
 * dimensionless values; the others are SI. All functions are pure and thread-safe. */
#ifndef MFT_JKR_H
#define MFT_JKR_H

#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Critical points (closed forms of MODEL.md section 2). */
#define MFT_JKR_A_JUMP_IN 0.7631428283688879   /* ā at jump-in, (2/3)^(2/3); δ̄ = 0 */
#define MFT_JKR_F_JUMP_IN (-8.0 / 9.0)        /* F̄ at jump-in */
#define MFT_JKR_A_FIXED_LOAD 0.6299605249474366 /* ā at the fixed-load pull-off, 2^(-2/3) */
#define MFT_JKR_F_FIXED_LOAD (-1.0)           /* F̄ at the fixed-load pull-off */
#define MFT_JKR_A_FIXED_GRIP 0.30285343213869 /* ā at the fixed-grip instability, 36^(-1/3) */
#define MFT_JKR_D_FIXED_GRIP (-0.8254818122236567) /* δ̄_c = 3ā_c² − 2ā_c^(1/2) */
#define MFT_JKR_F_FIXED_GRIP (-5.0 / 9.0)     /* F̄ at the fixed-grip instability */

/* Scales of one contact, SI. */
typedef struct {
    double a0_m;     /* contact radius at zero load */
    double delta0_m; /* approach scale a0²/(3R) */
    double F0_N;     /* fixed-load pull-off force 1.5 π R Δγ0 */
} mft_jkr_scales;

/* Scales for radius R [m], E* [Pa], Δγ0 [J/m^2]; MFT_ERR_RANGE unless all are finite and > 0. */
mft_status mft_jkr_scales_compute(double radius_m, double reduced_modulus_Pa,
                                  double work_of_adhesion_J_m2, mft_jkr_scales *out);

/* F̄ = 2ā(δ̄ − ā²): load for any (ā, δ̄), also off equilibrium (flat punch + Hertz). */
double mft_jkr_load_bar(double a_bar, double delta_bar);

/* G/Δγ0 = (9/4) ā³ (1 − δ̄/(3ā²))² for ā > 0. */
double mft_jkr_release_rate_bar(double a_bar, double delta_bar);

/* Equilibrium branch (G = Δγ0): δ̄ = 3ā² − 2ā^(1/2) and F̄ = 4ā³ − 4ā^(3/2). */
double mft_jkr_equilibrium_delta_bar(double a_bar);
double mft_jkr_equilibrium_load_bar(double a_bar);

/* Stable-branch contact radius for an approach δ̄ >= δ̄_c (fixed grip), to ~1e-15 relative.
 * Returns NaN when δ̄ < δ̄_c (no contact exists) or δ̄ is not finite. */
double mft_jkr_a_bar_from_delta_bar(double delta_bar);

/* Stable-branch contact radius for a load F̄ >= −1 (fixed load): ā = {½[1 + (1+F̄)^(1/2)]}^(2/3).
 * Returns NaN when F̄ < −1 or not finite. */
double mft_jkr_a_bar_from_load_bar(double load_bar);

/* Energy function P(ā) = (24/5)ā⁵ − 8ā^(7/2) + 2ā²: along the equilibrium branch
 * ∫ F̄ dδ̄ = P(ā₂) − P(ā₁). */
double mft_jkr_work_potential_bar(double a_bar);

/* Elastic adhesion hysteresis of one cycle under fixed grip (jump-in at δ̄ = 0, release at δ̄_c),
 * in units of F0 δ0: P(ā_c) − P(ā_in) = 0.7722405329. */
double mft_jkr_eah_bar(void);

/* Dimensional wrappers, SI. Load F [N] for contact radius a [m] and approach δ [m]:
 * F = 4E*a³/(3R) − (8π E* Δγ0 a³)^(1/2) · (off equilibrium: F̄ = 2ā(δ̄ − ā²) scaled). */
double mft_jkr_load_N(const mft_jkr_scales *s, double a_m, double delta_m);
/* Energy release rate G [J/m^2] for (a, δ); Δγ0 is the work of adhesion used for the scales. */
double mft_jkr_release_rate_J_m2(const mft_jkr_scales *s, double work_of_adhesion_J_m2,
                                 double a_m, double delta_m);
/* EAH [J] = 0.7722405329 F0 δ0. */
double mft_jkr_eah_J(const mft_jkr_scales *s);

#ifdef __cplusplus
}
#endif

#endif
