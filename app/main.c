/* app/main.c: the mft command — dispatch to subcommands, --help, --version.
 * The application is the only code that prints or exits; it turns GSL's aborting error handler
 * off once for the whole process (the library checks every GSL status itself). */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include <gsl/gsl_errno.h>

#include "cli.h"
#include "mft/mft.h"

void cli_error(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fputs("mft: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static void usage(FILE *out) {
    fprintf(out,
            "Usage: mft COMMAND [OPTIONS]\n"
            "\n"
            "Adhesive contact of a rigid sphere on a rough viscoelastic substrate: loading by a\n"
            "discrete Fuller-Tabor model with JKR micro-contacts, unloading by Muller's\n"
            "viscoelastic detachment at every micro-contact (MFT).\n"
            "\n"
            "Commands:\n"
            "  run SCENARIO [-o DIR] [--set SECTION.KEY=VALUE]... [--resume]\n"
            "                 run every loading-unloading cycle of a scenario file and write\n"
            "                 DIR/summary.json, DIR/curves/*.csv and DIR/surfaces/*.csv\n"
            "                 (mpirun -n N mft run ...: shared over N MPI ranks)\n"
            "  surface SCENARIO -o FILE [--realization K]\n"
            "                 write the asperity CSV a scenario's realization would use\n"
            "  plot DIR...    draw the figures of run folders (PNG and PDF, gnuplot)\n"
            "  paper [-o DIR] reproduce the paper's figures: runs, figures, DIR/report.md\n"
            "  fit jkr|gent-schultz|rate DATA.csv ...\n"
            "                 fit E* and the work of adhesion, or c and n, to measurements\n"
            "\n"
            "Options:\n"
            "  -h, --help     show this help (mft COMMAND --help for a command's)\n"
            "  -V, --version  show the version\n"
            "\n"
            "Scenario files, outputs and units: docs/cli.md. Physics: docs/model.md.\n");
}

int main(int argc, char **argv) {
    gsl_set_error_handler_off();
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "help") == 0) {
        usage(stdout);
        return EXIT_OK;
    }
    if (strcmp(cmd, "-V") == 0 || strcmp(cmd, "--version") == 0) {
        printf("mft %s%s\n", mft_version(), MFT_WITH_MPI ? " (with MPI)" : "");
        return EXIT_OK;
    }
    if (strcmp(cmd, "run") == 0) return cmd_run(argc - 1, argv + 1);
    if (strcmp(cmd, "surface") == 0) return cmd_surface(argc - 1, argv + 1);
    if (strcmp(cmd, "plot") == 0) return cmd_plot(argc - 1, argv + 1);
    if (strcmp(cmd, "paper") == 0) return cmd_paper(argc - 1, argv + 1);
    if (strcmp(cmd, "fit") == 0) return cmd_fit(argc - 1, argv + 1);
    cli_error("unknown command '%s' (try 'mft --help')", cmd);
    return EXIT_USAGE;
}
