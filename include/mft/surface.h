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
 * 0, else Gaussian (mean, sigma) redrawn until positive and at most twice the cap's radius (a
 * cap cannot be taller than its sphere); radii uniform in [radius_min_m,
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
 * count. GSL's mt19937 uses only the low 32 bits of the seed, and seed 0 is its default seed
 * 4357 (the two give the same surface).
 * Draw order (fixed): for each cap in turn (row-major for the lattice, x fastest), its radius
 * (one uniform; none when radius_min_m == radius_max_m), then its height (none when
 * height_sigma_m == 0, else gsl_ran_gaussian_ziggurat redrawn until 0 < h <= 2R: a Gaussian
 * truncated to (0, 2R]); for random, then, for each cap in turn, x and y (two uniforms) until
 * its base is clear of every cap placed before it.
 * Validation: side_m, density_m2, radius_min_m finite and > 0, radius_max_m >= radius_min_m,
 * height_sigma_m finite and >= 0, height_mean_m finite, and in (0, 2 radius_min_m] when
 * height_sigma_m is 0; with height_sigma_m > 0, a spec whose heights would fall in
 * (0, 2 radius_min_m] with probability < 0.01 is refused.
 *  - smooth: one asperity of radius lens_radius_m at the origin, height 0.
 *  - lattice: spacing s = 1/sqrt(density), M = floor(side/s + 1e-9) caps per row (an error
 *    when M = 0: the pattern holds no full cell), positions ((i − (M−1)/2) s, (j − (M−1)/2) s);
 *    each cap is checked against its earlier neighbours (sides and diagonals), an error naming
 *    both caps when their bases would overlap.
 *  - random: N = round(density × side²) caps (1 to 1e8), centres uniform in
 *    [−side/2, side/2]² (bases may overhang the border), placed by random sequential addition
 *    with non-overlapping bases (centre distance >= b_i + b_j, base radius
 *    b = sqrt(2Rh − h²)), in O(N) with a cell grid. "cannot be reached" errors: up front when
 *    N π b_min² exceeds the hexagonal packing fraction 0.907 of (side + 2 b_min)², and when a
 *    cap finds no free position in 10^4 consecutive attempts (the message says how many caps
 *    were placed). The paper's values (10 mm, 2e7 1/m², 40 ± 5 µm, 100–110 µm) are reached;
 *    that spec's limit is near 2.4e7 1/m².
 *  - file: mft_surface_read_csv(spec->file).
 * NULL with err on failure (the message names the parameter and value, or file and line);
 * nothing is left allocated. err is cleared on success. */
mft_surface *mft_surface_generate(const mft_surface_spec *spec, double lens_radius_m,
                                  unsigned long seed, mft_error *err);

/* Reads an asperity CSV: header "x_m,y_m,height_m,radius_m", then one asperity per row.
 * Every bad row (missing or extra field, not a number, non-finite, height <= 0, radius <= 0,
 * height > 2 radius) is an error naming the file, line and field; an empty file or a header
 * with no row is an error too. Accepted: LF or CRLF line endings, spaces and tabs around
 * fields and header names, a UTF-8 byte-order mark before the header, blank lines at the end
 * (not between rows), lines of any length. Numbers are strtod's syntax in the "C" locale
 * (whatever the application's locale), read in full; an overflow is an error, an underflow
 * keeps strtod's subnormal or zero. A missing file or a directory is MFT_ERR_IO with the
 * system's reason. The file is read whole into memory, then parsed by the parser of
 * mft_surface_parse_csv (one parser; messages name the file as path). NULL on failure; err is
 * cleared on success. */
mft_surface *mft_surface_read_csv(const char *path, mft_error *err);

/* The same parser on a CSV held in memory: text of len bytes, not necessarily NUL-terminated
 * (a NUL byte in it is an error naming its line, like any other malformed input); name is
 * used in messages as a file name would be ("name:7: ...", NULL: "(surface CSV)"). text may
 * be NULL when len is 0 (an empty input: an error). The text is not kept. Reentrant (the "C"
 * locale is installed for the calling thread only). NULL on failure; err is cleared on
 * success. */
mft_surface *mft_surface_parse_csv(const char *text, size_t len, const char *name,
                                   mft_error *err);

/* Writes the surface as such a CSV (%.17g in the "C" locale, LF endings: exact round trip, and
 * the same bytes for the same surface), atomically (temporary file, then rename: on failure
 * the previous file, if any, is intact). A smooth surface (height 0) is written but does not
 * read back (heights must be > 0). */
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
