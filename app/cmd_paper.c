/* app/cmd_paper.c: `mft paper [-o DIR]` — every numerical figure of the source paper: the
 * runs of examples/paper/, their figures, the cross-run figures and DIR/report.md. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli.h"
#include "mft/mft.h"

#ifndef MFT_DATA_DIR
#define MFT_DATA_DIR "/usr/local/share/mft"
#endif

static void usage(FILE *out) {
    fprintf(out,
            "Usage: mft paper [-o DIR] [--scenarios FOLDER] [--force] [--quiet]\n"
            "\n"
            "Reproduces the numerical figures of Violano, Chateauminois & Afferrante (2020),\n"
            "Part II: runs every scenario of examples/paper/ into DIR/<name>/ (smooth, sigma5,\n"
            "sigma5_max_load, sigma0, sigma10), draws each run's figures into DIR/<name>/figures/,\n"
            "the figures that compare runs into DIR/figures/, and writes DIR/report.md: the\n"
            "scalar results (mean +- std over realizations) per figure.\n"
            "\n"
            "Options:\n"
            "  -o, --output DIR       output folder (default: results)\n"
            "  --scenarios FOLDER     where the paper's scenarios are (default: examples/paper,\n"
            "                         else " MFT_DATA_DIR "/examples/paper)\n"
            "  --force                replace the results of an earlier run in DIR/<name>\n"
            "  -q, --quiet            no progress on standard error\n"
            "  -h, --help             show this help\n");
}

static int is_dir(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

typedef struct {
    int quiet;
    const char *name;
    size_t run, runs;
} paper_progress;

static int report(size_t done, size_t total, void *user) {
    const paper_progress *p = user;
    if (cli_interrupted()) return 1;
    if (!p->quiet && done == total)
        fprintf(stderr, "mft: paper %zu/%zu: %s, %zu cycles done\n", p->run + 1, p->runs, p->name,
                total);
    return 0;
}

int cmd_paper(int argc, char **argv) {
    const char *out_dir = "results", *scenarios = NULL;
    int quiet = 0, force = 0;
    cli_catch_interrupts();
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage(stdout);
            return EXIT_OK;
        } else if ((strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) && i + 1 < argc) {
            out_dir = argv[++i];
        } else if (strcmp(a, "--scenarios") == 0 && i + 1 < argc) {
            scenarios = argv[++i];
        } else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
            quiet = 1;
        } else if (strcmp(a, "--force") == 0) {
            force = 1;
        } else {
            cli_error("paper: unexpected argument '%s' (try 'mft paper --help')", a);
            return EXIT_USAGE;
        }
    }
    if (scenarios == NULL)
        scenarios = is_dir("examples/paper") ? "examples/paper" : MFT_DATA_DIR "/examples/paper";
    if (!is_dir(scenarios)) {
        cli_error("paper: no scenario folder %s (give it with --scenarios)", scenarios);
        return EXIT_USAGE;
    }
    size_t n_runs;
    const mft_paper_run *runs = mft_paper_runs(&n_runs);
    mft_scenario *sc = malloc(sizeof *sc);
    if (sc == NULL) {
        cli_error("out of memory");
        return EXIT_FAILURE_RUN;
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    mft_error err = {0};
    int rc = EXIT_OK;
    /* one gnuplot per core for all the figures, each run's drawn while the next computes */
    mft_plot_scripts *scripts = calloc(n_runs + 1, sizeof *scripts);
    if (scripts == NULL) {
        free(sc);
        cli_error("out of memory");
        return EXIT_FAILURE_RUN;
    }
    cli_figures *figures = cli_figures_begin(0);
    /* the runs that the cross-run figures read come first: those figures are drawn while the
     * others compute */
    size_t n_compared = 0, i = 0;
    for (size_t r = 0; r < n_runs; ++r) n_compared += runs[r].compared != 0;
    for (int pass = 1; pass >= 0; --pass) {
        for (size_t r = 0; r < n_runs && rc == EXIT_OK; ++r) {
            if ((runs[r].compared != 0) != pass) continue;
            ++i;
            char path[4200], dir[4200];
            snprintf(path, sizeof path, "%s/%s.ini", scenarios, runs[r].name);
            snprintf(dir, sizeof dir, "%s/%s", out_dir, runs[r].name);
            paper_progress pp = {quiet, runs[r].name, i - 1, n_runs};
            const mft_run_options opts = {
                .force = force, .progress = report, .progress_user = &pp};
            const int last_compared = i == n_compared;
            if (mft_scenario_load(path, NULL, 0, sc, &err) != MFT_OK ||
                mft_run_scenario(sc, dir, &opts, &err) != MFT_OK ||
                mft_plot_run_folder(dir, &scripts[r], &err) != MFT_OK ||
                (last_compared && mft_paper_figures(out_dir, &scripts[n_runs], &err) != MFT_OK)) {
                cli_error("%s", err.message);
                rc = EXIT_FAILURE_RUN;
            }
            if (rc == EXIT_OK) cli_figures_add(figures, &scripts[r]);
            if (rc == EXIT_OK && last_compared) cli_figures_add(figures, &scripts[n_runs]);
        }
    }
    free(sc);
    if (rc == EXIT_OK && mft_paper_report(out_dir, &err) != MFT_OK) {
        cli_error("%s", err.message);
        rc = EXIT_FAILURE_RUN;
    }
    if (rc == EXIT_OK && !quiet) fprintf(stderr, "mft: paper: drawing the last figures\n");
    const int drawn = cli_figures_end(figures, 1); /* waits for the figures already handed over */
    if (rc == EXIT_OK) rc = drawn;
    free(scripts);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (rc == EXIT_OK && !quiet)
        fprintf(stderr, "mft: paper done in %.1f s: %s/report.md and the figures\n",
                (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec),
                out_dir);
    return rc;
}
