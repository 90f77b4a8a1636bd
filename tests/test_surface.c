/* tests/test_surface.c: surfaces (src/surface.c, MODEL.md section 4): the lattice's count,
 * spacing and centring; random sequential addition with the paper's values (count, no two bases
 * overlapping, centres inside, height and radius statistics); seeded reproducibility; the
 * failures of an unreachable density; spec validation; the asperity CSV: exact write/read round
 * trip, deterministic bytes, accepted variants (CRLF, spaces, trailing blank lines, long lines)
 * and a table of malformed files, each checked for its status and for a message naming the
 * file, line and field; the buffer entry point (mft_surface_parse_csv) against the file reader,
 * embedded NUL bytes and input that is not NUL-terminated. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "../src/internal.h" /* mft__surface_generate_margin */
#include "mft/surface.h"

/* The paper's textured samples: a 10 mm pattern, 2e7 caps per m², heights 40 ± 5 µm, radii
 * 100–110 µm (mould smoothing). */
#define PAPER_SIDE_M 10e-3
#define PAPER_DENSITY_M2 2e7
#define PAPER_HEIGHT_MEAN_M 40e-6
#define PAPER_HEIGHT_SIGMA_M 5e-6
#define PAPER_RADIUS_MIN_M 100e-6
#define PAPER_RADIUS_MAX_M 110e-6
#define LENS_RADIUS_M 70e-3
/* Statistical checks allow this many standard errors (false alarm ~6e-5 per check). */
#define N_SIGMA 4.0

static char tmp_dir[256];

static int make_tmp_dir(void **state) {
    (void)state;
    snprintf(tmp_dir, sizeof tmp_dir, "/tmp/mft_test_surface_XXXXXX");
    return mkdtemp(tmp_dir) ? 0 : -1;
}

static int remove_tmp_dir(void **state) {
    (void)state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp_dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void tmp_path(char *buf, size_t size, const char *name) {
    snprintf(buf, size, "%s/%s", tmp_dir, name);
}

static void write_text(const char *path, const char *text, size_t len) {
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, len, f), len);
    assert_int_equal(fclose(f), 0);
}

/* Whole content of a file (malloc'ed, NUL-terminated); *len its size. */
static char *read_all(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    assert_non_null(buf);
    for (;;) {
        if (n + 1 >= cap) {
            cap *= 2;
            buf = realloc(buf, cap);
            assert_non_null(buf);
        }
        const size_t got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (got == 0) break;
    }
    assert_int_equal(fclose(f), 0);
    buf[n] = '\0';
    *len = n;
    return buf;
}

/* |actual − expected| <= tol, with the expression and line in the failure */
static void check_near_at(double actual, double expected, double tol, const char *what,
                          int line) {
    if (!(fabs(actual - expected) <= tol))
        fail_msg("line %d: %s = %.17g, expected %.17g within %.3g", line, what, actual,
                 expected, tol);
}
#define check_near(a, b, tol) check_near_at((a), (b), (tol), #a, __LINE__)

static void check_contains(const char *message, const char *fragment) {
    if (strstr(message, fragment) == NULL)
        fail_msg("message \"%s\" lacks \"%s\"", message, fragment);
}

static mft_surface_spec paper_spec(mft_surface_kind kind) {
    return (mft_surface_spec){.kind = kind,
                              .side_m = PAPER_SIDE_M,
                              .density_m2 = PAPER_DENSITY_M2,
                              .height_mean_m = PAPER_HEIGHT_MEAN_M,
                              .height_sigma_m = PAPER_HEIGHT_SIGMA_M,
                              .radius_min_m = PAPER_RADIUS_MIN_M,
                              .radius_max_m = PAPER_RADIUS_MAX_M,
                              .file = NULL};
}

static mft_surface *generate_ok(const mft_surface_spec *spec, unsigned long seed) {
    mft_error err;
    mft_surface *s = mft_surface_generate(spec, LENS_RADIUS_M, seed, &err);
    if (s == NULL) fail_msg("generate failed (%d): %s", (int)err.status, err.message);
    assert_int_equal(err.status, MFT_OK);
    assert_string_equal(err.message, "");
    return s;
}

static void generate_fails(const mft_surface_spec *spec, mft_status expected,
                           const char *fragment1, const char *fragment2) {
    mft_error err;
    mft_surface *s = mft_surface_generate(spec, LENS_RADIUS_M, 1, &err);
    if (s != NULL) {
        mft_surface_free(s);
        fail_msg("generate succeeded, expected a failure mentioning \"%s\"", fragment1);
    }
    assert_int_equal(err.status, expected);
    if (fragment1) check_contains(err.message, fragment1);
    if (fragment2) check_contains(err.message, fragment2);
}

static double base_radius(double h, double r) { return sqrt(h * (2.0 * r - h)); }

static void mean_std(const double *x, size_t n, double *mean, double *std) {
    double m = 0.0;
    for (size_t k = 0; k < n; ++k) m += x[k];
    m /= (double)n;
    double v = 0.0;
    for (size_t k = 0; k < n; ++k) v += (x[k] - m) * (x[k] - m);
    *mean = m;
    *std = sqrt(v / (double)(n - 1));
}

/* All pairs: distance between centres >= b_i + b_j (to rounding). */
static void check_no_overlap(const mft_surface *s) {
    const size_t n = mft_surface_count(s);
    const double *x = mft_surface_x_m(s), *y = mft_surface_y_m(s);
    const double *h = mft_surface_height_m(s), *r = mft_surface_radius_m(s);
    for (size_t i = 0; i < n; ++i) {
        const double bi = base_radius(h[i], r[i]);
        for (size_t j = i + 1; j < n; ++j) {
            const double reach = bi + base_radius(h[j], r[j]);
            const double d = hypot(x[i] - x[j], y[i] - y[j]);
            if (d < reach * (1.0 - 1e-12))
                fail_msg("caps %zu and %zu overlap: centres %.6g um apart, bases need %.6g um",
                         i, j, d * 1e6, reach * 1e6);
        }
    }
}

static int same_arrays(const mft_surface *a, const mft_surface *b) {
    const size_t n = mft_surface_count(a);
    if (n != mft_surface_count(b)) return 0;
    return memcmp(mft_surface_x_m(a), mft_surface_x_m(b), n * sizeof(double)) == 0 &&
           memcmp(mft_surface_y_m(a), mft_surface_y_m(b), n * sizeof(double)) == 0 &&
           memcmp(mft_surface_height_m(a), mft_surface_height_m(b), n * sizeof(double)) == 0 &&
           memcmp(mft_surface_radius_m(a), mft_surface_radius_m(b), n * sizeof(double)) == 0;
}

/* ---- object, smooth ------------------------------------------------------------------------ */

static void test_kind_names(void **state) {
    (void)state;
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_SMOOTH), "smooth");
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_LATTICE), "lattice");
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_RANDOM), "random");
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_FILE), "file");
    assert_string_equal(mft_surface_kind_name((mft_surface_kind)42), "unknown");
}

static void test_smooth(void **state) {
    (void)state;
    const mft_surface_spec spec = {.kind = MFT_SURFACE_SMOOTH};
    mft_surface *s = generate_ok(&spec, 7);
    assert_int_equal(mft_surface_count(s), 1);
    assert_true(mft_surface_x_m(s)[0] == 0.0 && mft_surface_y_m(s)[0] == 0.0);
    assert_true(mft_surface_height_m(s)[0] == 0.0);
    assert_true(mft_surface_radius_m(s)[0] == LENS_RADIUS_M);
    mft_surface_free(s);

    mft_error err;
    assert_null(mft_surface_generate(&spec, -1.0, 7, &err));
    assert_int_equal(err.status, MFT_ERR_RANGE);
    check_contains(err.message, "lens radius = -1 m");
}

static void test_add_capacity(void **state) {
    (void)state;
    mft_error err;
    mft_surface *s = mft_surface_create(1);
    assert_non_null(s);
    assert_int_equal(mft_surface_add(s, 0.0, 0.0, 1e-6, 1e-4, &err), MFT_OK);
    assert_int_equal(mft_surface_add(s, 0.0, 0.0, 1e-6, 1e-4, &err), MFT_ERR_NOMEM);
    assert_int_equal(mft_surface_add(s, NAN, 0.0, 1e-6, 1e-4, &err), MFT_ERR_RANGE);
    assert_int_equal(mft_surface_count(s), 1);
    mft_surface_free(s);
    mft_surface_free(NULL);
}

/* ---- lattice --------------------------------------------------------------------------------- */

static void test_lattice_count_spacing_centring(void **state) {
    (void)state;
    const mft_surface_spec spec = paper_spec(MFT_SURFACE_LATTICE);
    mft_surface *s = generate_ok(&spec, 3);
    const double spacing = 1.0 / sqrt(PAPER_DENSITY_M2);        /* 223.6 um */
    const size_t m = (size_t)floor(PAPER_SIDE_M / spacing);     /* 44 */
    assert_int_equal(m, 44);
    assert_int_equal(mft_surface_count(s), m * m);
    const double *x = mft_surface_x_m(s), *y = mft_surface_y_m(s);
    double sx = 0.0, sy = 0.0;
    for (size_t j = 0; j < m; ++j) {
        for (size_t i = 0; i < m; ++i) {
            const size_t k = j * m + i; /* row-major: x varies fastest */
            const double ex = ((double)i - 0.5 * (double)(m - 1)) * spacing;
            const double ey = ((double)j - 0.5 * (double)(m - 1)) * spacing;
            check_near(x[k], ex, 1e-12 * spacing);
            check_near(y[k], ey, 1e-12 * spacing);
            if (i > 0) check_near(x[k] - x[k - 1], spacing, 1e-12 * spacing);
            if (j > 0) check_near(y[k] - y[k - m], spacing, 1e-12 * spacing);
            assert_true(fabs(x[k]) <= 0.5 * PAPER_SIDE_M && fabs(y[k]) <= 0.5 * PAPER_SIDE_M);
            sx += x[k];
            sy += y[k];
        }
    }
    assert_true(fabs(sx / (double)(m * m)) < 1e-15);
    assert_true(fabs(sy / (double)(m * m)) < 1e-15);
    /* heights drawn per cap, in (0, 2R], radii in range */
    const double *h = mft_surface_height_m(s), *r = mft_surface_radius_m(s);
    size_t distinct = 0;
    for (size_t k = 0; k < m * m; ++k) {
        assert_true(h[k] > 0.0 && h[k] <= 2.0 * r[k]);
        assert_true(r[k] >= PAPER_RADIUS_MIN_M && r[k] <= PAPER_RADIUS_MAX_M);
        distinct += k > 0 && h[k] != h[k - 1];
    }
    assert_true(distinct > m * m / 2);
    check_no_overlap(s);
    mft_surface_free(s);
}

/* A side that is a whole number of spacings gives that number per row, although side/s may
 * round just below it: 0.3 mm / (1/sqrt(1e8)) = 2.9999999999999996 (3, not 2); 1 mm: 10. */
static void test_lattice_exact_multiple(void **state) {
    (void)state;
    const struct {
        double side_m;
        size_t per_row;
    } cases[] = {{0.3e-3, 3}, {1e-3, 10}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        mft_surface_spec spec = paper_spec(MFT_SURFACE_LATTICE);
        spec.side_m = cases[c].side_m;
        spec.density_m2 = 1e8; /* spacing 100 um */
        spec.height_mean_m = 10e-6;
        spec.height_sigma_m = 0.0;
        spec.radius_min_m = spec.radius_max_m = 50e-6; /* base 31 um */
        mft_surface *s = generate_ok(&spec, 1);
        const size_t m = cases[c].per_row;
        assert_int_equal(mft_surface_count(s), m * m);
        const double edge = 0.5 * (double)(m - 1) * 100e-6;
        check_near(mft_surface_x_m(s)[0], -edge, 1e-16);
        check_near(mft_surface_x_m(s)[m - 1], edge, 1e-16);
        check_near(mft_surface_y_m(s)[m * m - 1], edge, 1e-16);
        mft_surface_free(s);
    }
}

static void test_lattice_uniform_caps(void **state) {
    (void)state;
    mft_surface_spec spec = paper_spec(MFT_SURFACE_LATTICE);
    spec.height_sigma_m = 0.0;
    spec.radius_max_m = spec.radius_min_m;
    mft_surface *s = generate_ok(&spec, 11);
    const size_t n = mft_surface_count(s);
    assert_int_equal(n, 44 * 44);
    for (size_t k = 0; k < n; ++k) {
        assert_true(mft_surface_height_m(s)[k] == PAPER_HEIGHT_MEAN_M);
        assert_true(mft_surface_radius_m(s)[k] == PAPER_RADIUS_MIN_M);
    }
    mft_surface_free(s);
}

static void test_lattice_errors(void **state) {
    (void)state;
    mft_surface_spec spec = paper_spec(MFT_SURFACE_LATTICE);
    spec.side_m = 0.2e-3; /* less than the 223.6 um spacing */
    generate_fails(&spec, MFT_ERR_RANGE, "no full cell", "223.6");

    /* bases of 82.5 um at a 150 um spacing */
    spec = paper_spec(MFT_SURFACE_LATTICE);
    spec.height_sigma_m = 0.0;
    spec.radius_max_m = spec.radius_min_m = 105e-6;
    spec.density_m2 = 1.0 / (150e-6 * 150e-6);
    generate_fails(&spec, MFT_ERR_RANGE, "overlap", "spacing 150 um");
}

/* Diagonal neighbours: 2 × 2 lattices at a 100 um spacing with bases from 0 to 80 um (heights
 * 10 ± 150 um, truncated to (0, 160 um]). A few seeds give two big caps on a diagonal (141 um
 * apart) between two small ones, clear of their side neighbours: those must be refused too. So
 * over many seeds, every surface built has no overlapping pair, and some seeds are refused. */
static void test_lattice_diagonal_overlap(void **state) {
    (void)state;
    mft_surface_spec spec = paper_spec(MFT_SURFACE_LATTICE);
    spec.side_m = 200e-6;
    spec.density_m2 = 1e8;
    spec.height_mean_m = 10e-6;
    spec.height_sigma_m = 150e-6;
    spec.radius_min_m = spec.radius_max_m = 80e-6;
    size_t built = 0, refused = 0;
    for (unsigned long seed = 0; seed < 4000; ++seed) {
        mft_error err;
        mft_surface *s = mft_surface_generate(&spec, LENS_RADIUS_M, seed, &err);
        if (s == NULL) {
            assert_int_equal(err.status, MFT_ERR_RANGE);
            check_contains(err.message, "overlap");
            refused++;
            continue;
        }
        assert_int_equal(mft_surface_count(s), 4);
        check_no_overlap(s);
        built++;
        mft_surface_free(s);
    }
    assert_true(built > 10 && refused > 10);
}

static void test_lattice_reproducible(void **state) {
    (void)state;
    const mft_surface_spec spec = paper_spec(MFT_SURFACE_LATTICE);
    mft_surface *a = generate_ok(&spec, 42), *b = generate_ok(&spec, 42);
    mft_surface *c = generate_ok(&spec, 43);
    assert_true(same_arrays(a, b));
    assert_false(same_arrays(a, c));
    /* positions do not depend on the seed, heights do */
    const size_t n = mft_surface_count(a);
    assert_memory_equal(mft_surface_x_m(a), mft_surface_x_m(c), n * sizeof(double));
    assert_memory_not_equal(mft_surface_height_m(a), mft_surface_height_m(c),
                            n * sizeof(double));
    mft_surface_free(a);
    mft_surface_free(b);
    mft_surface_free(c);
}

/* ---- random ---------------------------------------------------------------------------------- */

static void test_random_paper(void **state) {
    (void)state;
    const mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    mft_surface *s = generate_ok(&spec, 2024);
    const size_t n = mft_surface_count(s);
    assert_int_equal(n, 2000); /* round(2e7 x 1e-4) */
    const double *x = mft_surface_x_m(s), *y = mft_surface_y_m(s);
    const double *h = mft_surface_height_m(s), *r = mft_surface_radius_m(s);
    for (size_t k = 0; k < n; ++k) {
        assert_true(fabs(x[k]) <= 0.5 * PAPER_SIDE_M);
        assert_true(fabs(y[k]) <= 0.5 * PAPER_SIDE_M);
        assert_true(h[k] > 0.0 && h[k] <= 2.0 * r[k]);
        assert_true(r[k] >= PAPER_RADIUS_MIN_M && r[k] <= PAPER_RADIUS_MAX_M);
    }
    check_no_overlap(s);

    double mean, std;
    mean_std(h, n, &mean, &std);
    const double sn = sqrt((double)n);
    check_near(mean, PAPER_HEIGHT_MEAN_M, N_SIGMA * PAPER_HEIGHT_SIGMA_M / sn);
    /* standard error of a Gaussian sample's std: sigma / sqrt(2(n − 1)) */
    check_near(std, PAPER_HEIGHT_SIGMA_M,
                        N_SIGMA * PAPER_HEIGHT_SIGMA_M / sqrt(2.0 * (double)(n - 1)));
    mean_std(r, n, &mean, &std);
    const double r_sd = (PAPER_RADIUS_MAX_M - PAPER_RADIUS_MIN_M) / sqrt(12.0);
    check_near(mean, 0.5 * (PAPER_RADIUS_MIN_M + PAPER_RADIUS_MAX_M),
                        N_SIGMA * r_sd / sn);
    check_near(std, r_sd, 0.05 * r_sd);

    /* positions uniform: each quadrant holds a quarter, binomial sd = sqrt(n/16) */
    size_t q[4] = {0, 0, 0, 0};
    for (size_t k = 0; k < n; ++k) q[(x[k] >= 0.0) + 2 * (y[k] >= 0.0)]++;
    for (int k = 0; k < 4; ++k)
        check_near((double)q[k], 0.25 * (double)n, N_SIGMA * sqrt((double)n / 16.0));
    mft_surface_free(s);
}

/* Flat caps (bases ~15 um) at the paper density: the grid is capped at ceil(sqrt(N)) = 45
 * cells per row (not 10 mm / 2 b_max ~ 250), cells much larger than the caps; the non-overlap
 * must hold all the same. */
static void test_random_small_caps_and_count_rounding(void **state) {
    (void)state;
    mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.height_mean_m = 1e-6;
    spec.height_sigma_m = 0.2e-6;
    mft_surface *s = generate_ok(&spec, 5);
    assert_int_equal(mft_surface_count(s), 2000);
    check_no_overlap(s);
    mft_surface_free(s);

    spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.side_m = 1e-3;
    spec.density_m2 = 2.6e6; /* 2.6 caps: round to 3 */
    s = generate_ok(&spec, 5);
    assert_int_equal(mft_surface_count(s), 3);
    mft_surface_free(s);

    spec.density_m2 = 0.4e6; /* 0.4 caps: none */
    generate_fails(&spec, MFT_ERR_RANGE, "0 caps", "density = 400000 1/m^2");
}

/* Heights with a large sigma: every one redrawn into (0, 2R]. */
static void test_random_heights_truncated(void **state) {
    (void)state;
    mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.height_mean_m = 40e-6;
    spec.height_sigma_m = 60e-6;
    spec.radius_min_m = spec.radius_max_m = 50e-6;
    spec.density_m2 = 1e6;
    mft_surface *s = generate_ok(&spec, 9);
    const double *h = mft_surface_height_m(s);
    double lo = INFINITY, hi = 0.0;
    for (size_t k = 0; k < mft_surface_count(s); ++k) {
        assert_true(h[k] > 0.0 && h[k] <= 100e-6);
        lo = fmin(lo, h[k]);
        hi = fmax(hi, h[k]);
    }
    assert_true(lo < 5e-6 && hi > 95e-6); /* both bounds bite */
    check_no_overlap(s);
    mft_surface_free(s);
}

static void test_random_reproducible(void **state) {
    (void)state;
    const mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    mft_surface *a = generate_ok(&spec, 77), *b = generate_ok(&spec, 77);
    mft_surface *c = generate_ok(&spec, 78);
    assert_true(same_arrays(a, b));
    const size_t n = mft_surface_count(a);
    assert_int_equal(mft_surface_count(c), n);
    assert_memory_not_equal(mft_surface_x_m(a), mft_surface_x_m(c), n * sizeof(double));
    assert_memory_not_equal(mft_surface_height_m(a), mft_surface_height_m(c),
                            n * sizeof(double));
    mft_surface_free(a);
    mft_surface_free(b);
    mft_surface_free(c);
}

/* Random sequential addition written out plainly (the draw order of src/surface.c's header,
 * every earlier cap tested): the oracle for the library's batched placement. */
static void sequential_rsa(const mft_surface_spec *sp, unsigned long seed, size_t n, double *x,
                           double *y) {
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    assert_non_null(rng);
    gsl_rng_set(rng, seed);
    double *b = malloc(n * sizeof *b);
    assert_non_null(b);
    for (size_t k = 0; k < n; ++k) {
        double r = sp->radius_min_m, h = sp->height_mean_m;
        if (sp->radius_max_m > sp->radius_min_m) {
            r = sp->radius_min_m + (sp->radius_max_m - sp->radius_min_m) * gsl_rng_uniform(rng);
            if (r > sp->radius_max_m) r = sp->radius_max_m;
        }
        if (sp->height_sigma_m > 0.0)
            do h = sp->height_mean_m + gsl_ran_gaussian_ziggurat(rng, sp->height_sigma_m);
            while (!(h > 0.0 && h <= 2.0 * r));
        b[k] = sqrt(h * (2.0 * r - h));
    }
    for (size_t k = 0; k < n; ++k) {
        for (int clear = 0; !clear;) {
            x[k] = (gsl_rng_uniform(rng) - 0.5) * sp->side_m;
            y[k] = (gsl_rng_uniform(rng) - 0.5) * sp->side_m;
            clear = 1;
            for (size_t q = 0; clear && q < k; ++q) {
                const double dx = x[k] - x[q], dy = y[k] - y[q], reach = b[k] + b[q];
                clear = !(dx * dx + dy * dy < reach * reach);
            }
        }
    }
    free(b);
    gsl_rng_free(rng);
}

/* The batched placement (clearances computed ahead, in parallel) is sequential addition: the
 * same positions bit for bit as the oracle, with the default tie margin and with one wide enough
 * (5 % of the largest base) that the exact test of near ties runs for many candidates; on the
 * paper's caps and on caps of very different bases (heights 40 ± 30 um). And the same bits for 1
 * and 2 threads on 40000 caps, where the clearances are computed in parallel. */
static void test_random_is_sequential_addition(void **state) {
    (void)state;
    for (int spread = 0; spread < 2; ++spread) {
        mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
        if (spread) spec.height_sigma_m = 30e-6;
        const size_t n = (size_t)round(spec.density_m2 * spec.side_m * spec.side_m);
        double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
        assert_non_null(x);
        assert_non_null(y);
        sequential_rsa(&spec, 31, n, x, y);
        for (int wide = 0; wide < 2; ++wide) {
            mft_error err;
            mft_surface *s =
                wide ? mft__surface_generate_margin(&spec, LENS_RADIUS_M, 31, 0.05, &err)
                     : mft_surface_generate(&spec, LENS_RADIUS_M, 31, &err);
            assert_non_null(s);
            assert_int_equal(mft_surface_count(s), n);
            assert_memory_equal(mft_surface_x_m(s), x, n * sizeof *x);
            assert_memory_equal(mft_surface_y_m(s), y, n * sizeof *y);
            mft_surface_free(s);
        }
        free(x);
        free(y);
    }
#ifdef _OPENMP
    mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.side_m = sqrt(40000.0 / spec.density_m2);
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    mft_surface *one = generate_ok(&spec, 8);
    omp_set_num_threads(2);
    mft_surface *two = generate_ok(&spec, 8);
    omp_set_num_threads(threads);
    assert_int_equal(mft_surface_count(one), 40000);
    assert_true(same_arrays(one, two));
    mft_surface_free(one);
    mft_surface_free(two);
#endif
}

/* The same at scale, where the oracle's O(N²) is out of reach: 2×10⁵ caps (the clearances' grid
 * in fixed point, its rounding covered by the decisions' margin) give the same positions with
 * the default tie margin and with one of 5 % of the largest base, under which every rounding
 * of the grid is tested exactly. Without the grid's rounding in the margin (CLEARANCE_ERROR
 * 0) the two differ. */
static void test_random_margins_agree_at_scale(void **state) {
    (void)state;
    mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.side_m = sqrt(2e5 / spec.density_m2);
    mft_error err;
    mft_surface *plain = mft_surface_generate(&spec, LENS_RADIUS_M, 3, &err);
    assert_non_null(plain);
    mft_surface *wide = mft__surface_generate_margin(&spec, LENS_RADIUS_M, 3, 0.05, &err);
    assert_non_null(wide);
    assert_int_equal(mft_surface_count(plain), 200000);
    assert_true(same_arrays(plain, wide));
    mft_surface_free(plain);
    mft_surface_free(wide);
}

static void test_random_unreachable(void **state) {
    (void)state;
    /* 9e5 caps of base >= ~60 um in 10 mm: far beyond the hexagonal limit, refused up front */
    mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.density_m2 = 9e9;
    generate_fails(&spec, MFT_ERR_RANGE, "cannot be reached", "packing");

    /* 150 caps of base 82.5 um in 2 mm: a packing fraction ~0.68 (with the border overhang),
     * possible in principle but beyond random sequential addition's jamming (~0.55) */
    spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.height_sigma_m = 0.0;
    spec.radius_min_m = spec.radius_max_m = 105e-6;
    spec.side_m = 2e-3;
    spec.density_m2 = 150.0 / (spec.side_m * spec.side_m);
    generate_fails(&spec, MFT_ERR_RANGE, "cannot be reached", "of 150 after 10000 attempts");
}

/* ---- spec validation ------------------------------------------------------------------------- */

static void test_spec_validation(void **state) {
    (void)state;
    mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.density_m2 = -1.0;
    generate_fails(&spec, MFT_ERR_RANGE, "density = -1 1/m^2", "> 0");

    spec = paper_spec(MFT_SURFACE_LATTICE);
    spec.radius_max_m = 90e-6;
    generate_fails(&spec, MFT_ERR_RANGE, "radius_max = 9e-05 m", ">= radius_min = 0.0001 m");

    spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.side_m = 0.0;
    generate_fails(&spec, MFT_ERR_RANGE, "side = 0 m", "> 0");

    spec = paper_spec(MFT_SURFACE_LATTICE);
    spec.height_sigma_m = NAN;
    generate_fails(&spec, MFT_ERR_RANGE, "height_sigma = nan m", "finite");

    spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.radius_min_m = INFINITY;
    generate_fails(&spec, MFT_ERR_RANGE, "radius_min = inf m", NULL);

    spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.height_sigma_m = 0.0;
    spec.height_mean_m = 0.0;
    generate_fails(&spec, MFT_ERR_RANGE, "height_mean = 0 m", "> 0");

    spec.height_mean_m = 300e-6; /* taller than its 100 um sphere's diameter */
    generate_fails(&spec, MFT_ERR_RANGE, "height_mean = 0.0003 m", "twice radius_min");

    spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.height_mean_m = -50e-6; /* positive heights 10 sigma away */
    generate_fails(&spec, MFT_ERR_RANGE, "height_mean = -5e-05 m", "probability");

    spec = paper_spec(MFT_SURFACE_FILE);
    generate_fails(&spec, MFT_ERR_INVALID, "file", NULL);

    spec = paper_spec((mft_surface_kind)42);
    generate_fails(&spec, MFT_ERR_INVALID, "unknown kind 42", NULL);

    mft_error err;
    assert_null(mft_surface_generate(NULL, LENS_RADIUS_M, 1, &err));
    assert_int_equal(err.status, MFT_ERR_INVALID);
    spec = paper_spec(MFT_SURFACE_RANDOM);
    spec.density_m2 = -1.0;
    assert_null(mft_surface_generate(&spec, LENS_RADIUS_M, 1, NULL)); /* err is optional */
}

/* ---- CSV ------------------------------------------------------------------------------------- */

static void test_csv_round_trip(void **state) {
    (void)state;
    const mft_surface_spec spec = paper_spec(MFT_SURFACE_RANDOM);
    char p1[512], p2[512];
    tmp_path(p1, sizeof p1, "a.csv");
    tmp_path(p2, sizeof p2, "b.csv");
    mft_error err;
    mft_surface *a = generate_ok(&spec, 31), *b = generate_ok(&spec, 31);
    assert_int_equal(mft_surface_write_csv(a, p1, &err), MFT_OK);
    assert_int_equal(mft_surface_write_csv(b, p2, &err), MFT_OK);
    size_t l1, l2;
    char *t1 = read_all(p1, &l1), *t2 = read_all(p2, &l2);
    assert_int_equal(l1, l2);
    assert_memory_equal(t1, t2, l1);
    assert_memory_equal(t1, "x_m,y_m,height_m,radius_m\n", 26);
    free(t1);
    free(t2);

    mft_surface *c = mft_surface_read_csv(p1, &err);
    if (c == NULL) fail_msg("read failed: %s", err.message);
    assert_true(same_arrays(a, c));
    mft_surface_free(c);

    /* the file kind reads the same */
    mft_surface_spec fs = {.kind = MFT_SURFACE_FILE, .file = p1};
    c = generate_ok(&fs, 0);
    assert_true(same_arrays(a, c));
    mft_surface_free(c);

    /* awkward doubles: -0, subnormal, huge, many digits */
    mft_surface *d = mft_surface_create(4);
    assert_non_null(d);
    assert_int_equal(mft_surface_add(d, -0.0, 5e-324, 0.1, 0.30000000000000004, &err), MFT_OK);
    assert_int_equal(mft_surface_add(d, 1e300, -1e-310, 1e-300, 1e300, &err), MFT_OK);
    assert_int_equal(mft_surface_add(d, 1.0 / 3.0, -2.0 / 3.0, 4e-5, 1.05e-4, &err), MFT_OK);
    assert_int_equal(mft_surface_write_csv(d, p2, &err), MFT_OK);
    c = mft_surface_read_csv(p2, &err);
    if (c == NULL) fail_msg("read failed: %s", err.message);
    assert_true(same_arrays(d, c));
    assert_true(signbit(mft_surface_x_m(c)[0]));
    mft_surface_free(c);
    mft_surface_free(d);
    mft_surface_free(a);
    mft_surface_free(b);

    /* a folder that does not exist: an I/O error, no file */
    char bad[600];
    snprintf(bad, sizeof bad, "%s/no/such/dir/s.csv", tmp_dir);
    assert_int_equal(mft_surface_write_csv(NULL, bad, &err), MFT_ERR_INVALID);
    mft_surface *one = mft_surface_create_smooth(1.0, &err);
    assert_int_equal(mft_surface_write_csv(one, bad, &err), MFT_ERR_IO);
    check_contains(err.message, "s.csv");
    mft_surface_free(one);
}

static void test_csv_accepted_variants(void **state) {
    (void)state;
    char path[512];
    tmp_path(path, sizeof path, "crlf.csv");
    const char text[] = "\xEF\xBB\xBF x_m , y_m,height_m ,\tradius_m\r\n"
                        "1e-3, -2e-3 ,4e-5,1.05e-4\r\n"
                        "\t0 ,0.5e-3,  3.9e-05 ,1.0e-4 \r\n"
                        "\r\n"
                        "   \n"
                        "\n";
    write_text(path, text, sizeof text - 1);
    mft_error err;
    mft_surface *s = mft_surface_read_csv(path, &err);
    if (s == NULL) fail_msg("read failed: %s", err.message);
    assert_int_equal(mft_surface_count(s), 2);
    assert_true(mft_surface_x_m(s)[0] == 1e-3 && mft_surface_y_m(s)[0] == -2e-3);
    assert_true(mft_surface_height_m(s)[0] == 4e-5 && mft_surface_radius_m(s)[0] == 1.05e-4);
    assert_true(mft_surface_x_m(s)[1] == 0.0 && mft_surface_y_m(s)[1] == 0.5e-3);
    assert_true(mft_surface_height_m(s)[1] == 3.9e-5 && mft_surface_radius_m(s)[1] == 1e-4);
    mft_surface_free(s);

    /* no newline at the end of the last row; a 20000-character line, read in full */
    tmp_path(path, sizeof path, "long.csv");
    const size_t pad = 20000;
    char *big = malloc(pad + 200);
    assert_non_null(big);
    int n = sprintf(big, "x_m,y_m,height_m,radius_m\n0.25");
    memset(big + n, '0', pad);
    n += (int)pad;
    n += sprintf(big + n, ",0,1e-5,1e-4");
    write_text(path, big, (size_t)n);
    s = mft_surface_read_csv(path, &err);
    if (s == NULL) fail_msg("read failed: %s", err.message);
    assert_int_equal(mft_surface_count(s), 1);
    assert_true(mft_surface_x_m(s)[0] == 0.25);
    mft_surface_free(s);
    /* the same long line with a fifth field at its end is refused, not cut */
    n += sprintf(big + n, ",7\n");
    write_text(path, big, (size_t)n);
    assert_null(mft_surface_read_csv(path, &err));
    check_contains(err.message, "long.csv:2: 5 fields");
    free(big);
}

typedef struct {
    const char *name;
    const char *text;
    size_t len; /* of text, which may hold a NUL byte */
    mft_status status;
    const char *fragment1, *fragment2;
} csv_case;

#define HDR "x_m,y_m,height_m,radius_m\n"
#define ROW "0,0,4e-5,1e-4\n"
#define TEXT(t) t, sizeof(t) - 1

static const csv_case bad_csv[] = {
    {"wrong header", TEXT("x,y,h,R\n" ROW), MFT_ERR_PARSE, "surf.csv:1: header 'x,y,h,R'",
     "x_m,y_m,height_m,radius_m"},
    {"header order", TEXT("y_m,x_m,height_m,radius_m\n" ROW), MFT_ERR_PARSE,
     "surf.csv:1: header", NULL},
    {"header 5 names", TEXT("x_m,y_m,height_m,radius_m,z\n" ROW), MFT_ERR_PARSE,
     "surf.csv:1: header", NULL},
    {"3 fields", TEXT(HDR ROW "0,0,4e-5\n"), MFT_ERR_PARSE,
     "surf.csv:3: 3 fields, expected 4 (x_m,y_m,height_m,radius_m)", NULL},
    {"5 fields", TEXT(HDR ROW ROW "0,0,4e-5,1e-4,1\n"), MFT_ERR_PARSE, "surf.csv:4: 5 fields",
     NULL},
    {"not a number", TEXT(HDR ROW ROW ROW ROW ROW "1,2,abc,1e-4\n"), MFT_ERR_PARSE,
     "surf.csv:7: field 3 (height_m) = 'abc' is not a number", NULL},
    {"trailing garbage", TEXT(HDR "0,1e-3m,4e-5,1e-4\n"), MFT_ERR_PARSE,
     "surf.csv:2: field 2 (y_m) = '1e-3m' is not a number", NULL},
    {"two numbers", TEXT(HDR "0,0,4e-5 1,1e-4\n"), MFT_ERR_PARSE,
     "surf.csv:2: field 3 (height_m) = '4e-5 1' is not a number", NULL},
    {"empty field", TEXT(HDR "0, ,4e-5,1e-4\n"), MFT_ERR_PARSE,
     "surf.csv:2: field 2 (y_m) is empty", NULL},
    {"NaN", TEXT(HDR "nan,0,4e-5,1e-4\n"), MFT_ERR_RANGE, "surf.csv:2: field 1 (x_m) = 'nan'",
     "not finite"},
    {"infinity", TEXT(HDR "0,0,4e-5,inf\n"), MFT_ERR_RANGE,
     "surf.csv:2: field 4 (radius_m) = 'inf'", "not finite"},
    {"overflow", TEXT(HDR "0,1e400,4e-5,1e-4\n"), MFT_ERR_RANGE,
     "surf.csv:2: field 2 (y_m) = '1e400'", "out of range"},
    {"negative radius", TEXT(HDR ROW "0,0,4e-5,-1e-4\n"), MFT_ERR_RANGE,
     "surf.csv:3: field 4 (radius_m) = -0.0001", "> 0"},
    {"zero height", TEXT(HDR "0,0,0,1e-4\n"), MFT_ERR_RANGE, "surf.csv:2: field 3 (height_m) = 0",
     "> 0"},
    {"height above 2R", TEXT(HDR "0,0,2.5e-4,1e-4\n"), MFT_ERR_RANGE,
     "surf.csv:2: field 3 (height_m) = 0.00025", "twice field 4 (radius_m) = 0.0001"},
    {"blank inside", TEXT(HDR ROW "\n" ROW), MFT_ERR_PARSE,
     "surf.csv:3: blank line inside the data", "line 4"},
    {"NUL byte", TEXT(HDR "0,0\0,4e-5,1e-4\n"), MFT_ERR_PARSE, "surf.csv:2: NUL byte", NULL},
    {"empty file", TEXT(""), MFT_ERR_PARSE, "surf.csv: empty file", NULL},
    {"header only", TEXT(HDR), MFT_ERR_PARSE, "surf.csv: no asperity after the header", NULL},
    {"header and blank lines", TEXT(HDR "\n\r\n"), MFT_ERR_PARSE, "surf.csv: no asperity", NULL},
};

static void test_csv_errors(void **state) {
    (void)state;
    char path[512];
    tmp_path(path, sizeof path, "surf.csv");
    for (size_t k = 0; k < sizeof bad_csv / sizeof bad_csv[0]; ++k) {
        const csv_case *c = &bad_csv[k];
        write_text(path, c->text, c->len);
        mft_error err;
        mft_surface *s = mft_surface_read_csv(path, &err);
        if (s != NULL) {
            mft_surface_free(s);
            fail_msg("case '%s': read succeeded", c->name);
        }
        if (err.status != c->status)
            fail_msg("case '%s': status %d, expected %d (%s)", c->name, (int)err.status,
                     (int)c->status, err.message);
        if (strstr(err.message, c->fragment1) == NULL ||
            (c->fragment2 && strstr(err.message, c->fragment2) == NULL))
            fail_msg("case '%s': message \"%s\" lacks \"%s\" / \"%s\"", c->name, err.message,
                     c->fragment1, c->fragment2 ? c->fragment2 : "");
    }
}

/* The buffer entry point is the file reader's parser: the same asperities from the same bytes,
 * the same messages with the given name, and no reliance on a terminating NUL. */
static void test_csv_parse_buffer(void **state) {
    (void)state;
    const mft_surface_spec spec = paper_spec(MFT_SURFACE_LATTICE);
    char path[512];
    tmp_path(path, sizeof path, "buf.csv");
    mft_error err;
    mft_surface *a = generate_ok(&spec, 7);
    assert_int_equal(mft_surface_write_csv(a, path, &err), MFT_OK);
    size_t len;
    char *text = read_all(path, &len);
    mft_surface *from_file = mft_surface_read_csv(path, &err);
    if (from_file == NULL) fail_msg("read failed: %s", err.message);
    mft_surface *from_text = mft_surface_parse_csv(text, len, "buf", &err);
    if (from_text == NULL) fail_msg("parse failed: %s", err.message);
    assert_int_equal(err.status, MFT_OK);
    assert_string_equal(err.message, "");
    assert_true(mft_surface_count(from_text) > 100);
    assert_true(same_arrays(a, from_text));
    assert_true(same_arrays(from_file, from_text));
    mft_surface_free(from_file);
    mft_surface_free(from_text);
    free(text);
    mft_surface_free(a);

    /* every malformed case of the table fails the same way, named as given */
    for (size_t k = 0; k < sizeof bad_csv / sizeof bad_csv[0]; ++k) {
        const csv_case *c = &bad_csv[k];
        mft_surface *s = mft_surface_parse_csv(c->text, c->len, "surf.csv", &err);
        if (s != NULL) {
            mft_surface_free(s);
            fail_msg("case '%s': parse succeeded", c->name);
        }
        assert_int_equal(err.status, c->status);
        check_contains(err.message, c->fragment1);
        if (c->fragment2) check_contains(err.message, c->fragment2);
    }

    /* files around the reader's first read size (64 KiB) and its doublings: one row padded
     * with zeros to the exact size, read in full (the NUL after the text fits in every case) */
    static const size_t sizes[] = {65535, 65536, 65537, 131072};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; ++k) {
        const size_t want = sizes[k];
        char *big = malloc(want + 1);
        assert_non_null(big);
        const char *head = "x_m,y_m,height_m,radius_m\n0.5";
        const char *tail = ",0,1e-5,1e-4\n";
        const size_t hl = strlen(head), tl = strlen(tail);
        memcpy(big, head, hl);
        memset(big + hl, '0', want - hl - tl);
        memcpy(big + want - tl, tail, tl);
        write_text(path, big, want);
        mft_surface *f = mft_surface_read_csv(path, &err);
        if (f == NULL) fail_msg("size %zu: read failed: %s", want, err.message);
        mft_surface *t = mft_surface_parse_csv(big, want, path, &err);
        if (t == NULL) fail_msg("size %zu: parse failed: %s", want, err.message);
        assert_int_equal(mft_surface_count(f), 1);
        assert_true(mft_surface_x_m(f)[0] == 0.5);
        assert_true(same_arrays(f, t));
        mft_surface_free(f);
        mft_surface_free(t);
        free(big);
    }

    /* no name, no text */
    assert_null(mft_surface_parse_csv(NULL, 0, NULL, &err));
    assert_int_equal(err.status, MFT_ERR_PARSE);
    check_contains(err.message, "(surface CSV): empty file");
    assert_null(mft_surface_parse_csv(NULL, 3, "x", &err));
    assert_int_equal(err.status, MFT_ERR_INVALID);
}

/* A NUL byte anywhere is an error naming its line, also in the last line without '\n' and in
 * the header; the text is read up to len only. */
static void test_csv_parse_buffer_bytes(void **state) {
    (void)state;
    mft_error err;
    static const char nul_last[] = HDR ROW "0,0,4e-5,1e-4\0";
    assert_null(mft_surface_parse_csv(nul_last, sizeof nul_last - 1, "n.csv", &err));
    assert_int_equal(err.status, MFT_ERR_PARSE);
    check_contains(err.message, "n.csv:3: NUL byte");
    static const char nul_header[] = "x_m,y_m\0,height_m,radius_m\n" ROW;
    assert_null(mft_surface_parse_csv(nul_header, sizeof nul_header - 1, "n.csv", &err));
    check_contains(err.message, "n.csv:1: NUL byte");

    /* not NUL-terminated: the bytes after len (here a fifth field) are never looked at */
    const char body[] = HDR "1e-3,2e-3,4e-5,1e-4,9\n";
    const size_t len = sizeof body - 1 - 3; /* up to "1e-4" */
    char *exact = malloc(len);
    assert_non_null(exact);
    memcpy(exact, body, len); /* a heap block of exactly len bytes: ASan sees any over-read */
    mft_surface *s = mft_surface_parse_csv(exact, len, "t.csv", &err);
    if (s == NULL) fail_msg("parse failed: %s", err.message);
    assert_int_equal(mft_surface_count(s), 1);
    assert_true(mft_surface_x_m(s)[0] == 1e-3 && mft_surface_radius_m(s)[0] == 1e-4);
    mft_surface_free(s);
    /* cut inside the last number: "1e-" is not a number */
    s = mft_surface_parse_csv(exact, len - 1, "t.csv", &err);
    assert_null(s);
    check_contains(err.message, "t.csv:2: field 4 (radius_m) = '1e-' is not a number");
    free(exact);
}

static void test_csv_bad_paths(void **state) {
    (void)state;
    mft_error err;
    assert_null(mft_surface_read_csv(tmp_dir, &err)); /* a directory */
    assert_int_equal(err.status, MFT_ERR_IO);
    check_contains(err.message, tmp_dir);
    check_contains(err.message, strerror(EISDIR));

    char path[512];
    tmp_path(path, sizeof path, "missing.csv");
    assert_null(mft_surface_read_csv(path, &err));
    assert_int_equal(err.status, MFT_ERR_IO);
    check_contains(err.message, "missing.csv");
    check_contains(err.message, strerror(ENOENT));

    assert_null(mft_surface_read_csv(NULL, &err));
    assert_int_equal(err.status, MFT_ERR_INVALID);
    assert_null(mft_surface_read_csv("", NULL));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_kind_names),
        cmocka_unit_test(test_smooth),
        cmocka_unit_test(test_add_capacity),
        cmocka_unit_test(test_lattice_count_spacing_centring),
        cmocka_unit_test(test_lattice_exact_multiple),
        cmocka_unit_test(test_lattice_uniform_caps),
        cmocka_unit_test(test_lattice_errors),
        cmocka_unit_test(test_lattice_diagonal_overlap),
        cmocka_unit_test(test_lattice_reproducible),
        cmocka_unit_test(test_random_paper),
        cmocka_unit_test(test_random_small_caps_and_count_rounding),
        cmocka_unit_test(test_random_heights_truncated),
        cmocka_unit_test(test_random_reproducible),
        cmocka_unit_test(test_random_is_sequential_addition),
        cmocka_unit_test(test_random_margins_agree_at_scale),
        cmocka_unit_test(test_random_unreachable),
        cmocka_unit_test(test_spec_validation),
        cmocka_unit_test(test_csv_round_trip),
        cmocka_unit_test(test_csv_accepted_variants),
        cmocka_unit_test(test_csv_errors),
        cmocka_unit_test(test_csv_bad_paths),
        cmocka_unit_test(test_csv_parse_buffer),
        cmocka_unit_test(test_csv_parse_buffer_bytes),
    };
    return cmocka_run_group_tests(tests, make_tmp_dir, remove_tmp_dir);
}
