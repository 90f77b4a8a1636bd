/* app/cmd_run.c: `mft run SCENARIO [-o DIR] [--set SECTION.KEY=VALUE]... [--quiet]`. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "mft/mft.h"

static void usage(FILE *out) {
    fprintf(out,
            "Usage: mft run SCENARIO [-o DIR] [--set SECTION.KEY=VALUE]... [--force] [--quiet]\n"
            "\n"
            "Runs one loading-unloading cycle for every combination of the scenario's list keys\n"
            "(max_load, velocity or beta, unloading) and every realization, and writes:\n"
            "  DIR/summary.json    inputs in SI, reference values, one object per cycle,\n"
            "                      mean and std over realizations\n"
            "  DIR/curves/*.csv    phase,delta_m,force_N,area_m2,contact_line_m,contacts\n"
            "                      (and mean_*.csv over realizations when there are several)\n"
            "  DIR/surfaces/r<k>.csv  the asperities of realization k (x_m,y_m,height_m,radius_m)\n"
            "The folder is written as a whole: into DIR.partial-XXXXXX, moved to DIR at the end,\n"
            "so an interrupted (Ctrl-C, SIGTERM) or failed run leaves DIR as it was.\n"
            "\n"
            "Options:\n"
            "  -o, --output DIR    output folder (default: results/<scenario name>)\n"
            "  --set S.K=VALUE     override a scenario key, e.g. --set protocol.max_load=\"30 mN\"\n"
            "                      (repeatable; applied after the file, in order)\n"
            "  --force             replace the results of an earlier run in DIR (refused\n"
            "                      otherwise)\n"
            "  --tolerance TOL     relative tolerance of the Muller integrations (default\n"
            "                      1e-11; 1e-13 is the benchmarks' reference mode)\n"
            "  -q, --quiet         no progress on standard error\n"
            "  -h, --help          show this help\n"
            "\n"
            "Values may carry units (\"25 mN\", \"0.83 MPa\", \"105 um\", \"2 um/s\"); a bare\n"
            "number is SI. See docs/cli.md for every key.\n");
}

typedef struct {
    int quiet;
    struct timespec start, last;
} progress_state;

static double seconds_between(struct timespec a, struct timespec b) {
    return (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
}

static int report_progress(size_t done, size_t total, void *user) {
    progress_state *ps = user;
    if (cli_interrupted()) return 1; /* stop: nothing of the output folder is changed */
    if (ps->quiet) return 0;
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (done < total && seconds_between(ps->last, now) < 0.5) return 0;
    ps->last = now;
    const double elapsed = seconds_between(ps->start, now);
    const double left = done ? elapsed * (double)(total - done) / (double)done : 0.0;
    fprintf(stderr, "mft: %zu/%zu cycles, %.1f s elapsed, ~%.1f s left\n", done, total, elapsed,
            left);
    return 0;
}

/* results/<basename of the scenario without its extension> */
static void default_output(const char *scenario, char *out, size_t size) {
    const char *base = strrchr(scenario, '/');
    base = base ? base + 1 : scenario;
    size_t len = strlen(base);
    const char *dot = strrchr(base, '.');
    if (dot && dot != base) len = (size_t)(dot - base);
    snprintf(out, size, "results/%.*s", (int)len, base);
}

int cmd_run(int argc, char **argv) {
    cli_scenario_args args = {.allow_force = 1};
    cli_catch_interrupts();
    const int parsed = cli_parse_scenario_args(argc, argv, "run", &args, usage);
    if (parsed != EXIT_OK) return parsed == CLI_HELP ? EXIT_OK : parsed;
    char default_dir[4096];
    const char *out_dir = args.output;
    if (out_dir == NULL) {
        default_output(args.scenario, default_dir, sizeof default_dir);
        out_dir = default_dir;
    }
    mft_scenario *sc = malloc(sizeof *sc);
    if (sc == NULL) {
        cli_error("out of memory");
        return EXIT_FAILURE_RUN;
    }
    mft_error err = {0};
    if (mft_scenario_load(args.scenario, args.overrides, args.override_count, sc, &err) !=
        MFT_OK) {
        cli_error("%s", err.message);
        free(sc);
        return EXIT_FAILURE_RUN;
    }
    progress_state ps = {args.quiet, {0, 0}, {0, 0}};
    clock_gettime(CLOCK_MONOTONIC, &ps.start);
    ps.last = ps.start;
    const mft_run_options opts = {.muller_tolerance = args.tolerance,
                                  .force = args.force,
                                  .progress = report_progress,
                                  .progress_user = &ps};
    const mft_status st = mft_run_scenario(sc, out_dir, &opts, &err);
    free(sc);
    if (st != MFT_OK) {
        cli_error("%s", err.message);
        return EXIT_FAILURE_RUN;
    }
    if (!args.quiet) fprintf(stderr, "mft: results in %s/summary.json\n", out_dir);
    return EXIT_OK;
}
