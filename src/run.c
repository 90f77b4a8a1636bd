/* src/run.c: a scenario's study (every list combination × realization) and its files.
 *
 * The output contract (docs/cli.md): summary.json with the inputs in SI, the smooth-lens
 * reference values (F_po,JKR = 1.5πR_LΔγ0 and its EAH), one object per cycle and the mean and
 * standard deviation over realizations; curves/<run>.csv with both branches of each cycle.
 *
 * The study is split into units (mft/run.h): unit u = (realization k, max_load index i),
 * u = k × n_loads + i, with all its unloadings. A unit is computed on its own (its surface
 * built, the lens loaded, probed, unloaded in every mode) into a self-contained blob: per cycle
 * the scalars of its run object, the exact text of its curve file and, with several
 * realizations, the curves as doubles for the mean curves; for i = 0 the text of its surface
 * file. Blobs are kept in the work folder out_dir.resume/ (one file per unit, atomic) and the
 * output folder is assembled from them in unit order, so its bytes do not depend on who
 * computed the units or in which order, nor on an interruption in between. Every file of the
 * output is written atomically into a staging folder moved into place at the end, summary.json
 * last, so a folder with a summary is complete. */
#include <errno.h>
#include <fcntl.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "internal.h"
#include "mft/contact.h"
#include "mft/jkr.h"
#include "mft/muller.h"
#include "mft/run.h"
#include "mft/surface.h"

/* One unloading of the protocol: elastic, or viscoelastic at one rate. */
typedef struct {
    unsigned mode;
    double velocity_m_s; /* NaN when elastic or when beta was given directly */
    double beta;         /* NaN when elastic */
} unloading_spec;

static size_t unloading_specs(const mft_scenario *sc, unloading_spec *out) {
    size_t n = 0;
    if (sc->protocol.unloading & MFT_UNLOADING_ELASTIC)
        out[n++] = (unloading_spec){MFT_UNLOADING_ELASTIC, NAN, NAN};
    if (sc->protocol.unloading & MFT_UNLOADING_VISCOELASTIC) {
        if (sc->protocol.beta_count > 0) {
            for (size_t j = 0; j < sc->protocol.beta_count; ++j)
                out[n++] = (unloading_spec){MFT_UNLOADING_VISCOELASTIC, NAN, sc->protocol.beta[j]};
        } else {
            for (size_t j = 0; j < sc->protocol.velocity_count; ++j) {
                const double v = sc->protocol.velocity_m_s[j];
                out[n++] = (unloading_spec){
                    MFT_UNLOADING_VISCOELASTIC, v,
                    mft_beta_from_velocity(&sc->material, v, sc->protocol.velocity_factor)};
            }
        }
    }
    return n;
}

size_t mft_run_cycle_count(const mft_scenario *sc) {
    unloading_spec specs[MFT_SCENARIO_LIST_MAX + 1];
    return (size_t)sc->surface.realizations * sc->protocol.max_load_count *
           unloading_specs(sc, specs);
}

/* ---- formatting ------------------------------------------------------------------------ */

static int curve_finite(mft_curve c) {
    for (size_t k = 0; k < c.count; ++k)
        if (!isfinite(c.delta_m[k]) || !isfinite(c.force_N[k]) || !isfinite(c.area_m2[k]) ||
            !isfinite(c.contact_line_m[k]))
            return 0;
    return 1;
}

static void append_curve(mft__text *t, const char *phase, mft_curve c) {
    for (size_t k = 0; k < c.count; ++k) {
        const double v[4] = {c.delta_m[k], c.force_N[k], c.area_m2[k], c.contact_line_m[k]};
        char tail[32] = ",";
        const size_t len = 1 + mft__format_size(c.contacts[k], tail + 1);
        memcpy(tail + len, "\n", 2);
        mft__text_append_row(t, phase, v, 4, tail);
    }
}

/* The text of a cycle's curve file (name: its name in messages). */
static mft_status curve_text(const char *name, mft_curve loading, mft_curve unloading,
                             mft__text *t, mft_error *err) {
    if (!curve_finite(loading) || !curve_finite(unloading))
        return mft__error_set(err, MFT_ERR_NUMERIC, "run: non-finite value in the curves of %s",
                              name);
    mft__text_appendf(t, "phase,delta_m,force_N,area_m2,contact_line_m,contacts\n");
    append_curve(t, "loading", loading);
    append_curve(t, "unloading", unloading);
    return t->failed ? mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory for %s", name)
                     : MFT_OK;
}

/* cJSON turns NaN into null silently: every number goes through here and is checked. */
static int add_number(cJSON *obj, const char *name, double x, int *bad) {
    if (!isfinite(x)) *bad = 1;
    return cJSON_AddNumberToObject(obj, name, x) != NULL;
}

static cJSON *number_list(const double *xs, size_t n) {
    cJSON *a = cJSON_CreateArray();
    for (size_t k = 0; a && k < n; ++k) cJSON_AddItemToArray(a, cJSON_CreateNumber(xs[k]));
    return a;
}

/* A surface parameter the scenario did not give (0) is written as null. */
static void add_given(cJSON *obj, const char *name, double x) {
    if (x > 0.0)
        cJSON_AddNumberToObject(obj, name, x);
    else
        cJSON_AddNullToObject(obj, name);
}

static cJSON *scenario_json(const mft_scenario *sc) {
    cJSON *s = cJSON_CreateObject();
    cJSON_AddStringToObject(s, "source", sc->source);
    cJSON *m = cJSON_AddObjectToObject(s, "material");
    cJSON_AddNumberToObject(m, "reduced_modulus_Pa", sc->material.reduced_modulus_Pa);
    cJSON_AddNumberToObject(m, "work_of_adhesion_J_m2", sc->material.work_of_adhesion_J_m2);
    cJSON_AddNumberToObject(m, "gent_schultz_c", sc->material.gent_schultz_c);
    cJSON_AddNumberToObject(m, "gent_schultz_n", sc->material.gent_schultz_n);
    cJSON *ind = cJSON_AddObjectToObject(s, "indenter");
    cJSON_AddNumberToObject(ind, "radius_m", sc->indenter_radius_m);
    cJSON *su = cJSON_AddObjectToObject(s, "surface");
    cJSON_AddStringToObject(su, "kind", mft_surface_kind_name(sc->surface.kind));
    if (sc->surface.file[0])
        cJSON_AddStringToObject(su, "file", sc->surface.file);
    else
        cJSON_AddNullToObject(su, "file");
    add_given(su, "side_m", sc->surface.side_m);
    add_given(su, "density_m2", sc->surface.density_m2);
    add_given(su, "height_mean_m", sc->surface.height_mean_m);
    cJSON_AddNumberToObject(su, "height_sigma_m", sc->surface.height_sigma_m);
    add_given(su, "radius_min_m", sc->surface.radius_min_m);
    add_given(su, "radius_max_m", sc->surface.radius_max_m);
    cJSON_AddNumberToObject(su, "seed", (double)sc->surface.seed);
    cJSON_AddNumberToObject(su, "realizations", sc->surface.realizations);
    cJSON *p = cJSON_AddObjectToObject(s, "protocol");
    cJSON_AddItemToObject(p, "max_load_N",
                          number_list(sc->protocol.max_load_N, sc->protocol.max_load_count));
    cJSON_AddItemToObject(p, "velocity_m_s",
                          number_list(sc->protocol.velocity_m_s, sc->protocol.velocity_count));
    cJSON_AddNumberToObject(p, "velocity_factor", sc->protocol.velocity_factor);
    if (sc->protocol.beta_count > 0)
        cJSON_AddItemToObject(p, "beta", number_list(sc->protocol.beta, sc->protocol.beta_count));
    else
        cJSON_AddNullToObject(p, "beta");
    cJSON *u = cJSON_AddArrayToObject(p, "unloading");
    if (sc->protocol.unloading & MFT_UNLOADING_ELASTIC)
        cJSON_AddItemToArray(u, cJSON_CreateString("elastic"));
    if (sc->protocol.unloading & MFT_UNLOADING_VISCOELASTIC)
        cJSON_AddItemToArray(u, cJSON_CreateString("viscoelastic"));
    cJSON *o = cJSON_AddObjectToObject(s, "output");
    if (sc->output.has_probe_load)
        cJSON_AddNumberToObject(o, "probe_load_N", sc->output.probe_load_N);
    else
        cJSON_AddNullToObject(o, "probe_load_N");
    cJSON_AddNumberToObject(o, "curve_points", (double)sc->output.curve_points);
    cJSON_AddBoolToObject(o, "write_surfaces", sc->output.write_surfaces);
    return s;
}

/* ---- the study ------------------------------------------------------------------------- */

static mft_surface *build_surface(const mft_scenario *sc, unsigned realization,
                                  mft_error *err) {
    const mft_surface_spec spec = {sc->surface.kind,          sc->surface.side_m,
                                   sc->surface.density_m2,    sc->surface.height_mean_m,
                                   sc->surface.height_sigma_m, sc->surface.radius_min_m,
                                   sc->surface.radius_max_m,  sc->surface.file};
    return mft_surface_generate(&spec, sc->indenter_radius_m, sc->surface.seed + realization,
                                err);
}

/* Scalar results of one cycle, kept for the statistics over realizations (NaN: not defined
 * for this cycle, e.g. no probe, or no elastic run to split the hysteresis against). */
typedef struct {
    double delta_max_m, contacts_at_max, area_at_max_m2, contact_line_at_max_m;
    double pull_off_N, pull_off_over_jkr, delta_at_pull_off_m, delta_at_release_m;
    double hysteresis_J, hysteresis_over_eah, hysteresis_elastic_J, hysteresis_viscous_J;
    double probe_area_m2, probe_contact_line_m, probe_contacts;
} cycle_scalars;

static const struct {
    const char *name;
    size_t offset;
} SCALARS[] = {
#define SCALAR(field) {#field, offsetof(cycle_scalars, field)}
    SCALAR(delta_max_m),          SCALAR(contacts_at_max),      SCALAR(area_at_max_m2),
    SCALAR(contact_line_at_max_m), SCALAR(pull_off_N),          SCALAR(pull_off_over_jkr),
    SCALAR(delta_at_pull_off_m),  SCALAR(delta_at_release_m),   SCALAR(hysteresis_J),
    SCALAR(hysteresis_over_eah),  SCALAR(hysteresis_elastic_J), SCALAR(hysteresis_viscous_J),
    SCALAR(probe_area_m2),        SCALAR(probe_contact_line_m), SCALAR(probe_contacts),
#undef SCALAR
};
#define SCALAR_COUNT (sizeof SCALARS / sizeof SCALARS[0])

static double scalar_of(const cycle_scalars *c, size_t k) {
    return *(const double *)((const char *)c + SCALARS[k].offset);
}

/* Mean and sample standard deviation (n − 1; 0 for a single value). */
static void mean_std(const double *x, size_t n, double *mean, double *std) {
    double m = 0.0;
    for (size_t k = 0; k < n; ++k) m += x[k];
    m /= (double)n;
    double v = 0.0;
    for (size_t k = 0; k < n; ++k) v += (x[k] - m) * (x[k] - m);
    *mean = m;
    *std = n > 1 ? sqrt(v / (double)(n - 1)) : 0.0;
}

static const char *mode_name(unsigned mode) {
    return mode == MFT_UNLOADING_ELASTIC ? "elastic" : "viscoelastic";
}

/* A cycle's two curves, copied for the mean curves over realizations. */
typedef struct {
    size_t n[2];    /* loading, unloading */
    double *v[2][4]; /* delta, force, area, line per branch (contacts as double) */
    double *contacts[2];
    double *block;
} kept_curves;

/* Resamples a branch (x monotone, either direction) at monotone abscissae xq, linearly between
 * samples, with a cursor since both run the same way; past the last sample of an unloading
 * branch there is no contact left (0), elsewhere the nearest end value is kept. */
static void resample(const double *x, const double *y, size_t n, const double *xq, size_t m,
                     int unloading, double *out) {
    const int desc = n > 1 && x[n - 1] < x[0];
    size_t j = 0;
    for (size_t q = 0; q < m; ++q) {
        const double v = xq[q];
        /* advance while v lies beyond segment [j, j+1] in the branch's direction */
        while (j + 1 < n && (desc ? v < x[j + 1] : v > x[j + 1])) ++j;
        if (j + 1 >= n) {
            out[q] = unloading && (desc ? v < x[n - 1] : v > x[n - 1]) ? 0.0 : y[n - 1];
        } else if (desc ? v > x[j] : v < x[j]) {
            out[q] = y[j]; /* before the first sample */
        } else {
            const double x0 = x[j], x1 = x[j + 1];
            out[q] = x1 == x0 ? y[j + 1] : y[j] + (y[j + 1] - y[j]) * (v - x0) / (x1 - x0);
        }
    }
}

/* curves/mean_F<i>_<mode>.csv: mean and std over realizations on a common abscissa, the
 * approach relative to each realization's own Δ_max (u = Δ − Δ_max): the realizations differ
 * in where Δ = 0 is (their highest cap) by more than the loop's width, but all reach F_max at
 * u = 0 and unload from there. Loading on [−min Δ_max, 0], unloading from 0 down to the
 * deepest release of any realization. */
static mft_status write_mean_curves(const char *path, kept_curves *kc, unsigned n_real,
                                    size_t points, mft_error *err) {
    double u_min = -INFINITY, u_end = 0.0;
    for (unsigned k = 0; k < n_real; ++k) {
        const double d_max = kc[k].v[0][0][kc[k].n[0] - 1];
        for (int b = 0; b < 2; ++b)
            for (size_t j = 0; j < kc[k].n[b]; ++j) kc[k].v[b][0][j] -= d_max;
        u_min = fmax(u_min, kc[k].v[0][0][0]);
        u_end = fmin(u_end, kc[k].v[1][0][kc[k].n[1] - 1]);
    }
    /* grid, then per quantity and realization the resampled values */
    double *grid = malloc(points * sizeof(double));
    double *vals = malloc((size_t)n_real * 4 * points * sizeof(double));
    double *col = malloc(n_real * sizeof(double));
    if (grid == NULL || vals == NULL || col == NULL) {
        free(grid);
        free(vals);
        free(col);
        return mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory");
    }
    mft__text t = {0};
    mft__text_appendf(&t, "phase,delta_minus_max_m,force_mean_N,force_std_N,area_mean_m2,area_std_m2,"
                          "contact_line_mean_m,contact_line_std_m,contacts_mean,contacts_std\n");
    for (int b = 0; b < 2; ++b) {
        for (size_t j = 0; j < points; ++j) {
            const double f = (double)j / (double)(points - 1);
            grid[j] = b == 0 ? u_min * (1.0 - f) : f * u_end;
        }
        for (unsigned k = 0; k < n_real; ++k)
            for (int q = 0; q < 4; ++q)
                resample(kc[k].v[b][0], q < 3 ? kc[k].v[b][q + 1] : kc[k].contacts[b], kc[k].n[b],
                         grid, points, b == 1, vals + ((size_t)k * 4 + (size_t)q) * points);
        for (size_t j = 0; j < points; ++j) {
            double row[9] = {grid[j]};
            for (int q = 0; q < 4; ++q) {
                for (unsigned k = 0; k < n_real; ++k)
                    col[k] = vals[((size_t)k * 4 + (size_t)q) * points + j];
                mean_std(col, n_real, &row[1 + 2 * q], &row[2 + 2 * q]);
            }
            mft__text_append_row(&t, b == 0 ? "loading" : "unloading", row, 9, "\n");
        }
    }
    free(grid);
    free(vals);
    free(col);
    const mft_status st = t.failed ? mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory")
                                   : mft__write_file_atomic(path, t.data, t.length, err);
    mft__text_free(&t);
    return st;
}

/* A cycle's numbers as kept in a unit blob: the scalars of the statistics and what else its
 * run object shows (the probe's load, approach and smooth-lens values; NaN without a probe;
 * how the Muller paths were obtained: NaN for an elastic unloading). */
typedef struct {
    cycle_scalars s;
    double max_load_N;
    double probe_load_N, probe_delta_m, probe_smooth_area_m2, probe_smooth_contact_line_m;
    double paths_tabulated;  /* 1: from a table, 0: each integrated */
    double table_paths;      /* integrated to build and check the table */
    double integration_steps; /* of the contacts' own integrated paths */
} cycle_record;
#define RECORD_DOUBLES (sizeof(cycle_record) / sizeof(double))
_Static_assert(sizeof(cycle_record) == 23 * sizeof(double), "a cycle record is 23 doubles");

static void add_run_json(cJSON *runs, const mft_scenario *sc, unsigned k,
                         const unloading_spec *spec, const cycle_record *r, const char *curve_rel,
                         int *bad) {
    const cycle_scalars *cs = &r->s;
    cJSON *run = cJSON_CreateObject();
    cJSON_AddItemToArray(runs, run);
    cJSON_AddNumberToObject(run, "realization", k);
    cJSON_AddNumberToObject(run, "seed", (double)(sc->surface.seed + k));
    add_number(run, "max_load_N", r->max_load_N, bad);
    cJSON_AddStringToObject(run, "unloading", mode_name(spec->mode));
    if (isfinite(spec->velocity_m_s))
        add_number(run, "velocity_m_s", spec->velocity_m_s, bad);
    else
        cJSON_AddNullToObject(run, "velocity_m_s");
    if (spec->mode == MFT_UNLOADING_VISCOELASTIC)
        add_number(run, "beta", spec->beta, bad);
    else
        cJSON_AddNullToObject(run, "beta");
    add_number(run, "delta_max_m", cs->delta_max_m, bad);
    cJSON_AddNumberToObject(run, "contacts_at_max", cs->contacts_at_max);
    add_number(run, "area_at_max_m2", cs->area_at_max_m2, bad);
    add_number(run, "contact_line_at_max_m", cs->contact_line_at_max_m, bad);
    add_number(run, "pull_off_N", cs->pull_off_N, bad);
    add_number(run, "pull_off_over_jkr", cs->pull_off_over_jkr, bad);
    add_number(run, "delta_at_pull_off_m", cs->delta_at_pull_off_m, bad);
    add_number(run, "delta_at_release_m", cs->delta_at_release_m, bad);
    add_number(run, "hysteresis_J", cs->hysteresis_J, bad);
    add_number(run, "hysteresis_over_eah", cs->hysteresis_over_eah, bad);
    if (isfinite(cs->hysteresis_viscous_J)) {
        add_number(run, "hysteresis_elastic_J", cs->hysteresis_elastic_J, bad);
        add_number(run, "hysteresis_viscous_J", cs->hysteresis_viscous_J, bad);
    } else {
        cJSON_AddNullToObject(run, "hysteresis_elastic_J");
        cJSON_AddNullToObject(run, "hysteresis_viscous_J");
    }
    if (spec->mode == MFT_UNLOADING_VISCOELASTIC) {
        cJSON_AddStringToObject(run, "muller_paths",
                                r->paths_tabulated != 0.0 ? "tabulated" : "integrated");
        add_number(run, "muller_table_paths", r->table_paths, bad);
        add_number(run, "muller_integration_steps", r->integration_steps, bad);
    } else {
        cJSON_AddNullToObject(run, "muller_paths");
        cJSON_AddNullToObject(run, "muller_table_paths");
        cJSON_AddNullToObject(run, "muller_integration_steps");
    }
    if (sc->output.has_probe_load) {
        cJSON *p = cJSON_AddObjectToObject(run, "probe");
        add_number(p, "load_N", r->probe_load_N, bad);
        add_number(p, "delta_m", r->probe_delta_m, bad);
        add_number(p, "area_m2", cs->probe_area_m2, bad);
        add_number(p, "contact_line_m", cs->probe_contact_line_m, bad);
        cJSON_AddNumberToObject(p, "contacts", cs->probe_contacts);
        add_number(p, "smooth_area_m2", r->probe_smooth_area_m2, bad);
        add_number(p, "smooth_contact_line_m", r->probe_smooth_contact_line_m, bad);
    } else {
        cJSON_AddNullToObject(run, "probe");
    }
    cJSON_AddStringToObject(run, "curve_csv", curve_rel);
}

/* ---- the study ------------------------------------------------------------------------- */

#define UNLOADINGS_MAX (MFT_SCENARIO_LIST_MAX + 1)
#define PATH_CAP 4400 /* out_dir (< MFT_SCENARIO_PATH_MAX) plus what the work folder adds */

struct mft_study {
    mft_scenario sc;
    mft_run_options opts;
    double tolerance; /* the Muller tolerance in effect */
    size_t block_asperities; /* in effect */
    size_t asperities;       /* of realization 0 */
    /* realization 0's surface: built to check it before any folder is made, and kept for its
     * units (a 10^6-cap surface takes ~1.6 s to generate) */
    mft_surface *first_surface;
    unloading_spec specs[UNLOADINGS_MAX];
    size_t n_specs, n_loads, n_units;
    unsigned n_real;
    int has_elastic;
    mft_jkr_scales lens;
    double eah_lens;
    char *fingerprint;         /* JSON text, written as fingerprint.json */
    uint64_t fingerprint_hash; /* in every unit blob */
    /* after mft_study_open */
    int opened;
    char out_dir[PATH_CAP], work_dir[PATH_CAP];
    int lock_fd;
    unsigned char *done; /* per unit */
    size_t units_done;
};

/* FNV-1a over 64-bit words (then the tail bytes): a checksum against damaged files, not a
 * cryptographic hash; by words, as the blobs run to megabytes and are summed three times. */
#define FNV_OFFSET 14695981039346656037ull
#define FNV_PRIME 1099511628211ull
static uint64_t fnv1a(uint64_t h, const void *data, size_t len) {
    const unsigned char *p = data;
    size_t k = 0;
    for (; k + sizeof(uint64_t) <= len; k += sizeof(uint64_t)) {
        uint64_t w;
        memcpy(&w, p + k, sizeof w);
        h = (h ^ w) * FNV_PRIME;
    }
    for (; k < len; ++k) h = (h ^ p[k]) * FNV_PRIME;
    return h;
}

/* curves/<name>: r<k>_F<i>_elastic.csv or r<k>_F<i>_visco<j>.csv (k < 0: mean_F<i>_...). */
static void cycle_file_name(const mft_study *st, long k, size_t i, size_t u, char *out,
                            size_t size) {
    char prefix[48];
    if (k < 0)
        snprintf(prefix, sizeof prefix, "mean_F%zu", i);
    else
        snprintf(prefix, sizeof prefix, "r%ld_F%zu", k, i);
    if (st->specs[u].mode == MFT_UNLOADING_ELASTIC)
        snprintf(out, size, "%s_elastic.csv", prefix);
    else
        snprintf(out, size, "%s_visco%zu.csv", prefix, u - (size_t)st->has_elastic);
}

static void unit_file_path(const mft_study *st, size_t unit, char *out, size_t size) {
    snprintf(out, size, "%s/r%zu_F%zu.unit", st->work_dir, unit / st->n_loads,
             unit % st->n_loads);
}

/* The fingerprint: what the units' results depend on, as JSON (the scenario in SI without its
 * source path, the version, the tolerance and summation blocks, the bytes of a surface
 * file). */
static char *fingerprint_json(const mft_scenario *sc, double tolerance, size_t block_asperities,
                              mft_paths_mode paths, mft_error *err) {
    cJSON *f = cJSON_CreateObject();
    cJSON_AddStringToObject(f, "mft_version", mft_version());
    cJSON_AddNumberToObject(f, "muller_tolerance", tolerance);
    cJSON_AddNumberToObject(f, "muller_paths", (double)paths);
    cJSON_AddNumberToObject(f, "block_asperities", (double)block_asperities);
    cJSON *s = scenario_json(sc);
    cJSON_DeleteItemFromObjectCaseSensitive(s, "source");
    cJSON_AddItemToObject(f, "scenario", s);
    if (sc->surface.kind == MFT_SURFACE_FILE) {
        size_t len = 0;
        void *bytes = mft__read_file(sc->surface.file, &len, err);
        if (bytes == NULL) {
            cJSON_Delete(f);
            return NULL;
        }
        char hex[32];
        snprintf(hex, sizeof hex, "%016llx", (unsigned long long)fnv1a(FNV_OFFSET, bytes, len));
        free(bytes);
        cJSON_AddStringToObject(f, "surface_file_fnv1a64", hex);
    } else {
        cJSON_AddNullToObject(f, "surface_file_fnv1a64");
    }
    char *text = cJSON_Print(f);
    cJSON_Delete(f);
    if (text == NULL) mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory");
    return text;
}

mft_study *mft_study_create(const mft_scenario *sc, const mft_run_options *options,
                            mft_error *err) {
    if (sc == NULL) {
        mft__error_set(err, MFT_ERR_INVALID, "run: NULL scenario");
        return NULL;
    }
    mft_study *st = calloc(1, sizeof *st);
    if (st == NULL) {
        mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory");
        return NULL;
    }
    st->lock_fd = -1;
    st->sc = *sc;
    st->opts = options ? *options : (mft_run_options){0};
    st->tolerance = st->opts.muller_tolerance > 0.0 ? st->opts.muller_tolerance
                                                     : MFT_MULLER_DEFAULT_TOLERANCE;
    st->block_asperities = st->opts.block_asperities > 0 ? st->opts.block_asperities
                                                         : MFT_CONTACT_BLOCK_ASPERITIES;
    st->n_specs = unloading_specs(sc, st->specs);
    st->n_loads = sc->protocol.max_load_count;
    st->n_real = sc->surface.realizations;
    st->n_units = (size_t)st->n_real * st->n_loads;
    st->has_elastic = st->n_specs > 0 && st->specs[0].mode == MFT_UNLOADING_ELASTIC;
    mft_status status = MFT_OK;
    if (st->n_units * st->n_specs == 0)
        status = mft__error_set(err, MFT_ERR_INVALID, "%s: the scenario asks for no cycle",
                                sc->source);
    for (size_t u = 0; status == MFT_OK && u < st->n_specs; ++u)
        if (st->specs[u].mode == MFT_UNLOADING_VISCOELASTIC && !mft__is_positive(st->specs[u].beta))
            status = mft__error_set(err, MFT_ERR_RANGE, "%s: beta = %g is not a valid rate",
                                    sc->source, st->specs[u].beta);
    /* everything that can be checked before a file is written */
    for (size_t i = 0; status == MFT_OK && sc->output.has_probe_load && i < st->n_loads; ++i)
        if (sc->output.probe_load_N > sc->protocol.max_load_N[i])
            status = mft__error_set(err, MFT_ERR_RANGE,
                                    "%s: [output] probe_load = %g N exceeds [protocol] max_load = "
                                    "%g N (the probe is read on the loading branch)",
                                    sc->source, sc->output.probe_load_N,
                                    sc->protocol.max_load_N[i]);
    if (status == MFT_OK &&
        mft_jkr_scales_compute(sc->indenter_radius_m, sc->material.reduced_modulus_Pa,
                               sc->material.work_of_adhesion_J_m2, &st->lens) != MFT_OK)
        status = mft__error_set(err, MFT_ERR_RANGE, "%s: invalid material or radius", sc->source);
    if (status == MFT_OK) {
        st->eah_lens = mft_jkr_eah_J(&st->lens);
        /* the first surface is built before any folder is made: a bad surface leaves nothing */
        st->first_surface = build_surface(sc, 0, err);
        if (st->first_surface == NULL) status = err ? err->status : MFT_ERR_INVALID;
        st->asperities = st->first_surface ? mft_surface_count(st->first_surface) : 0;
    }
    if (status == MFT_OK && (st->fingerprint = fingerprint_json(sc, st->tolerance,
                                                                st->block_asperities,
                                                                st->opts.paths, err)) == NULL)
        status = err ? err->status : MFT_ERR_NOMEM;
    if (status != MFT_OK) {
        mft_study_free(st);
        return NULL;
    }
    st->fingerprint_hash = fnv1a(FNV_OFFSET, st->fingerprint, strlen(st->fingerprint));
    return st;
}

void mft_study_free(mft_study *st) {
    if (st == NULL) return;
    if (st->opened && st->units_done == 0) mft__remove_tree(st->work_dir); /* nothing to keep */
    if (st->lock_fd >= 0) close(st->lock_fd);
    free(st->done);
    free(st->fingerprint);
    mft_surface_free(st->first_surface);
    free(st);
}

size_t mft_study_unit_count(const mft_study *st) { return st ? st->n_units : 0; }
size_t mft_study_asperities(const mft_study *st) { return st ? st->asperities : 0; }
size_t mft_study_unit_cycles(const mft_study *st) { return st ? st->n_specs : 0; }
int mft_study_unit_done(const mft_study *st, size_t unit) {
    return st && st->opened && unit < st->n_units && st->done[unit];
}
size_t mft_study_cycles_done(const mft_study *st) {
    return st ? st->units_done * st->n_specs : 0;
}
const char *mft_study_work_dir(const mft_study *st) {
    return st && st->opened ? st->work_dir : "";
}

/* ---- unit blobs -------------------------------------------------------------------------
 * Native byte order (checked), every length explicit:
 *   "MFTUNIT2", u64 byte-order mark, u64 fingerprint hash, u64 unit, u64 cycles, u64 flags
 *   (UNIT_CURVES: with the curves as doubles; UNIT_TEXTS_APART: the texts are files of their
 *   own); per cycle: RECORD_DOUBLES doubles, u64 length + curve file text, and with curves per
 *   branch (loading, unloading) u64 n + 5n doubles (Δ, F, A, L, N); then u64 length + surface
 *   file text (0: none); then u64 checksum of everything before.
 * A computed blob holds the texts; stored, they become the work folder's files
 * r<k>_F<i>_<mode>.csv and r<k>.csv (the very files of the output folder, hard-linked into it
 * at assembly: no copy), and r<k>_F<i>.unit keeps the rest with the texts' lengths only,
 * written last: a unit is done when its .unit file is there. */
static const char UNIT_MAGIC[8] = {'M', 'F', 'T', 'U', 'N', 'I', 'T', '2'};
#define UNIT_BYTE_ORDER 0x0102030405060708ull
#define UNIT_CURVES 1u
#define UNIT_TEXTS_APART 2u
#define UNIT_HEADER_BYTES (8 + 5 * 8)
#define UNIT_MIN_BYTES (UNIT_HEADER_BYTES + 8 + 8)

static void put_u64(mft__text *t, uint64_t v) { mft__text_append(t, &v, sizeof v); }
static void put_bytes(mft__text *t, const void *data, size_t len) {
    put_u64(t, len);
    mft__text_append(t, data, len);
}
static void put_branch(mft__text *t, mft_curve c) {
    put_u64(t, c.count);
    const double *q[4] = {c.delta_m, c.force_N, c.area_m2, c.contact_line_m};
    for (int k = 0; k < 4; ++k) mft__text_append(t, q[k], c.count * sizeof(double));
    for (size_t j = 0; j < c.count; ++j) {
        const double n = (double)c.contacts[j];
        mft__text_append(t, &n, sizeof n);
    }
}

typedef struct {
    const unsigned char *p;
    size_t left;
    int bad;
} reader;
static const unsigned char *take(reader *r, size_t n) {
    if (r->bad || n > r->left) {
        r->bad = 1;
        return NULL;
    }
    const unsigned char *p = r->p;
    r->p += n;
    r->left -= n;
    return p;
}
static uint64_t take_u64(reader *r) {
    uint64_t v = 0;
    const unsigned char *p = take(r, sizeof v);
    if (p) memcpy(&v, p, sizeof v);
    return v;
}
/* A length-prefixed run of bytes; *len its length. */
static const unsigned char *take_bytes(reader *r, size_t *len) {
    const uint64_t n = take_u64(r);
    *len = n <= r->left ? (size_t)n : 0;
    return n <= r->left ? take(r, (size_t)n) : take(r, SIZE_MAX);
}

/* Checks a blob's header against the study (and its checksum when full; apart: a stored
 * .unit file): MFT_OK and *unit, or MFT_ERR_INVALID saying what is wrong with `what`. */
static mft_status check_blob(const mft_study *st, const unsigned char *b, size_t size, int full,
                             int apart, size_t *unit, const char *what, mft_error *err) {
    MFT__RETURN_IF(size < UNIT_MIN_BYTES || memcmp(b, UNIT_MAGIC, sizeof UNIT_MAGIC) != 0, err,
                   MFT_ERR_INVALID, "%s: not an mft unit (format %.8s)", what, UNIT_MAGIC);
    reader r = {b + sizeof UNIT_MAGIC, UNIT_HEADER_BYTES - sizeof UNIT_MAGIC, 0};
    MFT__RETURN_IF(take_u64(&r) != UNIT_BYTE_ORDER, err, MFT_ERR_INVALID,
                   "%s: written on a machine of another byte order", what);
    MFT__RETURN_IF(take_u64(&r) != st->fingerprint_hash, err, MFT_ERR_INVALID,
                   "%s: a unit of another study (its fingerprint differs: another scenario, "
                   "--set, --tolerance, --block-asperities or mft version)", what);
    const uint64_t u = take_u64(&r), cycles = take_u64(&r), flags = take_u64(&r);
    MFT__RETURN_IF(u >= st->n_units || cycles != st->n_specs ||
                       (flags & UNIT_CURVES) != (st->n_real > 1 ? UNIT_CURVES : 0) ||
                       (flags & UNIT_TEXTS_APART) != (apart ? UNIT_TEXTS_APART : 0),
                   err, MFT_ERR_INVALID, "%s: unit %llu does not fit this study", what,
                   (unsigned long long)u);
    if (full) {
        uint64_t sum;
        memcpy(&sum, b + size - sizeof sum, sizeof sum);
        MFT__RETURN_IF(fnv1a(FNV_OFFSET, b, size - sizeof sum) != sum, err, MFT_ERR_INVALID,
                       "%s: damaged (checksum mismatch)", what);
    }
    *unit = (size_t)u;
    return MFT_OK;
}

/* One cycle of a decoded blob; pointers into the blob (doubles unaligned: memcpy them). */
typedef struct {
    cycle_record rec;
    const char *csv;
    size_t csv_len;
    size_t n[2];
    const unsigned char *curve[2]; /* 5 n doubles per branch */
} unit_cycle;
typedef struct {
    size_t unit;
    unit_cycle c[UNLOADINGS_MAX];
    const char *surface;
    size_t surface_len;
} unit_view;

/* A length-prefixed text, or with apart its length alone (the text is a file). */
static const char *take_text(reader *r, int apart, size_t *len) {
    if (!apart) return (const char *)take_bytes(r, len);
    const uint64_t n = take_u64(r);
    *len = (size_t)n;
    return NULL;
}

static mft_status decode_blob(const mft_study *st, const unsigned char *b, size_t size,
                              int apart, unit_view *v, const char *what, mft_error *err) {
    MFT__TRY(check_blob(st, b, size, 1, apart, &v->unit, what, err));
    reader r = {b + UNIT_HEADER_BYTES, size - UNIT_HEADER_BYTES - sizeof(uint64_t), 0};
    for (size_t u = 0; u < st->n_specs; ++u) {
        unit_cycle *c = &v->c[u];
        const unsigned char *rec = take(&r, sizeof c->rec);
        if (rec) memcpy(&c->rec, rec, sizeof c->rec);
        c->csv = take_text(&r, apart, &c->csv_len);
        for (int br = 0; br < 2; ++br) {
            c->n[br] = 0;
            c->curve[br] = NULL;
            if (st->n_real < 2) continue;
            const uint64_t n = take_u64(&r);
            c->n[br] = n <= r.left / (5 * sizeof(double)) ? (size_t)n : 0;
            c->curve[br] = take(&r, n <= r.left / (5 * sizeof(double))
                                        ? c->n[br] * 5 * sizeof(double)
                                        : SIZE_MAX);
        }
    }
    v->surface = take_text(&r, apart, &v->surface_len);
    MFT__RETURN_IF(r.bad || r.left != 0, err, MFT_ERR_INVALID, "%s: damaged (inconsistent lengths)", what);
    return MFT_OK;
}

/* A decoded cycle's curves, copied for the mean curves over realizations. */
static int keep_curves(kept_curves *kc, const unit_cycle *c) {
    kc->block = malloc(5 * (c->n[0] + c->n[1]) * sizeof(double));
    if (kc->block == NULL) return 0;
    double *p = kc->block;
    for (int b = 0; b < 2; ++b) {
        kc->n[b] = c->n[b];
        memcpy(p, c->curve[b], 5 * c->n[b] * sizeof(double));
        for (int q = 0; q < 4; ++q) kc->v[b][q] = p + (size_t)q * c->n[b];
        kc->contacts[b] = p + 4 * c->n[b];
        p += 5 * c->n[b];
    }
    return 1;
}

typedef struct {
    mft_progress_fn fn;
    void *user;
    size_t done;
} cycle_report;

/* One unit (realization k, load i): its surface, the loading, the probe, every unloading; by
 * this process alone (parts NULL) or as one part of a split cycle. */
static mft_status compute_unit(const mft_study *st, size_t unit, const mft_contact_split *parts,
                               mft_progress_fn cycle_done, void *user, void **blob, size_t *size,
                               mft_error *err) {
    MFT__RETURN_IF(st == NULL || blob == NULL || size == NULL, err, MFT_ERR_INVALID,
                   "run: NULL argument");
    *blob = NULL;
    *size = 0;
    MFT__RETURN_IF(unit >= st->n_units, err, MFT_ERR_INVALID,
                   "run: unit %zu out of range (%zu units)", unit, st->n_units);
    const mft_scenario *sc = &st->sc;
    const unsigned k = (unsigned)(unit / st->n_loads);
    const size_t i = unit % st->n_loads;
    mft__text b = {0};
    mft__text surface_csv = {0};
    mft_contact *contact = NULL;
    mft_status status = MFT_OK;
    mft_surface *own_surface = k == 0 ? NULL : build_surface(sc, k, err);
    const mft_surface *surface = k == 0 ? st->first_surface : own_surface;
    if (surface == NULL) return err ? err->status : MFT_ERR_INVALID;
    mft__text_append(&b, UNIT_MAGIC, sizeof UNIT_MAGIC);
    put_u64(&b, UNIT_BYTE_ORDER);
    put_u64(&b, st->fingerprint_hash);
    put_u64(&b, unit);
    put_u64(&b, st->n_specs);
    put_u64(&b, st->n_real > 1 ? UNIT_CURVES : 0);
    if (sc->output.write_surfaces && i == 0) {
        char name[64];
        snprintf(name, sizeof name, "surfaces/r%u.csv", k);
        if ((status = mft__surface_csv_text(surface, &surface_csv, name, err)) != MFT_OK)
            goto done;
    }
    mft_contact_split part = parts ? *parts : (mft_contact_split){0, 1, 0, NULL, NULL};
    part.block_asperities = st->block_asperities;
    contact = mft_contact_create_split(surface, &sc->material, sc->indenter_radius_m,
                                       sc->output.curve_points, &part, err);
    if (contact == NULL) {
        status = err ? err->status : MFT_ERR_INVALID;
        goto done;
    }
    if (parts == NULL) mft_contact_set_progress(contact, st->opts.path_progress,
                                                st->opts.path_progress_user);
    if (st->opts.path_memory_given) mft_contact_set_path_budget(contact, st->opts.path_memory_bytes);
    mft_contact_set_paths(contact, st->opts.paths);
    mft_loading_result L;
    mft_probe_result probe = {0};
    if ((status = mft_contact_load(contact, sc->protocol.max_load_N[i], &L, err)) != MFT_OK)
        goto done;
    if (sc->output.has_probe_load &&
        (status = mft_contact_probe(contact, sc->output.probe_load_N, &probe, err)) != MFT_OK)
        goto done;
    const int has_probe = sc->output.has_probe_load;
    double elastic_H = NAN;
    for (size_t u = 0; u < st->n_specs; ++u) {
        mft_unloading_result U;
        if ((status = mft_contact_unload(contact, st->specs[u].mode, st->specs[u].beta,
                                         st->opts.muller_tolerance, &U, err)) != MFT_OK)
            goto done;
        if (st->specs[u].mode == MFT_UNLOADING_ELASTIC) elastic_H = U.hysteresis_J;
        char name[128];
        cycle_file_name(st, k, i, u, name, sizeof name);
        const int visco = st->specs[u].mode == MFT_UNLOADING_VISCOELASTIC;
        const int split = visco && st->has_elastic;
        const cycle_record rec = {
            {
                L.delta_max_m,
                (double)L.contacts_at_max,
                L.area_at_max_m2,
                L.contact_line_at_max_m,
                U.pull_off_N,
                U.pull_off_N / st->lens.F0_N,
                U.delta_at_pull_off_m,
                U.delta_at_release_m,
                U.hysteresis_J,
                U.hysteresis_J / st->eah_lens,
                split ? elastic_H : NAN,
                split ? U.hysteresis_J - elastic_H : NAN,
                has_probe ? probe.area_m2 : NAN,
                has_probe ? probe.contact_line_m : NAN,
                has_probe ? (double)probe.contacts : NAN,
            },
            L.max_load_N,
            has_probe ? probe.load_N : NAN,
            has_probe ? probe.delta_m : NAN,
            has_probe ? probe.smooth_area_m2 : NAN,
            has_probe ? probe.smooth_contact_line_m : NAN,
            visco ? (double)U.paths_tabulated : NAN,
            visco ? (double)U.reference_paths : NAN,
            visco ? (double)U.integration_steps : NAN,
        };
        /* the run object is checked here, where the failure can name its cycle */
        int bad = 0;
        cJSON *scratch = cJSON_CreateArray();
        add_run_json(scratch, sc, k, &st->specs[u], &rec, name, &bad);
        cJSON_Delete(scratch);
        if (bad) {
            status = mft__error_set(err, MFT_ERR_NUMERIC, "%s: non-finite result in run %s",
                                    sc->source, name);
            goto done;
        }
        mft__text_append(&b, &rec, sizeof rec);
        const mft_curve lc = mft_contact_loading_curve(contact);
        const mft_curve uc = mft_contact_unloading_curve(contact);
        /* the curve text goes straight into the blob, its length patched in after */
        const size_t at = b.length;
        put_u64(&b, 0);
        if ((status = curve_text(name, lc, uc, &b, err)) != MFT_OK) goto done;
        const uint64_t csv_len = b.length - at - sizeof csv_len;
        if (!b.failed) memcpy(b.data + at, &csv_len, sizeof csv_len);
        if (st->n_real > 1) {
            put_branch(&b, lc);
            put_branch(&b, uc);
        }
        if (u == 0) /* the other cycles need about as much as the first: room at once */
            mft__text_reserve(&b, (st->n_specs - 1) * (b.length - at) * 9 / 8 + sizeof(uint64_t) +
                                      surface_csv.length + 16);
        if (cycle_done && cycle_done(u + 1, st->n_specs, user)) {
            status = mft__error_set(err, MFT_ERR_INTERRUPTED, "run: interrupted");
            goto done;
        }
    }
    put_bytes(&b, surface_csv.data, surface_csv.length);
    put_u64(&b, fnv1a(FNV_OFFSET, b.data, b.length));
    if (b.failed) status = mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory for a unit");

done:
    mft_contact_free(contact);
    mft_surface_free(own_surface);
    mft__text_free(&surface_csv);
    if (status != MFT_OK) {
        mft__text_free(&b);
        return status;
    }
    *blob = b.data;
    *size = b.length;
    return MFT_OK;
}

mft_status mft_study_compute_unit(const mft_study *st, size_t unit, mft_progress_fn cycle_done,
                                  void *user, void **blob, size_t *size, mft_error *err) {
    return compute_unit(st, unit, NULL, cycle_done, user, blob, size, err);
}

mft_status mft_study_compute_unit_split(const mft_study *st, size_t unit,
                                        const mft_contact_split *split,
                                        mft_progress_fn cycle_done, void *user, void **blob,
                                        size_t *size, mft_error *err) {
    MFT__RETURN_IF(split == NULL, err, MFT_ERR_INVALID, "run: NULL split");
    return compute_unit(st, unit, split, cycle_done, user, blob, size, err);
}

/* ---- the work folder --------------------------------------------------------------------- */

/* Locks dir/lock for this process (fcntl, released when the process ends, NFS included): 1,
 * 0 when another process holds it; where the file system has no locks, 1 without a lock. */
static int lock_work_dir(mft_study *st) {
    char path[PATH_CAP + 8];
    snprintf(path, sizeof path, "%s/lock", st->work_dir);
    const int fd = open(path, O_RDWR | O_CREAT, 0644);
    if (fd < 0) return 1;
    struct flock fl;
    memset(&fl, 0, sizeof fl);
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    if (fcntl(fd, F_SETLK, &fl) != 0 && (errno == EACCES || errno == EAGAIN)) {
        close(fd);
        return 0;
    }
    st->lock_fd = fd;
    return 1;
}

/* The path of the first difference between two JSON trees ("scenario.protocol.max_load_N"). */
static int json_difference(const cJSON *a, const cJSON *b, char *path, size_t size) {
    const size_t len = strlen(path);
    if (a == NULL || b == NULL || (a->type & 0xFF) != (b->type & 0xFF)) return 1;
    if (cJSON_IsNumber(a)) return a->valuedouble != b->valuedouble;
    if (cJSON_IsString(a)) return strcmp(a->valuestring, b->valuestring) != 0;
    if (cJSON_IsArray(a)) {
        if (cJSON_GetArraySize(a) != cJSON_GetArraySize(b)) return 1;
        for (int k = 0; k < cJSON_GetArraySize(a); ++k) {
            snprintf(path + len, size - len, "[%d]", k);
            if (json_difference(cJSON_GetArrayItem(a, k), cJSON_GetArrayItem(b, k), path, size))
                return 1;
        }
    } else if (cJSON_IsObject(a)) {
        const cJSON *item;
        cJSON_ArrayForEach(item, a) {
            snprintf(path + len, size - len, "%s%s", len ? "." : "", item->string);
            if (json_difference(item, cJSON_GetObjectItemCaseSensitive(b, item->string), path,
                                size))
                return 1;
        }
        cJSON_ArrayForEach(item, b) {
            snprintf(path + len, size - len, "%s%s", len ? "." : "", item->string);
            if (cJSON_GetObjectItemCaseSensitive(a, item->string) == NULL) return 1;
        }
    }
    path[len] = '\0';
    return 0;
}

/* Counts dir's unit files; with st, marks the valid ones of this study done; removes the
 * temporary files of writes that never finished (a killed process). */
static size_t scan_work_dir(mft_study *st, int mark) {
    DIR *d = opendir(st->work_dir);
    if (d == NULL) return 0;
    size_t count = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        const char *name = e->d_name;
        char path[PATH_CAP + 300];
        snprintf(path, sizeof path, "%s/%s", st->work_dir, name);
        if (strstr(name, ".tmp.") != NULL) {
            if (mark) unlink(path);
            continue;
        }
        const size_t len = strlen(name);
        if (len < 6 || strcmp(name + len - 5, ".unit") != 0) continue;
        ++count;
        unsigned k;
        size_t i;
        char again[PATH_CAP + 300];
        if (!mark || sscanf(name, "r%u_F%zu.unit", &k, &i) != 2 || k >= st->n_real ||
            i >= st->n_loads)
            continue;
        const size_t unit = (size_t)k * st->n_loads + i;
        unit_file_path(st, unit, again, sizeof again);
        if (strcmp(again, path) != 0) continue; /* not exactly the name it would have */
        unsigned char head[UNIT_HEADER_BYTES];
        FILE *f = fopen(path, "rb");
        struct stat sb;
        size_t found = SIZE_MAX;
        if (f != NULL && fread(head, 1, sizeof head, f) == sizeof head &&
            fstat(fileno(f), &sb) == 0 && (size_t)sb.st_size >= UNIT_MIN_BYTES &&
            check_blob(st, head, UNIT_MIN_BYTES, 0, 1, &found, path, NULL) == MFT_OK &&
            found == unit && !st->done[unit]) {
            st->done[unit] = 1;
            ++st->units_done;
        }
        if (f) fclose(f);
    }
    closedir(d);
    return count;
}

/* A new work folder, complete with its fingerprint before it gets its name. */
static mft_status create_work_dir(mft_study *st, mft_error *err) {
    char tmp[PATH_CAP + 16], path[PATH_CAP + 48];
    snprintf(tmp, sizeof tmp, "%s-XXXXXX", st->work_dir);
    if (mkdtemp(tmp) == NULL)
        return mft__error_set(err, MFT_ERR_IO, "output: cannot create a folder next to %s: %s",
                              st->out_dir, strerror(errno));
    snprintf(path, sizeof path, "%s/fingerprint.json", tmp);
    mft_status status = mft__write_file_atomic(path, st->fingerprint, strlen(st->fingerprint), err);
    if (status == MFT_OK && rename(tmp, st->work_dir) != 0)
        status = mft__error_set(err, MFT_ERR_IO, "output: cannot create %s: %s", st->work_dir,
                                strerror(errno));
    if (status != MFT_OK) mft__remove_tree(tmp);
    return status;
}

mft_status mft_study_open(mft_study *st, const char *out_dir, mft_error *err) {
    MFT__RETURN_IF(st == NULL || out_dir == NULL, err, MFT_ERR_INVALID, "run: NULL argument");
    MFT__RETURN_IF(st->opened, err, MFT_ERR_INVALID, "run: the study is already open");
    const size_t len = strlen(out_dir);
    MFT__RETURN_IF(len == 0 || len >= MFT_SCENARIO_PATH_MAX, err, MFT_ERR_INVALID,
                   "output: bad folder name '%s'", out_dir);
    MFT__TRY(mft__output_check(out_dir, st->opts.force, err));
    snprintf(st->out_dir, sizeof st->out_dir, "%s", out_dir);
    char base[PATH_CAP];
    snprintf(base, sizeof base, "%s", out_dir);
    for (size_t n = strlen(base); n > 1 && base[n - 1] == '/'; --n) base[n - 1] = '\0';
    snprintf(st->work_dir, sizeof st->work_dir, "%s.resume", base);
    st->done = calloc(st->n_units, 1);
    MFT__RETURN_IF(st->done == NULL, err, MFT_ERR_NOMEM, "run: out of memory for %zu units",
                   st->n_units);
    char parent[PATH_CAP];
    snprintf(parent, sizeof parent, "%s", base);
    char *slash = strrchr(parent, '/');
    if (slash != NULL) {
        slash[slash == parent ? 1 : 0] = '\0';
        MFT__TRY(mft__make_dirs(parent, err));
    }

    struct stat sb;
    char fp_path[PATH_CAP + 32];
    snprintf(fp_path, sizeof fp_path, "%s/fingerprint.json", st->work_dir);
    if (stat(st->work_dir, &sb) == 0) {
        MFT__RETURN_IF(!S_ISDIR(sb.st_mode) || stat(fp_path, &sb) != 0, err, MFT_ERR_IO,
                       "output: %s exists and is not an mft work folder (no fingerprint.json); "
                       "move it away or choose another output folder",
                       st->work_dir);
        MFT__RETURN_IF(!lock_work_dir(st), err, MFT_ERR_IO,
                       "output: another mft run is working in %s", st->work_dir);
        if (!st->opts.resume) {
            const size_t found = scan_work_dir(st, 0);
            MFT__RETURN_IF(!st->opts.force, err, MFT_ERR_IO,
                           "output: %s holds %zu finished unit(s) of an interrupted run: add "
                           "--resume to compute only the rest, or --force to discard them",
                           st->work_dir, found);
            mft__remove_tree(st->work_dir);
            close(st->lock_fd);
            st->lock_fd = -1;
        } else {
            char *text = mft__read_text_file(fp_path, err);
            if (text == NULL) return err ? err->status : MFT_ERR_IO;
            if (strcmp(text, st->fingerprint) != 0) {
                cJSON *a = cJSON_Parse(text), *b = cJSON_Parse(st->fingerprint);
                char where[512] = "";
                json_difference(a, b, where, sizeof where);
                cJSON_Delete(a);
                cJSON_Delete(b);
                free(text);
                return mft__error_set(err, MFT_ERR_INVALID,
                                      "output: %s holds the units of another study (%s differs "
                                      "from its fingerprint.json): resume with the same "
                                      "scenario, --set, --tolerance and --block-asperities, or run without "
                                      "--resume and with --force to discard them",
                                      st->work_dir, where[0] ? where : "the text");
            }
            free(text);
            scan_work_dir(st, 1);
            st->opened = 1;
            return MFT_OK;
        }
    }
    MFT__TRY(create_work_dir(st, err));
    MFT__RETURN_IF(!lock_work_dir(st), err, MFT_ERR_IO,
                   "output: another mft run is working in %s", st->work_dir);
    st->opened = 1;
    return MFT_OK;
}

/* The work folder's file of a unit's text: r<k>_F<i>_<mode>.csv for cycle u < n_specs, the
 * surface r<k>.csv for u = n_specs. */
static void text_file_path(const mft_study *st, size_t unit, size_t u, char *out, size_t size) {
    const size_t k = unit / st->n_loads, i = unit % st->n_loads;
    char name[128];
    if (u < st->n_specs)
        cycle_file_name(st, (long)k, i, u, name, sizeof name);
    else
        snprintf(name, sizeof name, "r%zu.csv", k);
    snprintf(out, size, "%s/%s", st->work_dir, name);
}

mft_status mft_study_store_unit(mft_study *st, const void *blob, size_t size, size_t *unit_out,
                                mft_error *err) {
    MFT__RETURN_IF(st == NULL || blob == NULL, err, MFT_ERR_INVALID, "run: NULL argument");
    MFT__RETURN_IF(!st->opened, err, MFT_ERR_INVALID, "run: store before mft_study_open");
    unit_view *v = malloc(sizeof *v);
    MFT__RETURN_IF(v == NULL, err, MFT_ERR_NOMEM, "run: out of memory");
    mft_status status = decode_blob(st, blob, size, 0, v, "unit blob", err);
    char path[PATH_CAP + 256];
    /* the texts first, as the files they will be; the .unit file last, with their lengths */
    for (size_t u = 0; status == MFT_OK && u <= st->n_specs; ++u) {
        const char *text = u < st->n_specs ? v->c[u].csv : v->surface;
        const size_t len = u < st->n_specs ? v->c[u].csv_len : v->surface_len;
        if (len == 0) continue;
        text_file_path(st, v->unit, u, path, sizeof path);
        status = mft__write_file_atomic(path, text, len, err);
    }
    mft__text rec = {0};
    if (status == MFT_OK) {
        mft__text_append(&rec, blob, UNIT_HEADER_BYTES);
        const uint64_t flags = (st->n_real > 1 ? UNIT_CURVES : 0) | UNIT_TEXTS_APART;
        if (!rec.failed) memcpy(rec.data + UNIT_HEADER_BYTES - sizeof flags, &flags, sizeof flags);
        for (size_t u = 0; u < st->n_specs; ++u) {
            const unit_cycle *c = &v->c[u];
            mft__text_append(&rec, &c->rec, sizeof c->rec);
            put_u64(&rec, c->csv_len);
            for (int br = 0; st->n_real > 1 && br < 2; ++br) {
                put_u64(&rec, c->n[br]);
                mft__text_append(&rec, c->curve[br], 5 * c->n[br] * sizeof(double));
            }
        }
        put_u64(&rec, v->surface_len);
        put_u64(&rec, fnv1a(FNV_OFFSET, rec.data, rec.length));
        unit_file_path(st, v->unit, path, sizeof path);
        status = rec.failed ? mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory")
                            : mft__write_file_atomic(path, rec.data, rec.length, err);
    }
    if (status == MFT_OK && !st->done[v->unit]) {
        st->done[v->unit] = 1;
        ++st->units_done;
    }
    if (status == MFT_OK && unit_out) *unit_out = v->unit;
    mft__text_free(&rec);
    free(v);
    return status;
}

/* A stored text into the staging folder: a hard link (the bytes are written once), or a copy
 * where the file system has none. *damaged when the work folder's file is not as stored. */
static mft_status place_file(const char *src, const char *dst, size_t len, int *damaged,
                             mft_error *err) {
    struct stat sb;
    if (stat(src, &sb) != 0 || (size_t)sb.st_size != len) {
        *damaged = 1;
        return mft__error_set(err, MFT_ERR_IO, "%s is missing or not of its %zu bytes", src, len);
    }
    if (link(src, dst) == 0) return MFT_OK;
    size_t n = 0;
    void *data = mft__read_file(src, &n, err);
    if (data == NULL) return err ? err->status : MFT_ERR_IO;
    const mft_status status = mft__write_file_atomic(dst, data, n, err);
    free(data);
    return status;
}

/* ---- the output folder from the units ------------------------------------------------------ */

mft_status mft_study_assemble(mft_study *st, mft_error *err) {
    MFT__RETURN_IF(st == NULL, err, MFT_ERR_INVALID, "run: NULL argument");
    MFT__RETURN_IF(!st->opened, err, MFT_ERR_INVALID, "run: assemble before mft_study_open");
    MFT__RETURN_IF(st->units_done < st->n_units, err, MFT_ERR_INVALID,
                   "run: %zu of %zu units are not done yet", st->n_units - st->units_done,
                   st->n_units);
    const mft_scenario *sc = &st->sc;
    const size_t n_specs = st->n_specs, n_loads = st->n_loads;
    const unsigned n_real = st->n_real;
    char staging[PATH_CAP], curves_dir[PATH_CAP + 16], surfaces_dir[PATH_CAP + 16];
    char path[PATH_CAP + 256];
    MFT__TRY(mft__output_begin(st->out_dir, st->opts.force, staging, sizeof staging, err));
    snprintf(curves_dir, sizeof curves_dir, "%s/curves", staging);
    snprintf(surfaces_dir, sizeof surfaces_dir, "%s/surfaces", staging);
    mft_status status = mft__make_dirs(curves_dir, err);
    if (status == MFT_OK && sc->output.write_surfaces) status = mft__make_dirs(surfaces_dir, err);

    int bad = 0;
    const size_t n_cycles = n_specs * n_loads * n_real;
    cycle_scalars *scalars = calloc(n_cycles, sizeof *scalars); /* [(u, i), k] */
    kept_curves *kept = calloc(n_cycles, sizeof *kept);
    double *column = malloc(n_real * sizeof(double));
    unit_view *view = malloc(sizeof *view);
    unsigned char *data = NULL;
    cJSON *root = cJSON_CreateObject();
    cJSON *runs = cJSON_CreateArray();
    if (status != MFT_OK) goto done;
    if (!scalars || !kept || !column || !view || !root || !runs) {
        status = mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory");
        goto done;
    }
    cJSON_AddStringToObject(root, "mft_version", mft_version());
    cJSON_AddItemToObject(root, "scenario", scenario_json(sc));
    cJSON *ref = cJSON_AddObjectToObject(root, "reference");
    add_number(ref, "pull_off_jkr_N", st->lens.F0_N, &bad);
    add_number(ref, "eah_smooth_J", st->eah_lens, &bad);
    cJSON_AddItemToObject(root, "runs", runs);
    runs = NULL; /* owned by root */

    for (size_t unit = 0; unit < st->n_units; ++unit) {
        const unsigned k = (unsigned)(unit / n_loads);
        const size_t i = unit % n_loads;
        char file[PATH_CAP + 64];
        unit_file_path(st, unit, file, sizeof file);
        size_t size = 0;
        if ((data = mft__read_file(file, &size, err)) == NULL) {
            status = err ? err->status : MFT_ERR_IO;
            goto done;
        }
        int damaged = decode_blob(st, data, size, 1, view, file, err) != MFT_OK ||
                      view->unit != unit;
        char src[PATH_CAP + 256];
        if (!damaged && view->surface_len > 0) {
            text_file_path(st, unit, n_specs, src, sizeof src);
            snprintf(path, sizeof path, "%s/r%u.csv", surfaces_dir, k);
            status = place_file(src, path, view->surface_len, &damaged, err);
        }
        for (size_t u = 0; !damaged && status == MFT_OK && u < n_specs; ++u) {
            const unit_cycle *c = &view->c[u];
            char name[128], rel[160];
            cycle_file_name(st, k, i, u, name, sizeof name);
            text_file_path(st, unit, u, src, sizeof src);
            snprintf(path, sizeof path, "%s/%s", curves_dir, name);
            snprintf(rel, sizeof rel, "curves/%s", name);
            if ((status = place_file(src, path, c->csv_len, &damaged, err)) != MFT_OK) break;
            const size_t slot = (u * n_loads + i) * n_real + k;
            scalars[slot] = c->rec.s;
            add_run_json(cJSON_GetObjectItemCaseSensitive(root, "runs"), sc, k, &st->specs[u],
                         &c->rec, rel, &bad);
            if (bad) {
                status = mft__error_set(err, MFT_ERR_NUMERIC, "%s: non-finite result in run %s",
                                        sc->source, name);
                goto done;
            }
            if (n_real > 1 && !keep_curves(&kept[slot], c)) {
                status = mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory for curves");
                goto done;
            }
        }
        if (damaged) { /* a resumed run computes it again */
            char cause[MFT_ERROR_MESSAGE_MAX];
            snprintf(cause, sizeof cause, "%s", err && err->message[0] ? err->message : "wrong unit");
            unlink(file);
            st->done[unit] = 0;
            --st->units_done;
            status = mft__error_set(err, MFT_ERR_IO,
                                    "run: unit %s is damaged (%s); it was removed: run again "
                                    "with --resume to compute it again",
                                    file, cause);
            goto done;
        }
        if (status != MFT_OK) goto done;
        free(data);
        data = NULL;
    }

    cJSON *stats = cJSON_AddArrayToObject(root, "statistics");
    for (size_t u = 0; u < n_specs; ++u)
        for (size_t i = 0; i < n_loads; ++i) {
            const unloading_spec *spec = &st->specs[u];
            cJSON *s = cJSON_CreateObject();
            cJSON_AddItemToArray(stats, s);
            cJSON_AddStringToObject(s, "unloading", mode_name(spec->mode));
            if (isfinite(spec->velocity_m_s))
                cJSON_AddNumberToObject(s, "velocity_m_s", spec->velocity_m_s);
            else
                cJSON_AddNullToObject(s, "velocity_m_s");
            if (spec->mode == MFT_UNLOADING_VISCOELASTIC)
                cJSON_AddNumberToObject(s, "beta", spec->beta);
            else
                cJSON_AddNullToObject(s, "beta");
            cJSON_AddNumberToObject(s, "max_load_N", sc->protocol.max_load_N[i]);
            cJSON_AddNumberToObject(s, "realizations", n_real);
            const cycle_scalars *group = &scalars[(u * n_loads + i) * n_real];
            for (size_t q = 0; q < SCALAR_COUNT; ++q) {
                if (!isfinite(scalar_of(&group[0], q))) continue; /* not defined here */
                for (unsigned k = 0; k < n_real; ++k) column[k] = scalar_of(&group[k], q);
                double m, sd;
                mean_std(column, n_real, &m, &sd);
                cJSON *o = cJSON_AddObjectToObject(s, SCALARS[q].name);
                add_number(o, "mean", m, &bad);
                add_number(o, "std", sd, &bad);
            }
            if (n_real > 1) {
                char name[128];
                cycle_file_name(st, -1, i, u, name, sizeof name);
                snprintf(path, sizeof path, "%s/%s", curves_dir, name);
                if ((status = write_mean_curves(path, &kept[(u * n_loads + i) * n_real], n_real,
                                                sc->output.curve_points, err)) != MFT_OK)
                    goto done;
                char rel[160];
                snprintf(rel, sizeof rel, "curves/%s", name);
                cJSON_AddStringToObject(s, "mean_curve_csv", rel);
            } else {
                cJSON_AddNullToObject(s, "mean_curve_csv");
            }
        }
    if (bad) {
        status = mft__error_set(err, MFT_ERR_NUMERIC, "%s: non-finite statistics", sc->source);
        goto done;
    }
    {
        char *text = cJSON_Print(root);
        if (text == NULL) {
            status = mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory printing JSON");
            goto done;
        }
        snprintf(path, sizeof path, "%s/summary.json", staging);
        mft__text t = {0};
        mft__text_appendf(&t, "%s\n", text);
        cJSON_free(text);
        status = t.failed ? mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory")
                          : mft__write_file_atomic(path, t.data, t.length, err);
        mft__text_free(&t);
    }
    if (status == MFT_OK) status = mft__output_commit(staging, st->out_dir, err);
    if (status == MFT_OK) { /* the results are in place: the units are not needed any more */
        mft__remove_tree(st->work_dir);
        close(st->lock_fd);
        st->lock_fd = -1;
        st->opened = 0;
    }

done:
    if (status != MFT_OK) mft__remove_tree(staging);
    free(data);
    cJSON_Delete(root);
    cJSON_Delete(runs);
    for (size_t q = 0; kept && q < n_cycles; ++q) free(kept[q].block);
    free(kept);
    free(scalars);
    free(column);
    free(view);
    return status;
}

void mft_study_explain_failure(const mft_study *st, mft_error *err) {
    if (st == NULL || err == NULL || !st->opened || err->status == MFT_ERR_NOMEM) return;
    size_t len = strlen(err->message);
    snprintf(err->message + len, sizeof err->message - len,
             "; nothing was written to %s (its previous content is intact)", st->out_dir);
    if (st->units_done == 0) return;
    len = strlen(err->message);
    snprintf(err->message + len, sizeof err->message - len,
             "; %zu finished cycles are kept in %s: run again with --resume to compute only the "
             "rest", mft_study_cycles_done(st), st->work_dir);
}

/* ---- the whole study in this process ----------------------------------------------------- */

/* Units are computed at once, one per thread, when there are several to compute and a unit has
 * at most this many asperities: a small cycle shared between threads spends its time
 * synchronising at every sum, while whole units on their own threads need none. The results
 * are the same bits either way (fixed summation blocks, mft/contact.h). Above it (hundreds of
 * MB per unit) the threads share each cycle instead. */
#define UNIT_PARALLEL_ASPERITIES 50000

typedef struct {
    const mft_run_options *opts;
    size_t base, total; /* cycles of the finished units; of the study */
    size_t reported;    /* the last count given to the progress callback */
    int stop;           /* a callback asked to stop: every unit stops (units at once) */
} serial_progress;

static int serial_cycle_done(size_t done, size_t total, void *user) {
    (void)total;
    serial_progress *sp = user;
    sp->reported = sp->base + done;
    return sp->opts->progress &&
           sp->opts->progress(sp->base + done, sp->total, sp->opts->progress_user);
}

/* Units at once: a cycle done anywhere adds one to the study's count, reported under a lock;
 * once a callback asks to stop, every unit's next call stops it too. */
static int parallel_cycle_done(size_t done, size_t total, void *user) {
    (void)done;
    (void)total;
    serial_progress *sp = user;
    int stop;
#pragma omp critical(mft_run_progress)
    {
        sp->reported += 1;
        if (!sp->stop && sp->opts->progress &&
            sp->opts->progress(sp->reported, sp->total, sp->opts->progress_user))
            sp->stop = 1;
        stop = sp->stop;
    }
    return stop;
}

static int parallel_paths_done(size_t done, size_t total, void *user) {
    serial_progress *sp = user;
    int stop;
#pragma omp critical(mft_run_progress)
    {
        if (!sp->stop && sp->opts->path_progress(done, total, sp->opts->path_progress_user))
            sp->stop = 1;
        stop = sp->stop;
    }
    return stop;
}

/* Every missing unit of st, several at once: each thread computes whole units (its cycles on
 * that thread alone) and stores them as they finish. The first failure by unit index is
 * reported; the units finished by then are kept. */
static mft_status compute_units_at_once(mft_study *st, serial_progress *sp, mft_error *err) {
    mft_status failed = MFT_OK;
    size_t failed_unit = SIZE_MAX;
    const long n = (long)st->n_units;
    sp->reported = sp->base;
    mft_run_options inner = st->opts;
    if (inner.path_progress != NULL) {
        inner.path_progress = parallel_paths_done;
        inner.path_progress_user = sp;
    }
    const mft_run_options outer = st->opts;
    st->opts = inner;
#pragma omp parallel for schedule(dynamic, 1)
    for (long unit = 0; unit < n; ++unit) {
        int stopping;
#pragma omp atomic read
        stopping = sp->stop;
        if (st->done[unit] || stopping) continue;
#ifdef _OPENMP
        omp_set_num_threads(1); /* this thread's own cycles: nested regions on it alone */
#endif
        mft_error e = {0};
        void *blob = NULL;
        size_t size = 0;
        mft_status status =
            mft_study_compute_unit(st, (size_t)unit, parallel_cycle_done, sp, &blob, &size, &e);
        if (status == MFT_OK) {
#pragma omp critical(mft_run_store)
            status = mft_study_store_unit(st, blob, size, NULL, &e);
        }
        free(blob);
        if (status != MFT_OK) {
            /* a real failure stops the other units, which then fail as interrupted: the
             * failure named is the real one of the lowest unit */
            const int real = status != MFT_ERR_INTERRUPTED;
#pragma omp critical(mft_run_failure)
            if (failed == MFT_OK || (real && failed == MFT_ERR_INTERRUPTED) ||
                (real == (failed != MFT_ERR_INTERRUPTED) && (size_t)unit < failed_unit)) {
                failed_unit = (size_t)unit;
                failed = status;
                if (err != NULL) *err = e;
            }
#pragma omp atomic write
            sp->stop = 1;
        }
    }
    st->opts = outer;
    if (failed == MFT_ERR_INTERRUPTED)
        mft__error_set(err, MFT_ERR_INTERRUPTED, "run: interrupted after %zu of %zu cycles",
                       sp->reported, sp->total);
    return failed;
}

mft_status mft_run_scenario(const mft_scenario *sc, const char *out_dir,
                            const mft_run_options *options, mft_error *err) {
    MFT__RETURN_IF(sc == NULL || out_dir == NULL, err, MFT_ERR_INVALID, "run: NULL argument");
    const mft_run_options opts = options ? *options : (mft_run_options){0};
    mft_study *st = mft_study_create(sc, &opts, err);
    if (st == NULL) return err ? err->status : MFT_ERR_INVALID;
    mft_status status = mft_study_open(st, out_dir, err);
    serial_progress sp = {&opts, mft_study_cycles_done(st), mft_run_cycle_count(sc), 0, 0};
    if (status == MFT_OK && opts.progress && opts.progress(sp.base, sp.total, opts.progress_user))
        status = mft__error_set(err, MFT_ERR_INTERRUPTED, "run: interrupted after %zu of %zu cycles",
                                sp.base, sp.total);
    size_t missing = 0;
    for (size_t unit = 0; status == MFT_OK && unit < st->n_units; ++unit)
        missing += !st->done[unit];
#ifdef _OPENMP
    const int at_once = omp_get_max_threads() > 1 && missing > 1 &&
                        st->asperities <= UNIT_PARALLEL_ASPERITIES;
#else
    const int at_once = 0;
#endif
    if (status == MFT_OK && at_once) status = compute_units_at_once(st, &sp, err);
    for (size_t unit = 0; status == MFT_OK && !at_once && unit < st->n_units; ++unit) {
        if (st->done[unit]) continue;
        void *blob = NULL;
        size_t size = 0;
        status = mft_study_compute_unit(st, unit, serial_cycle_done, &sp, &blob, &size, err);
        if (status == MFT_ERR_INTERRUPTED) /* the unit's finished cycles are not kept */
            mft__error_set(err, MFT_ERR_INTERRUPTED, "run: interrupted after %zu of %zu cycles",
                           sp.reported, sp.total);
        if (status == MFT_OK) status = mft_study_store_unit(st, blob, size, NULL, err);
        free(blob);
        if (status == MFT_OK) sp.base += st->n_specs;
    }
    if (status == MFT_OK) status = mft_study_assemble(st, err);
    mft_study_explain_failure(st, err);
    mft_study_free(st);
    return status;
}
