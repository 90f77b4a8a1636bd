/* src/material.c: material checks and Muller's rate parameters β and K (MODEL.md section 3,
 * paper eqs. (3)-(4)). β is dimensionless when c is in (m/s)^-n and V in m/s; the paper's
 * "β ≈ 679, 67.9, 6.79 mm/s" are these values ×1000 (MODEL.md explains the slip). */
#include <math.h>

#include "internal.h"
#include "mft/material.h"

mft_status mft_material_check(const mft_material *m, mft_error *err) {
    MFT__RETURN_IF(m == NULL, err, MFT_ERR_INVALID, "material: NULL");
    MFT__RETURN_IF(!mft__is_positive(m->reduced_modulus_Pa), err, MFT_ERR_RANGE,
                   "material: reduced_modulus = %g Pa must be finite and > 0",
                   m->reduced_modulus_Pa);
    MFT__RETURN_IF(!mft__is_positive(m->work_of_adhesion_J_m2), err, MFT_ERR_RANGE,
                   "material: work_of_adhesion = %g J/m^2 must be finite and > 0",
                   m->work_of_adhesion_J_m2);
    MFT__RETURN_IF(!mft__is_positive(m->gent_schultz_c), err, MFT_ERR_RANGE,
                   "material: gent_schultz_c = %g must be finite and > 0", m->gent_schultz_c);
    MFT__RETURN_IF(!(isfinite(m->gent_schultz_n) && m->gent_schultz_n > 0.0 &&
                     m->gent_schultz_n <= 1.0),
                   err, MFT_ERR_RANGE, "material: gent_schultz_n = %g must be in (0, 1]",
                   m->gent_schultz_n);
    return MFT_OK;
}

double mft_beta_from_velocity(const mft_material *m, double imposed_velocity_m_s,
                              double velocity_factor) {
    if (m == NULL || !mft__is_positive(m->gent_schultz_c) || !(m->gent_schultz_n > 0.0) ||
        !(m->gent_schultz_n <= 1.0) || !mft__is_positive(imposed_velocity_m_s) ||
        !mft__is_positive(velocity_factor))
        return NAN;
    const double v_act = velocity_factor * imposed_velocity_m_s;
    return cbrt(6.0 / MFT__PI) * pow(4.0 * m->gent_schultz_c / 9.0, 1.0 / m->gent_schultz_n) *
           v_act;
}

double mft_muller_K(const mft_material *m, double radius_m, double beta) {
    if (m == NULL || !mft__is_positive(radius_m) || !mft__is_positive(beta) ||
        !mft__is_positive(m->reduced_modulus_Pa) || !mft__is_positive(m->work_of_adhesion_J_m2))
        return NAN;
    return cbrt(m->work_of_adhesion_J_m2 / (radius_m * m->reduced_modulus_Pa)) / beta;
}
