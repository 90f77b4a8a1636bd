/* app/cmd_run.c: `mft run SCENARIO [-o DIR] [--set SECTION.KEY=VALUE]... [--resume] [--quiet]`,
 * in this process, or handed to the MPI driver (app/mpi_run.c) when started by mpirun/srun. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "mft/mft.h"

static void usage(FILE *out) {
    fprintf(out,
            "Usage: mft run SCENARIO [-o DIR] [--set SECTION.KEY=VALUE]... [--force] [--resume]\n"
            "               [--tolerance TOL] [--block-asperities N] [--path-memory MIB]\n"
            "               [--paths auto|direct|tabulated] [--split] [--quiet]\n"
            "       mpirun -n N mft run SCENARIO ...   (the cycles shared over N MPI ranks)\n"
            "\n"
            "Runs one loading-unloading cycle for every combination of the scenario's list keys\n"
            "(max_load, velocity or beta, unloading) and every realization, and writes:\n"
            "  DIR/summary.json    inputs in SI, reference values, one object per cycle,\n"
            "                      mean and std over realizations\n"
            "  DIR/curves/*.csv    phase,delta_m,force_N,area_m2,contact_line_m,contacts\n"
            "                      (and mean_*.csv over realizations when there are several)\n"
            "  DIR/surfaces/r<k>.csv  the asperities of realization k (x_m,y_m,height_m,radius_m)\n"
            "The folder is written as a whole: into DIR.partial-XXXXXX, moved to DIR at the end,\n"
            "so an interrupted (Ctrl-C, SIGTERM) or failed run leaves DIR as it was. Finished\n"
            "cycles are kept in DIR.resume/ meanwhile (one file per realization and max_load),\n"
            "removed when DIR is complete; --resume computes only what they lack.\n"
            "\n"
            "Options:\n"
            "  -o, --output DIR    output folder (default: results/<scenario name>)\n"
            "  --set S.K=VALUE     override a scenario key, e.g. --set protocol.max_load=\"30 mN\"\n"
            "                      (repeatable; applied after the file, in order)\n"
            "  --force             replace the results of an earlier run in DIR, and discard the\n"
            "                      DIR.resume/ of an interrupted one (refused otherwise)\n"
            "  --resume            keep the finished cycles in DIR.resume/ and compute the rest\n"
            "                      (same scenario, --set, --tolerance, --block-asperities,\n"
            "                      --paths)\n"
            "  --tolerance TOL     relative tolerance of the Muller integrations (default\n"
            "                      1e-11; 1e-13 is the benchmarks' reference mode)\n"
            "  --block-asperities N  asperities per summation block of a cycle (default 4096);\n"
            "                      results depend on it in the last bits only\n"
            "  --path-memory MIB   memory for a cycle's Muller paths (default 512): beyond it\n"
            "                      they are streamed, integrated twice but not kept; the same\n"
            "                      results either way\n"
            "  --paths MODE        how the viscoelastic Muller paths are obtained: direct (each\n"
            "                      integrated: the reference), tabulated (interpolated from a\n"
            "                      table of integrated paths, checked against direct ones; about\n"
            "                      the tolerance from direct) or auto (the default: tabulated\n"
            "                      from 4096 contacts on, when the table's own integrations\n"
            "                      are at most an eighth of them and it can be built)\n"
            "  --split             under mpirun: every cycle shared by all ranks, each with its\n"
            "                      blocks of asperities (automatic from 10^6 asperities)\n"
            "  -q, --quiet         no progress on standard error\n"
            "  -h, --help          show this help\n"
            "\n"
            "Under mpirun (or srun) every rank runs its units with its OpenMP threads\n"
            "(OMP_NUM_THREADS); rank 0 also hands them out, keeps them and writes DIR, the same\n"
            "files, byte for byte, as one process would. A pattern of 10^6 asperities or more\n"
            "(or --split) is split instead: all ranks compute each cycle together, each its own\n"
            "blocks of asperities, the sums added in block order: again the serial result, byte\n"
            "for byte. See docs/cluster.md.\n"
            "\n"
            "Values may carry units (\"25 mN\", \"0.83 MPa\", \"105 um\", \"2 um/s\"); a bare\n"
            "number is SI. See docs/cli.md for every key.\n");
}

static double seconds_between(struct timespec a, struct timespec b) {
    return (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
}

void cli_progress_init(cli_progress *p, int quiet) {
    memset(p, 0, sizeof *p);
    p->quiet = quiet;
    clock_gettime(CLOCK_MONOTONIC, &p->start);
    p->last = p->start;
}

int cli_progress_report(size_t done, size_t total, void *user) {
    cli_progress *ps = user;
    if (cli_interrupted()) return 1; /* stop: nothing of the output folder is changed */
    ps->done = done;
    ps->total = total;
    if (!ps->started) {
        ps->started = 1;
        ps->base = done;
        if (!ps->quiet && done > 0)
            fprintf(stderr, "mft: resuming: %zu of %zu cycles already done, %zu to compute\n",
                    done, total, total - done);
        return 0;
    }
    if (ps->quiet) return 0;
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (done < total && seconds_between(ps->last, now) < 0.5) return 0;
    ps->last = now;
    const double elapsed = seconds_between(ps->start, now);
    const double rate = elapsed > 0.0 ? (double)(done - ps->base) / elapsed : 0.0;
    const double left = rate > 0.0 ? (double)(total - done) / rate : 0.0;
    fprintf(stderr, "mft: %zu/%zu cycles, %.3g cycles/s, %.1f s elapsed, ~%.1f s left\n", done,
            total, rate, elapsed, left);
    return 0;
}

int cli_progress_paths(size_t done, size_t total, void *user) {
    cli_progress *ps = user;
    if (cli_interrupted()) return 1;
    if (ps->quiet || done >= total || ps->total == 0) return 0;
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (seconds_between(ps->last, now) < 0.5) return 0;
    ps->last = now;
    fprintf(stderr, "mft: cycle %zu of %zu: Muller paths %.0f %% (%zu of %zu paths)\n",
            ps->done + 1, ps->total, 100.0 * (double)done / (double)total, done, total);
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

/* How many MPI ranks the launcher started, from the variables it sets (OpenMPI's mpirun,
 * MPICH's and Slurm's PMI-2, PMIx): 0 when not started by one, -1 when PMIx does not say. */
static int launched_ranks(void) {
    const char *names[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; ++k) {
        const char *v = getenv(names[k]);
        if (v != NULL && v[0] != '\0') return atoi(v);
    }
    return getenv("PMIX_RANK") != NULL ? -1 : 0;
}

void cli_note_tolerance(const cli_scenario_args *args, const mft_scenario *sc) {
    if (!args->quiet && args->paths == MFT_PATHS_AUTO && args->tolerance > 0.0 &&
        args->tolerance < MFT_CONTACT_TABLE_MIN_TOLERANCE &&
        (sc->protocol.unloading & MFT_UNLOADING_VISCOELASTIC))
        fprintf(stderr,
                "mft: note: --tolerance below %g: no table of Muller paths, so a viscoelastic "
                "cycle of %d contacts or more integrates every contact's path too (10 to 25 "
                "times slower at 10^5 to 10^6 contacts; --paths in docs/cli.md)\n",
                MFT_CONTACT_TABLE_MIN_TOLERANCE, MFT_CONTACT_TABLE_CONTACTS);
}

int cli_run_serial(const cli_scenario_args *args, const char *out_dir) {
    mft_scenario *sc = malloc(sizeof *sc);
    if (sc == NULL) {
        cli_error("out of memory");
        return EXIT_FAILURE_RUN;
    }
    mft_error err = {0};
    if (mft_scenario_load(args->scenario, args->overrides, args->override_count, sc, &err) !=
        MFT_OK) {
        cli_error("%s", err.message);
        free(sc);
        return EXIT_FAILURE_RUN;
    }
    cli_note_tolerance(args, sc);
    cli_progress ps;
    cli_progress_init(&ps, args->quiet);
    const mft_run_options opts = {.muller_tolerance = args->tolerance,
                                  .force = args->force,
                                  .resume = args->resume,
                                  .progress = cli_progress_report,
                                  .progress_user = &ps,
                                  .path_progress = cli_progress_paths,
                                  .path_progress_user = &ps,
                                  .block_asperities = args->block_asperities,
                                  .path_memory_bytes = args->path_memory_bytes,
                                  .path_memory_given = args->path_memory_given,
                                  .paths = (mft_paths_mode)args->paths};
    const mft_status st = mft_run_scenario(sc, out_dir, &opts, &err);
    free(sc);
    if (st != MFT_OK) {
        cli_error("%s", err.message);
        return EXIT_FAILURE_RUN;
    }
    if (!args->quiet) fprintf(stderr, "mft: results in %s/summary.json\n", out_dir);
    return EXIT_OK;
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
    const int ranks = launched_ranks();
#if MFT_WITH_MPI
    if (ranks > 1 || ranks < 0) return cli_run_mpi(&args, out_dir);
#else
    if (ranks > 1) {
        cli_error("run: started as one of %d MPI ranks, but this mft was built without MPI "
                  "(cmake -DMFT_WITH_MPI=ON, docs/cluster.md); run it without mpirun", ranks);
        return EXIT_FAILURE_RUN;
    }
#endif
    return cli_run_serial(&args, out_dir);
}
