/* app/cmd_surface.c: `mft surface SCENARIO -o FILE [--realization K] [--set S.K=V]...` —
 * writes the surface a scenario's realization K would use, without running a cycle. */
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "mft/mft.h"

static void usage(FILE *out) {
    fprintf(out,
            "Usage: mft surface SCENARIO -o FILE [--realization K] [--set SECTION.KEY=VALUE]...\n"
            "\n"
            "Builds the surface of the scenario's [surface] section for realization K (default\n"
            "0, seed = seed + K) and writes it as an asperity CSV,\n"
            "  x_m,y_m,height_m,radius_m\n"
            "the same file `mft run` writes to DIR/surfaces/r<K>.csv. Such a file can be used as\n"
            "[surface] kind = file.\n"
            "\n"
            "Options:\n"
            "  -o, --output FILE   the CSV to write (required; written atomically)\n"
            "  --realization K     realization index (default 0)\n"
            "  --set S.K=VALUE     override a scenario key (repeatable)\n"
            "  -q, --quiet         no summary line on standard error\n"
            "  -h, --help          show this help\n");
}

int cmd_surface(int argc, char **argv) {
    cli_scenario_args args = {.allow_realization = 1};
    const int parsed = cli_parse_scenario_args(argc, argv, "surface", &args, usage);
    if (parsed != EXIT_OK) return parsed == CLI_HELP ? EXIT_OK : parsed;
    if (args.output == NULL) {
        cli_error("surface: -o FILE is required");
        return EXIT_USAGE;
    }
    mft_scenario *sc = malloc(sizeof *sc);
    if (sc == NULL) {
        cli_error("out of memory");
        return EXIT_FAILURE_RUN;
    }
    mft_error err = {0};
    int rc = EXIT_FAILURE_RUN;
    if (mft_scenario_load(args.scenario, args.overrides, args.override_count, sc, &err) !=
        MFT_OK) {
        cli_error("%s", err.message);
        goto done;
    }
    if (args.realization >= sc->surface.realizations) {
        cli_error("surface: --realization %u, but %s has %u realization(s)", args.realization,
                  args.scenario, sc->surface.realizations);
        rc = EXIT_USAGE;
        goto done;
    }
    const mft_surface_spec spec = {sc->surface.kind,          sc->surface.side_m,
                                   sc->surface.density_m2,    sc->surface.height_mean_m,
                                   sc->surface.height_sigma_m, sc->surface.radius_min_m,
                                   sc->surface.radius_max_m,  sc->surface.file};
    mft_surface *s = mft_surface_generate(&spec, sc->indenter_radius_m,
                                          sc->surface.seed + args.realization, &err);
    if (s == NULL) {
        cli_error("%s", err.message);
        goto done;
    }
    if (mft_surface_write_csv(s, args.output, &err) != MFT_OK) {
        cli_error("%s", err.message);
    } else {
        if (!args.quiet)
            fprintf(stderr, "mft: %zu asperities (%s, seed %lu) in %s\n", mft_surface_count(s),
                    mft_surface_kind_name(sc->surface.kind),
                    sc->surface.seed + args.realization, args.output);
        rc = EXIT_OK;
    }
    mft_surface_free(s);
done:
    free(sc);
    return rc;
}
