/* app/options.c: the options shared by the commands that read a scenario. */
#include <signal.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "mft/contact.h"

int cli_parse_scenario_args(int argc, char **argv, const char *command, cli_scenario_args *out,
                            void (*usage)(FILE *)) {
    const int allow_realization = out->allow_realization, allow_force = out->allow_force;
    memset(out, 0, sizeof *out);
    out->allow_realization = allow_realization;
    out->allow_force = allow_force;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage(stdout);
            return CLI_HELP;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) {
            if (++i >= argc) {
                cli_error("%s: %s needs a path", command, a);
                return EXIT_USAGE;
            }
            out->output = argv[i];
        } else if (strcmp(a, "--set") == 0 || strncmp(a, "--set=", 6) == 0) {
            const char *value = a[5] == '=' ? a + 6 : (++i < argc ? argv[i] : NULL);
            if (value == NULL) {
                cli_error("%s: --set needs SECTION.KEY=VALUE", command);
                return EXIT_USAGE;
            }
            if (out->override_count >= CLI_MAX_OVERRIDES) {
                cli_error("%s: more than %d --set options", command, CLI_MAX_OVERRIDES);
                return EXIT_USAGE;
            }
            out->overrides[out->override_count++] = value;
        } else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
            out->quiet = 1;
        } else if (strcmp(a, "--force") == 0 && out->allow_force) {
            out->force = 1;
        } else if (strcmp(a, "--resume") == 0 && out->allow_force) {
            out->resume = 1;
        } else if (strcmp(a, "--tolerance") == 0 && out->allow_force) {
            char *end = NULL;
            out->tolerance = ++i < argc ? strtod(argv[i], &end) : 0.0;
            if (end == NULL || *end != '\0' || !(out->tolerance >= 1e-14 && out->tolerance <= 1e-3)) {
                cli_error("%s: --tolerance needs a number in [1e-14, 1e-3]", command);
                return EXIT_USAGE;
            }
        } else if (strcmp(a, "--block-asperities") == 0 && out->allow_force) {
            unsigned v = 0;
            if (++i >= argc || cli_parse_unsigned(argv[i], &v) != 0 || v == 0) {
                cli_error("%s: --block-asperities needs a positive integer (asperities per "
                          "summation block)", command);
                return EXIT_USAGE;
            }
            out->block_asperities = v;
        } else if (strcmp(a, "--path-memory") == 0 && out->allow_force) {
            unsigned v = 0;
            if (++i >= argc || cli_parse_unsigned(argv[i], &v) != 0) {
                cli_error("%s: --path-memory needs a non-negative integer (MiB for the Muller "
                          "paths of a cycle)", command);
                return EXIT_USAGE;
            }
            out->path_memory_bytes = (size_t)v << 20;
            out->path_memory_given = 1;
        } else if (strcmp(a, "--paths") == 0 && out->allow_force) {
            const char *v = ++i < argc ? argv[i] : "";
            if (strcmp(v, "auto") == 0)
                out->paths = MFT_PATHS_AUTO;
            else if (strcmp(v, "direct") == 0)
                out->paths = MFT_PATHS_DIRECT;
            else if (strcmp(v, "tabulated") == 0)
                out->paths = MFT_PATHS_TABULATED;
            else {
                cli_error("%s: --paths needs auto, direct or tabulated (got '%s')", command, v);
                return EXIT_USAGE;
            }
        } else if (strcmp(a, "--split") == 0 && out->allow_force) {
            out->split = 1;
        } else if (strcmp(a, "--realization") == 0 && out->allow_realization) {
            if (++i >= argc || cli_parse_unsigned(argv[i], &out->realization) != 0) {
                cli_error("%s: --realization needs a non-negative integer", command);
                return EXIT_USAGE;
            }
        } else if (a[0] == '-' && a[1] != '\0') {
            cli_error("%s: unknown option '%s' (try 'mft %s --help')", command, a, command);
            return EXIT_USAGE;
        } else if (out->scenario == NULL) {
            out->scenario = a;
        } else {
            cli_error("%s: unexpected argument '%s' (one scenario at a time)", command, a);
            return EXIT_USAGE;
        }
    }
    if (out->scenario == NULL) {
        cli_error("%s: no scenario file (try 'mft %s --help')", command, command);
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

int cli_parse_unsigned(const char *text, unsigned *out) {
    unsigned long v = 0;
    if (text[0] == '\0') return -1;
    for (const char *p = text; *p; ++p) {
        if (*p < '0' || *p > '9') return -1;
        v = v * 10 + (unsigned long)(*p - '0');
        if (v > 1000000000ul) return -1;
    }
    *out = (unsigned)v;
    return 0;
}

/* ---- interruption: SIGINT and SIGTERM ask the run to stop at the next cycle ---- */

static volatile sig_atomic_t interrupted = 0;

static void on_signal(int sig) {
    interrupted = 1;
    signal(sig, SIG_DFL); /* a second one ends the process at once */
}

void cli_catch_interrupts(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGXFSZ, SIG_IGN); /* a file-size limit is a failing write, reported, not a crash */
}

int cli_interrupted(void) { return interrupted != 0; }
