/* fuzz/fuzz_options.c: libFuzzer harness for the command-line options of the commands that
 * read a scenario (cli_parse_scenario_args and cli_parse_unsigned, app/options.c).
 *
 * The input, cut at its NUL bytes, is argv[1..] (argv[0] is "run"); each argument is its own
 * heap block of exactly its length plus the NUL. It is parsed four times: with and without
 * --realization and --force allowed. app/main.c (which has main) is not linked: cli_error is
 * defined here, formats its message like the real one (so that a bad format argument is still
 * caught) and prints nothing; the usage function prints nothing either. Checked: the return
 * code is one of the three documented; on success the scenario is one of the arguments, the
 * overrides point into the arguments and are at most CLI_MAX_OVERRIDES, and options that are
 * not allowed were not set. Cap: at most MAX_ARGS arguments (more than enough to pass
 * CLI_MAX_OVERRIDES --set pairs; the rest of a larger input is ignored). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_ARGS 4096

void cli_error(const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
}

static void no_usage(FILE *f) { (void)f; }

static int is_argument(char *const *argv, int argc, const char *p) {
    for (int i = 1; i < argc; ++i)
        if (argv[i] <= p && p <= argv[i] + strlen(argv[i])) return 1;
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static char *argv[MAX_ARGS + 2];
    static char command[] = "run";
    int argc = 0;
    argv[argc++] = command;
    if (size > 0) {
        const uint8_t *p = data, *const end = data + size;
        while (argc < MAX_ARGS + 1) {
            const uint8_t *q = memchr(p, 0, (size_t)(end - p));
            const uint8_t *stop = q ? q : end;
            argv[argc++] = fuzz_strndup(p, (size_t)(stop - p));
            if (q == NULL || q + 1 == end) break; /* a final NUL ends the last argument */
            p = q + 1;
        }
    }
    argv[argc] = NULL;

    for (int allow = 0; allow < 4; ++allow) {
        cli_scenario_args a;
        memset(&a, 0x5a, sizeof a);
        a.allow_realization = allow & 1;
        a.allow_force = (allow >> 1) & 1;
        const int rc = cli_parse_scenario_args(argc, argv, "run", &a, no_usage);
        FUZZ_CHECK(rc == EXIT_OK || rc == EXIT_USAGE || rc == CLI_HELP, "rc %d", rc);
        FUZZ_CHECK(a.allow_realization == (allow & 1) && a.allow_force == ((allow >> 1) & 1),
                   "allow flags changed");
        if (rc != EXIT_OK) continue;
        FUZZ_CHECK(a.scenario != NULL && is_argument(argv, argc, a.scenario), "scenario");
        FUZZ_CHECK(a.output == NULL || is_argument(argv, argc, a.output), "output");
        FUZZ_CHECK(a.override_count <= CLI_MAX_OVERRIDES, "%zu overrides", a.override_count);
        for (size_t i = 0; i < a.override_count; ++i)
            FUZZ_CHECK(is_argument(argv, argc, a.overrides[i]), "override %zu", i);
        FUZZ_CHECK(a.allow_force || !a.force, "--force set though not allowed");
        FUZZ_CHECK(a.allow_force || !a.resume, "--resume set though not allowed");
        FUZZ_CHECK(a.resume == 0 || a.resume == 1, "resume %d", a.resume);
        FUZZ_CHECK(a.allow_realization || a.realization == 0, "--realization not allowed");
        FUZZ_CHECK(a.realization <= 1000000000u, "realization %u", a.realization);
        FUZZ_CHECK(a.quiet == 0 || a.quiet == 1, "quiet %d", a.quiet);
    }

    /* cli_parse_unsigned on each argument: digits only, at most 10^9 */
    for (int i = 1; i < argc; ++i) {
        unsigned v = 12345u;
        const int r = cli_parse_unsigned(argv[i], &v);
        if (r == 0) {
            FUZZ_CHECK(v <= 1000000000u, "'%s' gave %u", argv[i], v);
            FUZZ_CHECK(strspn(argv[i], "0123456789") == strlen(argv[i]) && argv[i][0] != '\0',
                       "'%s' accepted", argv[i]);
        } else {
            FUZZ_CHECK(v == 12345u, "'%s': output changed on failure", argv[i]);
        }
    }
    for (int i = 1; i < argc; ++i) free(argv[i]);
    return 0;
}
