/* mft/material.h: the substrate material and the dimensionless rate parameter β.
 *
 * Units are SI: Pa, J/m^2, (m/s)^-n for the Gent–Schultz constant c. */
#ifndef MFT_MATERIAL_H
#define MFT_MATERIAL_H

#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Elastic and viscoelastic properties of the substrate (MODEL.md sections 2 and 3).
 * Gent–Schultz law: G = Δγ0 [1 + c v_c^n], v_c the contact-line receding speed. */
typedef struct {
    double reduced_modulus_Pa;     /* E* > 0 */
    double work_of_adhesion_J_m2;  /* Δγ0 > 0, quasi-static */
    double gent_schultz_c;         /* c > 0, SI units (m/s)^-n */
    double gent_schultz_n;         /* n in (0, 1] */
} mft_material;

/* Checks every field (finite, in range); fills err with the first offending field and value. */
mft_status mft_material_check(const mft_material *material, mft_error *err);

/* Muller's dimensionless rate parameter, MODEL.md section 3:
 *   β = (6/π)^(1/3) (4c/9)^(1/n) V_act,  V_act = velocity_factor · imposed velocity [m/s].
 * Returns NaN when an argument is out of range (n outside (0, 1], c or a velocity <= 0). */
double mft_beta_from_velocity(const mft_material *material, double imposed_velocity_m_s,
                              double velocity_factor);

/* Muller's K = [Δγ0/(R E*)]^(1/3) / β for a contact of radius of curvature R [m]:
 * the factor in dā/dδ̄ = K max(g, 0)^(1/n). Returns NaN on non-positive arguments. */
double mft_muller_K(const mft_material *material, double radius_m, double beta);

#ifdef __cplusplus
}
#endif

#endif
