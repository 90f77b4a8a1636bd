/* fuzz/fuzz_scenario.c: libFuzzer harness for scenario files (mft_scenario_parse and
 * mft_scenario_load, src/scenario.c: the INI reader, units, lists, overrides, final checks).
 *
 * The input is cut at its NUL bytes: the first part is the scenario text, the next ones (at
 * most MAX_OVERRIDES) are "--set" overrides. Each input is parsed
 *   1. whole, both from memory (mft_scenario_parse) and from a file (mft_scenario_load on an
 *      anonymous memfd, /proc/self/fd/N): the two must agree on the status, the message and
 *      the struct (with a NUL byte in the input, both take the NUL error path);
 *   2. as the text before the first NUL (all of it when there is none), without overrides;
 *   3. as that text with the overrides, when there are any.
 * Every part lives in its own heap block of exactly its size (the text is not NUL-terminated).
 * Checked in 2 and 3 beyond the sanitizers: the status and err agree; a parsed scenario is in
 * range (list counts, curve points, realizations, finite values); and it survives a round
 * trip: mft_scenario_write_ini then mft_scenario_load give back the same struct (the header's
 * promise), when the writer accepts it. The round trip writes into $MFT_FUZZ_TMPDIR, or a
 * private folder under /tmp removed at exit. No size cap: lines are limited to 197 characters by the reader. */
#define _GNU_SOURCE /* memfd_create */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "fuzz_common.h"
#include "mft/scenario.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define NAME "fuzz.ini"
#define BASE_DIR "/fuzz/base"
#define MAX_OVERRIDES 4

static const char memfd_dir[] = "/proc/self/fd/";

static char round_trip_dir[64];
static char round_trip_path[128];

static void remove_round_trip_dir(void) {
    if (round_trip_path[0] != '\0') unlink(round_trip_path);
    if (round_trip_dir[0] != '\0') rmdir(round_trip_dir);
}

/* The round trip's folder: $MFT_FUZZ_TMPDIR when set (fuzz/run.sh gives one under its build
 * folder and empties it: libFuzzer ends a timed run with _Exit, without atexit handlers), else
 * a fresh folder under /tmp removed at a normal exit. */
static void make_round_trip_dir(void) {
    const char *given = getenv("MFT_FUZZ_TMPDIR");
    if (given != NULL && given[0] != '\0' && strlen(given) < 64) {
        snprintf(round_trip_path, sizeof round_trip_path, "%s/rt.%ld.ini", given,
                 (long)getpid());
        return;
    }
    snprintf(round_trip_dir, sizeof round_trip_dir, "/tmp/mft_fuzz_scenario_XXXXXX");
    if (mkdtemp(round_trip_dir) == NULL) __builtin_trap();
    snprintf(round_trip_path, sizeof round_trip_path, "%s/rt.ini", round_trip_dir);
    atexit(remove_round_trip_dir);
}

static int same_list(const double *a, size_t na, const double *b, size_t nb) {
    if (na != nb) return 0;
    for (size_t i = 0; i < na; ++i)
        if (memcmp(&a[i], &b[i], sizeof a[i]) != 0) return 0; /* bitwise: -0 and 0 differ */
    return 1;
}

static int same_double(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* Field by field (char arrays as strings: bytes after the NUL are not part of the value). */
static const char *first_difference(const mft_scenario *a, const mft_scenario *b) {
    if (!same_double(a->material.reduced_modulus_Pa, b->material.reduced_modulus_Pa))
        return "reduced_modulus";
    if (!same_double(a->material.work_of_adhesion_J_m2, b->material.work_of_adhesion_J_m2))
        return "work_of_adhesion";
    if (!same_double(a->material.gent_schultz_c, b->material.gent_schultz_c))
        return "gent_schultz_c";
    if (!same_double(a->material.gent_schultz_n, b->material.gent_schultz_n))
        return "gent_schultz_n";
    if (!same_double(a->indenter_radius_m, b->indenter_radius_m)) return "radius";
    if (a->surface.kind != b->surface.kind) return "kind";
    if (strcmp(a->surface.file, b->surface.file) != 0) return "file";
    if (!same_double(a->surface.side_m, b->surface.side_m)) return "side";
    if (!same_double(a->surface.density_m2, b->surface.density_m2)) return "density";
    if (!same_double(a->surface.height_mean_m, b->surface.height_mean_m)) return "height_mean";
    if (!same_double(a->surface.height_sigma_m, b->surface.height_sigma_m))
        return "height_sigma";
    if (!same_double(a->surface.radius_min_m, b->surface.radius_min_m)) return "radius_min";
    if (!same_double(a->surface.radius_max_m, b->surface.radius_max_m)) return "radius_max";
    if (a->surface.seed != b->surface.seed) return "seed";
    if (a->surface.realizations != b->surface.realizations) return "realizations";
    if (!same_list(a->protocol.max_load_N, a->protocol.max_load_count, b->protocol.max_load_N,
                   b->protocol.max_load_count))
        return "max_load";
    if (!same_list(a->protocol.velocity_m_s, a->protocol.velocity_count,
                   b->protocol.velocity_m_s, b->protocol.velocity_count))
        return "velocity";
    if (!same_double(a->protocol.velocity_factor, b->protocol.velocity_factor))
        return "velocity_factor";
    if (!same_list(a->protocol.beta, a->protocol.beta_count, b->protocol.beta,
                   b->protocol.beta_count))
        return "beta";
    if (a->protocol.unloading != b->protocol.unloading) return "unloading";
    if (a->output.has_probe_load != b->output.has_probe_load) return "has_probe_load";
    if (a->output.has_probe_load && !same_double(a->output.probe_load_N, b->output.probe_load_N))
        return "probe_load";
    if (a->output.curve_points != b->output.curve_points) return "curve_points";
    return NULL;
}

static void check_ranges(const mft_scenario *sc) {
    FUZZ_CHECK(strcmp(sc->source, NAME) == 0, "source '%s'", sc->source);
    FUZZ_CHECK(memchr(sc->surface.file, '\0', sizeof sc->surface.file) != NULL, "file");
    const size_t lists[3] = {sc->protocol.max_load_count, sc->protocol.velocity_count,
                             sc->protocol.beta_count};
    FUZZ_CHECK(lists[0] >= 1, "no max_load");
    for (int i = 0; i < 3; ++i)
        FUZZ_CHECK(lists[i] <= MFT_SCENARIO_LIST_MAX, "list %d has %zu values", i, lists[i]);
    for (size_t i = 0; i < lists[0]; ++i) FUZZ_CHECK(isfinite(sc->protocol.max_load_N[i]), "F");
    for (size_t i = 0; i < lists[1]; ++i)
        FUZZ_CHECK(isfinite(sc->protocol.velocity_m_s[i]), "V");
    for (size_t i = 0; i < lists[2]; ++i) FUZZ_CHECK(isfinite(sc->protocol.beta[i]), "beta");
    FUZZ_CHECK(isfinite(sc->material.reduced_modulus_Pa) &&
                   isfinite(sc->material.work_of_adhesion_J_m2) &&
                   isfinite(sc->material.gent_schultz_c) &&
                   isfinite(sc->material.gent_schultz_n) && isfinite(sc->indenter_radius_m),
               "material or radius not finite");
    FUZZ_CHECK(sc->protocol.velocity_factor > 0.0 && isfinite(sc->protocol.velocity_factor),
               "velocity_factor %g", sc->protocol.velocity_factor);
    FUZZ_CHECK(sc->output.curve_points >= 10 && sc->output.curve_points <= 10000000,
               "curve_points %zu", sc->output.curve_points);
    FUZZ_CHECK(sc->surface.realizations >= 1, "realizations 0");
    FUZZ_CHECK(sc->protocol.unloading != 0, "no unloading");
}

/* write_ini then load: the same struct back (source aside), or the writer refuses. */
static void check_round_trip(const mft_scenario *sc) {
    if (round_trip_path[0] == '\0') make_round_trip_dir();
    mft_error err;
    const mft_status st = mft_scenario_write_ini(sc, round_trip_path, &err);
    if (st != MFT_OK) {
        FUZZ_CHECK(st == MFT_ERR_RANGE, "write_ini failed with %d: %s", (int)st, err.message);
        FUZZ_CHECK(access(round_trip_path, F_OK) != 0, "write_ini failed but wrote a file");
        return;
    }
    mft_scenario *back = malloc(sizeof *back);
    if (back == NULL) __builtin_trap();
    const mft_status lt = mft_scenario_load(round_trip_path, NULL, 0, back, &err);
    FUZZ_CHECK(lt == MFT_OK, "written scenario does not load: %s", err.message);
    const char *diff = first_difference(sc, back);
    FUZZ_CHECK(diff == NULL, "round trip changes %s", diff);
    free(back);
    unlink(round_trip_path);
}

static void parse_one(const char *text, size_t len, const char *const *overrides, size_t count,
                      mft_scenario *sc) {
    mft_error err;
    memset(&err, 0x5a, sizeof err);
    const mft_status st = mft_scenario_parse(text, len, NAME, BASE_DIR, overrides, count, sc, &err);
    FUZZ_CHECK(st == err.status, "status %d, err.status %d", (int)st, (int)err.status);
    if (st == MFT_OK) {
        FUZZ_CHECK(err.message[0] == '\0', "success with message '%s'", err.message);
        check_ranges(sc);
        check_round_trip(sc);
    } else {
        FUZZ_CHECK(st < 0, "status %d", (int)st);
        FUZZ_CHECK(fuzz_message_ok(err.message, sizeof err.message), "bad message");
    }
}

/* The whole input from memory and from a file: the same outcome, byte for byte. */
static void parse_and_load(const uint8_t *data, size_t size, mft_scenario *sc) {
    const char *memfd_path = fuzz_as_file("fuzz_scenario", data, size);
    char *whole = fuzz_memdup(data, size);
    mft_error e1, e2;
    const mft_status s1 = mft_scenario_parse(whole, size, memfd_path, memfd_dir, NULL, 0, sc, &e1);
    free(whole);
    mft_scenario *loaded = malloc(sizeof *loaded);
    if (loaded == NULL) __builtin_trap();
    const mft_status s2 = mft_scenario_load(memfd_path, NULL, 0, loaded, &e2);
    FUZZ_CHECK(s1 == s2, "parse %d ('%s'), load %d ('%s')", (int)s1, e1.message, (int)s2,
               e2.message);
    FUZZ_CHECK(strcmp(e1.message, e2.message) == 0, "parse '%s', load '%s'", e1.message,
               e2.message);
    if (s1 == MFT_OK) {
        const char *diff = first_difference(sc, loaded);
        FUZZ_CHECK(diff == NULL, "parse and load differ in %s", diff);
        FUZZ_CHECK(strcmp(sc->source, loaded->source) == 0, "source");
    }
    free(loaded);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    mft_scenario *sc = malloc(sizeof *sc);
    if (sc == NULL) __builtin_trap();

    const uint8_t *nul = memchr(data, 0, size);
    const size_t text_len = nul ? (size_t)(nul - data) : size;
    char *overrides[MAX_OVERRIDES];
    size_t count = 0;
    parse_and_load(data, size, sc);
    if (nul != NULL) {
        const uint8_t *p = nul + 1, *const end = data + size;
        while (count < MAX_OVERRIDES && p <= end) {
            const uint8_t *q = memchr(p, 0, (size_t)(end - p));
            const uint8_t *stop = q ? q : end;
            overrides[count++] = fuzz_strndup(p, (size_t)(stop - p));
            if (q == NULL) break;
            p = q + 1;
        }
    }
    char *text = fuzz_memdup(data, text_len);
    parse_one(text, text_len, NULL, 0, sc);
    if (count > 0) parse_one(text, text_len, (const char *const *)overrides, count, sc);
    free(text);
    for (size_t i = 0; i < count; ++i) free(overrides[i]);
    free(sc);
    return 0;
}
