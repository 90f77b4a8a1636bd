/* src/fit.c: material parameters fitted to experiments (mft/fit.h, docs/cli.md `mft fit`).
 *
 * Models: JKR contact radius against load (MODEL.md section 2, paper eq. (2) inverted as
 * mft_jkr_a_bar_from_load_bar), Gent–Schultz G = Δγ0 [1 + c v^n] (MODEL.md section 3, paper
 * eq. (3)), and the pull-off of the smooth lens from the forward model (MODEL.md sections 2, 3,
 * 6: equilibrium loading to F_max, then Muller's path, src/muller.c).
 *
 * One least-squares driver (fit_solve) serves the three: GSL's trust-region solver
 * (gsl_multifit_nlinear_trust, Levenberg–Marquardt, Moré scaling, QR), stepped with
 * gsl_multifit_nlinear_iterate under our own stopping test, because GSL's test is not scale
 * free (its gradient test compares |Jᵀf| with max(½|f|², 1), so residuals of a few µm would
 * "converge" at once) and its step test is relative to |x|, which means nothing for ln p near 0.
 * Ours: converged when max_j |J_jᵀ f| / (|J_j| |f|) <= cos_tol (MINPACK's orthogonality test,
 * invariant under scaling of residuals and parameters), or when the rms residual is at the
 * model's rounding floor (exact data: there f is rounding noise and the cosine means nothing).
 *
 * Domain. A model may be undefined at a trial point (a JKR load below −F0; a Muller K outside
 * the solver's validated range; n outside (0, 1]). The residual function then returns a
 * constant, huge residual (BARRIER_RESIDUAL): the trial step is rejected by the trust-region
 * ratio test and the radius shrinks, which confines the iterates to the domain without a
 * discontinuous penalty inside it. When the solution lies beyond the edge the iterates press
 * against it, the orthogonality test never passes, and the failure message names the edge.
 *
 * Nothing here prints; the only allocations are the GSL workspace, the data copies and one
 * Muller path per rate fit. */
#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include "internal.h"
#include "mft/fit.h"
#include "mft/jkr.h"
#include "mft/material.h"
#include "mft/muller.h"

/* Residual of every point at a trial point outside the model's domain (see the top): above any
 * residual a fit can have (GSL rejects a trial whose |f| is not below the current one), while
 * |f|² stays finite for any number of points (dnrm2 scales). */
#define BARRIER_RESIDUAL 1e100
/* Iteration limits. Analytic fits converge in a handful of iterations from their linearised
 * starts; the rate fit from a start a factor 3 off in c takes a few tens. */
#define MAX_ITERATIONS 500
/* Orthogonality tolerances: analytic Jacobians reach 1e-15; the rate fit's differenced
 * Jacobian carries the Muller noise (1e-12) over the step (1e-5), about 1e-7 relative. */
#define COS_TOL_ANALYTIC 1e-10
#define COS_TOL_DIFFERENCED 1e-6
/* Rms residual at or below which a data set is fitted exactly: a few hundred roundings for the
 * closed forms, a hundred Muller tolerances for the rate model. */
#define EXACT_FLOOR_ANALYTIC 1e-12
#define EXACT_FLOOR_RATE_FACTOR 10.0
/* Columns of J whose norm is below this times the largest are taken as removed by the
 * covariance's rank-revealing QR (gsl_multifit_nlinear_covar's epsrel). */
#define COVARIANCE_EPSREL 1e-12
/* The Muller solver's validated range of K (mft/muller.h). */
#define MULLER_K_MIN 1e-8
#define MULLER_K_MAX 1e8
/* Fraction below min G of the start Δγ0 when Δγ0 is fitted (Gent–Schultz). */
#define GS_START_DG_FRACTION 0.9
/* The JKR start keeps every measured load this much inside −F0. */
#define JKR_START_MARGIN 1.05

#define WHY_MAX 512

const char *mft_fit_parameter_name(mft_fit_parameter parameter) {
    switch (parameter) {
    case MFT_FIT_REDUCED_MODULUS: return "reduced_modulus_Pa";
    case MFT_FIT_WORK_OF_ADHESION: return "work_of_adhesion_J_m2";
    case MFT_FIT_GENT_SCHULTZ_C: return "gent_schultz_c";
    case MFT_FIT_GENT_SCHULTZ_N: return "gent_schultz_n";
    }
    return "unknown";
}

void mft_fit_result_apply(const mft_fit_result *r, mft_material *m) {
    if (r == NULL || m == NULL) return;
    for (size_t i = 0; i < r->count && i < MFT_FIT_MAX_PARAMETERS; ++i) {
        switch (r->parameter[i]) {
        case MFT_FIT_REDUCED_MODULUS: m->reduced_modulus_Pa = r->value[i]; break;
        case MFT_FIT_WORK_OF_ADHESION: m->work_of_adhesion_J_m2 = r->value[i]; break;
        case MFT_FIT_GENT_SCHULTZ_C: m->gent_schultz_c = r->value[i]; break;
        case MFT_FIT_GENT_SCHULTZ_N: m->gent_schultz_n = r->value[i]; break;
        }
    }
}

mft_status mft_fit_result_get(const mft_fit_result *r, mft_fit_parameter parameter,
                              double *value, double *std_error) {
    if (r == NULL) return MFT_ERR_INVALID;
    for (size_t i = 0; i < r->count && i < MFT_FIT_MAX_PARAMETERS; ++i) {
        if (r->parameter[i] != parameter) continue;
        if (value) *value = r->value[i];
        if (std_error) *std_error = r->std_error[i];
        return MFT_OK;
    }
    return MFT_ERR_INVALID;
}

/* ----------------------------------------------------------------------------------------- */
/* Data files                                                                                 */

struct mft_fit_data {
    size_t count, capacity;
    double *x, *y;
    size_t *line;
};

void mft_fit_data_free(mft_fit_data *d) {
    if (d == NULL) return;
    free(d->x);
    free(d->y);
    free(d->line);
    free(d);
}

size_t mft_fit_data_count(const mft_fit_data *d) { return d ? d->count : 0; }
const double *mft_fit_data_x(const mft_fit_data *d) { return d ? d->x : NULL; }
const double *mft_fit_data_y(const mft_fit_data *d) { return d ? d->y : NULL; }
size_t mft_fit_data_line(const mft_fit_data *d, size_t i) {
    return d && i < d->count ? d->line[i] : 0;
}

static int is_blank(int c) { return c == ' ' || c == '\t'; }
static int is_digit(int c) { return c >= '0' && c <= '9'; }

/* Trims blanks (and a final '\r' once the line is cut) around [s, s + *len). */
static const char *trim(const char *s, size_t *len) {
    size_t n = *len;
    while (n > 0 && is_blank((unsigned char)*s)) {
        ++s;
        --n;
    }
    while (n > 0 && is_blank((unsigned char)s[n - 1])) --n;
    *len = n;
    return s;
}

/* Whether [s, s + len) is a decimal number [+-]digits[.digits][(e|E)[+-]digits] (no hex, nan,
 * inf: strtod would take them). */
static int is_decimal(const char *s, size_t len) {
    size_t i = 0, digits = 0;
    if (i < len && (s[i] == '+' || s[i] == '-')) ++i;
    while (i < len && is_digit((unsigned char)s[i])) ++i, ++digits;
    if (i < len && s[i] == '.') {
        ++i;
        while (i < len && is_digit((unsigned char)s[i])) ++i, ++digits;
    }
    if (digits == 0) return 0;
    if (i < len && (s[i] == 'e' || s[i] == 'E')) {
        ++i;
        if (i < len && (s[i] == '+' || s[i] == '-')) ++i;
        size_t exp_digits = 0;
        while (i < len && is_digit((unsigned char)s[i])) ++i, ++exp_digits;
        if (exp_digits == 0) return 0;
    }
    return i == len;
}

/* Whether the text looks like a spelling of NaN or infinity (for a precise message). */
static int names_non_finite(const char *s, size_t len) {
    char buf[16];
    size_t k = 0;
    for (size_t i = 0; i < len && k + 1 < sizeof buf; ++i) {
        const char c = s[i];
        if (c == '+' || c == '-') continue;
        buf[k++] = (char)(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    }
    buf[k] = '\0';
    return strcmp(buf, "nan") == 0 || strcmp(buf, "inf") == 0 || strcmp(buf, "infinity") == 0 ||
           strncmp(buf, "nan(", 4) == 0;
}

/* Parses one field; on failure why says what is wrong with it. */
static int parse_field(const char *s, size_t len, int positive, double *out, char *why,
                       size_t why_size) {
    char buf[128];
    if (len == 0) {
        snprintf(why, why_size, "is empty");
        return 0;
    }
    if (!is_decimal(s, len)) {
        if (names_non_finite(s, len))
            snprintf(why, why_size, "= '%.*s' is not a finite number", (int)(len > 60 ? 60 : len),
                     s);
        else
            snprintf(why, why_size, "= '%.*s' is not a number", (int)(len > 60 ? 60 : len), s);
        return 0;
    }
    if (len >= sizeof buf) {
        snprintf(why, why_size, "= '%.40s...' has more than %zu characters", s, sizeof buf - 1);
        return 0;
    }
    memcpy(buf, s, len);
    buf[len] = '\0';
    errno = 0;
    char *end = NULL;
    const double v = strtod(buf, &end);
    if (end != buf + len) {
        snprintf(why, why_size, "= '%s' is not a number", buf);
        return 0;
    }
    if (errno == ERANGE) {
        snprintf(why, why_size, "= '%s' is %s", buf,
                 isinf(v) ? "out of range of a double (overflow)"
                          : "too small for a double (underflow)");
        return 0;
    }
    if (positive && !(v > 0.0)) {
        snprintf(why, why_size, "= %s must be > 0", buf);
        return 0;
    }
    *out = v;
    return 1;
}

static int data_push(mft_fit_data *d, double x, double y, size_t line) {
    if (d->count == d->capacity) {
        const size_t cap = d->capacity ? 2 * d->capacity : 64;
        double *nx = realloc(d->x, cap * sizeof *nx);
        if (nx == NULL) return 0;
        d->x = nx;
        double *ny = realloc(d->y, cap * sizeof *ny);
        if (ny == NULL) return 0;
        d->y = ny;
        size_t *nl = realloc(d->line, cap * sizeof *nl);
        if (nl == NULL) return 0;
        d->line = nl;
        d->capacity = cap;
    }
    d->x[d->count] = x;
    d->y[d->count] = y;
    d->line[d->count] = line;
    d->count++;
    return 1;
}

/* Shortest %g form of v that reads back to v (messages quote data values exactly). */
static void format_shortest(double v, char *buf, size_t size) {
    for (int prec = 1; prec <= 17; ++prec) {
        snprintf(buf, size, "%.*g", prec, v);
        if (strtod(buf, NULL) == v) return;
    }
}

typedef struct {
    double x;
    size_t index;
} keyed;

static int keyed_cmp(const void *pa, const void *pb) {
    const keyed *a = pa, *b = pb;
    if (a->x < b->x) return -1;
    if (a->x > b->x) return 1;
    return a->index < b->index ? -1 : (a->index > b->index ? 1 : 0);
}

/* First pair (i < j in data order) of points with the same x; 0 when none, -1 out of memory. */
static int find_duplicate(const double *x, size_t count, size_t *first, size_t *second) {
    if (count < 2) return 0;
    keyed *k = malloc(count * sizeof *k);
    if (k == NULL) return -1;
    for (size_t i = 0; i < count; ++i) k[i] = (keyed){x[i], i};
    qsort(k, count, sizeof *k, keyed_cmp);
    int found = 0;
    for (size_t i = 1; i < count; ++i) {
        if (k[i].x != k[i - 1].x) continue;
        /* report the pair whose later member comes first in the file */
        if (!found || k[i].index < *second) {
            *first = k[i - 1].index;
            *second = k[i].index;
            found = 1;
        }
    }
    free(k);
    return found;
}

/* The body of mft_fit_data_read_csv, under the C locale. */
static mft_fit_data *read_csv(FILE *f, const char *path, const char *x_name, const char *y_name,
                              unsigned flags, size_t min_points, mft_error *err) {
    mft_fit_data *d = calloc(1, sizeof *d);
    if (d == NULL) {
        mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory", path);
        return NULL;
    }
    char *line = NULL;
    size_t line_cap = 0;
    size_t lineno = 0;
    int have_header = 0;
    char why[WHY_MAX];
    ssize_t got;
    errno = 0;
    while ((got = getline(&line, &line_cap, f)) >= 0) {
        ++lineno;
        size_t len = (size_t)got;
        if (memchr(line, '\0', len) != NULL) {
            mft__error_set(err, MFT_ERR_PARSE, "%s:%zu: line contains a NUL byte", path, lineno);
            goto fail;
        }
        if (len > 0 && line[len - 1] == '\n') --len;
        if (len > 0 && line[len - 1] == '\r') --len;
        const char *s = line;
        if (lineno == 1 && len >= 3 && memcmp(s, "\xEF\xBB\xBF", 3) == 0) {
            s += 3; /* UTF-8 byte-order mark (spreadsheets write one) */
            len -= 3;
        }
        size_t tlen = len;
        const char *t = trim(s, &tlen);
        if (tlen == 0) continue; /* blank line */
        const char *comma = memchr(t, ',', tlen);
        size_t fields = 1;
        if (comma != NULL) {
            fields = 2;
            if (memchr(comma + 1, ',', tlen - (size_t)(comma + 1 - t)) != NULL) fields = 3;
        }
        if (!have_header) {
            size_t l0 = comma ? (size_t)(comma - t) : tlen;
            const char *h0 = trim(t, &l0);
            size_t l1 = comma ? tlen - (size_t)(comma + 1 - t) : 0;
            const char *h1 = comma ? trim(comma + 1, &l1) : "";
            if (fields != 2 || l0 != strlen(x_name) || memcmp(h0, x_name, l0) != 0 ||
                l1 != strlen(y_name) || memcmp(h1, y_name, l1) != 0) {
                mft__error_set(err, MFT_ERR_PARSE,
                               "%s:%zu: header '%.*s' must name the two columns %s,%s (in this "
                               "order)",
                               path, lineno, (int)(tlen > 200 ? 200 : tlen), t, x_name, y_name);
                goto fail;
            }
            have_header = 1;
            continue;
        }
        if (fields != 2) {
            size_t n = 1;
            for (size_t i = 0; i < tlen; ++i) n += t[i] == ',';
            mft__error_set(err, MFT_ERR_PARSE, "%s:%zu: expected 2 fields (%s,%s), found %zu",
                           path, lineno, x_name, y_name, n);
            goto fail;
        }
        size_t lx = (size_t)(comma - t), ly = tlen - (size_t)(comma + 1 - t);
        const char *fx = trim(t, &lx), *fy = trim(comma + 1, &ly);
        double x = 0.0, y = 0.0;
        if (!parse_field(fx, lx, (flags & MFT_FIT_X_POSITIVE) != 0, &x, why, sizeof why)) {
            mft__error_set(err, MFT_ERR_PARSE, "%s:%zu: %s %s", path, lineno, x_name, why);
            goto fail;
        }
        if (!parse_field(fy, ly, (flags & MFT_FIT_Y_POSITIVE) != 0, &y, why, sizeof why)) {
            mft__error_set(err, MFT_ERR_PARSE, "%s:%zu: %s %s", path, lineno, y_name, why);
            goto fail;
        }
        if (!data_push(d, x, y, lineno)) {
            mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory at line %zu", path, lineno);
            goto fail;
        }
        errno = 0;
    }
    if (ferror(f)) {
        mft__error_set(err, MFT_ERR_IO, "%s: cannot read: %s", path,
                       strerror(errno ? errno : EIO));
        goto fail;
    }
    if (!have_header) {
        mft__error_set(err, MFT_ERR_PARSE, "%s: empty file (expected the header %s,%s)", path,
                       x_name, y_name);
        goto fail;
    }
    size_t i = 0, j = 0;
    const int dup = find_duplicate(d->x, d->count, &i, &j);
    if (dup < 0) {
        mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory", path);
        goto fail;
    }
    if (dup > 0) {
        char xs[32];
        format_shortest(d->x[j], xs, sizeof xs);
        mft__error_set(err, MFT_ERR_PARSE,
                       "%s:%zu: duplicate row: %s = %s is also at line %zu (average the "
                       "repeated measurements or drop one)",
                       path, d->line[j], x_name, xs, d->line[i]);
        goto fail;
    }
    if (d->count < min_points) {
        mft__error_set(err, MFT_ERR_RANGE,
                       "%s: %zu data point%s, but this fit needs at least %zu (one more than "
                       "its parameters)",
                       path, d->count, d->count == 1 ? "" : "s", min_points);
        goto fail;
    }
    free(line);
    return d;
fail:
    free(line);
    mft_fit_data_free(d);
    return NULL;
}

mft_fit_data *mft_fit_data_read_csv(const char *path, const char *x_name, const char *y_name,
                                    unsigned flags, size_t min_points, mft_error *err) {
    mft__error_clear(err);
    if (path == NULL || x_name == NULL || y_name == NULL) {
        mft__error_set(err, MFT_ERR_INVALID, "fit data: NULL argument");
        return NULL;
    }
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        mft__error_set(err, MFT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    /* strtod follows LC_NUMERIC: read in the "C" locale, for this thread only. */
    locale_t c_locale = newlocale(LC_ALL_MASK, "C", (locale_t)0);
    if (c_locale == (locale_t)0) {
        fclose(f);
        mft__error_set(err, MFT_ERR_NOMEM, "%s: cannot create the C locale", path);
        return NULL;
    }
    const locale_t previous = uselocale(c_locale);
    mft_fit_data *d = read_csv(f, path, x_name, y_name, flags, min_points, err);
    uselocale(previous);
    freelocale(c_locale);
    fclose(f); /* read-only */
    return d;
}

/* ----------------------------------------------------------------------------------------- */
/* Models                                                                                     */

double mft_fit_jkr_contact_radius_m(double radius_m, double E, double dg, double force_N) {
    mft_jkr_scales s;
    if (!isfinite(force_N) || mft_jkr_scales_compute(radius_m, E, dg, &s) != MFT_OK) return NAN;
    return s.a0_m * mft_jkr_a_bar_from_load_bar(force_N / s.F0_N);
}

double mft_fit_gent_schultz_G_J_m2(double dg, double c, double n, double v) {
    if (!mft__is_positive(dg) || !mft__is_positive(c) || !isfinite(n) || !mft__is_positive(v))
        return NAN;
    return dg * (1.0 + c * pow(v, n));
}

/* ----------------------------------------------------------------------------------------- */
/* The least-squares driver                                                                   */

/* What every model context starts with. */
typedef struct {
    size_t evaluations;
    int outside;              /* the last evaluated point was outside the domain */
    size_t outside_count;     /* trial points rejected for being outside */
    char outside_why[WHY_MAX]; /* why the last one was */
    mft_status hard_status;   /* a failure that is not a domain edge (out of memory) */
    char hard_why[WHY_MAX];
} fit_common;

static void fill_barrier(gsl_vector *f) { gsl_vector_set_all(f, BARRIER_RESIDUAL); }

static void mark_outside(fit_common *c, const char *fmt, ...) MFT__PRINTF(2, 3);
static void mark_outside(fit_common *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->outside_why, sizeof c->outside_why, fmt, ap);
    va_end(ap);
    c->outside = 1;
    c->outside_count++;
}

typedef struct {
    const char *name; /* "fit jkr" */
    size_t n, p;
    int (*f)(const gsl_vector *x, void *ctx, gsl_vector *f);
    int (*df)(const gsl_vector *x, void *ctx, gsl_matrix *J);
    void *ctx; /* starts with a fit_common */
    double cos_tol, exact_floor;
    const char *hint; /* appended to a failure to converge: what the model needs of the data */
    /* Describes x (the fitted point) for messages: "c = 31, n = 0.25". */
    void (*describe)(const gsl_vector *x, const void *ctx, char *buf, size_t size);
} fit_problem;

typedef struct {
    double cos_max, rms;
} fit_measure;

static fit_measure measure(const gsl_matrix *J, const gsl_vector *f) {
    fit_measure m;
    const double fnorm = gsl_blas_dnrm2(f);
    m.rms = fnorm / sqrt((double)f->size);
    m.cos_max = 0.0;
    for (size_t j = 0; j < J->size2; ++j) {
        gsl_vector_const_view col = gsl_matrix_const_column(J, j);
        const double cnorm = gsl_blas_dnrm2(&col.vector);
        double dot = 0.0;
        gsl_blas_ddot(&col.vector, f, &dot);
        /* a zero column says nothing about convergence; the covariance check refuses it */
        if (cnorm > 0.0) m.cos_max = fmax(m.cos_max, fabs(dot) / (cnorm * fnorm));
    }
    if (!isfinite(m.rms)) m.cos_max = NAN;
    return m;
}

/* The solution of a converged problem: x, covariance of x and the residual vector. */
typedef struct {
    double x[MFT_FIT_MAX_PARAMETERS];
    double cov[MFT_FIT_MAX_PARAMETERS][MFT_FIT_MAX_PARAMETERS]; /* scaled by χ²/dof */
    double chi2;
    size_t iterations, evaluations;
    int exact;
    int singular;          /* the covariance removed a column: the fit cannot separate them */
    char where[WHY_MAX];   /* the solution, described for messages */
} fit_solution;

/* Iterations looked back on to tell whether a fit that ran out of iterations was pressing
 * against the domain's edge. */
#define EDGE_LOOKBACK 20

static mft_status fit_solve(const fit_problem *pb, const double *x0, double *residuals_out,
                            fit_solution *sol, mft_error *err) {
    fit_common *common = pb->ctx;
    char where[WHY_MAX];
    gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
    params.trs = gsl_multifit_nlinear_trs_lm;
    params.scale = gsl_multifit_nlinear_scale_more;
    params.solver = gsl_multifit_nlinear_solver_qr;
    gsl_multifit_nlinear_fdf fdf = {0};
    fdf.f = pb->f;
    fdf.df = pb->df;
    fdf.fvv = NULL;
    fdf.n = pb->n;
    fdf.p = pb->p;
    fdf.params = pb->ctx;

    gsl_error_handler_t *old_handler = gsl_set_error_handler_off();
    mft_status st = MFT_OK;
    gsl_multifit_nlinear_workspace *w =
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, pb->n, pb->p);
    gsl_vector *x = gsl_vector_alloc(pb->p);
    gsl_vector *f0 = gsl_vector_alloc(pb->n);
    gsl_matrix *covar = gsl_matrix_alloc(pb->p, pb->p);
    if (w == NULL || x == NULL || f0 == NULL || covar == NULL) {
        st = mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory", pb->name);
        goto done;
    }
    for (size_t j = 0; j < pb->p; ++j) gsl_vector_set(x, j, x0[j]);

    /* The start must be inside the domain (GSL would otherwise start from a barrier). */
    pb->f(x, pb->ctx, f0);
    if (common->hard_status == MFT_OK && common->outside) {
        pb->describe(x, pb->ctx, where, sizeof where);
        st = mft__error_set(err, MFT_ERR_RANGE,
                            "%s: the starting point (%s) is outside the model's domain: %s",
                            pb->name, where, common->outside_why);
        goto done;
    }
    int gs = common->hard_status == MFT_OK ? gsl_multifit_nlinear_init(x, &fdf, w) : GSL_SUCCESS;
    if (common->hard_status != MFT_OK) {
        st = mft__error_set(err, common->hard_status, "%s: %s", pb->name, common->hard_why);
        goto done;
    }
    if (gs != GSL_SUCCESS) {
        st = mft__error_set(err, MFT_ERR_NUMERIC, "%s: cannot start: %s", pb->name,
                            gsl_strerror(gs));
        goto done;
    }
    common->outside_count = 0;
    size_t iterations = 0;
    int converged = 0, exact = 0, no_progress = 0;
    size_t outside_before_last = 0;          /* domain rejections before the last iteration */
    size_t outside_history[EDGE_LOOKBACK] = {0}; /* the same, EDGE_LOOKBACK iterations back */
    for (;;) {
        const fit_measure m = measure(gsl_multifit_nlinear_jac(w),
                                      gsl_multifit_nlinear_residual(w));
        if (m.rms <= pb->exact_floor) {
            converged = exact = 1;
            break;
        }
        if (m.cos_max <= pb->cos_tol) {
            converged = 1;
            break;
        }
        if (no_progress) {
            /* The trust region cannot reduce |f| any further. At a minimum whose residuals
             * carry the model's noise that is expected: accept it when the orthogonality is
             * within the square root of the tolerance and the rejected steps were not at the
             * domain's edge. */
            if (m.cos_max <= sqrt(pb->cos_tol) && common->outside_count == outside_before_last)
                converged = 1;
            break;
        }
        if (iterations >= MAX_ITERATIONS) break;
        outside_history[iterations % EDGE_LOOKBACK] = common->outside_count;
        outside_before_last = common->outside_count;
        gs = gsl_multifit_nlinear_iterate(w);
        ++iterations;
        if (common->hard_status != MFT_OK) {
            st = mft__error_set(err, common->hard_status, "%s: %s", pb->name, common->hard_why);
            goto done;
        }
        if (gs == GSL_ENOPROG) {
            no_progress = 1;
            continue;
        }
        if (gs != GSL_SUCCESS) {
            st = mft__error_set(err, MFT_ERR_NUMERIC, "%s: iteration %zu failed: %s", pb->name,
                                iterations, gsl_strerror(gs));
            goto done;
        }
    }
    const gsl_vector *xf = gsl_multifit_nlinear_position(w);
    pb->describe(xf, pb->ctx, where, sizeof where);
    if (!converged) {
        const fit_measure m = measure(gsl_multifit_nlinear_jac(w),
                                      gsl_multifit_nlinear_residual(w));
        /* at the edge: domain rejections in the failing iteration, or in the last ones */
        const size_t back = outside_history[iterations % EDGE_LOOKBACK];
        const int at_edge = no_progress ? common->outside_count > outside_before_last
                                        : common->outside_count > back;
        if (at_edge) {
            st = mft__error_set(err, MFT_ERR_NOCONV,
                                "%s: did not converge after %zu iterations: the best fit lies "
                                "beyond the edge of the model's domain (%s); last point %s, "
                                "rms residual %.3g: the data do not follow the model (%s)",
                                pb->name, iterations, common->outside_why, where, m.rms,
                                pb->hint);
        } else {
            st = mft__error_set(err, MFT_ERR_NOCONV,
                                "%s: did not converge after %zu iterations (%s; gradient "
                                "cosine %.2g > %.2g) at %s, rms residual %.3g: the data do "
                                "not follow the model (%s)",
                                pb->name, iterations,
                                no_progress ? "the trust region could not reduce the residuals"
                                            : "the iteration limit was reached",
                                m.cos_max, pb->cos_tol, where, m.rms, pb->hint);
        }
        goto done;
    }

    /* Covariance (JᵀJ)⁻¹ at the solution, scaled by the residual variance χ²/dof. */
    const gsl_vector *f = gsl_multifit_nlinear_residual(w);
    double chi2 = 0.0;
    gsl_blas_ddot(f, f, &chi2);
    gs = gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), COVARIANCE_EPSREL, covar);
    if (gs != GSL_SUCCESS) {
        st = mft__error_set(err, MFT_ERR_NUMERIC, "%s: covariance: %s", pb->name,
                            gsl_strerror(gs));
        goto done;
    }
    const double dof = (double)(pb->n - pb->p);
    sol->singular = 0;
    for (size_t i = 0; i < pb->p; ++i) {
        const double cii = gsl_matrix_get(covar, i, i);
        if (!(cii > 0.0) || !isfinite(cii)) sol->singular = 1;
    }
    snprintf(sol->where, sizeof sol->where, "%s", where);
    for (size_t i = 0; i < pb->p; ++i) {
        sol->x[i] = gsl_vector_get(xf, i);
        for (size_t j = 0; j < pb->p; ++j)
            sol->cov[i][j] = gsl_matrix_get(covar, i, j) * chi2 / dof;
    }
    sol->chi2 = chi2;
    sol->iterations = iterations;
    sol->evaluations = common->evaluations;
    sol->exact = exact;
    if (residuals_out)
        for (size_t i = 0; i < pb->n; ++i) residuals_out[i] = gsl_vector_get(f, i);
done:
    gsl_matrix_free(covar);
    gsl_vector_free(f0);
    gsl_vector_free(x);
    gsl_multifit_nlinear_free(w);
    gsl_set_error_handler(old_handler);
    return st;
}

/* Fills out from a solution whose parameter j is ln p_j when is_log[j], p_j otherwise.
 * residual_scale converts the solver's residuals to the reported unit. */
static mft_status fill_result(const char *name, const fit_solution *sol, size_t points,
                              size_t p, const mft_fit_parameter *which, const int *is_log,
                              double residual_scale, mft_fit_result *out, mft_error *err) {
    memset(out, 0, sizeof *out);
    out->count = p;
    for (size_t i = 0; i < p; ++i) {
        const double se_x = sqrt(sol->cov[i][i]);
        out->parameter[i] = which[i];
        out->value[i] = is_log[i] ? exp(sol->x[i]) : sol->x[i];
        out->std_error[i] = is_log[i] ? out->value[i] * se_x : se_x;
        const int positive = which[i] != MFT_FIT_GENT_SCHULTZ_N;
        if (!isfinite(out->value[i]) || !isfinite(out->std_error[i]) ||
            (positive && !(out->value[i] > 0.0)))
            return mft__error_set(err, MFT_ERR_RANGE,
                                  "%s: %s = %g (standard error %g) is not a finite positive "
                                  "number",
                                  name, mft_fit_parameter_name(which[i]), out->value[i],
                                  out->std_error[i]);
        if (which[i] == MFT_FIT_GENT_SCHULTZ_N &&
            !(out->value[i] >= MFT_FIT_N_MIN && out->value[i] <= 1.0))
            return mft__error_set(
                err, MFT_ERR_RANGE,
                "%s: the fitted n = %.6g is outside [%g, 1], the physical range of the "
                "Gent-Schultz exponent (%s): the data do not follow the model",
                name, out->value[i], MFT_FIT_N_MIN,
                out->value[i] > 1.0 ? "n > 1: the dissipation grows faster than v"
                : out->value[i] < -MFT_FIT_N_MIN
                    ? "n < 0: the dissipation decreases with the velocity"
                    : "n -> 0: no rate dependence");
    }
    /* after the range checks, which say more about data that do not fit the model */
    MFT__RETURN_IF(sol->singular, err, MFT_ERR_NUMERIC,
                   "%s: the data do not determine the parameters separately (the Jacobian is "
                   "singular at %s): measure over a wider range",
                   name, sol->where);
    for (size_t i = 0; i < p; ++i)
        for (size_t j = 0; j < p; ++j)
            out->correlation[i][j] =
                i == j ? 1.0 : sol->cov[i][j] / sqrt(sol->cov[i][i] * sol->cov[j][j]);
    for (size_t i = 0; i < p; ++i) {
        if (isfinite(out->std_error[i])) continue;
        return mft__error_set(err, MFT_ERR_NUMERIC, "%s: the standard error of %s is not finite",
                              name, mft_fit_parameter_name(which[i]));
    }
    out->points = points;
    out->dof = points - p;
    out->residual_norm = sqrt(sol->chi2) * residual_scale;
    out->rms_residual = out->residual_norm / sqrt((double)points);
    out->iterations = sol->iterations;
    out->evaluations = sol->evaluations;
    out->converged = 1;
    out->exact = sol->exact;
    return MFT_OK;
}

/* Common checks of a data set: count, finiteness, positivity, no repeated x. */
static mft_status check_points(const char *name, const char *x_name, const char *y_name,
                               const double *x, const double *y, size_t count, size_t p,
                               int x_positive, int y_positive, mft_error *err) {
    MFT__RETURN_IF(x == NULL || y == NULL, err, MFT_ERR_INVALID, "%s: data is NULL", name);
    MFT__RETURN_IF(count < p + 1, err, MFT_ERR_RANGE,
                   "%s: %zu data point%s, but fitting %zu parameters needs at least %zu", name,
                   count, count == 1 ? "" : "s", p, p + 1);
    for (size_t i = 0; i < count; ++i) {
        MFT__RETURN_IF(!isfinite(x[i]) || (x_positive && !(x[i] > 0.0)), err, MFT_ERR_RANGE,
                       "%s: point %zu: %s = %g must be finite%s", name, i + 1, x_name, x[i],
                       x_positive ? " and > 0" : "");
        MFT__RETURN_IF(!isfinite(y[i]) || (y_positive && !(y[i] > 0.0)), err, MFT_ERR_RANGE,
                       "%s: point %zu: %s = %g must be finite%s", name, i + 1, y_name, y[i],
                       y_positive ? " and > 0" : "");
    }
    size_t a = 0, b = 0;
    const int dup = find_duplicate(x, count, &a, &b);
    MFT__RETURN_IF(dup < 0, err, MFT_ERR_NOMEM, "%s: out of memory", name);
    if (dup > 0) {
        char xs[32];
        format_shortest(x[a], xs, sizeof xs);
        return mft__error_set(err, MFT_ERR_INVALID,
                              "%s: points %zu and %zu have the same %s = %s (duplicate rows)",
                              name, a + 1, b + 1, x_name, xs);
    }
    return MFT_OK;
}

/* Least-squares line y = a + b x; 0 when x has no spread. */
static int fit_line(const double *x, const double *y, size_t n, double *a, double *b) {
    double mx = 0.0, my = 0.0;
    for (size_t i = 0; i < n; ++i) {
        mx += x[i];
        my += y[i];
    }
    mx /= (double)n;
    my /= (double)n;
    double sxx = 0.0, sxy = 0.0;
    for (size_t i = 0; i < n; ++i) {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
    }
    if (!(sxx > 0.0)) return 0;
    *b = sxy / sxx;
    *a = my - *b * mx;
    return isfinite(*a) && isfinite(*b);
}

/* ----------------------------------------------------------------------------------------- */
/* JKR                                                                                        */

typedef struct {
    fit_common common;
    const double *F, *a;
    size_t n;
    double R, a_scale; /* residuals are (a_model − a)/a_scale inside the solver */
} jkr_ctx;

static void jkr_describe(const gsl_vector *x, const void *vctx, char *buf, size_t size) {
    (void)vctx;
    snprintf(buf, size, "E* = %.6g Pa, work of adhesion = %.6g J/m^2", exp(gsl_vector_get(x, 0)),
             exp(gsl_vector_get(x, 1)));
}

/* Scales at x; 0 (and the domain marked) when a load is below −F0 or a scale is not finite. */
static int jkr_scales_at(jkr_ctx *c, const gsl_vector *x, mft_jkr_scales *s) {
    const double E = exp(gsl_vector_get(x, 0)), dg = exp(gsl_vector_get(x, 1));
    if (mft_jkr_scales_compute(c->R, E, dg, s) != MFT_OK) {
        mark_outside(&c->common, "E* = %g Pa and work of adhesion %g J/m^2 are not finite "
                     "positive numbers", E, dg);
        return 0;
    }
    for (size_t i = 0; i < c->n; ++i)
        if (!(c->F[i] / s->F0_N > -1.0)) {
            mark_outside(&c->common,
                         "a load %g N below -F0 = -1.5 pi R work_of_adhesion = %g N, where the "
                         "stable JKR branch does not exist",
                         c->F[i], -s->F0_N);
            return 0;
        }
    return 1;
}

static int jkr_f(const gsl_vector *x, void *vctx, gsl_vector *f) {
    jkr_ctx *c = vctx;
    mft_jkr_scales s;
    c->common.evaluations++;
    c->common.outside = 0;
    if (!jkr_scales_at(c, x, &s)) {
        fill_barrier(f);
        return GSL_SUCCESS;
    }
    for (size_t i = 0; i < c->n; ++i) {
        const double a = s.a0_m * mft_jkr_a_bar_from_load_bar(c->F[i] / s.F0_N);
        gsl_vector_set(f, i, (a - c->a[i]) / c->a_scale);
    }
    return GSL_SUCCESS;
}

/* ∂a/∂ln E* = −a/3 (a0 ∝ E*^(−1/3), F̄ independent of E*);
 * ∂a/∂ln Δγ0 = a/3 + a0 (dā/dF̄)(−F̄), with dā/dF̄ = h^(−1/3)/(6s), s = (1+F̄)^(1/2), h = (1+s)/2. */
static int jkr_df(const gsl_vector *x, void *vctx, gsl_matrix *J) {
    jkr_ctx *c = vctx;
    mft_jkr_scales s;
    if (!jkr_scales_at(c, x, &s)) {
        /* Only called at accepted points, which are inside the domain. */
        c->common.hard_status = MFT_ERR_NUMERIC;
        snprintf(c->common.hard_why, sizeof c->common.hard_why,
                 "Jacobian requested outside the domain");
        return GSL_EDOM;
    }
    for (size_t i = 0; i < c->n; ++i) {
        const double Fb = c->F[i] / s.F0_N;
        const double sq = sqrt(1.0 + Fb), h = 0.5 * (1.0 + sq);
        const double abar = cbrt(h * h);
        const double a = s.a0_m * abar;
        const double dabar = 1.0 / (6.0 * sq * cbrt(h));
        gsl_matrix_set(J, i, 0, -a / 3.0 / c->a_scale);
        gsl_matrix_set(J, i, 1, (a / 3.0 - s.a0_m * dabar * Fb) / c->a_scale);
    }
    return GSL_SUCCESS;
}

mft_status mft_fit_jkr(const double *force_N, const double *contact_radius_m, size_t count,
                       double radius_m, mft_fit_result *out, double *residuals,
                       mft_error *err) {
    static const char name[] = "fit jkr";
    mft__error_clear(err);
    MFT__RETURN_IF(out == NULL, err, MFT_ERR_INVALID, "%s: out is NULL", name);
    MFT__RETURN_IF(!mft__is_positive(radius_m), err, MFT_ERR_RANGE,
                   "%s: sphere radius %g m must be finite and > 0", name, radius_m);
    MFT__TRY(check_points(name, "force_N", "contact_radius_m", force_N, contact_radius_m, count,
                          2, 0, 1, err));

    /* Start: F/a^(3/2) = (4E* / 3R) a^(3/2) − (8πΔγ0E*)^(1/2), exact for JKR data. */
    double *u = malloc(2 * count * sizeof *u);
    MFT__RETURN_IF(u == NULL, err, MFT_ERR_NOMEM, "%s: out of memory", name);
    double *v = u + count, a_sum = 0.0, F_min = INFINITY;
    for (size_t i = 0; i < count; ++i) {
        const double a15 = contact_radius_m[i] * sqrt(contact_radius_m[i]);
        u[i] = a15;
        v[i] = force_N[i] / a15;
        a_sum += contact_radius_m[i];
        F_min = fmin(F_min, force_N[i]);
    }
    double intercept = 0.0, slope = 0.0;
    const int line_ok = fit_line(u, v, count, &intercept, &slope);
    free(u);
    MFT__RETURN_IF(!line_ok, err, MFT_ERR_RANGE,
                   "%s: every point has the same contact radius: nothing to fit", name);
    MFT__RETURN_IF(!(slope > 0.0), err, MFT_ERR_RANGE,
                   "%s: the contact radius does not grow with the load (slope of F/a^1.5 "
                   "against a^1.5 is %g): the data do not follow JKR",
                   name, slope);
    const double E0 = 0.75 * radius_m * slope;
    double dg0;
    if (intercept < 0.0) {
        dg0 = intercept * intercept / (8.0 * MFT__PI * E0);
    } else {
        /* No adhesion visible in the linearisation (noise): start from an adhesive term of 10 %
         * of the Hertz term at the mean radius. */
        const double am = a_sum / (double)count;
        const double hertz = 4.0 * E0 * am * am * am / (3.0 * radius_m);
        const double adh = 0.1 * hertz / (am * sqrt(am));
        dg0 = adh * adh / (8.0 * MFT__PI * E0);
    }
    /* Every load must stay above −F0 = −1.5πRΔγ0. */
    if (F_min < 0.0) dg0 = fmax(dg0, JKR_START_MARGIN * -F_min / (1.5 * MFT__PI * radius_m));

    jkr_ctx ctx = {.F = force_N, .a = contact_radius_m, .n = count, .R = radius_m,
                   .a_scale = a_sum / (double)count};
    const fit_problem pb = {name, count, 2, jkr_f, jkr_df, &ctx, COS_TOL_ANALYTIC,
                            EXACT_FLOOR_ANALYTIC,
                            "the contact radius must grow with the load as a JKR contact's",
                            jkr_describe};
    const double x0[2] = {log(E0), log(dg0)};
    fit_solution sol;
    MFT__TRY(fit_solve(&pb, x0, residuals, &sol, err));
    if (residuals)
        for (size_t i = 0; i < count; ++i) residuals[i] *= ctx.a_scale;
    static const mft_fit_parameter which[2] = {MFT_FIT_REDUCED_MODULUS, MFT_FIT_WORK_OF_ADHESION};
    static const int is_log[2] = {1, 1};
    return fill_result(name, &sol, count, 2, which, is_log, ctx.a_scale, out, err);
}

/* ----------------------------------------------------------------------------------------- */
/* Gent–Schultz                                                                               */

typedef struct {
    fit_common common;
    const double *v, *G;
    size_t n;
    double dg_fixed; /* > 0: given; 0: fitted as x[2] = ln Δγ0 */
} gs_ctx;

static void gs_describe(const gsl_vector *x, const void *vctx, char *buf, size_t size) {
    const gs_ctx *c = vctx;
    if (c->dg_fixed > 0.0)
        snprintf(buf, size, "c = %.6g, n = %.6g", exp(gsl_vector_get(x, 0)),
                 gsl_vector_get(x, 1));
    else
        snprintf(buf, size, "c = %.6g, n = %.6g, work of adhesion = %.6g J/m^2",
                 exp(gsl_vector_get(x, 0)), gsl_vector_get(x, 1), exp(gsl_vector_get(x, 2)));
}

/* Whether x is inside the domain: every c v_i^n finite and, when Δγ0 is fitted, the largest at
 * least MFT_FIT_VISCOUS_MIN (below that G does not depend on v and c, n are meaningless). */
static int gs_inside(gs_ctx *c, const gsl_vector *x) {
    const double lc = gsl_vector_get(x, 0), n = gsl_vector_get(x, 1);
    double t_max = 0.0;
    for (size_t i = 0; i < c->n; ++i) {
        const double t = exp(lc + n * log(c->v[i]));
        if (!isfinite(t)) {
            mark_outside(&c->common, "c v^n = %g is not finite at v = %g m/s", t, c->v[i]);
            return 0;
        }
        t_max = fmax(t_max, t);
    }
    if (c->dg_fixed == 0.0 && t_max < MFT_FIT_VISCOUS_MIN) {
        mark_outside(&c->common,
                     "the viscous term c v^n below %g at every velocity, i.e. G independent "
                     "of the velocity: the data show no rate dependence to fit",
                     MFT_FIT_VISCOUS_MIN);
        return 0;
    }
    return 1;
}

static int gs_f(const gsl_vector *x, void *vctx, gsl_vector *f) {
    gs_ctx *c = vctx;
    c->common.evaluations++;
    c->common.outside = 0;
    if (!gs_inside(c, x)) {
        fill_barrier(f);
        return GSL_SUCCESS;
    }
    const double lc = gsl_vector_get(x, 0), n = gsl_vector_get(x, 1);
    const double ldg = c->dg_fixed > 0.0 ? log(c->dg_fixed) : gsl_vector_get(x, 2);
    for (size_t i = 0; i < c->n; ++i) {
        const double t = exp(lc + n * log(c->v[i]));
        gsl_vector_set(f, i, ldg + log1p(t) - log(c->G[i]));
    }
    return GSL_SUCCESS;
}

/* ∂/∂ln c = t/(1+t), ∂/∂n = t ln v/(1+t), ∂/∂ln Δγ0 = 1. */
static int gs_df(const gsl_vector *x, void *vctx, gsl_matrix *J) {
    gs_ctx *c = vctx;
    const double lc = gsl_vector_get(x, 0), n = gsl_vector_get(x, 1);
    for (size_t i = 0; i < c->n; ++i) {
        const double lv = log(c->v[i]);
        const double t = exp(lc + n * lv);
        const double w = t / (1.0 + t);
        gsl_matrix_set(J, i, 0, w);
        gsl_matrix_set(J, i, 1, w * lv);
        if (c->dg_fixed == 0.0) gsl_matrix_set(J, i, 2, 1.0);
    }
    return GSL_SUCCESS;
}

mft_status mft_fit_gent_schultz(const double *velocity_m_s, const double *G_J_m2, size_t count,
                                double work_of_adhesion_J_m2, mft_fit_result *out,
                                double *residuals, mft_error *err) {
    static const char name[] = "fit gent-schultz";
    mft__error_clear(err);
    MFT__RETURN_IF(out == NULL, err, MFT_ERR_INVALID, "%s: out is NULL", name);
    MFT__RETURN_IF(!(work_of_adhesion_J_m2 == 0.0 || mft__is_positive(work_of_adhesion_J_m2)),
                   err, MFT_ERR_RANGE,
                   "%s: work of adhesion %g J/m^2 must be finite and > 0 (or 0 to fit it)",
                   name, work_of_adhesion_J_m2);
    const int fit_dg = work_of_adhesion_J_m2 == 0.0;
    const size_t p = fit_dg ? 3 : 2;
    MFT__TRY(check_points(name, "velocity_m_s", "energy_release_rate_J_m2", velocity_m_s, G_J_m2,
                          count, p, 1, 1, err));

    double G_min = INFINITY;
    for (size_t i = 0; i < count; ++i) G_min = fmin(G_min, G_J_m2[i]);
    const double dg0 = fit_dg ? GS_START_DG_FRACTION * G_min : work_of_adhesion_J_m2;

    /* Start: ln(G/Δγ0 − 1) = ln c + n ln v over the points with G > Δγ0. */
    double *lx = malloc(2 * count * sizeof *lx);
    MFT__RETURN_IF(lx == NULL, err, MFT_ERR_NOMEM, "%s: out of memory", name);
    double *ly = lx + count;
    size_t m = 0;
    for (size_t i = 0; i < count; ++i) {
        if (!(G_J_m2[i] > dg0)) continue;
        lx[m] = log(velocity_m_s[i]);
        ly[m] = log(G_J_m2[i] / dg0 - 1.0);
        if (isfinite(ly[m])) ++m;
    }
    double lc0 = 0.0, n0 = 0.0;
    const int line_ok = m >= 2 && fit_line(lx, ly, m, &lc0, &n0);
    if (line_ok && !(n0 >= MFT_FIT_N_MIN && n0 <= 1.0)) {
        /* clamp n into the model's range and refit ln c for it: the start stays on the data */
        n0 = fmin(fmax(n0, MFT_FIT_N_MIN), 1.0);
        double sum = 0.0;
        for (size_t i = 0; i < m; ++i) sum += ly[i] - n0 * lx[i];
        lc0 = sum / (double)m;
    }
    free(lx);
    MFT__RETURN_IF(!line_ok, err, MFT_ERR_RANGE,
                   "%s: %zu point%s with G above the work of adhesion %g J/m^2: at least two "
                   "are needed to see the rate dependence",
                   name, m, m == 1 ? "" : "s", dg0);

    gs_ctx ctx = {.v = velocity_m_s, .G = G_J_m2, .n = count,
                  .dg_fixed = fit_dg ? 0.0 : work_of_adhesion_J_m2};
    const fit_problem pb = {name, count, p, gs_f, gs_df, &ctx, COS_TOL_ANALYTIC,
                            EXACT_FLOOR_ANALYTIC,
                            "G must grow with the velocity as a power law above the work of "
                            "adhesion",
                            gs_describe};
    const double x0[3] = {lc0, n0, log(dg0)};
    fit_solution sol;
    MFT__TRY(fit_solve(&pb, x0, residuals, &sol, err));
    static const mft_fit_parameter which[3] = {MFT_FIT_GENT_SCHULTZ_C, MFT_FIT_GENT_SCHULTZ_N,
                                               MFT_FIT_WORK_OF_ADHESION};
    static const int is_log[3] = {1, 0, 1};
    return fill_result(name, &sol, count, p, which, is_log, 1.0, out, err);
}

/* ----------------------------------------------------------------------------------------- */
/* Rate: pull-off of the smooth lens from the forward model                                  */

typedef struct {
    fit_common common;
    const double *V, *P; /* imposed velocities, measured pull-offs */
    size_t n;
    mft_fit_rate_setup setup;
    mft_jkr_scales lens;
    double a_start, d_start; /* equilibrium at F_max, dimensionless */
    double tol;
    mft_muller_path *path;
    gsl_vector *fp, *fm; /* work vectors of the differenced Jacobian */
} rate_ctx;

static void rate_describe(const gsl_vector *x, const void *vctx, char *buf, size_t size) {
    (void)vctx;
    snprintf(buf, size, "c = %.6g, n = %.6g", exp(gsl_vector_get(x, 0)), gsl_vector_get(x, 1));
}

/* Model pull-off [N] at imposed velocity V for c, n; 0 with the domain marked when undefined. */
static int rate_pull_off(rate_ctx *c, double gs_c, double n, double V, double *pull_off_N) {
    if (!(n > 0.0 && n <= 1.0) || !isfinite(n)) {
        mark_outside(&c->common, "n = %g outside (0, 1]", n);
        return 0;
    }
    if (!mft__is_positive(gs_c)) {
        mark_outside(&c->common, "c = %g is not a finite positive number", gs_c);
        return 0;
    }
    mft_material m = c->setup.material;
    m.gent_schultz_c = gs_c;
    m.gent_schultz_n = n;
    const double beta = mft_beta_from_velocity(&m, V, c->setup.velocity_factor);
    const double K = mft_muller_K(&m, c->setup.lens_radius_m, beta);
    if (!(K >= MULLER_K_MIN && K <= MULLER_K_MAX)) {
        mark_outside(&c->common,
                     "Muller's K = %g at V = %g m/s is outside the solver's validated range "
                     "[%g, %g]%s",
                     K, V, MULLER_K_MIN, MULLER_K_MAX,
                     K > MULLER_K_MAX ? " (beta -> 0, the elastic limit: c V^n too small, as "
                                        "for pull-offs that hardly grow with the rate)"
                                      : " (beta too large: c V^n too large)");
        return 0;
    }
    const mft_status st = mft_muller_path_solve(c->path, n, K, c->a_start, c->d_start, c->tol);
    if (st != MFT_OK) {
        if (st == MFT_ERR_NOMEM) {
            c->common.hard_status = st;
            snprintf(c->common.hard_why, sizeof c->common.hard_why, "out of memory");
        }
        mark_outside(&c->common, "the Muller path at V = %g m/s failed: %s", V,
                     mft_muller_path_error(c->path));
        return 0;
    }
    *pull_off_N = c->lens.F0_N * mft_muller_path_summary(c->path)->pull_off_bar;
    return 1;
}

static int rate_eval(rate_ctx *c, double lc, double n, gsl_vector *f) {
    c->common.evaluations++;
    c->common.outside = 0;
    for (size_t i = 0; i < c->n; ++i) {
        double P = 0.0;
        if (!rate_pull_off(c, exp(lc), n, c->V[i], &P)) return 0;
        gsl_vector_set(f, i, (P - c->P[i]) / c->P[i]);
    }
    return 1;
}

static int rate_f(const gsl_vector *x, void *vctx, gsl_vector *f) {
    rate_ctx *c = vctx;
    if (!rate_eval(c, gsl_vector_get(x, 0), gsl_vector_get(x, 1), f)) fill_barrier(f);
    return c->common.hard_status == MFT_OK ? GSL_SUCCESS : GSL_ENOMEM;
}

/* Central differences of step MFT_FIT_RATE_FD_STEP (one-sided at the edge n = 1). */
static int rate_df(const gsl_vector *x, void *vctx, gsl_matrix *J) {
    rate_ctx *c = vctx;
    const double x0[2] = {gsl_vector_get(x, 0), gsl_vector_get(x, 1)};
    const size_t outside_before = c->common.outside_count;
    for (size_t j = 0; j < 2; ++j) {
        const double h = MFT_FIT_RATE_FD_STEP * (j == 0 ? 1.0 : fmax(x0[1], 0.1));
        double xp[2] = {x0[0], x0[1]}, xm[2] = {x0[0], x0[1]};
        xp[j] += h;
        xm[j] -= h;
        double span = 2.0 * h;
        const int ok_p = rate_eval(c, xp[0], xp[1], c->fp);
        const int ok_m = rate_eval(c, xm[0], xm[1], c->fm);
        if (ok_p && !ok_m) { /* one-sided from the centre, towards the defined side */
            span = h;
            if (!rate_eval(c, x0[0], x0[1], c->fm)) goto fail;
        } else if (!ok_p && ok_m) {
            span = h;
            if (!rate_eval(c, x0[0], x0[1], c->fp)) goto fail;
        } else if (!ok_p && !ok_m) {
            goto fail;
        }
        for (size_t i = 0; i < c->n; ++i)
            gsl_matrix_set(J, i, j, (gsl_vector_get(c->fp, i) - gsl_vector_get(c->fm, i)) / span);
    }
    /* the differencing probes are not trial points: they do not count as domain rejections */
    c->common.outside_count = outside_before;
    c->common.outside = 0;
    return GSL_SUCCESS;
fail:
    if (c->common.hard_status == MFT_OK) {
        c->common.hard_status = MFT_ERR_NUMERIC;
        snprintf(c->common.hard_why, sizeof c->common.hard_why,
                 "the Jacobian cannot be differenced at c = %g, n = %g: %.300s", exp(x0[0]), x0[1],
                 c->common.outside_why);
    }
    return GSL_EDOM;
}

/* Validates the setup and computes the lens scales and the start of every path. */
static mft_status rate_prepare(const char *name, const mft_fit_rate_setup *setup, rate_ctx *c,
                               mft_error *err) {
    MFT__RETURN_IF(setup == NULL, err, MFT_ERR_INVALID, "%s: setup is NULL", name);
    MFT__RETURN_IF(!mft__is_positive(setup->material.reduced_modulus_Pa) ||
                       !mft__is_positive(setup->material.work_of_adhesion_J_m2),
                   err, MFT_ERR_RANGE,
                   "%s: E* = %g Pa and work of adhesion %g J/m^2 must be finite and > 0", name,
                   setup->material.reduced_modulus_Pa, setup->material.work_of_adhesion_J_m2);
    MFT__RETURN_IF(!mft__is_positive(setup->lens_radius_m), err, MFT_ERR_RANGE,
                   "%s: lens radius %g m must be finite and > 0", name, setup->lens_radius_m);
    MFT__RETURN_IF(!mft__is_positive(setup->max_load_N), err, MFT_ERR_RANGE,
                   "%s: maximum load %g N must be finite and > 0", name, setup->max_load_N);
    MFT__RETURN_IF(!mft__is_positive(setup->velocity_factor), err, MFT_ERR_RANGE,
                   "%s: velocity factor %g must be finite and > 0", name,
                   setup->velocity_factor);
    const double tol = setup->tolerance == 0.0 ? MFT_FIT_RATE_DEFAULT_TOLERANCE
                                               : setup->tolerance;
    MFT__RETURN_IF(!(tol >= 1e-14 && tol <= 1e-6), err, MFT_ERR_RANGE,
                   "%s: tolerance %g must be in [1e-14, 1e-6] (or 0 for the default)", name,
                   setup->tolerance);
    c->setup = *setup;
    c->tol = tol;
    MFT__RETURN_IF(mft_jkr_scales_compute(setup->lens_radius_m, setup->material.reduced_modulus_Pa,
                                          setup->material.work_of_adhesion_J_m2,
                                          &c->lens) != MFT_OK,
                   err, MFT_ERR_RANGE, "%s: the lens scales are not finite", name);
    c->a_start = mft_jkr_a_bar_from_load_bar(setup->max_load_N / c->lens.F0_N);
    c->d_start = mft_jkr_equilibrium_delta_bar(c->a_start);
    MFT__RETURN_IF(!isfinite(c->a_start) || !isfinite(c->d_start), err, MFT_ERR_RANGE,
                   "%s: no equilibrium contact at the maximum load %g N", name,
                   setup->max_load_N);
    c->path = mft_muller_path_create();
    MFT__RETURN_IF(c->path == NULL, err, MFT_ERR_NOMEM, "%s: out of memory", name);
    return MFT_OK;
}

mft_status mft_fit_rate_pull_off_N(const mft_fit_rate_setup *setup, double gs_c, double n,
                                   const double *velocity_m_s, size_t count, double *pull_off_N,
                                   mft_error *err) {
    static const char name[] = "rate model";
    mft__error_clear(err);
    MFT__RETURN_IF((velocity_m_s == NULL || pull_off_N == NULL) && count > 0, err,
                   MFT_ERR_INVALID, "%s: NULL array", name);
    rate_ctx c = {0};
    MFT__TRY(rate_prepare(name, setup, &c, err));
    mft_status st = MFT_OK;
    for (size_t i = 0; i < count; ++i) {
        if (!mft__is_positive(velocity_m_s[i])) {
            st = mft__error_set(err, MFT_ERR_RANGE, "%s: velocity %g m/s must be finite and > 0",
                                name, velocity_m_s[i]);
            break;
        }
        if (!rate_pull_off(&c, gs_c, n, velocity_m_s[i], &pull_off_N[i])) {
            st = mft__error_set(err, c.common.hard_status != MFT_OK ? c.common.hard_status
                                                                    : MFT_ERR_RANGE,
                                "%s: %s", name, c.common.outside_why);
            break;
        }
    }
    mft_muller_path_free(c.path);
    return st;
}

mft_status mft_fit_rate(const double *velocity_m_s, const double *pull_off_N, size_t count,
                        const mft_fit_rate_setup *setup, mft_fit_result *out, double *residuals,
                        mft_error *err) {
    static const char name[] = "fit rate";
    mft__error_clear(err);
    MFT__RETURN_IF(out == NULL, err, MFT_ERR_INVALID, "%s: out is NULL", name);
    MFT__TRY(check_points(name, "velocity_m_s", "pull_off_N", velocity_m_s, pull_off_N, count, 2,
                          1, 1, err));
    MFT__RETURN_IF(setup == NULL, err, MFT_ERR_INVALID, "%s: setup is NULL", name);
    MFT__RETURN_IF(!mft__is_positive(setup->material.gent_schultz_c) ||
                       !(setup->material.gent_schultz_n > 0.0 &&
                         setup->material.gent_schultz_n <= 1.0),
                   err, MFT_ERR_RANGE,
                   "%s: the starting point c = %g, n = %g needs c > 0 and n in (0, 1]", name,
                   setup->material.gent_schultz_c, setup->material.gent_schultz_n);
    rate_ctx ctx = {0};
    MFT__TRY(rate_prepare(name, setup, &ctx, err));
    mft_status st = MFT_OK;
    size_t below = 0;
    for (size_t i = 0; i < count; ++i) below += pull_off_N[i] < ctx.lens.F0_N;
    if (below == count) {
        st = mft__error_set(err, MFT_ERR_RANGE,
                            "%s: every pull-off is below the elastic JKR pull-off F0 = 1.5 pi "
                            "R_L work_of_adhesion = %g N, which the model exceeds at any rate: "
                            "check E*, the work of adhesion and R_L of the scenario",
                            name, ctx.lens.F0_N);
        goto done;
    }
    ctx.V = velocity_m_s;
    ctx.P = pull_off_N;
    ctx.n = count;
    ctx.fp = gsl_vector_alloc(count);
    ctx.fm = gsl_vector_alloc(count);
    if (ctx.fp == NULL || ctx.fm == NULL) {
        st = mft__error_set(err, MFT_ERR_NOMEM, "%s: out of memory", name);
        goto done;
    }
    const fit_problem pb = {name, count, 2, rate_f, rate_df, &ctx, COS_TOL_DIFFERENCED,
                            EXACT_FLOOR_RATE_FACTOR * ctx.tol,
                            "the model's pull-off grows with the velocity for every c > 0 and n "
                            "in (0, 1]: the measured ones must too",
                            rate_describe};
    const double x0[2] = {log(setup->material.gent_schultz_c), setup->material.gent_schultz_n};
    fit_solution sol;
    st = fit_solve(&pb, x0, residuals, &sol, err);
    if (st == MFT_OK) {
        static const mft_fit_parameter which[2] = {MFT_FIT_GENT_SCHULTZ_C,
                                                   MFT_FIT_GENT_SCHULTZ_N};
        static const int is_log[2] = {1, 0};
        st = fill_result(name, &sol, count, 2, which, is_log, 1.0, out, err);
    }
done:
    gsl_vector_free(ctx.fp);
    gsl_vector_free(ctx.fm);
    mft_muller_path_free(ctx.path);
    return st;
}
