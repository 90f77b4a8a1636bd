/* src/plot.c: gnuplot scripts for the figures of run folders (mft/plot.h).
 *
 * The scripts read the run's own CSV files (the curves folder) directly, so a figure can be redrawn
 * or restyled by hand; the only tables written here are the statistics against a varying
 * parameter (stats_*.dat). Styles follow the paper's figures: loading black dashed (FT),
 * viscoelastic unloading solid, one colour per rate or load (MFT), elastic unloading dotted.
 * `set datafile nofpe_trap`: gnuplot otherwise installs a SIGFPE handler around every `using`
 * expression of every data row (two system calls each), which was half of its drawing time;
 * the expressions here are floating-point only, which raises no signal. */
/* realpath is XSI in glibc headers */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "internal.h"
#include "mft/plot.h"

/* Journal column: 8.6 cm wide. The PNG is the same figure at about 250 dpi. */
#define PDF_TERMINAL "pdfcairo enhanced color font \"Helvetica,8\" size 8.6cm,6.4cm"
#define PNG_TERMINAL "pngcairo enhanced color font \"Helvetica,20\" size 860,640"

/* A colour-blind-safe palette (Okabe–Ito) for the rates or loads. */
static const char *const PALETTE[] = {"#D55E00", "#009E73", "#0072B2", "#E69F00",
                                      "#CC79A7", "#56B4E9", "#F0E442", "#000000"};
#define PALETTE_SIZE (sizeof PALETTE / sizeof PALETTE[0])

mft_status mft_plot_script(const char *folder, const char *name, const char *body,
                           mft_plot_scripts *out, mft_error *err) {
    MFT__RETURN_IF(out->count >= MFT_PLOT_MAX_SCRIPTS, err, MFT_ERR_INVALID,
                   "plot: more than %d figures", MFT_PLOT_MAX_SCRIPTS);
    /* absolute, so the script runs from any folder */
    char *abs = realpath(folder, NULL);
    MFT__RETURN_IF(abs == NULL, err, MFT_ERR_IO, "plot: %s: %s", folder, strerror(errno));
    if (strchr(abs, '\'') != NULL) {
        free(abs);
        return mft__error_set(err, MFT_ERR_INVALID,
                              "plot: folder name with a quote is not supported: %s", folder);
    }
    mft__text t = {0};
    mft__text_appendf(&t,
                      "# %s: drawn by mft %s; run with `gnuplot %s.gp` (any folder)\n"
                      "cd '%s'\n"
                      "set encoding utf8\n"
                      "set datafile separator \",\"\n"
                      "set datafile nofpe_trap\n"
                      "set grid lc rgb \"#dddddd\"\n"
                      "set border lw 1.2\n"
                      "set key samplen 2.5\n",
                      name, mft_version(), name, abs);
    free(abs);
    for (int pass = 0; pass < 2; ++pass) {
        mft__text_appendf(&t, "\nset terminal %s\nset output '%s.%s'\n%s\nunset output\n",
                          pass == 0 ? PNG_TERMINAL : PDF_TERMINAL, name, pass == 0 ? "png" : "pdf",
                          body);
    }
    char path[MFT_PLOT_PATH_MAX];
    const int n = snprintf(path, sizeof path, "%s/%s.gp", folder, name);
    mft_status st = MFT_OK;
    if (n < 0 || (size_t)n >= sizeof path)
        st = mft__error_set(err, MFT_ERR_INVALID, "plot: path too long in %s", folder);
    else if (t.failed)
        st = mft__error_set(err, MFT_ERR_NOMEM, "plot: out of memory");
    else
        st = mft__write_file_atomic(path, t.data, t.length, err);
    mft__text_free(&t);
    if (st == MFT_OK) memcpy(out->path[out->count++], path, (size_t)n + 1);
    return st;
}

/* ---- reading a run folder -------------------------------------------------------------- */


/* One curve group of the run: a statistics entry and the file drawn for it. */
typedef struct {
    int elastic;
    double beta, velocity_m_s, max_load_N; /* NaN when not given */
    char file[512];                        /* relative to the run folder: the mean curves ... */
    int mean;                              /* (mean_*.csv columns) or realization 0's */
    char file0[512];                       /* realization 0's curves */
    char every[2][32], every0[2][32];      /* gnuplot's rows of each phase of file, file0 */
    double po_mean, po_std, H_mean, H_std;
} group;

static double number_or_nan(const cJSON *o, const char *key) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static double field_stat(const cJSON *o, const char *key, const char *which) {
    return number_or_nan(cJSON_GetObjectItemCaseSensitive(o, key), which);
}

static int same(double a, double b) { return (isnan(a) && isnan(b)) || a == b; }

/* Reads the groups of summary.json; returns their number (0 on error, with err). */
static size_t read_groups(const cJSON *root, group *g, size_t cap, mft_error *err) {
    const cJSON *stats = cJSON_GetObjectItemCaseSensitive(root, "statistics");
    const cJSON *runs = cJSON_GetObjectItemCaseSensitive(root, "runs");
    if (!cJSON_IsArray(stats) || !cJSON_IsArray(runs)) {
        mft__error_set(err, MFT_ERR_PARSE, "plot: summary.json has no statistics or runs");
        return 0;
    }
    size_t n = 0;
    const cJSON *s;
    cJSON_ArrayForEach(s, stats) {
        if (n >= cap) break;
        group *x = &g[n];
        memset(x, 0, sizeof *x);
        const cJSON *mode = cJSON_GetObjectItemCaseSensitive(s, "unloading");
        x->elastic = cJSON_IsString(mode) && strcmp(mode->valuestring, "elastic") == 0;
        x->beta = number_or_nan(s, "beta");
        x->velocity_m_s = number_or_nan(s, "velocity_m_s");
        x->max_load_N = number_or_nan(s, "max_load_N");
        x->po_mean = field_stat(s, "pull_off_over_jkr", "mean");
        x->po_std = field_stat(s, "pull_off_over_jkr", "std");
        x->H_mean = field_stat(s, "hysteresis_over_eah", "mean");
        x->H_std = field_stat(s, "hysteresis_over_eah", "std");
        const cJSON *r; /* realization 0 of the same cycle */
        cJSON_ArrayForEach(r, runs) {
            const cJSON *rm = cJSON_GetObjectItemCaseSensitive(r, "unloading");
            if (number_or_nan(r, "realization") != 0.0 || !cJSON_IsString(rm) ||
                !cJSON_IsString(mode) || strcmp(rm->valuestring, mode->valuestring) != 0 ||
                !same(number_or_nan(r, "beta"), x->beta) ||
                !same(number_or_nan(r, "max_load_N"), x->max_load_N))
                continue;
            const cJSON *csv = cJSON_GetObjectItemCaseSensitive(r, "curve_csv");
            if (cJSON_IsString(csv)) snprintf(x->file0, sizeof x->file0, "%s", csv->valuestring);
            break;
        }
        const cJSON *mc = cJSON_GetObjectItemCaseSensitive(s, "mean_curve_csv");
        x->mean = cJSON_IsString(mc);
        snprintf(x->file, sizeof x->file, "%s", x->mean ? mc->valuestring : x->file0);
        if (x->file[0] == '\0' || x->file0[0] == '\0') {
            mft__error_set(err, MFT_ERR_PARSE, "plot: no curve file for a statistics entry");
            return 0;
        }
        ++n;
    }
    if (n == 0) mft__error_set(err, MFT_ERR_PARSE, "plot: summary.json lists no cycle");
    return n;
}

/* Distinct values (in order of appearance). */
static size_t distinct(const double *x, size_t n, double *out) {
    size_t m = 0;
    for (size_t k = 0; k < n; ++k) {
        size_t j = 0;
        while (j < m && out[j] != x[k]) ++j;
        if (j == m && !isnan(x[k])) out[m++] = x[k];
    }
    return m;
}

static size_t index_of(const double *v, size_t n, double x) {
    for (size_t k = 0; k < n; ++k)
        if (v[k] == x) return k;
    return 0;
}

static void rate_label(char *buf, size_t size, const group *g) {
    if (isfinite(g->velocity_m_s))
        snprintf(buf, size, "V = %g µm/s", g->velocity_m_s * 1e6);
    else
        snprintf(buf, size, "β = %.3g", g->beta);
}

mft_status mft__curve_phase_every(const char *path, char *loading, char *unloading, size_t size,
                                   mft_error *err) {
    char *csv = mft__read_text_file(path, err);
    if (csv == NULL) return err ? err->status : MFT_ERR_IO;
    size_t rows[2] = {0, 0}, line = 0;
    mft_status st = MFT_OK;
    for (const char *p = csv; *p != '\0' && st == MFT_OK; ++line) {
        const char *end = strchr(p, '\n');
        if (line > 0) { /* below the header */
            const int unload = strncmp(p, "unloading,", 10) == 0;
            if (!unload && strncmp(p, "loading,", 8) != 0)
                st = mft__error_set(err, MFT_ERR_PARSE, "plot: %s, line %zu: no phase", path,
                                    line + 1);
            else if (!unload && rows[1] > 0)
                st = mft__error_set(err, MFT_ERR_PARSE,
                                    "plot: %s, line %zu: a loading row after the unloading ones",
                                    path, line + 1);
            else
                ++rows[unload];
        }
        if (end == NULL) break;
        p = end + 1;
    }
    free(csv);
    if (st != MFT_OK) return st;
    MFT__RETURN_IF(rows[0] == 0 || rows[1] == 0, err, MFT_ERR_PARSE,
                   "plot: %s: no %s rows", path, rows[0] == 0 ? "loading" : "unloading");
    /* gnuplot counts the header line as point 0 */
    snprintf(loading, size, "every ::1::%zu", rows[0]);
    snprintf(unloading, size, "every ::%zu", rows[0] + 1);
    return MFT_OK;
}

/* The loop figures: x and y columns (1-based, scaled) of a curve file. */
typedef struct {
    const char *name, *xlabel, *ylabel, *key;
    int x_single, x_mean, y_single, y_mean;
    double x_scale, y_scale;
    int use_mean; /* the mean curves when there are any, else realization 0 */
} loop_figure;

static void append_loops(mft__text *t, const loop_figure *f, const group *g, size_t n,
                         const double *rates, size_t n_rates, const double *loads,
                         size_t n_loads) {
    mft__text_appendf(t, "set xlabel \"%s\"\nset ylabel \"%s\"\nset key %s\nplot ", f->xlabel,
                      f->ylabel, f->key);
    int first = 1, loading_titled = 0, elastic_titled = 0;
    for (size_t l = 0; l < n_loads; ++l) { /* one loading curve per load */
        for (size_t k = 0; k < n; ++k) {
            if (g[k].max_load_N != loads[l]) continue;
            const int mean = f->use_mean && g[k].mean;
            const int xc = mean ? f->x_mean : f->x_single;
            const int yc = mean ? f->y_mean : f->y_single;
            mft__text_appendf(t,
                              "%s'../%s' %s using ($%d*%g):($%d*%g) "
                              "with lines dt 2 lw 2 lc rgb \"black\" %s",
                              first ? "" : ", \\\n     ", mean ? g[k].file : g[k].file0,
                              mean ? g[k].every[0] : g[k].every0[0], xc, f->x_scale, yc,
                              f->y_scale,
                              loading_titled ? "notitle" : "title \"loading (FT)\"");
            first = 0;
            loading_titled = 1;
            break;
        }
    }
    for (size_t k = 0; k < n; ++k) {
        const int mean = f->use_mean && g[k].mean;
        const int xc = mean ? f->x_mean : f->x_single;
        const int yc = mean ? f->y_mean : f->y_single;
        char title[128], label[64];
        const char *style;
        char colour[64];
        if (g[k].elastic) {
            style = "dt 3 lw 2.5";
            snprintf(colour, sizeof colour, "gray40");
            if (elastic_titled)
                snprintf(title, sizeof title, "notitle");
            else
                snprintf(title, sizeof title, "title \"elastic unloading (FT)\"");
            elastic_titled = 1;
        } else {
            style = "dt 1 lw 2.5";
            const size_t ci = n_rates > 1 ? index_of(rates, n_rates, g[k].beta)
                                          : index_of(loads, n_loads, g[k].max_load_N);
            snprintf(colour, sizeof colour, "%s", PALETTE[ci % PALETTE_SIZE]);
            rate_label(label, sizeof label, &g[k]);
            if (n_loads > 1 && n_rates > 1)
                snprintf(title, sizeof title, "title \"%s, F_{max} = %g mN\"", label,
                         g[k].max_load_N * 1e3);
            else if (n_loads > 1)
                snprintf(title, sizeof title, "title \"F_{max} = %g mN\"", g[k].max_load_N * 1e3);
            else
                snprintf(title, sizeof title, "title \"%s\"", label);
        }
        mft__text_appendf(t,
                          "%s'../%s' %s using ($%d*%g):($%d*%g) with lines %s lc rgb \"%s\" %s",
                          first ? "" : ", \\\n     ", mean ? g[k].file : g[k].file0,
                          mean ? g[k].every[1] : g[k].every0[1], xc, f->x_scale, yc, f->y_scale,
                          style, colour, title);
        first = 0;
    }
    mft__text_appendf(t, "\n");
}

/* stats_vs_<param>.dat: param, F_po/F_po,JKR mean, std, H/EAH mean, std — one block per value
 * of the other parameter (gnuplot's index). */
static mft_status write_stats(const char *path, const group *g, size_t n, int by_velocity,
                              const double *others, size_t n_others, mft_error *err) {
    mft__text t = {0};
    mft__text_appendf(&t, "# %s po_over_jkr_mean po_over_jkr_std H_over_eah_mean H_over_eah_std\n",
                      by_velocity ? "velocity_um_s" : "max_load_mN");
    for (size_t o = 0; o < n_others; ++o) {
        if (o > 0) mft__text_appendf(&t, "\n\n");
        for (size_t k = 0; k < n; ++k) {
            if (g[k].elastic) continue;
            if (by_velocity ? g[k].max_load_N != others[o] : g[k].beta != others[o]) continue;
            const double x = by_velocity ? (isfinite(g[k].velocity_m_s) ? g[k].velocity_m_s * 1e6
                                                                        : g[k].beta)
                                         : g[k].max_load_N * 1e3;
            mft__text_appendf(&t, "%.10g %.10g %.10g %.10g %.10g\n", x, g[k].po_mean,
                              g[k].po_std, g[k].H_mean, g[k].H_std);
        }
    }
    const mft_status st = t.failed ? mft__error_set(err, MFT_ERR_NOMEM, "plot: out of memory")
                                   : mft__write_file_atomic(path, t.data, t.length, err);
    mft__text_free(&t);
    return st;
}

mft_status mft_plot_run_folder(const char *dir, mft_plot_scripts *out, mft_error *err) {
    char path[MFT_PLOT_PATH_MAX + 64], figures[MFT_PLOT_PATH_MAX];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    const int fn = snprintf(figures, sizeof figures, "%s/figures", dir);
    MFT__RETURN_IF(fn < 0 || (size_t)fn >= sizeof figures, err, MFT_ERR_INVALID,
                   "plot: folder name too long");
    char *text = mft__read_text_file(path, err);
    if (text == NULL) return err ? err->status : MFT_ERR_IO;
    cJSON *root = cJSON_Parse(text);
    free(text);
    MFT__RETURN_IF(root == NULL, err, MFT_ERR_PARSE, "plot: %s is not valid JSON", path);
    enum { MAX_GROUPS = 4 * MFT_PLOT_MAX_SCRIPTS };
    group g[MAX_GROUPS];
    const size_t n = read_groups(root, g, MAX_GROUPS, err);
    cJSON_Delete(root);
    if (n == 0) return err ? err->status : MFT_ERR_PARSE;
    for (size_t k = 0; k < n; ++k)
        for (int which = 0; which < 2; ++which) {
            char(*every)[32] = which ? g[k].every0 : g[k].every;
            if (which && strcmp(g[k].file0, g[k].file) == 0) { /* no mean curves: one file */
                memcpy(g[k].every0, g[k].every, sizeof g[k].every);
                continue;
            }
            char curve[4700];
            snprintf(curve, sizeof curve, "%s/%s", dir, which ? g[k].file0 : g[k].file);
            MFT__TRY(mft__curve_phase_every(curve, every[0], every[1], sizeof every[0], err));
        }
    MFT__TRY(mft__make_dirs(figures, err));

    double betas[MAX_GROUPS], loads_all[MAX_GROUPS], rates[MAX_GROUPS], loads[MAX_GROUPS];
    for (size_t k = 0; k < n; ++k) {
        betas[k] = g[k].elastic ? NAN : g[k].beta;
        loads_all[k] = g[k].max_load_N;
    }
    const size_t n_rates = distinct(betas, n, rates);
    const size_t n_loads = distinct(loads_all, n, loads);

    static const loop_figure figs[] = {
        {"af_loops", "Force F (mN)", "Real contact area A (mm^2)", "bottom right", 3, 3, 4, 5,
         1e3, 1e6, 1},
        {"f_delta", "Approach Δ (µm)", "Force F (mN)", "top left", 2, 2, 3, 3, 1e6, 1e3, 0},
    };
    mft_status st = MFT_OK;
    for (size_t f = 0; f < 2 && st == MFT_OK; ++f) {
        mft__text t = {0};
        append_loops(&t, &figs[f], g, n, rates, n_rates, loads, n_loads);
        st = t.failed ? mft__error_set(err, MFT_ERR_NOMEM, "plot: out of memory")
                      : mft_plot_script(figures, figs[f].name, t.data, out, err);
        mft__text_free(&t);
    }
    /* scalar results against what varies */
    for (int by_velocity = 1; by_velocity >= 0 && st == MFT_OK; --by_velocity) {
        if ((by_velocity ? n_rates : n_loads) < 2 || n_rates == 0) continue;
        const char *param = by_velocity ? "velocity" : "max_load";
        snprintf(path, sizeof path, "%s/stats_vs_%s.dat", figures, param);
        st = write_stats(path, g, n, by_velocity, by_velocity ? loads : rates,
                         by_velocity ? n_loads : n_rates, err);
        const int given_velocity = isfinite(g[n - 1].velocity_m_s);
        const char *xlabel = by_velocity ? (given_velocity ? "Imposed velocity V (µm/s)" : "β")
                                         : "Maximum load F_{max} (mN)";
        for (int q = 0; q < 2 && st == MFT_OK; ++q) {
            mft__text t = {0};
            mft__text_appendf(&t,
                              "set datafile separator whitespace\n%s"
                              "set xlabel \"%s\"\nset ylabel \"%s\"\nset key top left\n"
                              "set offsets graph 0.05, graph 0.05, graph 0.1, graph 0.1\nplot ",
                              by_velocity ? "set logscale x\n" : "", xlabel,
                              q == 0 ? "F_{po} / F_{po,JKR}" : "H / EAH");
            const size_t blocks = by_velocity ? n_loads : n_rates;
            for (size_t b = 0; b < blocks; ++b) {
                char title[96];
                if (blocks == 1)
                    snprintf(title, sizeof title, "notitle");
                else if (by_velocity)
                    snprintf(title, sizeof title, "title \"F_{max} = %g mN\"", loads[b] * 1e3);
                else
                    snprintf(title, sizeof title, "title \"β = %.3g\"", rates[b]);
                mft__text_appendf(&t,
                                  "%s'stats_vs_%s.dat' index %zu using 1:%d:%d with yerrorlines "
                                  "pt 7 ps 1.2 lw 2 lc rgb \"%s\" %s",
                                  b ? ", \\\n     " : "", param, b, q == 0 ? 2 : 4, q == 0 ? 3 : 5,
                                  PALETTE[b % PALETTE_SIZE], title);
            }
            mft__text_appendf(&t, "\n");
            char name[64];
            snprintf(name, sizeof name, "%s_vs_%s", q == 0 ? "pull_off" : "hysteresis", param);
            st = t.failed ? mft__error_set(err, MFT_ERR_NOMEM, "plot: out of memory")
                          : mft_plot_script(figures, name, t.data, out, err);
            mft__text_free(&t);
        }
    }
    return st;
}
