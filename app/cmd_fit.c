/* app/cmd_fit.c: `mft fit jkr|gent-schultz|rate` — material parameters from measurements
 * (mft/fit.h): a human summary on standard output, and on request the JSON result, a scenario
 * with the fitted values, and a figure of the data and the fit (gnuplot). */
/* realpath (XSI) */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "cli.h"
#include "gnuplot.h"
#include "mft/mft.h"

/* Samples of the fitted curve in a figure (the rate model costs one Muller path each). */
#define CURVE_SAMPLES 200
#define RATE_CURVE_SAMPLES 60

static void usage(FILE *out) {
    fprintf(out,
            "Usage: mft fit jkr DATA.csv --radius R [OPTIONS]\n"
            "       mft fit gent-schultz DATA.csv [--work-of-adhesion W] [OPTIONS]\n"
            "       mft fit rate DATA.csv SCENARIO [--set SECTION.KEY=VALUE]... [OPTIONS]\n"
            "\n"
            "Fits material parameters to measurements by nonlinear least squares (GSL):\n"
            "  jkr           E* and the work of adhesion from the JKR contact radius against the\n"
            "                load at equilibrium; columns force_N,contact_radius_m\n"
            "  gent-schultz  c and n (and the work of adhesion unless given) from the energy\n"
            "                release rate against the contact-line velocity, G = dg0 (1 + c v^n);\n"
            "                columns velocity_m_s,energy_release_rate_J_m2\n"
            "  rate          c and n from pull-off forces of a smooth sphere at several imposed\n"
            "                velocities, with the Muller model of the scenario inside the fit;\n"
            "                columns velocity_m_s,pull_off_N\n"
            "Each prints a summary (values with standard errors, correlation, residuals).\n"
            "\n"
            "Options (every subcommand):\n"
            "  --json FILE            write the result as JSON (SI values)\n"
            "  --plot FILE.png        draw data and fit to FILE.png and FILE.pdf (gnuplot),\n"
            "                         with FILE.dat and FILE.gp beside them\n"
            "  --write-scenario FILE  write a scenario with the fitted values (jkr and\n"
            "                         gent-schultz take the rest from --scenario BASE.ini)\n"
            "  -q, --quiet            no notes on standard error\n"
            "  -h, --help             show this help (mft fit SUBCOMMAND --help for one)\n"
            "\n"
            "Exit status: 0 on success, 1 when the data or the fit fail (or a requested figure\n"
            "cannot be drawn), 2 for a usage error. See docs/cli.md, section `mft fit`.\n");
}

static void usage_jkr(FILE *out) {
    fprintf(out,
            "Usage: mft fit jkr DATA.csv --radius R [--json FILE] [--plot FILE.png]\n"
            "                   [--scenario BASE.ini --write-scenario FILE] [-q]\n"
            "\n"
            "Fits E* and the work of adhesion dg0 to contact radii measured at equilibrium\n"
            "under several loads (JKR, MODEL.md section 2):\n"
            "  a = a0 abar(F/F0),  abar = {[1 + (1 + F/F0)^(1/2)]/2}^(2/3),\n"
            "  a0 = 3R (pi dg0 / (6 E* R))^(1/3),  F0 = 1.5 pi R dg0.\n"
            "DATA.csv has the header force_N,contact_radius_m (SI; loads may be negative,\n"
            "down to -F0). Residuals are in contact radius (m).\n"
            "\n"
            "Options:\n"
            "  --radius R             radius of the sphere, with a unit (\"70mm\") or in m\n"
            "                         (required)\n"
            "  --json FILE            write the result as JSON\n"
            "  --plot FILE.png        contact radius (mm) against force (mN), data and fit\n"
            "  --scenario BASE.ini    the scenario --write-scenario starts from\n"
            "  --write-scenario FILE  BASE.ini with reduced_modulus and work_of_adhesion fitted\n"
            "  -q, --quiet            no notes on standard error\n"
            "  -h, --help             show this help\n");
}

static void usage_gs(FILE *out) {
    fprintf(out,
            "Usage: mft fit gent-schultz DATA.csv [--work-of-adhesion W] [--json FILE]\n"
            "                   [--plot FILE.png] [--scenario BASE.ini --write-scenario FILE] [-q]\n"
            "\n"
            "Fits the Gent-Schultz law G = dg0 (1 + c v^n) (MODEL.md section 3) to energy release\n"
            "rates measured at several contact-line velocities: c and n, and dg0 unless\n"
            "--work-of-adhesion gives it. DATA.csv has the header\n"
            "velocity_m_s,energy_release_rate_J_m2 (SI, all > 0). Residuals are ln G_model -\n"
            "ln G_data, so that every decade of velocity weighs the same.\n"
            "\n"
            "Options:\n"
            "  --work-of-adhesion W   the quasi-static work of adhesion, with a unit\n"
            "                         (\"0.037J/m^2\", \"37 mJ/m^2\") or in J/m^2; fitted if absent\n"
            "  --json FILE            write the result as JSON\n"
            "  --plot FILE.png        G (J/m^2) against v (m/s), log-log, data and fit\n"
            "  --scenario BASE.ini    the scenario --write-scenario starts from\n"
            "  --write-scenario FILE  BASE.ini with gent_schultz_c, gent_schultz_n (and\n"
            "                         work_of_adhesion when fitted) replaced\n"
            "  -q, --quiet            no notes on standard error\n"
            "  -h, --help             show this help\n");
}

static void usage_rate(FILE *out) {
    fprintf(out,
            "Usage: mft fit rate DATA.csv SCENARIO [--set SECTION.KEY=VALUE]... [--json FILE]\n"
            "                   [--plot FILE.png] [--write-scenario FILE] [-q]\n"
            "\n"
            "Fits c and n to pull-off forces of a smooth sphere measured at several imposed\n"
            "unloading velocities, running the forward model inside the fit: for each V the\n"
            "lens is loaded at equilibrium to the scenario's first max_load, then unloaded along\n"
            "Muller's path with beta from c, n and V_act = velocity_factor V. The scenario gives\n"
            "E*, the work of adhesion, the lens radius, max_load and velocity_factor; its\n"
            "gent_schultz_c and gent_schultz_n are the starting point. DATA.csv has the header\n"
            "velocity_m_s,pull_off_N (SI, all > 0; V is the imposed velocity). Residuals are\n"
            "relative, (model - data)/data.\n"
            "\n"
            "Options:\n"
            "  --set S.K=VALUE        override a scenario key (repeatable), e.g. a start\n"
            "                         --set material.gent_schultz_c=10\n"
            "  --json FILE            write the result as JSON\n"
            "  --plot FILE.png        pull-off (mN) against V (um/s, log), data and fit\n"
            "  --write-scenario FILE  SCENARIO with gent_schultz_c and gent_schultz_n fitted\n"
            "  -q, --quiet            no notes on standard error\n"
            "  -h, --help             show this help\n");
}

typedef enum { FIT_JKR, FIT_GS, FIT_RATE } fit_kind;

typedef struct {
    fit_kind kind;
    const char *data, *scenario; /* scenario: rate's SCENARIO, or --scenario */
    const char *json, *plot, *write_scenario, *radius, *work_of_adhesion;
    const char *overrides[CLI_MAX_OVERRIDES];
    size_t override_count;
    int quiet;
} fit_args;

/* The value of option a at argv[*i]: "--opt VALUE" or "--opt=VALUE"; NULL if it is not opt. */
static const char *option_value(int argc, char **argv, int *i, const char *opt, int *missing) {
    const char *a = argv[*i];
    const size_t len = strlen(opt);
    if (strncmp(a, opt, len) != 0) return NULL;
    if (a[len] == '=') return a + len + 1;
    if (a[len] != '\0') return NULL;
    if (*i + 1 >= argc) {
        *missing = 1;
        return NULL;
    }
    return argv[++*i];
}

static int parse_args(int argc, char **argv, fit_args *out) {
    static const char *const names[] = {"jkr", "gent-schultz", "rate"};
    void (*const usages[])(FILE *) = {usage_jkr, usage_gs, usage_rate};
    const char *name = names[out->kind];
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        int missing = 0;
        const char *v = NULL;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usages[out->kind](stdout);
            return CLI_HELP;
        } else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
            out->quiet = 1;
        } else if ((v = option_value(argc, argv, &i, "--json", &missing)) != NULL) {
            out->json = v;
        } else if (!missing && (v = option_value(argc, argv, &i, "--plot", &missing)) != NULL) {
            out->plot = v;
        } else if (!missing &&
                   (v = option_value(argc, argv, &i, "--write-scenario", &missing)) != NULL) {
            out->write_scenario = v;
        } else if (!missing && out->kind != FIT_RATE &&
                   (v = option_value(argc, argv, &i, "--scenario", &missing)) != NULL) {
            out->scenario = v;
        } else if (!missing && out->kind == FIT_JKR &&
                   (v = option_value(argc, argv, &i, "--radius", &missing)) != NULL) {
            out->radius = v;
        } else if (!missing && out->kind == FIT_GS &&
                   (v = option_value(argc, argv, &i, "--work-of-adhesion", &missing)) != NULL) {
            out->work_of_adhesion = v;
        } else if (!missing && out->kind == FIT_RATE &&
                   (v = option_value(argc, argv, &i, "--set", &missing)) != NULL) {
            if (out->override_count >= CLI_MAX_OVERRIDES) {
                cli_error("fit %s: more than %d --set options", name, CLI_MAX_OVERRIDES);
                return EXIT_USAGE;
            }
            out->overrides[out->override_count++] = v;
        } else if (missing) {
            cli_error("fit %s: %s needs a value", name, a);
            return EXIT_USAGE;
        } else if (a[0] == '-' && a[1] != '\0') {
            cli_error("fit %s: unknown option '%s' (try 'mft fit %s --help')", name, a, name);
            return EXIT_USAGE;
        } else if (out->data == NULL) {
            out->data = a;
        } else if (out->kind == FIT_RATE && out->scenario == NULL) {
            out->scenario = a;
        } else {
            cli_error("fit %s: unexpected argument '%s'", name, a);
            return EXIT_USAGE;
        }
    }
    if (out->data == NULL) {
        cli_error("fit %s: no data file (try 'mft fit %s --help')", name, name);
        return EXIT_USAGE;
    }
    if (out->kind == FIT_RATE && out->scenario == NULL) {
        cli_error("fit rate: no scenario file: mft fit rate DATA.csv SCENARIO");
        return EXIT_USAGE;
    }
    if (out->kind == FIT_JKR && out->radius == NULL) {
        cli_error("fit jkr: --radius R is required (the sphere's radius, e.g. --radius 70mm)");
        return EXIT_USAGE;
    }
    if (out->write_scenario != NULL && out->scenario == NULL) {
        cli_error("fit %s: --write-scenario needs --scenario BASE.ini, the scenario whose "
                  "other values it keeps",
                  name);
        return EXIT_USAGE;
    }
    if (out->plot != NULL) {
        const size_t len = strlen(out->plot);
        const char *slash = strrchr(out->plot, '/');
        const char *base = slash ? slash + 1 : out->plot;
        if (len < 5 || strcmp(out->plot + len - 4, ".png") != 0 || strlen(base) <= 4) {
            cli_error("fit %s: --plot needs a file name ending in .png (got '%s')", name,
                      out->plot);
            return EXIT_USAGE;
        }
        if (strpbrk(out->plot, "'\"\n") != NULL) {
            cli_error("fit %s: --plot: quotes and newlines are not supported in the file name",
                      name);
            return EXIT_USAGE;
        }
    }
    return EXIT_OK;
}

/* ---- output helpers --------------------------------------------------------------------- */

/* Writes len bytes to path through a temporary file in the same folder and a rename. */
static int write_file_atomic(const char *path, const char *data, size_t len) {
    char tmp[4200];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.XXXXXX", path) >= (int)sizeof tmp) {
        cli_error("%s: file name too long", path);
        return -1;
    }
    const int fd = mkstemp(tmp);
    if (fd < 0) {
        cli_error("cannot create a file next to %s: %s", path, strerror(errno));
        return -1;
    }
    size_t done = 0;
    while (done < len) {
        const ssize_t w = write(fd, data + done, len - done);
        if (w < 0 && errno == EINTR) continue;
        if (w < 0) break;
        done += (size_t)w;
    }
    const int e = errno;
    if (done < len || fsync(fd) != 0 || fchmod(fd, 0644) != 0) {
        cli_error("writing %s failed: %s", path, strerror(done < len ? e : errno));
        close(fd);
        unlink(tmp);
        return -1;
    }
    if (close(fd) != 0 || rename(tmp, path) != 0) {
        cli_error("writing %s failed: %s", path, strerror(errno));
        unlink(tmp);
        return -1;
    }
    return 0;
}

/* A growing text buffer for the figure data. */
typedef struct {
    char *data;
    size_t len, cap;
    int failed;
} text_buf;

static void tb_printf(text_buf *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void tb_printf(text_buf *t, const char *fmt, ...) {
    if (t->failed) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        const int n = vsnprintf(t->data ? t->data + t->len : NULL, t->cap - t->len, fmt, ap);
        va_end(ap);
        if (n < 0) {
            t->failed = 1;
            return;
        }
        if ((size_t)n < t->cap - t->len) {
            t->len += (size_t)n;
            return;
        }
        size_t cap = t->cap ? 2 * t->cap : 8192;
        while (cap - t->len <= (size_t)n) cap *= 2;
        char *grown = realloc(t->data, cap);
        if (grown == NULL) {
            t->failed = 1;
            return;
        }
        t->data = grown;
        t->cap = cap;
    }
}

/* "value ± error" in a display unit (value and error SI, scale: display units per SI unit),
 * with the decimals that two significant digits of the error need (at most 12 significant
 * digits of the value; then the error is shown in exponent form). */
static void format_pm(char *buf, size_t size, double value, double se, double scale) {
    const double v = value * scale, e = se * scale;
    int dec_value = 11 - (v != 0.0 ? (int)floor(log10(fabs(v))) : 0);
    int dec = e > 0.0 ? 1 - (int)floor(log10(e)) : dec_value;
    if (dec > dec_value || e == 0.0) {
        dec = dec_value < 0 ? 0 : (dec_value > 15 ? 15 : dec_value);
        snprintf(buf, size, "%.*f ± %.2g", dec, v, e);
        return;
    }
    if (dec < 0) dec = 0;
    snprintf(buf, size, "%.*f ± %.*f", dec, v, dec, e);
}

/* Display unit of each parameter. */
static void parameter_display(mft_fit_parameter p, const char **label, const char **unit,
                              double *scale) {
    switch (p) {
    case MFT_FIT_REDUCED_MODULUS: *label = "E*", *unit = " MPa", *scale = 1e-6; return;
    case MFT_FIT_WORK_OF_ADHESION: *label = "Δγ0", *unit = " mJ/m²", *scale = 1e3; return;
    case MFT_FIT_GENT_SCHULTZ_C: *label = "c", *unit = " (m/s)^-n", *scale = 1.0; return;
    case MFT_FIT_GENT_SCHULTZ_N: *label = "n", *unit = "", *scale = 1.0; return;
    }
    *label = "?", *unit = "", *scale = 1.0;
}

static void print_summary(const char *what, const mft_fit_result *r, const char *extra,
                          const char *residual_text) {
    printf("%s\n", what);
    for (size_t i = 0; i < r->count; ++i) {
        const char *label, *unit;
        double scale;
        char pm[128];
        parameter_display(r->parameter[i], &label, &unit, &scale);
        format_pm(pm, sizeof pm, r->value[i], r->std_error[i], scale);
        printf("%s%s = %s%s", i ? ", " : "", label, pm, unit);
    }
    printf("%s\n", extra);
    if (r->count == 2) {
        printf("correlation %.2f", r->correlation[0][1]);
    } else {
        printf("correlations");
        for (size_t i = 0; i < r->count; ++i)
            for (size_t j = i + 1; j < r->count; ++j) {
                const char *li, *lj, *u;
                double s;
                parameter_display(r->parameter[i], &li, &u, &s);
                parameter_display(r->parameter[j], &lj, &u, &s);
                printf("%s %s–%s %.2f", i + j > 1 ? "," : "", li, lj, r->correlation[i][j]);
            }
    }
    printf(", %zu points, rms residual %s, %s in %zu iteration%s\n", r->points, residual_text,
           r->exact ? "exact fit" : "converged", r->iterations, r->iterations == 1 ? "" : "s");
}

/* A JSON number that reads back to the same double: the shortest %g that round-trips (cJSON's
 * own printing stops at 15 digits when they match to a relative DBL_EPSILON, not exactly).
 * The command never calls setlocale, so the decimal point is '.'. */
static cJSON *json_number(double v) {
    char buf[40];
    for (int prec = 1; prec <= 17; ++prec) {
        snprintf(buf, sizeof buf, "%.*g", prec, v);
        if (strtod(buf, NULL) == v) break;
    }
    return cJSON_CreateRaw(buf);
}

static void add_number(cJSON *o, const char *key, double v) {
    cJSON_AddItemToObject(o, key, json_number(v));
}

static cJSON *number_array(const double *v, size_t n) {
    cJSON *a = cJSON_CreateArray();
    for (size_t i = 0; i < n; ++i) cJSON_AddItemToArray(a, json_number(v[i]));
    return a;
}

/* The JSON result: the contract's keys, then extras. */
static int write_json(const char *path, const char *fit_name, const char *data_path,
                      const mft_fit_result *r, const double *residuals, const char *residual_unit,
                      cJSON *fixed) {
    cJSON *root = cJSON_CreateObject();
    cJSON *params = cJSON_AddObjectToObject(root, "parameters");
    for (size_t i = 0; i < r->count; ++i) {
        cJSON *p = cJSON_AddObjectToObject(params, mft_fit_parameter_name(r->parameter[i]));
        add_number(p, "value", r->value[i]);
        add_number(p, "std_error", r->std_error[i]);
    }
    add_number(root, "residual_norm", r->residual_norm);
    add_number(root, "points", (double)r->points);
    cJSON_AddBoolToObject(root, "converged", r->converged);
    cJSON_AddStringToObject(root, "fit", fit_name);
    cJSON_AddStringToObject(root, "data", data_path);
    cJSON_AddStringToObject(root, "mft_version", mft_version());
    add_number(root, "degrees_of_freedom", (double)r->dof);
    add_number(root, "rms_residual", r->rms_residual);
    cJSON_AddStringToObject(root, "residual_unit", residual_unit);
    add_number(root, "iterations", (double)r->iterations);
    add_number(root, "evaluations", (double)r->evaluations);
    cJSON_AddBoolToObject(root, "exact", r->exact);
    cJSON *corr = cJSON_AddObjectToObject(root, "correlation");
    cJSON *names = cJSON_AddArrayToObject(corr, "parameters");
    cJSON *matrix = cJSON_AddArrayToObject(corr, "matrix");
    for (size_t i = 0; i < r->count; ++i) {
        cJSON_AddItemToArray(names, cJSON_CreateString(mft_fit_parameter_name(r->parameter[i])));
        cJSON_AddItemToArray(matrix, number_array(r->correlation[i], r->count));
    }
    cJSON_AddItemToObject(root, "residuals", number_array(residuals, r->points));
    cJSON_AddItemToObject(root, "fixed", fixed);
    char *text = cJSON_Print(root);
    cJSON_Delete(root);
    if (text == NULL) {
        cli_error("%s: out of memory", path);
        return -1;
    }
    text_buf t = {0};
    tb_printf(&t, "%s\n", text);
    free(text);
    const int rc = t.failed ? -1 : write_file_atomic(path, t.data, t.len);
    if (t.failed) cli_error("%s: out of memory", path);
    free(t.data);
    return rc;
}

/* A relative [surface] file is stored resolved against the base scenario's folder, i.e.
 * relative to the working directory: made absolute, the new scenario finds it from anywhere. */
static int absolute_surface_file(mft_scenario *sc) {
    if (sc->surface.file[0] == '\0' || sc->surface.file[0] == '/') return 0;
    char *abs = realpath(sc->surface.file, NULL);
    char joined[MFT_SCENARIO_PATH_MAX];
    if (abs == NULL) {
        char cwd[MFT_SCENARIO_PATH_MAX];
        if (getcwd(cwd, sizeof cwd) == NULL ||
            snprintf(joined, sizeof joined, "%s/%s", cwd, sc->surface.file) >= (int)sizeof joined)
            return -1;
    } else {
        const int n = snprintf(joined, sizeof joined, "%s", abs);
        free(abs);
        if (n >= (int)sizeof joined) return -1;
    }
    memcpy(sc->surface.file, joined, strlen(joined) + 1);
    return 0;
}

static int write_scenario(mft_scenario *sc, const mft_fit_result *r, const char *path,
                          int quiet) {
    mft_fit_result_apply(r, &sc->material);
    if (absolute_surface_file(sc) != 0) {
        cli_error("%s: cannot make the surface file '%s' absolute", path, sc->surface.file);
        return -1;
    }
    mft_error err = {0};
    if (mft_scenario_write_ini(sc, path, &err) != MFT_OK) {
        cli_error("%s", err.message);
        return -1;
    }
    if (!quiet) fprintf(stderr, "mft: scenario with the fitted values in %s\n", path);
    return 0;
}

/* A figure: FILE.dat (data, then the fitted curve, as two gnuplot index blocks), FILE.gp and
 * gnuplot's FILE.png and FILE.pdf. 0 on success, -1 after printing why. */
static int draw_figure(const char *png, const char *dat_text, size_t dat_len, const char *body,
                       int quiet) {
    char folder[4096], name[1024], dat[4200];
    const char *slash = strrchr(png, '/');
    if (slash == NULL) {
        snprintf(folder, sizeof folder, ".");
        snprintf(name, sizeof name, "%.*s", (int)(strlen(png) - 4), png);
    } else {
        snprintf(folder, sizeof folder, "%.*s", slash == png ? 1 : (int)(slash - png), png);
        snprintf(name, sizeof name, "%.*s", (int)(strlen(slash + 1) - 4), slash + 1);
    }
    snprintf(dat, sizeof dat, "%.*s.dat", (int)(strlen(png) - 4), png);
    if (write_file_atomic(dat, dat_text, dat_len) != 0) return -1;
    mft_plot_scripts scripts = {0};
    mft_error err = {0};
    if (mft_plot_script(folder, name, body, &scripts, &err) != MFT_OK) {
        cli_error("%s", err.message);
        return -1;
    }
    char why[2048];
    const int rc = cli_gnuplot_run(scripts.path[0], why, sizeof why);
    if (rc != 0) {
        cli_error("fit: the figure %s was not drawn: %s (%s and %s are written)", png, why, dat,
                  scripts.path[0]);
        return -1;
    }
    if (!quiet) fprintf(stderr, "mft: figure %s (and .pdf, .dat, .gp)\n", png);
    return 0;
}

static double min_of(const double *x, size_t n) {
    double m = INFINITY;
    for (size_t i = 0; i < n; ++i) m = fmin(m, x[i]);
    return m;
}
static double max_of(const double *x, size_t n) {
    double m = -INFINITY;
    for (size_t i = 0; i < n; ++i) m = fmax(m, x[i]);
    return m;
}

/* ---- the three fits --------------------------------------------------------------------- */

/* What the three share once the data and fit are there. */
typedef struct {
    const fit_args *args;
    const char *fit_name;
    mft_fit_data *data;
    mft_fit_result result;
    double *residuals;
    mft_scenario *base; /* for --write-scenario (NULL when not requested) */
} fit_run;

static int load_base(const fit_args *a, mft_scenario **out) {
    *out = NULL;
    if (a->scenario == NULL) return EXIT_OK;
    mft_scenario *sc = malloc(sizeof *sc);
    if (sc == NULL) {
        cli_error("out of memory");
        return EXIT_FAILURE_RUN;
    }
    mft_error err = {0};
    if (mft_scenario_load(a->scenario, a->overrides, a->override_count, sc, &err) != MFT_OK) {
        cli_error("%s", err.message);
        free(sc);
        return EXIT_FAILURE_RUN;
    }
    *out = sc;
    return EXIT_OK;
}

static int read_data(const fit_args *a, const char *x, const char *y, unsigned flags,
                     size_t parameters, fit_run *run) {
    mft_error err = {0};
    run->data = mft_fit_data_read_csv(a->data, x, y, flags, parameters + 1, &err);
    if (run->data == NULL) {
        cli_error("%s", err.message);
        return EXIT_FAILURE_RUN;
    }
    run->residuals = calloc(mft_fit_data_count(run->data), sizeof *run->residuals);
    if (run->residuals == NULL) {
        cli_error("out of memory");
        return EXIT_FAILURE_RUN;
    }
    return EXIT_OK;
}

/* JSON, scenario and figure, in this order (a figure that cannot be drawn fails last). */
static int write_outputs(fit_run *run, const char *residual_unit, cJSON *fixed,
                         const text_buf *dat, const char *body) {
    const fit_args *a = run->args;
    int rc = EXIT_OK;
    if (a->json != NULL) {
        if (write_json(a->json, run->fit_name, a->data, &run->result, run->residuals,
                       residual_unit, fixed) != 0)
            return EXIT_FAILURE_RUN;
        if (!a->quiet) fprintf(stderr, "mft: result in %s\n", a->json);
    } else {
        cJSON_Delete(fixed);
    }
    if (a->write_scenario != NULL &&
        write_scenario(run->base, &run->result, a->write_scenario, a->quiet) != 0)
        return EXIT_FAILURE_RUN;
    if (a->plot != NULL) {
        if (dat->failed) {
            cli_error("out of memory");
            return EXIT_FAILURE_RUN;
        }
        if (draw_figure(a->plot, dat->data, dat->len, body, a->quiet) != 0) rc = EXIT_FAILURE_RUN;
    }
    return rc;
}

static void fit_run_free(fit_run *run) {
    mft_fit_data_free(run->data);
    free(run->residuals);
    free(run->base);
}

static int quantity_option(const char *cmd, const char *option, const char *text,
                           const char *unit, double *out) {
    mft_error err = {0};
    if (mft_quantity_parse(text, unit, out, &err) != MFT_OK) {
        cli_error("fit %s: %s %s", cmd, option, err.message);
        return EXIT_USAGE;
    }
    if (!(*out > 0.0)) {
        cli_error("fit %s: %s %s must be > 0", cmd, option, text);
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

static int fit_jkr(const fit_args *a) {
    double R = 0.0;
    int rc = quantity_option("jkr", "--radius", a->radius, "m", &R);
    if (rc != EXIT_OK) return rc;
    fit_run run = {a, "jkr", NULL, {0}, NULL, NULL};
    if ((rc = load_base(a, &run.base)) != EXIT_OK ||
        (rc = read_data(a, "force_N", "contact_radius_m", MFT_FIT_Y_POSITIVE, 2, &run)) !=
            EXIT_OK) {
        fit_run_free(&run);
        return rc;
    }
    const size_t n = mft_fit_data_count(run.data);
    const double *F = mft_fit_data_x(run.data), *am = mft_fit_data_y(run.data);
    mft_error err = {0};
    if (mft_fit_jkr(F, am, n, R, &run.result, run.residuals, &err) != MFT_OK) {
        cli_error("%s: %s", a->data, err.message);
        fit_run_free(&run);
        return EXIT_FAILURE_RUN;
    }
    const double E = run.result.value[0], dg = run.result.value[1];
    char what[4300], extra[128], res[64];
    snprintf(what, sizeof what, "fit jkr: %s, sphere radius %g mm", a->data, R * 1e3);
    extra[0] = '\0';
    snprintf(res, sizeof res, "%.3g µm", run.result.rms_residual * 1e6);
    print_summary(what, &run.result, extra, res);

    text_buf dat = {0};
    tb_printf(&dat, "# mft fit jkr: index 0 the data (%s), index 1 the fitted JKR curve\n"
                    "# E* = %.17g Pa, work_of_adhesion = %.17g J/m^2, radius = %.17g m\n"
                    "# force_N,contact_radius_m\n",
              a->data, E, dg, R);
    for (size_t i = 0; i < n; ++i) tb_printf(&dat, "%.17g,%.17g\n", F[i], am[i]);
    tb_printf(&dat, "\n\n# force_N,contact_radius_m (fit)\n");
    const double F0 = 1.5 * 3.14159265358979323846 * R * dg;
    const double lo = fmax(-F0, min_of(F, n) - 0.05 * (max_of(F, n) - min_of(F, n)));
    const double hi = max_of(F, n) + 0.05 * (max_of(F, n) - min_of(F, n));
    for (int k = 0; k <= CURVE_SAMPLES; ++k) {
        const double f = lo + (hi - lo) * k / CURVE_SAMPLES;
        const double r = mft_fit_jkr_contact_radius_m(R, E, dg, f);
        if (isfinite(r)) tb_printf(&dat, "%.17g,%.17g\n", f, r);
    }
    const char *slash = strrchr(a->plot ? a->plot : "", '/');
    const char *png = a->plot ? (slash ? slash + 1 : a->plot) : "";
    char body[2048];
    snprintf(body, sizeof body,
             "set xlabel \"Force F (mN)\"\n"
             "set ylabel \"Contact radius a (mm)\"\n"
             "set key top left\n"
             "set title \"JKR fit: E* = %.4g MPa, Δγ_0 = %.4g mJ/m^2\"\n"
             "plot '%.*s.dat' index 0 using ($1*1e3):($2*1e3) with points pt 7 ps 1.2 "
             "lc rgb \"#0072B2\" title \"data\", \\\n"
             "     '' index 1 using ($1*1e3):($2*1e3) with lines lw 2 lc rgb \"#D55E00\" "
             "title \"fit\"",
             E * 1e-6, dg * 1e3, (int)(strlen(png) >= 4 ? strlen(png) - 4 : 0), png);
    cJSON *fixed = cJSON_CreateObject();
    add_number(fixed, "radius_m", R);
    rc = write_outputs(&run, "m", fixed, &dat, body);
    free(dat.data);
    fit_run_free(&run);
    return rc;
}

static int fit_gs(const fit_args *a) {
    double dg_given = 0.0;
    int rc = EXIT_OK;
    if (a->work_of_adhesion != NULL &&
        (rc = quantity_option("gent-schultz", "--work-of-adhesion", a->work_of_adhesion,
                              "J/m^2", &dg_given)) != EXIT_OK)
        return rc;
    fit_run run = {a, "gent-schultz", NULL, {0}, NULL, NULL};
    if ((rc = load_base(a, &run.base)) != EXIT_OK ||
        (rc = read_data(a, "velocity_m_s", "energy_release_rate_J_m2",
                        MFT_FIT_X_POSITIVE | MFT_FIT_Y_POSITIVE, dg_given > 0.0 ? 2 : 3,
                        &run)) != EXIT_OK) {
        fit_run_free(&run);
        return rc;
    }
    const size_t n = mft_fit_data_count(run.data);
    const double *v = mft_fit_data_x(run.data), *G = mft_fit_data_y(run.data);
    mft_error err = {0};
    if (mft_fit_gent_schultz(v, G, n, dg_given, &run.result, run.residuals, &err) != MFT_OK) {
        cli_error("%s: %s", a->data, err.message);
        fit_run_free(&run);
        return EXIT_FAILURE_RUN;
    }
    double c = 0.0, nn = 0.0, dg = dg_given;
    mft_fit_result_get(&run.result, MFT_FIT_GENT_SCHULTZ_C, &c, NULL);
    mft_fit_result_get(&run.result, MFT_FIT_GENT_SCHULTZ_N, &nn, NULL);
    if (dg_given == 0.0) mft_fit_result_get(&run.result, MFT_FIT_WORK_OF_ADHESION, &dg, NULL);
    char what[4300], extra[128], res[64];
    snprintf(what, sizeof what, "fit gent-schultz: %s", a->data);
    if (dg_given > 0.0)
        snprintf(extra, sizeof extra, " (Δγ0 = %g mJ/m², given)", dg_given * 1e3);
    else
        extra[0] = '\0';
    snprintf(res, sizeof res, "%.3g %% in G", run.result.rms_residual * 100.0);
    print_summary(what, &run.result, extra, res);

    text_buf dat = {0};
    tb_printf(&dat, "# mft fit gent-schultz: index 0 the data (%s), index 1 the fitted law\n"
                    "# G = work_of_adhesion (1 + c v^n): work_of_adhesion = %.17g J/m^2, c = "
                    "%.17g, n = %.17g\n"
                    "# velocity_m_s,energy_release_rate_J_m2\n",
              a->data, dg, c, nn);
    for (size_t i = 0; i < n; ++i) tb_printf(&dat, "%.17g,%.17g\n", v[i], G[i]);
    tb_printf(&dat, "\n\n# velocity_m_s,energy_release_rate_J_m2 (fit)\n");
    const double lo = log(min_of(v, n) / 2.0), hi = log(max_of(v, n) * 2.0);
    for (int k = 0; k <= CURVE_SAMPLES; ++k) {
        const double vv = exp(lo + (hi - lo) * k / CURVE_SAMPLES);
        tb_printf(&dat, "%.17g,%.17g\n", vv, mft_fit_gent_schultz_G_J_m2(dg, c, nn, vv));
    }
    const char *slash = strrchr(a->plot ? a->plot : "", '/');
    const char *png = a->plot ? (slash ? slash + 1 : a->plot) : "";
    char body[2048];
    snprintf(body, sizeof body,
             "set logscale xy\n"
             "set format x \"10^{%%L}\"\n"
             "set xlabel \"Contact-line velocity v (m/s)\"\n"
             "set ylabel \"Energy release rate G (J/m^2)\"\n"
             "set key top left\n"
             "set title \"G = Δγ_0 (1 + c v^n): c = %.4g, n = %.3g, Δγ_0 = %.4g mJ/m^2\"\n"
             "plot '%.*s.dat' index 0 using 1:2 with points pt 7 ps 1.2 lc rgb \"#0072B2\" "
             "title \"data\", \\\n"
             "     '' index 1 using 1:2 with lines lw 2 lc rgb \"#D55E00\" title \"fit\"",
             c, nn, dg * 1e3, (int)(strlen(png) >= 4 ? strlen(png) - 4 : 0), png);
    cJSON *fixed = cJSON_CreateObject();
    if (dg_given > 0.0) add_number(fixed, "work_of_adhesion_J_m2", dg_given);
    rc = write_outputs(&run, "ln(J/m^2)", fixed, &dat, body);
    free(dat.data);
    fit_run_free(&run);
    return rc;
}

static int fit_rate(const fit_args *a) {
    fit_run run = {a, "rate", NULL, {0}, NULL, NULL};
    int rc = load_base(a, &run.base);
    if (rc != EXIT_OK ||
        (rc = read_data(a, "velocity_m_s", "pull_off_N", MFT_FIT_X_POSITIVE | MFT_FIT_Y_POSITIVE,
                        2, &run)) != EXIT_OK) {
        fit_run_free(&run);
        return rc;
    }
    const mft_scenario *sc = run.base;
    const mft_fit_rate_setup setup = {sc->material, sc->indenter_radius_m,
                                      sc->protocol.max_load_N[0], sc->protocol.velocity_factor,
                                      0.0};
    if (sc->protocol.max_load_count > 1 && !a->quiet)
        fprintf(stderr, "mft: fit rate: %s has %zu max_load values; using the first, %g mN\n",
                a->scenario, sc->protocol.max_load_count, setup.max_load_N * 1e3);
    const size_t n = mft_fit_data_count(run.data);
    const double *V = mft_fit_data_x(run.data), *P = mft_fit_data_y(run.data);
    mft_error err = {0};
    const mft_status st = mft_fit_rate(V, P, n, &setup, &run.result, run.residuals, &err);
    if (st != MFT_OK) {
        cli_error("%s: %s", a->data, err.message);
        if (strstr(err.message, "starting point") != NULL)
            cli_error("fit rate: start from other values with --set material.gent_schultz_c=C "
                      "--set material.gent_schultz_n=N");
        fit_run_free(&run);
        return EXIT_FAILURE_RUN;
    }
    const double c = run.result.value[0], nn = run.result.value[1];
    char what[4300], extra[256], res[64];
    snprintf(what, sizeof what,
             "fit rate: %s with %s (E* = %g MPa, Δγ0 = %g mJ/m², R_L = %g mm, F_max = %g mN, "
             "velocity factor %g)",
             a->data, a->scenario, setup.material.reduced_modulus_Pa * 1e-6,
             setup.material.work_of_adhesion_J_m2 * 1e3, setup.lens_radius_m * 1e3,
             setup.max_load_N * 1e3, setup.velocity_factor);
    extra[0] = '\0';
    snprintf(res, sizeof res, "%.3g %% in pull-off", run.result.rms_residual * 100.0);
    print_summary(what, &run.result, extra, res);

    text_buf dat = {0};
    if (a->plot != NULL) {
        tb_printf(&dat,
                  "# mft fit rate: index 0 the data (%s), index 1 the fitted model (%s)\n"
                  "# c = %.17g, n = %.17g\n# velocity_m_s,pull_off_N\n",
                  a->data, a->scenario, c, nn);
        for (size_t i = 0; i < n; ++i) tb_printf(&dat, "%.17g,%.17g\n", V[i], P[i]);
        tb_printf(&dat, "\n\n# velocity_m_s,pull_off_N (fit)\n");
        double vs[RATE_CURVE_SAMPLES + 1], ps[RATE_CURVE_SAMPLES + 1];
        /* a little beyond the data, or just over them if the model leaves its domain there */
        for (int attempt = 0; attempt < 2; ++attempt) {
            const double widen = attempt == 0 ? 1.5 : 1.0;
            const double lo = log(min_of(V, n) / widen), hi = log(max_of(V, n) * widen);
            for (int k = 0; k <= RATE_CURVE_SAMPLES; ++k)
                vs[k] = exp(lo + (hi - lo) * k / RATE_CURVE_SAMPLES);
            if (mft_fit_rate_pull_off_N(&setup, c, nn, vs, RATE_CURVE_SAMPLES + 1, ps, &err) ==
                MFT_OK) {
                for (int k = 0; k <= RATE_CURVE_SAMPLES; ++k)
                    tb_printf(&dat, "%.17g,%.17g\n", vs[k], ps[k]);
                break;
            }
        }
    }
    const char *slash = strrchr(a->plot ? a->plot : "", '/');
    const char *png = a->plot ? (slash ? slash + 1 : a->plot) : "";
    char body[2048];
    snprintf(body, sizeof body,
             "set logscale x\n"
             "set xlabel \"Imposed velocity V (µm/s)\"\n"
             "set ylabel \"Pull-off force (mN)\"\n"
             "set key top left\n"
             "set title \"Muller model: c = %.4g, n = %.3g\"\n"
             "plot '%.*s.dat' index 0 using ($1*1e6):($2*1e3) with points pt 7 ps 1.2 "
             "lc rgb \"#0072B2\" title \"data\", \\\n"
             "     '' index 1 using ($1*1e6):($2*1e3) with lines lw 2 lc rgb \"#D55E00\" "
             "title \"fit\"",
             c, nn, (int)(strlen(png) >= 4 ? strlen(png) - 4 : 0), png);
    cJSON *fixed = cJSON_CreateObject();
    cJSON_AddStringToObject(fixed, "scenario", a->scenario);
    add_number(fixed, "reduced_modulus_Pa", setup.material.reduced_modulus_Pa);
    add_number(fixed, "work_of_adhesion_J_m2", setup.material.work_of_adhesion_J_m2);
    add_number(fixed, "lens_radius_m", setup.lens_radius_m);
    add_number(fixed, "max_load_N", setup.max_load_N);
    add_number(fixed, "velocity_factor", setup.velocity_factor);
    add_number(fixed, "start_gent_schultz_c", setup.material.gent_schultz_c);
    add_number(fixed, "start_gent_schultz_n", setup.material.gent_schultz_n);
    rc = write_outputs(&run, "relative", fixed, &dat, body);
    free(dat.data);
    fit_run_free(&run);
    return rc;
}

int cmd_fit(int argc, char **argv) {
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    const char *sub = argv[1];
    if (strcmp(sub, "-h") == 0 || strcmp(sub, "--help") == 0) {
        usage(stdout);
        return EXIT_OK;
    }
    fit_args a = {0};
    if (strcmp(sub, "jkr") == 0)
        a.kind = FIT_JKR;
    else if (strcmp(sub, "gent-schultz") == 0)
        a.kind = FIT_GS;
    else if (strcmp(sub, "rate") == 0)
        a.kind = FIT_RATE;
    else {
        cli_error("fit: unknown fit '%s' (jkr, gent-schultz or rate; try 'mft fit --help')",
                  sub);
        return EXIT_USAGE;
    }
    const int parsed = parse_args(argc - 1, argv + 1, &a);
    if (parsed != EXIT_OK) return parsed == CLI_HELP ? EXIT_OK : parsed;
    switch (a.kind) {
    case FIT_JKR: return fit_jkr(&a);
    case FIT_GS: return fit_gs(&a);
    case FIT_RATE: return fit_rate(&a);
    }
    return EXIT_USAGE;
}
