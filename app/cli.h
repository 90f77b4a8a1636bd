/* app/cli.h: the mft command's subcommands and shared helpers. */
#ifndef MFT_APP_CLI_H
#define MFT_APP_CLI_H

#include <stddef.h>
#include <stdio.h>

#include <time.h>

#include "mft/plot.h"
#include "mft/scenario.h"

/* Exit codes of every subcommand; CLI_HELP: --help was shown, exit 0. */
enum { EXIT_OK = 0, EXIT_FAILURE_RUN = 1, EXIT_USAGE = 2, CLI_HELP = -1 };

int cmd_run(int argc, char **argv);
int cmd_surface(int argc, char **argv);
int cmd_plot(int argc, char **argv);
int cmd_paper(int argc, char **argv);
int cmd_fit(int argc, char **argv);

/* Figures drawn while the rest is computed: begin starts one gnuplot per core (at most
 * `expected`, the number of figures to come, when known: else 0), add hands it
 * the written scripts of a set (the set must live until end), end waits for every figure,
 * prints one line per figure on stderr unless quiet and returns EXIT_OK, or EXIT_FAILURE_RUN
 * after printing why (gnuplot missing or failing, naming the script). begin may return NULL
 * (out of memory): add ignores it and end reports it. */
typedef struct cli_figures cli_figures;
cli_figures *cli_figures_begin(size_t expected);
void cli_figures_add(cli_figures *f, const mft_plot_scripts *set);
int cli_figures_end(cli_figures *f, int quiet);

/* begin, add every set, end. */
int cli_render_all(const mft_plot_scripts *sets, size_t n_sets, int quiet);

/* Prints "mft: <message>" to standard error. */
void cli_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#define CLI_MAX_OVERRIDES 256

/* The options of a command that reads a scenario: SCENARIO [-o PATH] [--set S.K=V]... [-q]
 * (and --realization K where allowed). */
typedef struct {
    const char *scenario, *output;
    const char *overrides[CLI_MAX_OVERRIDES];
    size_t override_count;
    int quiet;
    int allow_realization; /* set by the caller before parsing */
    unsigned realization;
    int allow_force; /* set by the caller before parsing: --force, --resume, --tolerance */
    int force;
    int resume;
    double tolerance; /* Muller integration tolerance, 0 = the library's default */
    size_t block_asperities; /* --block-asperities (0: the library's default) */
    size_t path_memory_bytes; /* --path-memory (given in MiB), when path_memory_given */
    int path_memory_given;
    int paths;               /* --paths: an mft_paths_mode */
    int split;               /* --split: every cycle shared by all MPI ranks */
} cli_scenario_args;

/* Parses argv[1..argc) (argv[0] is the command's name); returns EXIT_OK, CLI_HELP after
 * printing usage, or EXIT_USAGE after printing the error. */
int cli_parse_scenario_args(int argc, char **argv, const char *command, cli_scenario_args *out,
                            void (*usage)(FILE *));

/* SIGINT and SIGTERM set a flag that the progress callbacks turn into a clean stop (the
 * output folder left unchanged); a second signal ends the process. */
void cli_catch_interrupts(void);
int cli_interrupted(void);

/* Progress of `mft run` on standard error (an mft_progress_fn and its state): the first call
 * gives the cycles already done (a resumed run says how many), then at most two lines a second
 * and the last one: "mft: 12/40 cycles, 3.1 cycles/s, 3.9 s elapsed, ~9.0 s left". Returns
 * non-zero once a SIGINT or SIGTERM came (cli_interrupted). */
typedef struct {
    int quiet, started;
    size_t base; /* cycles done before this process started */
    size_t done, total; /* as last reported */
    struct timespec start, last;
} cli_progress;
void cli_progress_init(cli_progress *p, int quiet);
int cli_progress_report(size_t done, size_t total, void *user);
/* Within a long viscoelastic cycle (an mft_progress_fn for mft_run_options.path_progress, on
 * the same state): at most two lines a second, "mft: cycle 3 of 40: Muller paths 45 % (874000
 * of 1942718 integrations)": one per contact, two when the paths are streamed; non-zero once a SIGINT or SIGTERM came, which stops the cycle. */
int cli_progress_paths(size_t done, size_t total, void *user);

/* Unless quiet: a note on standard error when --tolerance leaves auto without a table of
 * Muller paths for the scenario's viscoelastic cycles (every path integrated). */
void cli_note_tolerance(const cli_scenario_args *args, const mft_scenario *sc);

/* mft run in this process alone: loads the scenario, runs, says where the results are; the
 * exit status. */
int cli_run_serial(const cli_scenario_args *args, const char *out_dir);
/* mft run as one of several MPI ranks (app/mpi_run.c, built with MFT_WITH_MPI): rank 0 loads
 * the scenario, hands out the units, stores and assembles; the exit status of the run. */
int cli_run_mpi(const cli_scenario_args *args, const char *out_dir);

/* Decimal digits only, at most 10^9; 0 on success. */
int cli_parse_unsigned(const char *text, unsigned *out);

#endif
