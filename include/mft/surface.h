/* mft/surface.h: the textured substrate as a list of spherical caps (asperities).
 *
 * MODEL.md section 4. A surface is a structure of arrays over asperities: position x, y [m] in
 * the pattern plane (the lens axis passes through x = y = 0), cap height h [m] and radius of
 * curvature R [m]. The smooth sample is a surface of one asperity of radius R_L at the origin
 * and runs through the same machinery as any other surface. Generators for lattice, random and
 * file surfaces build on the same object.
 * Thread safety: a surface is read-only once built and may be shared between threads. */
#ifndef MFT_SURFACE_H
#define MFT_SURFACE_H

#include <stddef.h>

#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mft_surface mft_surface;

/* Empty surface with room for capacity asperities; NULL when out of memory. */
mft_surface *mft_surface_create(size_t capacity);
/* Frees a surface; accepts NULL. */
void mft_surface_free(mft_surface *surface);

/* Appends one asperity. MFT_ERR_RANGE (with err) for a non-finite position, a height that is
 * not finite and > 0 (0 is allowed for the smooth sphere), a radius that is not finite and > 0;
 * MFT_ERR_NOMEM when the capacity is exhausted. */
mft_status mft_surface_add(mft_surface *surface, double x_m, double y_m, double height_m,
                           double radius_m, mft_error *err);

/* The smooth sample: one asperity of radius lens_radius_m at the origin, height 0. */
mft_surface *mft_surface_create_smooth(double lens_radius_m, mft_error *err);

/* Number of asperities and read-only views of the arrays (valid until the surface is freed). */
size_t mft_surface_count(const mft_surface *surface);
const double *mft_surface_x_m(const mft_surface *surface);
const double *mft_surface_y_m(const mft_surface *surface);
const double *mft_surface_height_m(const mft_surface *surface);
const double *mft_surface_radius_m(const mft_surface *surface);

#ifdef __cplusplus
}
#endif

#endif
