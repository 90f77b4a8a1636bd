/* src/run.c: a scenario's study (every list combination × realization) and its files.
 *
 * The output contract (docs/cli.md): summary.json with the inputs in SI, the smooth-lens
 * reference values (F_po,JKR = 1.5πR_LΔγ0 and its EAH), one object per cycle and the mean and
 * standard deviation over realizations; curves/<run>.csv with both branches of each cycle.
 * Every file is written atomically, summary.json last, so a folder with a summary is complete. */
#include <locale.h>
#include <stddef.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "internal.h"
#include "mft/contact.h"
#include "mft/jkr.h"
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

/* %.17g with '.' whatever the caller's locale (round trip exact). */
static void append_double(mft__text *t, double x) {
    char buf[64];
    snprintf(buf, sizeof buf, "%.17g", x);
    const char *dp = localeconv()->decimal_point;
    if (dp != NULL && dp[0] != '.' && dp[0] != '\0') {
        char *p = strchr(buf, dp[0]);
        if (p) *p = '.';
    }
    mft__text_appendf(t, "%s", buf);
}

static int curve_finite(mft_curve c) {
    for (size_t k = 0; k < c.count; ++k)
        if (!isfinite(c.delta_m[k]) || !isfinite(c.force_N[k]) || !isfinite(c.area_m2[k]) ||
            !isfinite(c.contact_line_m[k]))
            return 0;
    return 1;
}

static void append_curve(mft__text *t, const char *phase, mft_curve c) {
    for (size_t k = 0; k < c.count; ++k) {
        mft__text_appendf(t, "%s,", phase);
        append_double(t, c.delta_m[k]);
        mft__text_appendf(t, ",");
        append_double(t, c.force_N[k]);
        mft__text_appendf(t, ",");
        append_double(t, c.area_m2[k]);
        mft__text_appendf(t, ",");
        append_double(t, c.contact_line_m[k]);
        mft__text_appendf(t, ",%zu\n", c.contacts[k]);
    }
}

static mft_status write_curves(const char *path, mft_curve loading, mft_curve unloading,
                               mft_error *err) {
    if (!curve_finite(loading) || !curve_finite(unloading))
        return mft__error_set(err, MFT_ERR_NUMERIC, "run: non-finite value in the curves of %s",
                              path);
    mft__text t = {0};
    mft__text_appendf(&t, "phase,delta_m,force_N,area_m2,contact_line_m,contacts\n");
    append_curve(&t, "loading", loading);
    append_curve(&t, "unloading", unloading);
    mft_status st = t.failed ? mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory for %s",
                                              path)
                             : mft__write_file_atomic(path, t.data, t.length, err);
    mft__text_free(&t);
    return st;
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

static int keep_curves(kept_curves *kc, mft_curve loading, mft_curve unloading) {
    const mft_curve cs[2] = {loading, unloading};
    kc->block = malloc(5 * (loading.count + unloading.count) * sizeof(double));
    if (kc->block == NULL) return 0;
    double *p = kc->block;
    for (int b = 0; b < 2; ++b) {
        const size_t n = cs[b].count;
        kc->n[b] = n;
        const double *src[4] = {cs[b].delta_m, cs[b].force_N, cs[b].area_m2, cs[b].contact_line_m};
        for (int q = 0; q < 4; ++q) {
            kc->v[b][q] = p;
            memcpy(p, src[q], n * sizeof(double));
            p += n;
        }
        kc->contacts[b] = p;
        for (size_t j = 0; j < n; ++j) p[j] = (double)cs[b].contacts[j];
        p += n;
    }
    return 1;
}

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
            mft__text_appendf(&t, "%s,", b == 0 ? "loading" : "unloading");
            append_double(&t, grid[j]);
            for (int q = 0; q < 4; ++q) {
                for (unsigned k = 0; k < n_real; ++k)
                    col[k] = vals[((size_t)k * 4 + (size_t)q) * points + j];
                double m, sd;
                mean_std(col, n_real, &m, &sd);
                mft__text_appendf(&t, ",");
                append_double(&t, m);
                mft__text_appendf(&t, ",");
                append_double(&t, sd);
            }
            mft__text_appendf(&t, "\n");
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

static void add_run_json(cJSON *runs, const mft_scenario *sc, unsigned k,
                         const unloading_spec *spec, const mft_loading_result *L,
                         const mft_probe_result *probe, const mft_unloading_result *U,
                         const cycle_scalars *cs, const char *curve_rel, int *bad) {
    cJSON *run = cJSON_CreateObject();
    cJSON_AddItemToArray(runs, run);
    cJSON_AddNumberToObject(run, "realization", k);
    cJSON_AddNumberToObject(run, "seed", (double)(sc->surface.seed + k));
    add_number(run, "max_load_N", L->max_load_N, bad);
    cJSON_AddStringToObject(run, "unloading", mode_name(spec->mode));
    if (isfinite(spec->velocity_m_s))
        add_number(run, "velocity_m_s", spec->velocity_m_s, bad);
    else
        cJSON_AddNullToObject(run, "velocity_m_s");
    if (spec->mode == MFT_UNLOADING_VISCOELASTIC)
        add_number(run, "beta", spec->beta, bad);
    else
        cJSON_AddNullToObject(run, "beta");
    add_number(run, "delta_max_m", L->delta_max_m, bad);
    cJSON_AddNumberToObject(run, "contacts_at_max", (double)L->contacts_at_max);
    add_number(run, "area_at_max_m2", L->area_at_max_m2, bad);
    add_number(run, "contact_line_at_max_m", L->contact_line_at_max_m, bad);
    add_number(run, "pull_off_N", U->pull_off_N, bad);
    add_number(run, "pull_off_over_jkr", cs->pull_off_over_jkr, bad);
    add_number(run, "delta_at_pull_off_m", U->delta_at_pull_off_m, bad);
    add_number(run, "delta_at_release_m", U->delta_at_release_m, bad);
    add_number(run, "hysteresis_J", U->hysteresis_J, bad);
    add_number(run, "hysteresis_over_eah", cs->hysteresis_over_eah, bad);
    if (isfinite(cs->hysteresis_viscous_J)) {
        add_number(run, "hysteresis_elastic_J", cs->hysteresis_elastic_J, bad);
        add_number(run, "hysteresis_viscous_J", cs->hysteresis_viscous_J, bad);
    } else {
        cJSON_AddNullToObject(run, "hysteresis_elastic_J");
        cJSON_AddNullToObject(run, "hysteresis_viscous_J");
    }
    if (probe != NULL) {
        cJSON *p = cJSON_AddObjectToObject(run, "probe");
        add_number(p, "load_N", probe->load_N, bad);
        add_number(p, "delta_m", probe->delta_m, bad);
        add_number(p, "area_m2", probe->area_m2, bad);
        add_number(p, "contact_line_m", probe->contact_line_m, bad);
        cJSON_AddNumberToObject(p, "contacts", (double)probe->contacts);
        add_number(p, "smooth_area_m2", probe->smooth_area_m2, bad);
        add_number(p, "smooth_contact_line_m", probe->smooth_contact_line_m, bad);
    } else {
        cJSON_AddNullToObject(run, "probe");
    }
    cJSON_AddStringToObject(run, "curve_csv", curve_rel);
}

mft_status mft_run_scenario(const mft_scenario *sc, const char *out_dir,
                            const mft_run_options *options, mft_error *err) {
    MFT__RETURN_IF(sc == NULL || out_dir == NULL, err, MFT_ERR_INVALID, "run: NULL argument");
    const mft_run_options opts = options ? *options : (mft_run_options){0};
    unloading_spec specs[MFT_SCENARIO_LIST_MAX + 1];
    const size_t n_specs = unloading_specs(sc, specs);
    const size_t n_loads = sc->protocol.max_load_count;
    const unsigned n_real = sc->surface.realizations;
    const size_t total = mft_run_cycle_count(sc);
    const int has_elastic = n_specs > 0 && specs[0].mode == MFT_UNLOADING_ELASTIC;
    MFT__RETURN_IF(total == 0, err, MFT_ERR_INVALID, "%s: the scenario asks for no cycle",
                   sc->source);
    for (size_t u = 0; u < n_specs; ++u)
        MFT__RETURN_IF(specs[u].mode == MFT_UNLOADING_VISCOELASTIC &&
                           !mft__is_positive(specs[u].beta),
                       err, MFT_ERR_RANGE, "%s: beta = %g is not a valid rate", sc->source,
                       specs[u].beta);

    /* everything that can be checked before a file is written */
    if (sc->output.has_probe_load)
        for (size_t i = 0; i < n_loads; ++i)
            MFT__RETURN_IF(sc->output.probe_load_N > sc->protocol.max_load_N[i], err,
                           MFT_ERR_RANGE,
                           "%s: [output] probe_load = %g N exceeds [protocol] max_load = %g N "
                           "(the probe is read on the loading branch)",
                           sc->source, sc->output.probe_load_N, sc->protocol.max_load_N[i]);
    mft_jkr_scales lens;
    MFT__RETURN_IF(mft_jkr_scales_compute(sc->indenter_radius_m, sc->material.reduced_modulus_Pa,
                                          sc->material.work_of_adhesion_J_m2,
                                          &lens) != MFT_OK,
                   err, MFT_ERR_RANGE, "%s: invalid material or radius", sc->source);
    const double eah_lens = mft_jkr_eah_J(&lens);
    /* the first surface is built before any folder is made: a bad surface leaves nothing */
    mft_surface *surface = build_surface(sc, 0, err);
    if (surface == NULL) return err ? err->status : MFT_ERR_INVALID;

    /* everything is written into a staging folder beside out_dir, moved into place at the end:
     * an interrupted or failed run leaves out_dir as it was */
    char staging[4200], curves_dir[4300], surfaces_dir[4300], path[4600];
    mft_status status = mft__output_begin(out_dir, opts.force, staging, sizeof staging, err);
    if (status != MFT_OK) {
        mft_surface_free(surface);
        return status;
    }
    snprintf(curves_dir, sizeof curves_dir, "%s/curves", staging);
    snprintf(surfaces_dir, sizeof surfaces_dir, "%s/surfaces", staging);
    status = mft__make_dirs(curves_dir, err);
    if (status == MFT_OK && sc->output.write_surfaces) status = mft__make_dirs(surfaces_dir, err);

    int bad = 0;
    size_t done = 0;
    const size_t n_cycles = n_specs * n_loads * n_real;
    cycle_scalars *scalars = calloc(n_cycles, sizeof *scalars); /* [(u, i), k] */
    kept_curves *kept = calloc(n_cycles, sizeof *kept);
    double *column = malloc(n_real * sizeof(double));
    cJSON *root = cJSON_CreateObject();
    cJSON *runs = cJSON_CreateArray();
    mft_contact *contact = NULL;
    if (status != MFT_OK) goto done;
    if (!scalars || !kept || !column || !root || !runs) {
        status = mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory");
        goto done;
    }
    cJSON_AddStringToObject(root, "mft_version", mft_version());
    cJSON_AddItemToObject(root, "scenario", scenario_json(sc));
    cJSON *ref = cJSON_AddObjectToObject(root, "reference");
    add_number(ref, "pull_off_jkr_N", lens.F0_N, &bad);
    add_number(ref, "eah_smooth_J", eah_lens, &bad);
    cJSON_AddItemToObject(root, "runs", runs);

    for (unsigned k = 0; k < n_real; ++k) {
        if (surface == NULL && (surface = build_surface(sc, k, err)) == NULL) {
            status = err ? err->status : MFT_ERR_INVALID;
            goto done;
        }
        snprintf(path, sizeof path, "%s/r%u.csv", surfaces_dir, k);
        if (sc->output.write_surfaces &&
            (status = mft_surface_write_csv(surface, path, err)) != MFT_OK)
            goto done;
        contact = mft_contact_create(surface, &sc->material, sc->indenter_radius_m,
                                     sc->output.curve_points, err);
        if (contact == NULL) {
            status = err ? err->status : MFT_ERR_INVALID;
            goto done;
        }
        for (size_t i = 0; i < n_loads; ++i) {
            mft_loading_result L;
            mft_probe_result probe;
            if ((status = mft_contact_load(contact, sc->protocol.max_load_N[i], &L, err)) != MFT_OK)
                goto done;
            if (sc->output.has_probe_load &&
                (status = mft_contact_probe(contact, sc->output.probe_load_N, &probe, err)) !=
                    MFT_OK)
                goto done;
            double elastic_H = NAN;
            for (size_t u = 0; u < n_specs; ++u) {
                mft_unloading_result U;
                if ((status = mft_contact_unload(contact, specs[u].mode, specs[u].beta,
                                                 opts.muller_tolerance, &U, err)) != MFT_OK)
                    goto done;
                if (specs[u].mode == MFT_UNLOADING_ELASTIC) elastic_H = U.hysteresis_J;
                char name[128], rel[160];
                if (specs[u].mode == MFT_UNLOADING_ELASTIC)
                    snprintf(name, sizeof name, "r%u_F%zu_elastic.csv", k, i);
                else
                    snprintf(name, sizeof name, "r%u_F%zu_visco%zu.csv", k, i,
                             u - (size_t)has_elastic);
                snprintf(path, sizeof path, "%s/%s", curves_dir, name);
                snprintf(rel, sizeof rel, "curves/%s", name);
                const mft_curve lc = mft_contact_loading_curve(contact);
                const mft_curve uc = mft_contact_unloading_curve(contact);
                if ((status = write_curves(path, lc, uc, err)) != MFT_OK) goto done;

                const size_t slot = (u * n_loads + i) * n_real + k;
                const int split = specs[u].mode == MFT_UNLOADING_VISCOELASTIC && has_elastic;
                cycle_scalars *cs = &scalars[slot];
                *cs = (cycle_scalars){
                    L.delta_max_m,
                    (double)L.contacts_at_max,
                    L.area_at_max_m2,
                    L.contact_line_at_max_m,
                    U.pull_off_N,
                    U.pull_off_N / lens.F0_N,
                    U.delta_at_pull_off_m,
                    U.delta_at_release_m,
                    U.hysteresis_J,
                    U.hysteresis_J / eah_lens,
                    split ? elastic_H : NAN,
                    split ? U.hysteresis_J - elastic_H : NAN,
                    sc->output.has_probe_load ? probe.area_m2 : NAN,
                    sc->output.has_probe_load ? probe.contact_line_m : NAN,
                    sc->output.has_probe_load ? (double)probe.contacts : NAN,
                };
                add_run_json(runs, sc, k, &specs[u], &L, sc->output.has_probe_load ? &probe : NULL,
                             &U, cs, rel, &bad);
                if (bad) {
                    status = mft__error_set(err, MFT_ERR_NUMERIC,
                                            "%s: non-finite result in run %s", sc->source, name);
                    goto done;
                }
                if (n_real > 1 && !keep_curves(&kept[slot], lc, uc)) {
                    status = mft__error_set(err, MFT_ERR_NOMEM, "run: out of memory for curves");
                    goto done;
                }
                ++done;
                if (opts.progress && opts.progress(done, total, opts.progress_user)) {
                    status = mft__error_set(err, MFT_ERR_INTERRUPTED,
                                            "run: interrupted after %zu of %zu cycles", done,
                                            total);
                    goto done;
                }
            }
        }
        mft_contact_free(contact);
        contact = NULL;
        mft_surface_free(surface);
        surface = NULL;
    }

    cJSON *stats = cJSON_AddArrayToObject(root, "statistics");
    for (size_t u = 0; u < n_specs; ++u)
        for (size_t i = 0; i < n_loads; ++i) {
            cJSON *s = cJSON_CreateObject();
            cJSON_AddItemToArray(stats, s);
            cJSON_AddStringToObject(s, "unloading", mode_name(specs[u].mode));
            if (isfinite(specs[u].velocity_m_s))
                cJSON_AddNumberToObject(s, "velocity_m_s", specs[u].velocity_m_s);
            else
                cJSON_AddNullToObject(s, "velocity_m_s");
            if (specs[u].mode == MFT_UNLOADING_VISCOELASTIC)
                cJSON_AddNumberToObject(s, "beta", specs[u].beta);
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
                if (specs[u].mode == MFT_UNLOADING_ELASTIC)
                    snprintf(name, sizeof name, "mean_F%zu_elastic.csv", i);
                else
                    snprintf(name, sizeof name, "mean_F%zu_visco%zu.csv", i,
                             u - (size_t)has_elastic);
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

    if (status == MFT_OK) status = mft__output_commit(staging, out_dir, err);

done:
    if (status != MFT_OK) {
        mft__remove_tree(staging);
        if (err != NULL && status != MFT_ERR_NOMEM) {
            const size_t len = strlen(err->message);
            snprintf(err->message + len, sizeof err->message - len,
                     "; nothing was written to %s (its previous content is intact)", out_dir);
        }
    }
    mft_contact_free(contact);
    mft_surface_free(surface);
    cJSON_Delete(root);
    for (size_t q = 0; kept && q < n_cycles; ++q) free(kept[q].block);
    free(kept);
    free(scalars);
    free(column);
    return status;
}
