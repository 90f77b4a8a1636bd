/* app/cmd_plot.c: `mft plot DIR...` — the figures of run folders (gnuplot). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "gnuplot.h"
#include "mft/mft.h"

static void usage(FILE *out) {
    fprintf(out,
            "Usage: mft plot DIR... [--scripts-only]\n"
            "\n"
            "Draws the figures of each run folder written by `mft run` into DIR/figures, as PNG\n"
            "and PDF (gnuplot):\n"
            "  af_loops        real contact area (mm^2) against force (mN)\n"
            "  f_delta         force (mN) against the approach (um)\n"
            "  pull_off_vs_*   F_po/F_po,JKR against the rate or the load, +-1 std\n"
            "  hysteresis_vs_* H/EAH against the rate or the load, +-1 std\n"
            "Loading dashed, viscoelastic unloading solid (one colour per rate or load), elastic\n"
            "unloading dotted. Each figure's gnuplot script (NAME.gp) is kept beside it and\n"
            "reads the run's own CSV files, so it can be edited and rerun.\n"
            "\n"
            "Options:\n"
            "  --scripts-only   write the scripts and tables, do not run gnuplot\n"
            "  -h, --help       show this help\n");
}

struct cli_figures {
    cli_gnuplot_pool *pool; /* NULL when gnuplot could not be started */
    char why[2048];         /* the first failure, reported at the end */
    const char **paths;     /* the scripts handed over, for the list printed at the end */
    size_t count, cap;
};

cli_figures *cli_figures_begin(size_t expected) {
    cli_figures *f = calloc(1, sizeof *f);
    if (f == NULL) return NULL;
    const long cores = sysconf(_SC_NPROCESSORS_ONLN);
    size_t jobs = cores > 0 ? (size_t)cores : 1;
    if (expected > 0 && expected < jobs) jobs = expected;
    if (cli_gnuplot_pool_open(&f->pool, jobs, f->why, sizeof f->why) != 0) f->pool = NULL;
    return f;
}

void cli_figures_add(cli_figures *f, const mft_plot_scripts *set) {
    if (f == NULL || f->pool == NULL || f->why[0] != '\0') return;
    for (size_t k = 0; k < set->count; ++k) {
        if (f->count == f->cap) {
            const size_t cap = f->cap ? 2 * f->cap : 32;
            const char **grown = realloc(f->paths, cap * sizeof *grown);
            if (grown == NULL) {
                snprintf(f->why, sizeof f->why, "out of memory");
                return;
            }
            f->paths = grown;
            f->cap = cap;
        }
        f->paths[f->count++] = set->path[k];
        if (cli_gnuplot_pool_add(f->pool, set->path[k], f->why, sizeof f->why) != 0) return;
    }
}

int cli_figures_end(cli_figures *f, int quiet) {
    if (f == NULL) {
        cli_error("plot: out of memory");
        return EXIT_FAILURE_RUN;
    }
    int rc = EXIT_OK;
    char why[2048] = "";
    if (f->pool != NULL && cli_gnuplot_pool_close(f->pool, cli_interrupted, why, sizeof why) != 0 &&
        f->why[0] == '\0')
        snprintf(f->why, sizeof f->why, "%s", why);
    if (cli_interrupted()) {
        rc = EXIT_FAILURE_RUN;
        cli_error("plot: interrupted: the figures are not all drawn");
    } else if (f->why[0] != '\0') {
        cli_error("plot: %s", f->why);
        rc = EXIT_FAILURE_RUN;
    }
    for (size_t k = 0; rc == EXIT_OK && !quiet && k < f->count; ++k) {
        const size_t len = strlen(f->paths[k]);
        fprintf(stderr, "mft: %.*s.png and .pdf\n", (int)(len - 3), f->paths[k]);
    }
    free(f->paths);
    free(f);
    return rc;
}

int cli_render_all(const mft_plot_scripts *sets, size_t n_sets, int quiet) {
    size_t count = 0;
    for (size_t s = 0; s < n_sets; ++s) count += sets[s].count;
    cli_figures *f = cli_figures_begin(count ? count : 1);
    for (size_t s = 0; s < n_sets; ++s) cli_figures_add(f, &sets[s]);
    return cli_figures_end(f, quiet);
}

int cmd_plot(int argc, char **argv) {
    int scripts_only = 0, folders = 0;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return EXIT_OK;
        }
        if (strcmp(argv[i], "--scripts-only") == 0) {
            scripts_only = 1;
        } else if (argv[i][0] == '-') {
            cli_error("plot: unknown option '%s' (try 'mft plot --help')", argv[i]);
            return EXIT_USAGE;
        } else {
            ++folders;
        }
    }
    if (folders == 0) {
        cli_error("plot: no run folder (try 'mft plot --help')");
        return EXIT_USAGE;
    }
    for (int i = 1; i < argc; ++i) {
        if (argv[i][0] == '-') continue;
        mft_plot_scripts scripts = {0};
        mft_error err = {0};
        if (mft_plot_run_folder(argv[i], &scripts, &err) != MFT_OK) {
            cli_error("%s", err.message);
            return EXIT_FAILURE_RUN;
        }
        if (scripts_only) continue;
        const int rc = cli_render_all(&scripts, 1, 0);
        if (rc != EXIT_OK) return rc;
    }
    return EXIT_OK;
}
