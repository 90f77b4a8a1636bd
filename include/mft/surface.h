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

typedef enum {
    MFT_SURFACE_SMOOTH = 0, /* one sphere of radius R_L: the smooth sample */
    MFT_SURFACE_LATTICE,    /* square network at a given density, centred on the pattern */
    MFT_SURFACE_RANDOM,     /* random sequential addition of non-overlapping caps */
    MFT_SURFACE_FILE        /* an asperity CSV (x_m,y_m,height_m,radius_m) */
} mft_surface_kind;

/* What to generate (MODEL.md section 4), SI. Heights: all height_mean_m when height_sigma_m is
 * 0, else Gaussian (mean, sigma) redrawn until positive; radii uniform in [radius_min_m,
 * radius_max_m] (all radius_min_m when they coincide). The pattern is side_m × side_m centred
 * on the lens axis (x = y = 0). */
typedef struct {
    mft_surface_kind kind;
    double side_m;
    double density_m2; /* asperities per m² */
    double height_mean_m, height_sigma_m;
    double radius_min_m, radius_max_m;
    const char *file; /* MFT_SURFACE_FILE */
} mft_surface_spec;

/* Builds a surface; seed seeds GSL's mt19937 (realization k of a scenario uses seed + k), so
 * the same spec and seed give the same asperities, bit for bit, on every machine and thread
 * count.
 *  - smooth: one asperity of radius lens_radius_m at the origin, height 0.
 *  - lattice: spacing s = 1/sqrt(density), M = floor(side/s) caps per row, positions
 *    (i − (M−1)/2) s; an error when neighbouring cap bases would overlap.
 *  - random: N = round(density × side²) caps placed uniformly by random sequential addition
 *    with non-overlapping bases (base radius sqrt(2Rh − h²)), in O(N) with a cell grid; a
 *    clear error when the density cannot be reached.
 *  - file: mft_surface_read_csv(spec->file).
 * NULL with err on failure (the message names the parameter and value, or file and line). */
mft_surface *mft_surface_generate(const mft_surface_spec *spec, double lens_radius_m,
                                  unsigned long seed, mft_error *err);

/* Reads an asperity CSV: header "x_m,y_m,height_m,radius_m", then one asperity per row.
 * Every bad row (missing or extra field, not a number, non-finite, height <= 0, radius <= 0,
 * height > 2 radius) is an error naming the file, line and field; an empty file or a header
 * with no row is an error too. */
mft_surface *mft_surface_read_csv(const char *path, mft_error *err);

/* Writes the surface as such a CSV (%.17g, exact round trip), atomically (temporary file,
 * then rename). */
mft_status mft_surface_write_csv(const mft_surface *surface, const char *path, mft_error *err);

/* Name of a surface kind ("smooth", "lattice", "random", "file"). */
const char *mft_surface_kind_name(mft_surface_kind kind);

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
