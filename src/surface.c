/* src/surface.c: asperity lists as structures of arrays, their generators and their CSV form
 * (MODEL.md section 4; API and units in mft/surface.h).
 *
 * Generators (lattice, random) draw from GSL's mt19937 seeded with the caller's seed, in an
 * order fixed here once and for all, so that a spec and a seed give the same asperities bit for
 * bit:
 *   1. for each cap in turn (row-major for the lattice, index order for random): its radius
 *      R = R_min + (R_max − R_min) u (one gsl_rng_uniform; no draw when R_min == R_max), then
 *      its height (no draw when σ = 0, else gsl_ran_gaussian_ziggurat draws until 0 < h <= 2R);
 *   2. random only, for each cap in turn: x then y (two gsl_rng_uniform) until the cap's base
 *      overlaps no cap placed before it (the positions are drawn ahead in batches and their
 *      tests prepared in parallel, which changes no draw and no decision: rsa_candidate).
 * Radius before height, because the height's upper bound 2R (a cap cannot be taller than its
 * sphere) depends on it: the height is then a Gaussian truncated to (0, 2R], and no pair has to
 * be redrawn. All sizes are drawn before any position, so the placement never biases the
 * height or radius distribution, and the cell grid is sized from the actual largest base.
 * The ziggurat is used rather than the polar Box–Muller method (gsl_ran_gaussian, one log per
 * pair) because most of its draws are table look-ups and products, exactly rounded in IEEE
 * arithmetic; libm's exp and log enter only in its rare wedge and tail branches (a few per
 * cent of draws). Everything else here is +, −, ×, ÷, sqrt, floor and round, so bit identity
 * between machines rests only on their libm agreeing on those exp/log values.
 *
 * The cap base radius is b = sqrt(h (2R − h)) (= sqrt(2Rh − h²), written so that it cannot go
 * negative by rounding when h = 2R). Random sequential addition rejects a position when the
 * centre distance d of any earlier cap satisfies d² < (b_i + b_j)²; a uniform cell grid of cell
 * size >= 2 b_max makes each test look at 3×3 cells only, O(N) on average.
 *
 * CSV files are read and written in the "C" numeric locale for the calling thread only
 * (uselocale), like scenario files, so an application's setlocale() cannot change '.' to ','. */
#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "internal.h"
#include "mft/surface.h"

#ifdef _OPENMP
#include <omp.h>
#endif

struct mft_surface {
    size_t count, capacity;
    double *x_m, *y_m, *height_m, *radius_m;
    void *arrays; /* theirs: one allocation (surface_arrays) */
};

/* Largest number of asperities a generator or a file may produce (memory: 4 doubles each plus
 * the generator's work arrays; 1e8 caps is already ~5 GB). */
#define SURFACE_MAX_COUNT 1e8
/* floor(side/s + LATTICE_COUNT_TOLERANCE): a side that is an exact multiple of the spacing,
 * up to rounding of 1/sqrt(density), gives the full count (1 mm at 1e8 1/m^2: 10, not 9). */
#define LATTICE_COUNT_TOLERANCE 1e-9
/* Random sequential addition gives up on a cap after this many rejected positions in a row:
 * at that point less than ~1e-4 of the pattern is still available to its centre, i.e. the
 * pattern is close to jamming (≈ 0.547 area fraction for equal disks), and trying on would
 * cost more than it can bring. */
#define RSA_MAX_ATTEMPTS 10000
/* Densest packing of equal disks in the plane, π/(2√3) (Thue): above it no placement exists. */
#define HEX_PACKING_FRACTION 0.90689968211710892
/* A Gaussian height is redrawn until 0 < h <= 2R; a spec whose acceptance probability (for
 * R = R_min) is below HEIGHT_ACCEPT_MIN is refused up front, and HEIGHT_MAX_DRAWS bounds the
 * redraws of one cap: with p >= 0.01 failing by chance has probability <= 0.99^1e4 ≈ 2e-44. */
#define HEIGHT_ACCEPT_MIN 0.01
#define HEIGHT_MAX_DRAWS 10000
/* Relative margin of the grid's cell size over 2 b_max (many ulps, still negligible). */
#define GRID_MARGIN 1e-9
/* A grid cell holds no cap yet. */
#define CELL_EMPTY SIZE_MAX
/* Unit scales for messages. */
#define UM_PER_M 1e6
#define MM_PER_M 1e3

/* ---- the object --------------------------------------------------------------------------- */

/* Moves the asperities into new arrays of cap entries (one large allocation: huge pages for
 * the placement's and the contact's random reads); on failure s is untouched. */
static int surface_arrays(mft_surface *s, size_t cap) {
    enum { ARRAYS = 4 };
    const size_t size[ARRAYS] = {sizeof(double), sizeof(double), sizeof(double), sizeof(double)};
    size_t at[ARRAYS];
    char *block = mft__alloc_arrays(cap, ARRAYS, size, at);
    if (block == NULL) return 0;
    double *const to[ARRAYS] = {(double *)(block + at[0]), (double *)(block + at[1]),
                                (double *)(block + at[2]), (double *)(block + at[3])};
    const double *const from[ARRAYS] = {s->x_m, s->y_m, s->height_m, s->radius_m};
    for (int k = 0; k < ARRAYS && s->count > 0; ++k)
        memcpy(to[k], from[k], s->count * sizeof(double));
    free(s->arrays);
    s->arrays = block;
    s->x_m = to[0];
    s->y_m = to[1];
    s->height_m = to[2];
    s->radius_m = to[3];
    s->capacity = cap;
    return 1;
}

mft_surface *mft_surface_create(size_t capacity) {
    mft_surface *s = calloc(1, sizeof *s);
    if (s == NULL) return NULL;
    if (!surface_arrays(s, capacity ? capacity : 1)) {
        free(s);
        return NULL;
    }
    return s;
}

void mft_surface_free(mft_surface *s) {
    if (s == NULL) return;
    free(s->arrays);
    free(s);
}

/* Room for at least need asperities (doubling). On failure the capacity is unchanged. */
static int surface_reserve(mft_surface *s, size_t need) {
    if (need <= s->capacity) return 1;
    size_t cap = s->capacity;
    while (cap < need) {
        if (cap > SIZE_MAX / 2 / sizeof(double)) return 0;
        cap *= 2;
    }
    return surface_arrays(s, cap);
}

mft_status mft_surface_add(mft_surface *s, double x_m, double y_m, double height_m,
                           double radius_m, mft_error *err) {
    MFT__RETURN_IF(s == NULL, err, MFT_ERR_INVALID, "surface: NULL");
    MFT__RETURN_IF(!isfinite(x_m) || !isfinite(y_m), err, MFT_ERR_RANGE,
                   "surface: asperity position (%g m, %g m) is not finite", x_m, y_m);
    MFT__RETURN_IF(!(isfinite(height_m) && height_m >= 0.0), err, MFT_ERR_RANGE,
                   "surface: asperity height %g m must be finite and >= 0", height_m);
    MFT__RETURN_IF(!mft__is_positive(radius_m), err, MFT_ERR_RANGE,
                   "surface: asperity radius %g m must be finite and > 0", radius_m);
    MFT__RETURN_IF(s->count >= s->capacity, err, MFT_ERR_NOMEM,
                   "surface: capacity of %zu asperities exhausted", s->capacity);
    const size_t i = s->count++;
    s->x_m[i] = x_m;
    s->y_m[i] = y_m;
    s->height_m[i] = height_m;
    s->radius_m[i] = radius_m;
    return MFT_OK;
}

mft_surface *mft_surface_create_smooth(double lens_radius_m, mft_error *err) {
    mft_surface *s = mft_surface_create(1);
    if (s == NULL) {
        mft__error_set(err, MFT_ERR_NOMEM, "surface: out of memory");
        return NULL;
    }
    if (mft_surface_add(s, 0.0, 0.0, 0.0, lens_radius_m, err) != MFT_OK) {
        mft_surface_free(s);
        return NULL;
    }
    return s;
}

size_t mft_surface_count(const mft_surface *s) { return s->count; }
const double *mft_surface_x_m(const mft_surface *s) { return s->x_m; }
const double *mft_surface_y_m(const mft_surface *s) { return s->y_m; }
const double *mft_surface_height_m(const mft_surface *s) { return s->height_m; }
const double *mft_surface_radius_m(const mft_surface *s) { return s->radius_m; }

const char *mft_surface_kind_name(mft_surface_kind kind) {
    switch (kind) {
    case MFT_SURFACE_SMOOTH: return "smooth";
    case MFT_SURFACE_LATTICE: return "lattice";
    case MFT_SURFACE_RANDOM: return "random";
    case MFT_SURFACE_FILE: return "file";
    }
    return "unknown";
}

/* ---- generators ---------------------------------------------------------------------------- */

/* Base radius of a cap of height h on a sphere of radius R (0 < h <= 2R). */
static double base_radius(double height_m, double radius_m) {
    return sqrt(height_m * (2.0 * radius_m - height_m));
}

/* Standard normal CDF, from libm's erfc (used only for the a-priori height check). */
static double normal_cdf(double z) { return 0.5 * erfc(-z / sqrt(2.0)); }

/* Checks the fields lattice and random use; messages name the parameter and its value. */
static mft_status validate_generated(const mft_surface_spec *sp, mft_error *err) {
    MFT__RETURN_IF(!mft__is_positive(sp->side_m), err, MFT_ERR_RANGE,
                   "surface: side = %g m must be finite and > 0", sp->side_m);
    MFT__RETURN_IF(!mft__is_positive(sp->density_m2), err, MFT_ERR_RANGE,
                   "surface: density = %g 1/m^2 must be finite and > 0", sp->density_m2);
    MFT__RETURN_IF(!isfinite(sp->height_mean_m), err, MFT_ERR_RANGE,
                   "surface: height_mean = %g m must be finite", sp->height_mean_m);
    MFT__RETURN_IF(!(isfinite(sp->height_sigma_m) && sp->height_sigma_m >= 0.0), err,
                   MFT_ERR_RANGE, "surface: height_sigma = %g m must be finite and >= 0",
                   sp->height_sigma_m);
    MFT__RETURN_IF(!mft__is_positive(sp->radius_min_m), err, MFT_ERR_RANGE,
                   "surface: radius_min = %g m must be finite and > 0", sp->radius_min_m);
    MFT__RETURN_IF(!(isfinite(sp->radius_max_m) && sp->radius_max_m >= sp->radius_min_m), err,
                   MFT_ERR_RANGE, "surface: radius_max = %g m must be finite and >= radius_min "
                   "= %g m", sp->radius_max_m, sp->radius_min_m);
    const double h = sp->height_mean_m, sigma = sp->height_sigma_m, r_min = sp->radius_min_m;
    if (sigma == 0.0) {
        MFT__RETURN_IF(!(h > 0.0), err, MFT_ERR_RANGE,
                       "surface: height_mean = %g m must be > 0 when height_sigma = 0", h);
        MFT__RETURN_IF(h > 2.0 * r_min, err, MFT_ERR_RANGE,
                       "surface: height_mean = %g m is more than twice radius_min = %g m (a "
                       "cap cannot be taller than its sphere)", h, r_min);
    } else {
        /* Probability that one Gaussian draw is in (0, 2 R_min]: the redraw loop's acceptance
         * rate at worst. Refused when redrawing would be the rule rather than the exception. */
        const double p = normal_cdf((2.0 * r_min - h) / sigma) - normal_cdf(-h / sigma);
        MFT__RETURN_IF(!(p >= HEIGHT_ACCEPT_MIN), err, MFT_ERR_RANGE,
                       "surface: heights Gaussian(height_mean = %g m, height_sigma = %g m) fall "
                       "in (0, 2 radius_min = %g m] with probability %.3g only (< %g): a cap "
                       "height must be > 0 and at most twice its radius", h, sigma,
                       2.0 * r_min, p, HEIGHT_ACCEPT_MIN);
    }
    return MFT_OK;
}

/* Draw order step 1 for one cap: radius, then height (see the file's header). */
static mft_status draw_cap(gsl_rng *rng, const mft_surface_spec *sp, double *height_m,
                           double *radius_m, mft_error *err) {
    double r = sp->radius_min_m;
    if (sp->radius_max_m > sp->radius_min_m) {
        r = sp->radius_min_m + (sp->radius_max_m - sp->radius_min_m) * gsl_rng_uniform(rng);
        if (r > sp->radius_max_m) r = sp->radius_max_m; /* rounding of the difference */
    }
    *radius_m = r;
    if (sp->height_sigma_m == 0.0) {
        *height_m = sp->height_mean_m;
        return MFT_OK;
    }
    for (int k = 0; k < HEIGHT_MAX_DRAWS; ++k) {
        const double h = sp->height_mean_m + gsl_ran_gaussian_ziggurat(rng, sp->height_sigma_m);
        if (h > 0.0 && h <= 2.0 * r) {
            *height_m = h;
            return MFT_OK;
        }
    }
    return mft__error_set(err, MFT_ERR_NUMERIC,
                          "surface: no height in (0, 2R = %g m] after %d Gaussian draws "
                          "(height_mean = %g m, height_sigma = %g m)",
                          2.0 * r, HEIGHT_MAX_DRAWS, sp->height_mean_m, sp->height_sigma_m);
}

/* The neighbours placed before cap (i, j), as (di, dj): left, lower-left, lower, lower-right. */
static const int lattice_earlier[4][2] = {{-1, 0}, {-1, -1}, {0, -1}, {1, -1}};

/* Square network, row-major (j = row along y, i = column along x). Each cap is checked,
 * exactly, against the four neighbours placed before it (left, lower-left, lower, lower-right):
 * the diagonals are needed too (a big cap between two small side neighbours can still reach
 * the diagonal one), and once every adjacent pair is clear every base is smaller than the
 * spacing s, so caps two or more cells apart (distance >= 2s) cannot touch. */
static mft_surface *generate_lattice(const mft_surface_spec *sp, gsl_rng *rng,
                                     mft_error *err) {
    const double s = 1.0 / sqrt(sp->density_m2);
    const double m_real = floor(sp->side_m / s + LATTICE_COUNT_TOLERANCE);
    if (m_real < 1.0) {
        mft__error_set(err, MFT_ERR_RANGE,
                       "surface: lattice spacing 1/sqrt(density) = %g um (density = %g 1/m^2) "
                       "is larger than side = %g mm: the pattern holds no full cell",
                       s * UM_PER_M, sp->density_m2, sp->side_m * MM_PER_M);
        return NULL;
    }
    if (m_real * m_real > SURFACE_MAX_COUNT) {
        mft__error_set(err, MFT_ERR_RANGE,
                       "surface: lattice of %.0f x %.0f caps (density = %g 1/m^2, side = %g mm) "
                       "exceeds %g asperities", m_real, m_real, sp->density_m2,
                       sp->side_m * MM_PER_M, SURFACE_MAX_COUNT);
        return NULL;
    }
    const size_t m = (size_t)m_real;
    mft_surface *surf = mft_surface_create(m * m);
    double *base = malloc(m * m * sizeof *base);
    if (surf == NULL || base == NULL) {
        mft__error_set(err, MFT_ERR_NOMEM, "surface: out of memory for %zu lattice caps",
                       m * m);
        goto fail;
    }
    const double centre = 0.5 * (double)(m - 1);
    for (size_t j = 0; j < m; ++j) {
        for (size_t i = 0; i < m; ++i) {
            const size_t k = j * m + i;
            double h, r;
            if (draw_cap(rng, sp, &h, &r, err) != MFT_OK) goto fail;
            surf->x_m[k] = ((double)i - centre) * s;
            surf->y_m[k] = ((double)j - centre) * s;
            surf->height_m[k] = h;
            surf->radius_m[k] = r;
            base[k] = base_radius(h, r);
            for (int q = 0; q < 4; ++q) {
                const int di = lattice_earlier[q][0], dj = lattice_earlier[q][1];
                if ((di < 0 && i == 0) || (dj < 0 && j == 0) || (di > 0 && i + 1 == m))
                    continue;
                const size_t in = di < 0 ? i - 1 : di > 0 ? i + 1 : i;
                const size_t jn = dj < 0 ? j - 1 : j;
                const size_t n = jn * m + in;
                const double dx = surf->x_m[k] - surf->x_m[n], dy = surf->y_m[k] - surf->y_m[n];
                const double reach = base[k] + base[n];
                if (dx * dx + dy * dy < reach * reach) {
                    mft__error_set(err, MFT_ERR_RANGE,
                                   "surface: lattice caps overlap: cap (%zu, %zu) (radius %g um,"
                                   " height %g um, base radius %g um) and cap (%zu, %zu) (base "
                                   "radius %g um) need %g um between centres, they are %g um "
                                   "apart (density = %g 1/m^2, spacing %g um)",
                                   i, j, r * UM_PER_M, h * UM_PER_M, base[k] * UM_PER_M, in, jn,
                                   base[n] * UM_PER_M, reach * UM_PER_M,
                                   sqrt(dx * dx + dy * dy) * UM_PER_M, sp->density_m2,
                                   s * UM_PER_M);
                    goto fail;
                }
            }
        }
    }
    surf->count = m * m;
    free(base);
    return surf;
fail:
    free(base);
    mft_surface_free(surf);
    return NULL;
}

/* Grid cell index (clamped) of a coordinate in [−side/2, side/2]. */
static size_t cell_of(double coord_m, double half_side_m, double cell_m, size_t cells) {
    const double t = floor((coord_m + half_side_m) / cell_m);
    if (!(t > 0.0)) return 0;
    if (t >= (double)cells) return cells - 1;
    return (size_t)t;
}

/* A placed cap as the overlap test reads it, in one place in memory, and the next cap of its
 * grid cell's list. */
typedef struct {
    double x_m, y_m, base_m;
    size_t next;
} placed_cap;

/* The exact grid is each cell's list of caps through placed_cap.next, the last placed first:
 * heads[c], CELL_EMPTY for none. Only the rare near ties (rsa_clear) read it: the clearances
 * read the grid of fast cells below. */

/* Cap p overlaps the base of radius b at (x, y). */
static int overlaps(const placed_cap *p, double x, double y, double b) {
    const double dx = x - p->x_m, dy = y - p->y_m, reach = b + p->base_m;
    return dx * dx + dy * dy < reach * reach;
}

/* No cap of the list from `head` overlaps the base of radius b at (x, y). */
static int is_clear(const placed_cap *placed, size_t head, double x, double y, double b) {
    for (size_t q = head; q != CELL_EMPTY; q = placed[q].next)
        if (overlaps(&placed[q], x, y, b)) return 0;
    return 1;
}

/* The grid again for the clearances (rsa_clearance), in 16 bytes a cell: its first two caps
 * inline, in fixed point (the centre from the cell's corner in units of cell/FAST_UNITS, the
 * base in units of b_max/FAST_UNITS), and from its third on its list (which visits the first
 * two again: harmless, and rare). At 2e7 caps per m² a cell holds 0.7 caps on average and
 * often two: with one inline, the second was a dependent miss into placed[] (half the
 * clearances' time at 10^6 caps). A row of three cells is 48 bytes, one or two cache lines
 * (the clearances wait on the lines they ask for: 16 bytes a cell put the placement ~7 % ahead
 * of 32, single precision). The clearances then err by at most CLEARANCE_ERROR (cell + b_max):
 * each offset is rounded by half a unit (√2 of it for the distance), the base by half its
 * unit; the placement adds that to its margin, so the decisions stay exact. A cap's index
 * fits in `more` since a pattern has at most SURFACE_MAX_COUNT < 2^32 caps. */
#define FAST_UNITS 65534.0   /* 65535: an empty slot */
#define FAST_EMPTY UINT16_MAX
#define FAST_NONE UINT32_MAX /* no third cap */
typedef struct {
    uint16_t dx[2], dy[2], base[2]; /* base FAST_EMPTY: the slot is empty */
    uint32_t more;                  /* its list from the third cap, or FAST_NONE */
} fast_cell;
#define CLEARANCE_ERROR (2.0 / FAST_UNITS)

/* The corner of cell column or row i: where a fast_cell's offsets start. */
static double cell_corner(size_t i, double half, double cell) { return -half + (double)i * cell; }

/* v in [0, range] in units of range/FAST_UNITS, rounded (half up) and clamped. */
static uint16_t fast_units(double v, double range) {
    const double q = v / range * FAST_UNITS + 0.5;
    return (uint16_t)(q > 0.0 ? q < FAST_UNITS ? q : FAST_UNITS : 0.0);
}

/* Cap k (already in placed) into grid cell c of both grids. */
static void cell_add(placed_cap *placed, size_t *heads, fast_cell *fast, size_t g, double half,
                     double cell, double b_max, size_t c, size_t k) {
    fast_cell *fc = &fast[c];
    const int slot = heads[c] == CELL_EMPTY ? 0 : fc->base[1] == FAST_EMPTY ? 1 : 2;
    if (slot < 2) {
        fc->dx[slot] = fast_units(placed[k].x_m - cell_corner(c % g, half, cell), cell);
        fc->dy[slot] = fast_units(placed[k].y_m - cell_corner(c / g, half, cell), cell);
        fc->base[slot] = fast_units(placed[k].base_m, b_max);
    }
    placed[k].next = heads[c];
    heads[c] = k;
    if (slot == 2) fc->more = (uint32_t)k;
}

/* Asks for grid cell c of both grids, to be written (cell_add) CELL_ADD_PREFETCH caps ahead: a
 * batch's caps enter the grids in order while the other thread waits, and each cell is a miss
 * at 10^6 caps (the placement ~9 % faster). */
#define CELL_ADD_PREFETCH 16
static void cell_prefetch(const size_t *heads, const fast_cell *fast, size_t c) {
#if defined(__GNUC__)
    __builtin_prefetch(&heads[c], 1);
    __builtin_prefetch(&fast[c], 1);
#else
    (void)heads;
    (void)fast;
    (void)c;
#endif
}

/* A candidate position drawn ahead of its placement, its cell, and its clearance: the largest
 * base radius it would take among the caps placed before the batch before its own, min
 * (d − b_q) over them (+∞ if none is near; any value below b_min once it is below, since no
 * cap fits then). Computing the clearances is the placement's costly part (each reads a few
 * cache lines at random); it is done for RSA_BATCH candidates at once, in parallel, while the
 * batch before is decided, and the placement then takes the candidates in order exactly as
 * sequential addition does: a base below the clearance by more than RSA_CLEARANCE_MARGIN·b_max
 * fits (unless a cap placed from its batch or the one before is in the way), one above it by
 * as much does not, and the rare ones in between are tested exactly as before (rsa_clear).
 * The pattern is the same bits for any number of threads and as one candidate at a time. */
#define RSA_BATCH 4096
#define RSA_CLEARANCE_MARGIN 1e-9 /* rounding in d − b_q is ~1e-16 of it */
#define RSA_PARALLEL_CAPS 20000   /* fewer caps: the batch is too small to share */

typedef struct {
    double x_m, y_m, clearance_m;
    size_t cx, cy;
} rsa_candidate;

/* The cells around candidate cd's (3×3 within the g × g grid): [*x0, *x1] × [*y0, *y1]. */
static void around(const rsa_candidate *cd, size_t g, size_t *x0, size_t *x1, size_t *y0,
                   size_t *y1) {
    *x0 = cd->cx > 0 ? cd->cx - 1 : 0;
    *x1 = cd->cx + 1 < g ? cd->cx + 1 : g - 1;
    *y0 = cd->cy > 0 ? cd->cy - 1 : 0;
    *y1 = cd->cy + 1 < g ? cd->cy + 1 : g - 1;
}

/* The caps placed from one batch, by cell: an open-addressing table of (cell, first cap) with
 * RSA_BATCH_SLOTS slots (a power of two, twice the batch), the caps' own chain in next and
 * their cells in cap_cell (both indexed from the batch's first cap); a bit a grid cell in
 * occupied says whether the table holds it, so that the decisions' nine cells a table (most
 * of them empty) cost a bit each, not a hashed look-up. */
#define RSA_BATCH_SLOTS (2 * RSA_BATCH)
typedef struct {
    size_t cell[RSA_BATCH_SLOTS], first[RSA_BATCH_SLOTS];
    size_t used[RSA_BATCH], used_count;
    size_t first_cap, next[RSA_BATCH], cap_cell[RSA_BATCH];
    uint64_t *occupied; /* g × g bits */
} batch_cells;

/* The two batches' tables (NULL: nothing). */
static void batch_cells_free(batch_cells *bc) {
    if (bc == NULL) return;
    for (int t = 0; t < 2; ++t) free(bc[t].occupied);
    free(bc);
}

static int batch_cells_holds(const batch_cells *bc, size_t cell) {
    return (int)((bc->occupied[cell >> 6] >> (cell & 63)) & 1u);
}

static void batch_cells_clear(batch_cells *bc, size_t first_cap) {
    for (size_t u = 0; u < bc->used_count; ++u) {
        const size_t cell = bc->cell[bc->used[u]];
        bc->occupied[cell >> 6] &= ~((uint64_t)1 << (cell & 63));
        bc->cell[bc->used[u]] = CELL_EMPTY;
    }
    bc->used_count = 0;
    bc->first_cap = first_cap;
}

static size_t batch_cells_slot(const batch_cells *bc, size_t cell) {
    size_t h = (size_t)((cell * 0x9E3779B97F4A7C15ULL) >> 20) & (RSA_BATCH_SLOTS - 1);
    while (bc->cell[h] != CELL_EMPTY && bc->cell[h] != cell) h = (h + 1) & (RSA_BATCH_SLOTS - 1);
    return h;
}

static void batch_cells_add(batch_cells *bc, size_t cell, size_t cap) {
    const size_t h = batch_cells_slot(bc, cell);
    if (bc->cell[h] == CELL_EMPTY) {
        bc->cell[h] = cell;
        bc->first[h] = CELL_EMPTY;
        bc->used[bc->used_count++] = h;
        bc->occupied[cell >> 6] |= (uint64_t)1 << (cell & 63);
    }
    bc->next[cap - bc->first_cap] = bc->first[h];
    bc->cap_cell[cap - bc->first_cap] = cell;
    bc->first[h] = cap;
}

/* No cap placed from the batch in `cell` overlaps the base of radius b at (x, y). */
static int batch_clear(const batch_cells *bc, const placed_cap *placed, size_t cell, double x,
                       double y, double b) {
    if (!batch_cells_holds(bc, cell)) return 1;
    const size_t h = batch_cells_slot(bc, cell);
    for (size_t q = bc->first[h]; q != CELL_EMPTY; q = bc->next[q - bc->first_cap])
        if (overlaps(&placed[q], x, y, b)) return 0;
    return 1;
}

/* The clearance d − b_q of the base at (x, y) from cap q, tightened into *clearance; whether it
 * fell below enough_m (the candidate fits no cap). */
static int tighten(double x, double y, double qx, double qy, double qb, double enough_m,
                   double *clearance) {
    const double dx = x - qx, dy = y - qy, c = sqrt(dx * dx + dy * dy) - qb;
    /* not fmin: libm's is a call here (no NaN can occur), and it spilled the loop's registers
     * (the placement ~5 % faster at 10^6 caps) */
    if (c < *clearance) *clearance = c;
    return *clearance < enough_m;
}

static double rsa_clearance(const placed_cap *placed, const fast_cell *cells, size_t g,
                            double half, double cell, double b_max, const rsa_candidate *cd,
                            double enough_m) {
    const double unit = cell / FAST_UNITS, b_unit = b_max / FAST_UNITS;
    double clearance = INFINITY;
    size_t x0, x1, y0, y1;
    around(cd, g, &x0, &x1, &y0, &y1);
    /* the own cell first: most candidates that fit no cap are told there */
    for (int pass = 0; pass < 2; ++pass)
        for (size_t jy = y0; jy <= y1; ++jy)
            for (size_t ix = x0; ix <= x1; ++ix) {
                if ((ix == cd->cx && jy == cd->cy) != (pass == 0)) continue;
                const fast_cell *fc = &cells[jy * g + ix];
                if (fc->base[0] == FAST_EMPTY) continue;
                const double ox = cell_corner(ix, half, cell), oy = cell_corner(jy, half, cell);
                for (int q = 0; q < 2 && fc->base[q] != FAST_EMPTY; ++q)
                    if (tighten(cd->x_m, cd->y_m, ox + fc->dx[q] * unit, oy + fc->dy[q] * unit,
                                fc->base[q] * b_unit, enough_m, &clearance))
                        return clearance; /* fits no cap */
                if (fc->more == FAST_NONE) continue;
                for (size_t q = fc->more; q != CELL_EMPTY; q = placed[q].next)
                    if (tighten(cd->x_m, cd->y_m, placed[q].x_m, placed[q].y_m,
                                placed[q].base_m, enough_m, &clearance))
                        return clearance;
            }
    return clearance;
}

/* Asks for the three rows of cells candidate cd's clearance will read (RSA_PREFETCH candidates
 * ahead: the misses of several candidates then overlap). */
#define RSA_PREFETCH 8
static void rsa_prefetch(const fast_cell *cells, size_t g, const rsa_candidate *cd) {
#if defined(__GNUC__)
    size_t x0, x1, y0, y1;
    around(cd, g, &x0, &x1, &y0, &y1);
    for (size_t jy = y0; jy <= y1; ++jy) {
        __builtin_prefetch(&cells[jy * g + x0]);
        __builtin_prefetch(&cells[jy * g + x1]);
    }
#else
    (void)cells;
    (void)g;
    (void)cd;
#endif
}

/* Whether the base b at candidate cd of batch B overlaps no cap placed so far. Its clearance
 * was computed against the caps of the batches before B − 1 (in the grid then); those of
 * batch B − 1 are now in the grid and in prev, those of batch B in cur. A base below the
 * clearance by more than the margin meets none of the first: prev and cur are tested; one
 * above it by as much meets one; one in between is tested exactly against the grid and cur. */
static int rsa_clear(const placed_cap *placed, const size_t *heads, size_t g,
                     const batch_cells *prev, const batch_cells *cur, const rsa_candidate *cd,
                     double b, double margin) {
    if (b >= cd->clearance_m + margin) return 0;
    const int tie = b > cd->clearance_m - margin;
    size_t x0, x1, y0, y1;
    around(cd, g, &x0, &x1, &y0, &y1);
    for (size_t jy = y0; jy <= y1; ++jy)
        for (size_t ix = x0; ix <= x1; ++ix) {
            const size_t c = jy * g + ix;
            if (tie ? !is_clear(placed, heads[c], cd->x_m, cd->y_m, b)
                    : !batch_clear(prev, placed, c, cd->x_m, cd->y_m, b))
                return 0;
            if (!batch_clear(cur, placed, c, cd->x_m, cd->y_m, b)) return 0;
        }
    return 1;
}

/* A batch of candidate positions, x then y, in draw order (their cells: rsa_clearances), made
 * known RSA_CLAIM at a time: *drawn, the candidates drawn so far. */
#define RSA_CLAIM 256
static void rsa_draw(gsl_rng *rng, double side, rsa_candidate *batch, size_t *drawn) {
    for (size_t j0 = 0; j0 < RSA_BATCH; j0 += RSA_CLAIM) {
        for (size_t j = j0; j < j0 + RSA_CLAIM && j < RSA_BATCH; ++j) {
            batch[j].x_m = (gsl_rng_uniform(rng) - 0.5) * side;
            batch[j].y_m = (gsl_rng_uniform(rng) - 0.5) * side;
        }
#pragma omp atomic write seq_cst
        *drawn = j0 + RSA_CLAIM < RSA_BATCH ? j0 + RSA_CLAIM : RSA_BATCH;
    }
}

static void rsa_cell(rsa_candidate *cd, double half, double cell, size_t g) {
    cd->cx = cell_of(cd->x_m, half, cell, g);
    cd->cy = cell_of(cd->y_m, half, cell, g);
}

/* The cells and clearances of a batch, RSA_CLAIM candidates at a time for whichever thread
 * claims them next (*claimed: the first not claimed), once drawn (*drawn, rsa_draw: a thread
 * that has decided its batch starts on the candidates drawn while the other draws the rest),
 * prefetched RSA_PREFETCH ahead within a claim. */
static void rsa_clearances(const placed_cap *placed, const fast_cell *cells, size_t g,
                           double half, double cell, double b_max, rsa_candidate *batch,
                           double enough_m, size_t *claimed, const size_t *drawn) {
    for (;;) {
        size_t j0;
#pragma omp atomic capture
        {
            j0 = *claimed;
            *claimed += RSA_CLAIM;
        }
        if (j0 >= RSA_BATCH) return;
        const size_t j1 = j0 + RSA_CLAIM < RSA_BATCH ? j0 + RSA_CLAIM : RSA_BATCH;
        for (size_t ready = 0; ready < j1;) {
#pragma omp atomic read seq_cst
            ready = *drawn;
        }
        for (size_t j = j0; j < j1 && j < j0 + RSA_PREFETCH; ++j) {
            rsa_cell(&batch[j], half, cell, g);
            rsa_prefetch(cells, g, &batch[j]);
        }
        for (size_t j = j0; j < j1; ++j) {
            if (j + RSA_PREFETCH < j1) {
                rsa_cell(&batch[j + RSA_PREFETCH], half, cell, g);
                rsa_prefetch(cells, g, &batch[j + RSA_PREFETCH]);
            }
            batch[j].clearance_m =
                rsa_clearance(placed, cells, g, half, cell, b_max, &batch[j], enough_m);
        }
    }
}

/* Random sequential addition (draw order in the file's header). */
static mft_surface *generate_random(const mft_surface_spec *sp, gsl_rng *rng, double tie_margin,
                                    mft_error *err) {
    const double side = sp->side_m, half = 0.5 * side;
    const double n_real = round(sp->density_m2 * side * side);
    if (!(n_real >= 1.0)) {
        mft__error_set(err, MFT_ERR_RANGE,
                       "surface: density = %g 1/m^2 on a %g mm pattern gives round(density x "
                       "side^2) = 0 caps", sp->density_m2, side * MM_PER_M);
        return NULL;
    }
    if (n_real > SURFACE_MAX_COUNT) {
        mft__error_set(err, MFT_ERR_RANGE,
                       "surface: density = %g 1/m^2 on a %g mm pattern gives %.0f caps, more "
                       "than %g", sp->density_m2, side * MM_PER_M, n_real, SURFACE_MAX_COUNT);
        return NULL;
    }
    const size_t n = (size_t)n_real;
    mft_surface *surf = mft_surface_create(n);
    double *base = mft__alloc_large(n * sizeof *base);
    placed_cap *placed = mft__alloc_large(n * sizeof *placed);
    rsa_candidate *batch = malloc(2 * RSA_BATCH * sizeof *batch); /* two batches */
    batch_cells *bc = malloc(2 * sizeof *bc);                    /* their placed caps */
    if (bc != NULL) bc[0].occupied = bc[1].occupied = NULL;
    size_t *heads = NULL;
    fast_cell *fast = NULL;
    if (surf == NULL || base == NULL || placed == NULL || batch == NULL || bc == NULL) goto nomem;
    for (int t = 0; t < 2; ++t) {
        for (size_t h = 0; h < RSA_BATCH_SLOTS; ++h) bc[t].cell[h] = CELL_EMPTY;
        bc[t].used_count = 0;
        bc[t].first_cap = 0;
    }

    /* step 1: all sizes */
    double b_min = HUGE_VAL, b_max = 0.0;
    for (size_t k = 0; k < n; ++k) {
        if (draw_cap(rng, sp, &surf->height_m[k], &surf->radius_m[k], err) != MFT_OK)
            goto fail;
        base[k] = base_radius(surf->height_m[k], surf->radius_m[k]);
        if (base[k] < b_min) b_min = base[k];
        if (base[k] > b_max) b_max = base[k];
    }

    /* Necessary condition: shrunk to b_min, the bases are equal disks packed in the square
     * their centres span, enlarged by b_min on each side (caps may overhang the border). */
    const double hull = side + 2.0 * b_min;
    const double fraction = n_real * MFT__PI * b_min * b_min / (hull * hull);
    if (fraction > HEX_PACKING_FRACTION) {
        mft__error_set(err, MFT_ERR_RANGE,
                       "surface: density %g 1/m^2 cannot be reached with non-overlapping caps "
                       "of base radius at least %g um in a %g mm pattern: %zu caps would cover "
                       "a packing fraction %.3g of it (with the overhang at the border), above "
                       "the hexagonal packing limit %.3f",
                       sp->density_m2, b_min * UM_PER_M, side * MM_PER_M, n, fraction,
                       HEX_PACKING_FRACTION);
        goto fail;
    }

    /* Cells of size side/g >= 2 b_max (with a margin, so that rounding in the cell size and
     * in the cell index can never put two touching caps two cells apart), and no more cells
     * than caps (tiny caps would otherwise ask for a huge, mostly empty grid; bigger cells
     * stay correct). */
    double g_real = floor(side / (2.0 * b_max * (1.0 + GRID_MARGIN))); /* +inf if b_max = 0 */
    const double g_cap = ceil(sqrt(n_real));
    if (!(g_real <= g_cap)) g_real = g_cap;
    if (g_real < 1.0) g_real = 1.0;
    const size_t g = (size_t)g_real;
    const double cell = side / g_real;
    /* aligned to cache lines: a row of three fast cells then spans one or two */
    heads = mft__alloc_large(g * g * sizeof *heads);
    fast = mft__alloc_large(g * g * sizeof *fast);
    for (int t = 0; t < 2; ++t) bc[t].occupied = calloc((g * g + 63) / 64, sizeof(uint64_t));
    if (heads == NULL || fast == NULL || bc[0].occupied == NULL || bc[1].occupied == NULL)
        goto nomem;
    /* in parallel: the first touch of the grids' pages (36 MB at 10^6 caps) is the kernel's
     * zeroing them, on the thread that touches them */
    const int parallel = n >= RSA_PARALLEL_CAPS;
#pragma omp parallel for schedule(static) if (parallel)
    for (size_t c = 0; c < g * g; ++c) {
        heads[c] = CELL_EMPTY;
        fast[c] = (fast_cell){{0, 0}, {0, 0}, {FAST_EMPTY, FAST_EMPTY}, FAST_NONE};
    }

    /* step 2: positions, from candidates drawn RSA_BATCH at a time (rsa_clearance). While
     * batch B is decided in order, the next one is drawn and its clearances computed against
     * the grid, which holds the caps of the batches before B (batch B − 1's are added when B
     * starts; B's own wait in bc): the decisions' serial part overlaps the parallel one. */
    /* the clearances' rounding (fast_cell) widens the decisions' margin */
    const double margin = tie_margin * b_max + CLEARANCE_ERROR * (cell + b_max);
    const double enough_m = b_min - margin;
    size_t claimed = 0, drawn = 0;
    rsa_draw(rng, side, batch, &drawn);
#pragma omp parallel if (parallel)
    rsa_clearances(placed, fast, g, half, cell, b_max, batch, enough_m, &claimed, &drawn);
    size_t k = 0;
    int attempts = 0, failed = 0;
    for (size_t B = 0; k < n; ++B) {
        rsa_candidate *cur_batch = batch + (B & 1) * RSA_BATCH;
        rsa_candidate *next_batch = batch + ((B + 1) & 1) * RSA_BATCH;
        batch_cells *prev = &bc[(B + 1) & 1], *cur = &bc[B & 1];
        for (size_t q = prev->first_cap; q < k; ++q) {
            if (q + CELL_ADD_PREFETCH < k)
                cell_prefetch(heads, fast, prev->cap_cell[q + CELL_ADD_PREFETCH - prev->first_cap]);
            cell_add(placed, heads, fast, g, half, cell, b_max,
                     prev->cap_cell[q - prev->first_cap], q);
        }
        batch_cells_clear(cur, k);
        claimed = 0;
        drawn = 0;
#pragma omp parallel if (parallel)
        {
#ifdef _OPENMP
            const int thread = omp_get_thread_num(), last = omp_get_num_threads() - 1;
#else
            const int thread = 0, last = 0;
#endif
            if (thread == last) /* draws the next batch (one thread: first) */
                rsa_draw(rng, side, next_batch, &drawn);
            if (thread == 0) { /* decides this one in order */
                for (size_t j = 0; j < RSA_BATCH && k < n; ++j) {
                    if (attempts == RSA_MAX_ATTEMPTS) {
                        failed = 1;
                        break;
                    }
                    ++attempts;
                    const rsa_candidate *cd = &cur_batch[j];
                    const double b = base[k];
                    if (!rsa_clear(placed, heads, g, prev, cur, cd, b, margin)) continue;
                    surf->x_m[k] = cd->x_m;
                    surf->y_m[k] = cd->y_m;
                    placed[k] = (placed_cap){cd->x_m, cd->y_m, b, CELL_EMPTY};
                    batch_cells_add(cur, cd->cy * g + cd->cx, k);
                    ++k;
                    attempts = 0;
                }
            }
            rsa_clearances(placed, fast, g, half, cell, b_max, next_batch, enough_m, &claimed,
                           &drawn);
        }
        if (failed) {
            mft__error_set(err, MFT_ERR_RANGE,
                           "surface: density %g 1/m^2 cannot be reached with non-overlapping "
                           "caps of base radius up to %g um in a %g mm pattern (placed %zu of "
                           "%zu after %d attempts for the next)",
                           sp->density_m2, b_max * UM_PER_M, side * MM_PER_M, k, n,
                           RSA_MAX_ATTEMPTS);
            goto fail;
        }
    }
    surf->count = n;
    free(fast);
    free(heads);
    batch_cells_free(bc);
    free(batch);
    free(placed);
    free(base);
    return surf;
nomem:
    mft__error_set(err, MFT_ERR_NOMEM, "surface: out of memory for %zu random caps", n);
fail:
    free(fast);
    free(heads);
    batch_cells_free(bc);
    free(batch);
    free(placed);
    free(base);
    mft_surface_free(surf);
    return NULL;
}

mft_surface *mft__surface_generate_margin(const mft_surface_spec *spec, double lens_radius_m,
                                          unsigned long seed, double tie_margin,
                                          mft_error *err) {
    if (spec == NULL) {
        mft__error_set(err, MFT_ERR_INVALID, "surface: NULL spec");
        return NULL;
    }
    mft_surface *surf = NULL;
    switch (spec->kind) {
    case MFT_SURFACE_SMOOTH:
        if (!mft__is_positive(lens_radius_m)) {
            mft__error_set(err, MFT_ERR_RANGE,
                           "surface: lens radius = %g m must be finite and > 0", lens_radius_m);
            return NULL;
        }
        surf = mft_surface_create_smooth(lens_radius_m, err);
        break;
    case MFT_SURFACE_FILE:
        if (spec->file == NULL || spec->file[0] == '\0') {
            mft__error_set(err, MFT_ERR_INVALID, "surface: kind = file needs a file name");
            return NULL;
        }
        return mft_surface_read_csv(spec->file, err);
    case MFT_SURFACE_LATTICE:
    case MFT_SURFACE_RANDOM: {
        if (validate_generated(spec, err) != MFT_OK) return NULL;
        gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
        if (rng == NULL) {
            mft__error_set(err, MFT_ERR_NOMEM, "surface: out of memory for the generator");
            return NULL;
        }
        gsl_rng_set(rng, seed);
        surf = spec->kind == MFT_SURFACE_LATTICE ? generate_lattice(spec, rng, err)
                                                 : generate_random(spec, rng, tie_margin, err);
        gsl_rng_free(rng);
        break;
    }
    default:
        mft__error_set(err, MFT_ERR_INVALID, "surface: unknown kind %d", (int)spec->kind);
        return NULL;
    }
    if (surf != NULL) mft__error_clear(err);
    return surf;
}

mft_surface *mft_surface_generate(const mft_surface_spec *spec, double lens_radius_m,
                                  unsigned long seed, mft_error *err) {
    return mft__surface_generate_margin(spec, lens_radius_m, seed, RSA_CLEARANCE_MARGIN, err);
}

/* ---- CSV ----------------------------------------------------------------------------------- */

#define CSV_FIELDS 4
#define CSV_HEADER "x_m,y_m,height_m,radius_m"
static const char *const csv_names[CSV_FIELDS] = {"x_m", "y_m", "height_m", "radius_m"};
/* First guess of the row count of a file (grown by doubling). */
#define CSV_INITIAL_CAPACITY 1024
/* At most this many characters of a bad field are quoted in a message. */
#define CSV_QUOTE_MAX 64
/* A UTF-8 byte-order mark, as spreadsheet programs write at the start of a CSV. */
#define UTF8_BOM "\xEF\xBB\xBF"
/* Name in messages of a buffer parsed without one (mft_surface_parse_csv). */
#define CSV_UNNAMED "(surface CSV)"
/* First read size of a CSV file, grown by doubling. */
#define CSV_READ_CHUNK 65536

static int is_blank_char(char c) { return c == ' ' || c == '\t'; }

/* Trims spaces and tabs around [*a, *b). */
static void trim(const char **a, const char **b) {
    while (*a < *b && is_blank_char(**a)) ++*a;
    while (*b > *a && is_blank_char((*b)[-1])) --*b;
}

/* How much of a field a message quotes, and the ellipsis after it. */
static int quote_len(size_t len) { return (int)(len > CSV_QUOTE_MAX ? CSV_QUOTE_MAX : len); }
static const char *quote_more(size_t len) { return len > CSV_QUOTE_MAX ? "..." : ""; }

static size_t count_fields(const char *line, size_t len) {
    size_t n = 1;
    for (size_t k = 0; k < len; ++k)
        if (line[k] == ',') ++n;
    return n;
}

static mft_status csv_check_header(const char *path, const char *line, size_t len,
                                   mft_error *err) {
    int ok = count_fields(line, len) == CSV_FIELDS;
    const char *p = line, *const end = line + len;
    for (int f = 0; ok && f < CSV_FIELDS; ++f) {
        const char *comma = memchr(p, ',', (size_t)(end - p));
        const char *a = p, *b = comma ? comma : end;
        trim(&a, &b);
        ok = (size_t)(b - a) == strlen(csv_names[f]) &&
             memcmp(a, csv_names[f], (size_t)(b - a)) == 0;
        p = comma ? comma + 1 : end;
    }
    MFT__RETURN_IF(!ok, err, MFT_ERR_PARSE,
                   "%s:1: header '%.*s%s' must be '" CSV_HEADER "' (spaces around names "
                   "allowed)", path, quote_len(len), line, quote_more(len));
    return MFT_OK;
}

/* Parses one data row (line is NUL-terminated at len and writable) and appends it. */
static mft_status csv_parse_row(const char *path, size_t lineno, char *line, size_t len,
                                mft_surface *s, mft_error *err) {
    const size_t fields = count_fields(line, len);
    MFT__RETURN_IF(fields != CSV_FIELDS, err, MFT_ERR_PARSE,
                   "%s:%zu: %zu fields, expected %d (" CSV_HEADER ")", path, lineno, fields,
                   CSV_FIELDS);
    double v[CSV_FIELDS];
    char *p = line, *const end = line + len;
    for (int f = 0; f < CSV_FIELDS; ++f) {
        char *comma = memchr(p, ',', (size_t)(end - p));
        char *field_end = comma ? comma : end;
        const char *a = p, *b = field_end;
        trim(&a, &b);
        const size_t flen = (size_t)(b - a);
        MFT__RETURN_IF(flen == 0, err, MFT_ERR_PARSE, "%s:%zu: field %d (%s) is empty", path,
                       lineno, f + 1, csv_names[f]);
        /* strtod needs the field alone: cut the line after it for the call */
        char *cut = line + (b - line);
        const char saved = *cut;
        *cut = '\0';
        char *stop = NULL;
        errno = 0;
        const double x = strtod(a, &stop);
        const int range_error = errno == ERANGE;
        *cut = saved;
        MFT__RETURN_IF(stop != b, err, MFT_ERR_PARSE,
                       "%s:%zu: field %d (%s) = '%.*s%s' is not a number", path, lineno, f + 1,
                       csv_names[f], quote_len(flen), a, quote_more(flen));
        /* ERANGE with a finite result is an underflow to a subnormal or zero: kept, so that
         * every double written with %.17g reads back as itself. */
        MFT__RETURN_IF(!isfinite(x) && range_error, err, MFT_ERR_RANGE,
                       "%s:%zu: field %d (%s) = '%.*s%s' is out of range (overflows a double)",
                       path, lineno, f + 1, csv_names[f], quote_len(flen), a, quote_more(flen));
        MFT__RETURN_IF(!isfinite(x), err, MFT_ERR_RANGE,
                       "%s:%zu: field %d (%s) = '%.*s%s' is not finite", path, lineno, f + 1,
                       csv_names[f], quote_len(flen), a, quote_more(flen));
        v[f] = x;
        p = comma ? comma + 1 : end;
    }
    MFT__RETURN_IF(!(v[2] > 0.0), err, MFT_ERR_RANGE,
                   "%s:%zu: field 3 (height_m) = %g must be > 0", path, lineno, v[2]);
    MFT__RETURN_IF(!(v[3] > 0.0), err, MFT_ERR_RANGE,
                   "%s:%zu: field 4 (radius_m) = %g must be > 0", path, lineno, v[3]);
    MFT__RETURN_IF(v[2] > 2.0 * v[3], err, MFT_ERR_RANGE,
                   "%s:%zu: field 3 (height_m) = %g is more than twice field 4 (radius_m) = %g "
                   "(a cap cannot be taller than its sphere)", path, lineno, v[2], v[3]);
    MFT__RETURN_IF((double)s->count >= SURFACE_MAX_COUNT, err, MFT_ERR_RANGE,
                   "%s:%zu: more than %g asperities", path, lineno, SURFACE_MAX_COUNT);
    MFT__RETURN_IF(!surface_reserve(s, s->count + 1), err, MFT_ERR_NOMEM,
                   "%s:%zu: out of memory for %zu asperities", path, lineno, s->count + 1);
    return mft_surface_add(s, v[0], v[1], v[2], v[3], err);
}

/* Reads every line of text (writable, len bytes followed by a NUL) into s. Lines end at '\n'
 * (a last line may lack it) and lose one '\r' before it; each line's end is overwritten with
 * a NUL in place, so that a row can be cut for strtod. */
static mft_status csv_parse_text(char *text, size_t len, const char *name, mft_surface *s,
                                 mft_error *err) {
    size_t lineno = 0, first_blank = 0;
    char *pos = text, *const text_end = text + len;
    while (pos < text_end) {
        char *newline = memchr(pos, '\n', (size_t)(text_end - pos));
        char *const line_end = newline ? newline : text_end;
        char *line = pos;
        size_t line_len = (size_t)(line_end - line);
        pos = newline ? newline + 1 : text_end;
        ++lineno;
        MFT__RETURN_IF(memchr(line, '\0', line_len) != NULL, err, MFT_ERR_PARSE,
                       "%s:%zu: NUL byte in the line (not a text CSV)", name, lineno);
        *line_end = '\0'; /* the '\n', or the NUL after the text */
        if (line_len > 0 && line[line_len - 1] == '\r') line[--line_len] = '\0';
        if (lineno == 1) {
            if (line_len >= 3 && memcmp(line, UTF8_BOM, 3) == 0) {
                line += 3;
                line_len -= 3;
            }
            MFT__TRY(csv_check_header(name, line, line_len, err));
            continue;
        }
        const char *a = line, *b = line + line_len;
        trim(&a, &b);
        if (a == b) {
            if (first_blank == 0) first_blank = lineno;
            continue;
        }
        MFT__RETURN_IF(first_blank != 0, err, MFT_ERR_PARSE,
                       "%s:%zu: blank line inside the data (line %zu has a row after it); only "
                       "trailing blank lines are allowed",
                       name, first_blank, lineno);
        MFT__TRY(csv_parse_row(name, lineno, line, line_len, s, err));
    }
    MFT__RETURN_IF(lineno == 0, err, MFT_ERR_PARSE,
                   "%s: empty file, expected the header '" CSV_HEADER "' and asperity rows",
                   name);
    MFT__RETURN_IF(s->count == 0, err, MFT_ERR_PARSE,
                   "%s: no asperity after the header (expected rows of " CSV_HEADER ")", name);
    return MFT_OK;
}

/* The parser behind both entry points: text is writable, len bytes followed by a NUL, and is
 * cut in place; name is for messages. */
static mft_surface *csv_parse_owned(char *text, size_t len, const char *name, mft_error *err) {
    mft_surface *s = mft_surface_create(CSV_INITIAL_CAPACITY);
    locale_t c_locale = newlocale(LC_ALL_MASK, "C", (locale_t)0);
    if (s == NULL || c_locale == (locale_t)0) {
        if (c_locale != (locale_t)0) freelocale(c_locale);
        mft_surface_free(s);
        mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory", name);
        return NULL;
    }
    const locale_t previous = uselocale(c_locale);
    const mft_status status = csv_parse_text(text, len, name, s, err);
    uselocale(previous);
    freelocale(c_locale);
    if (status != MFT_OK) {
        mft_surface_free(s);
        return NULL;
    }
    mft__error_clear(err);
    return s;
}

mft_surface *mft_surface_parse_csv(const char *text, size_t len, const char *name,
                                   mft_error *err) {
    if (name == NULL) name = CSV_UNNAMED;
    if (text == NULL && len > 0) {
        mft__error_set(err, MFT_ERR_INVALID, "%s: text is NULL but len is %zu", name, len);
        return NULL;
    }
    /* A writable, NUL-terminated copy: rows are cut in place for strtod, and the caller's text
     * need not be terminated. */
    char *copy = len < SIZE_MAX ? malloc(len + 1) : NULL;
    if (copy == NULL) {
        mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory", name);
        return NULL;
    }
    if (len > 0) memcpy(copy, text, len);
    copy[len] = '\0';
    mft_surface *s = csv_parse_owned(copy, len, name, err);
    free(copy);
    return s;
}

/* The whole of an open file, binary-safe (*len bytes, any of them may be NUL, and room for one
 * more: the buffer is grown before every read that would start full, so the last read, which
 * returns 0, leaves n < cap); NULL with err on a read error or when memory runs out. */
static char *read_whole_file(FILE *f, const char *path, size_t *len, mft_error *err) {
    size_t cap = CSV_READ_CHUNK, n = 0;
    char *buf = malloc(cap);
    if (buf == NULL) {
        mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    for (;;) {
        if (n == cap) {
            char *grown = cap <= SIZE_MAX / 2 ? realloc(buf, cap * 2) : NULL;
            if (grown == NULL) {
                free(buf);
                mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory for %zu bytes", path, n);
                return NULL;
            }
            buf = grown;
            cap *= 2;
        }
        errno = 0;
        const size_t got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got > 0) continue;
        if (ferror(f)) {
            const int e = errno;
            free(buf);
            mft__error_set(err, MFT_ERR_IO, "%s: cannot read: %s", path,
                           strerror(e ? e : EIO));
            return NULL;
        }
        break; /* end of file */
    }
    *len = n;
    return buf;
}

mft_surface *mft_surface_read_csv(const char *path, mft_error *err) {
    if (path == NULL || path[0] == '\0') {
        mft__error_set(err, MFT_ERR_INVALID, "surface: no CSV file name given");
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        mft__error_set(err, MFT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    /* fopen succeeds on a directory on Linux; say so rather than "cannot read" later */
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        mft__error_set(err, MFT_ERR_IO, "%s: cannot read: %s", path, strerror(EISDIR));
        return NULL;
    }
    size_t len = 0;
    char *text = read_whole_file(f, path, &len, err);
    fclose(f); /* read-only: nothing to lose at close */
    if (text == NULL) return NULL;
    text[len] = '\0'; /* the room read_whole_file leaves */
    mft_surface *s = csv_parse_owned(text, len, path, err); /* in place: no second copy */
    free(text);
    return s;
}

mft_status mft__surface_csv_text(const mft_surface *s, mft__text *t, const char *what,
                                 mft_error *err) {
    locale_t c_locale = newlocale(LC_ALL_MASK, "C", (locale_t)0);
    MFT__RETURN_IF(c_locale == (locale_t)0, err, MFT_ERR_NOMEM,
                   "%s: cannot create the C locale", what);
    const locale_t previous = uselocale(c_locale);
    mft__text_appendf(t, "%s\n", CSV_HEADER);
    mft__text_reserve(t, s->count * (4 * MFT__DOUBLE_TEXT));
    for (size_t k = 0; k < s->count && !t->failed; ++k) {
        const double v[4] = {s->x_m[k], s->y_m[k], s->height_m[k], s->radius_m[k]};
        mft__text_append_row(t, "", v, 4, "\n");
    }
    uselocale(previous);
    freelocale(c_locale);
    MFT__RETURN_IF(t->failed, err, MFT_ERR_NOMEM, "%s: out of memory formatting %zu asperities",
                   what, s->count);
    return MFT_OK;
}

mft_status mft_surface_write_csv(const mft_surface *s, const char *path, mft_error *err) {
    MFT__RETURN_IF(s == NULL, err, MFT_ERR_INVALID, "surface: NULL surface to write");
    MFT__RETURN_IF(path == NULL || path[0] == '\0', err, MFT_ERR_INVALID,
                   "surface: no CSV file name given");
    mft__text t = {0};
    mft_status status = mft__surface_csv_text(s, &t, path, err);
    if (status == MFT_OK) status = mft__write_file_atomic(path, t.data, t.length, err);
    mft__text_free(&t);
    if (status == MFT_OK) mft__error_clear(err);
    return status;
}
