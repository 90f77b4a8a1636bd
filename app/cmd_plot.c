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

int cli_render_all(const mft_plot_scripts *sets, size_t n_sets, int quiet) {
    size_t count = 0;
    for (size_t s = 0; s < n_sets; ++s) count += sets[s].count;
    const char **paths = malloc((count ? count : 1) * sizeof *paths);
    if (paths == NULL) {
        cli_error("plot: out of memory");
        return EXIT_FAILURE_RUN;
    }
    count = 0;
    for (size_t s = 0; s < n_sets; ++s)
        for (size_t k = 0; k < sets[s].count; ++k) paths[count++] = sets[s].path[k];
    const long cores = sysconf(_SC_NPROCESSORS_ONLN);
    char why[2048];
    size_t failed = 0;
    const int rc = cli_gnuplot_run_all(paths, count, cores > 0 ? (size_t)cores : 1, &failed,
                                       why, sizeof why);
    if (rc != 0) {
        if (rc < 0)
            cli_error("plot: %s", why);
        else
            cli_error("plot: %s: %s", failed < count ? paths[failed] : "gnuplot", why);
        free(paths);
        return EXIT_FAILURE_RUN;
    }
    for (size_t k = 0; !quiet && k < count; ++k) {
        const size_t len = strlen(paths[k]);
        fprintf(stderr, "mft: %.*s.png and .pdf\n", (int)(len - 3), paths[k]);
    }
    free(paths);
    return EXIT_OK;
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
