/* bench/phases.c: wall time of each phase of one cycle (docs/performance.md, "Where the time
 * goes now").
 *
 * Usage: bench_phases SCENARIO (SURFACE.csv | --generate) [--streamed]
 * Reads the asperities from SURFACE.csv or, with --generate, generates them from the
 * scenario's [surface] (its seed, realization 0) and times that. Loads the lens on them with
 * the scenario's material, lens, first
 * max_load and curve points, then unloads elastically and viscoelastically at the scenario's
 * first velocity (its velocity factor) and prints the seconds of each phase, the mean number
 * of accepted integration steps of a contact's path and the pull-offs.
 * --streamed streams the Muller paths (path budget STREAMED_BUDGET: paths beyond ~32000
 * contacts are streamed, a few blocks of them at a time as with the default budget); without it
 * every path is kept (budget SIZE_MAX: ~2.4 kB a contact, 2.3 GB at 10^6 caps), whatever the
 * default would do. For the
 * benchmark's 10^5 caps: bench.sh's scenario (bench/bench.sh), its surface from
 * `build/mft surface b.ini -o s.csv`, then
 *   cmake --build build --target bench_phases && build/bench_phases b.ini s.csv */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mft/mft.h"

/* 128 MiB: four blocks of 4096 nominal 256-node paths (src/contact.c streams as many blocks at
 * a time as the budget holds, two a thread at most) */
#define STREAMED_BUDGET ((size_t)128 << 20)

static double seconds(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int fail(const char *what, const mft_error *err) {
    fprintf(stderr, "bench_phases: %s: %s\n", what, err->message);
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 3 || (argc == 4 && strcmp(argv[3], "--streamed") != 0) || argc > 4) {
        fprintf(stderr, "usage: bench_phases SCENARIO (SURFACE.csv | --generate) [--streamed]\n");
        return 2;
    }
    const int generate = strcmp(argv[2], "--generate") == 0;
    mft_scenario *sc = malloc(sizeof *sc);
    mft_error err = {0};
    if (sc == NULL) return 1;
    if (mft_scenario_load(argv[1], NULL, 0, sc, &err) != MFT_OK) return fail(argv[1], &err);
    if (sc->protocol.velocity_count == 0) {
        fprintf(stderr, "bench_phases: %s: no velocity\n", argv[1]);
        return 1;
    }
    const mft_surface_spec spec = {sc->surface.kind,          sc->surface.side_m,
                                   sc->surface.density_m2,    sc->surface.height_mean_m,
                                   sc->surface.height_sigma_m, sc->surface.radius_min_m,
                                   sc->surface.radius_max_m,  sc->surface.file};
    const double t0 = seconds();
    mft_surface *s = generate ? mft_surface_generate(&spec, sc->indenter_radius_m,
                                                     sc->surface.seed, &err)
                              : mft_surface_read_csv(argv[2], &err);
    if (s == NULL) return fail(generate ? "generating the surface" : argv[2], &err);
    const double t1 = seconds();
    mft_contact *c = mft_contact_create(s, &sc->material, sc->indenter_radius_m,
                                        sc->output.curve_points, &err);
    if (c == NULL) return fail("contact", &err);
    /* streamed: STREAMED_BUDGET; else every path kept, whatever the default budget would do */
    mft_contact_set_path_budget(c, argc == 4 ? STREAMED_BUDGET : SIZE_MAX);
    mft_loading_result L;
    mft_unloading_result E, V;
    const double t2 = seconds();
    if (mft_contact_load(c, sc->protocol.max_load_N[0], &L, &err) != MFT_OK)
        return fail("loading", &err);
    const double t3 = seconds();
    if (mft_contact_unload(c, MFT_UNLOADING_ELASTIC, 0.0, 0.0, &E, &err) != MFT_OK)
        return fail("elastic unloading", &err);
    const double t4 = seconds();
    const double beta = mft_beta_from_velocity(&sc->material, sc->protocol.velocity_m_s[0],
                                               sc->protocol.velocity_factor);
    if (mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &V, &err) != MFT_OK)
        return fail("viscoelastic unloading", &err);
    const double t5 = seconds();
    printf("%zu contacts, paths %s: %s %.2f s, create %.2f s, loading %.2f s, elastic %.2f s, "
           "viscoelastic %.2f s (%.1f steps a path); pull-offs %.12g N, %.12g N\n",
           L.contacts_at_max, argc == 4 ? "streamed" : "kept", generate ? "generate" : "read",
           t1 - t0, t2 - t1, t3 - t2,
           t4 - t3, t5 - t4, (double)V.integration_steps / (double)L.contacts_at_max,
           E.pull_off_N, V.pull_off_N);
    mft_contact_free(c);
    mft_surface_free(s);
    free(sc);
    return 0;
}
