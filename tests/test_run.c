/* tests/test_run.c: the study as units (mft/run.h) — units computed in any order, stored and
 * assembled give the very bytes of mft_run_scenario; resuming, refusals, damaged units. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cmocka.h>

#include "mft/mft.h"
#include "support.h"

/* A rough study small enough to be quick (under valgrind too): 3 realizations × 2 loads ×
 * (elastic + 1 rate), 6 units of 2 cycles. */
static const char *const SHRINK[] = {"surface.side=3 mm", "surface.realizations=3",
                                     "protocol.max_load=20 mN, 25 mN", "protocol.velocity=2 um/s",
                                     "output.curve_points=200"};
static mft_scenario *scenario(const char *extra) {
    mft_scenario *sc = malloc(sizeof *sc);
    const char *overrides[8];
    size_t n = 0;
    for (; n < sizeof SHRINK / sizeof SHRINK[0]; ++n) overrides[n] = SHRINK[n];
    if (extra) overrides[n++] = extra;
    mft_error err = {0};
    if (sc == NULL || mft_scenario_load(MFT_SOURCE_DIR "/examples/paper/sigma5.ini", overrides,
                                        n, sc, &err) != MFT_OK)
        fail_msg("scenario: %s", err.message);
    return sc;
}

static void path_of(char *out, size_t size, const char *name) {
    snprintf(out, size, "%s/%s", support_tmp, name);
}

/* Fails unless the folders hold the same files with the same bytes. */
static void assert_same_tree(const char *a, const char *b) {
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "diff -r '%s/%s' '%s/%s' >/dev/null", support_tmp, a, support_tmp,
             b);
    if (system(cmd) != 0) fail_msg("%s and %s differ", a, b);
}

/* The reference: mft_run_scenario in one go, into `name`. */
static void run_whole(const char *name) {
    mft_scenario *sc = scenario(NULL);
    char dir[512];
    path_of(dir, sizeof dir, name);
    mft_error err = {0};
    if (mft_run_scenario(sc, dir, NULL, &err) != MFT_OK) fail_msg("run: %s", err.message);
    free(sc);
}

/* Computes (in reverse order: assembly must not care) the units not done, stores them. */
static void compute_missing(mft_study *st, size_t limit) {
    mft_error err = {0};
    size_t computed = 0;
    for (size_t u = mft_study_unit_count(st); u-- > 0 && computed < limit;) {
        if (mft_study_unit_done(st, u)) continue;
        void *blob = NULL;
        size_t size = 0;
        if (mft_study_compute_unit(st, u, NULL, NULL, &blob, &size, &err) != MFT_OK)
            fail_msg("unit %zu: %s", u, err.message);
        size_t stored = SIZE_MAX;
        if (mft_study_store_unit(st, blob, size, &stored, &err) != MFT_OK)
            fail_msg("store %zu: %s", u, err.message);
        assert_int_equal(stored, u);
        assert_true(mft_study_unit_done(st, u));
        free(blob);
        ++computed;
    }
}

static void test_units_in_any_order_equal_the_serial_run(void **state) {
    (void)state;
    run_whole("whole");
    mft_scenario *sc = scenario(NULL);
    mft_error err = {0};
    mft_study *st = mft_study_create(sc, NULL, &err);
    assert_non_null(st);
    assert_int_equal(mft_study_unit_count(st), 6);
    assert_int_equal(mft_study_unit_cycles(st), 2);
    char dir[512];
    path_of(dir, sizeof dir, "units");
    assert_int_equal(mft_study_open(st, dir, &err), MFT_OK);
    assert_string_equal(mft_study_work_dir(st), strcat(dir, ".resume"));
    /* not everything done yet: refused */
    assert_int_equal(mft_study_assemble(st, &err), MFT_ERR_INVALID);
    support_check_contains(err.message, "6 of 6 units are not done");
    compute_missing(st, SIZE_MAX);
    assert_int_equal(mft_study_cycles_done(st), 12);
    assert_int_equal(mft_study_assemble(st, &err), MFT_OK);
    mft_study_free(st);
    assert_same_tree("whole", "units");
    assert_false(support_exists(dir)); /* units.resume: removed with the results in place */
    free(sc);
}

static void test_blobs_of_another_study_or_damaged_are_refused(void **state) {
    (void)state;
    mft_scenario *sc = scenario(NULL);
    mft_error err = {0};
    const mft_run_options tighter = {.muller_tolerance = 1e-12};
    mft_study *st = mft_study_create(sc, NULL, &err), *other = mft_study_create(sc, &tighter, &err);
    assert_non_null(st);
    assert_non_null(other);
    char dir[512];
    path_of(dir, sizeof dir, "refuse");
    assert_int_equal(mft_study_open(st, dir, &err), MFT_OK);
    void *blob = NULL;
    size_t size = 0;
    assert_int_equal(mft_study_compute_unit(other, 1, NULL, NULL, &blob, &size, &err), MFT_OK);
    assert_int_equal(mft_study_store_unit(st, blob, size, NULL, &err), MFT_ERR_INVALID);
    support_check_contains(err.message, "another study");
    free(blob);
    assert_int_equal(mft_study_compute_unit(st, 1, NULL, NULL, &blob, &size, &err), MFT_OK);
    unsigned char *b = blob;
    b[size / 2] ^= 0x40; /* one bit in a curve */
    assert_int_equal(mft_study_store_unit(st, blob, size, NULL, &err), MFT_ERR_INVALID);
    support_check_contains(err.message, "checksum");
    b[size / 2] ^= 0x40;
    assert_int_equal(mft_study_store_unit(st, blob, size / 3, NULL, &err), MFT_ERR_INVALID);
    assert_int_equal(mft_study_cycles_done(st), 0);
    assert_int_equal(mft_study_store_unit(st, blob, size, NULL, &err), MFT_OK);
    assert_int_equal(mft_study_cycles_done(st), 2);
    free(blob);
    /* a unit out of range, and a callback that stops a unit */
    assert_int_equal(mft_study_compute_unit(st, 6, NULL, NULL, &blob, &size, &err),
                     MFT_ERR_INVALID);
    mft_study_free(other);
    mft_study_free(st);
    free(sc);
}

static int stop_at_once(size_t done, size_t total, void *user) {
    (void)total;
    *(size_t *)user = done;
    return 1;
}

/* Half the units, the study dropped (an interruption), then a resumed study computes the rest:
 * the finished units are not computed again and the folder equals the whole run's. */
static void test_resume_computes_only_the_rest(void **state) {
    (void)state;
    mft_scenario *sc = scenario(NULL);
    mft_error err = {0};
    char dir[512], work[600];
    path_of(dir, sizeof dir, "resumed");
    snprintf(work, sizeof work, "%s.resume", dir);
    mft_study *st = mft_study_create(sc, NULL, &err);
    assert_int_equal(mft_study_open(st, dir, &err), MFT_OK);
    compute_missing(st, 3); /* units 5, 4, 3 */
    void *blob = NULL;
    size_t size = 0, seen = 0;
    assert_int_equal(mft_study_compute_unit(st, 0, stop_at_once, &seen, &blob, &size, &err),
                     MFT_ERR_INTERRUPTED);
    assert_int_equal(seen, 1);
    assert_null(blob);
    mft_study_free(st);
    assert_false(support_exists(dir));
    assert_true(support_exists(work)); /* kept: 3 finished units */

    /* without resume (and without force) the leftover is refused, naming both ways out */
    st = mft_study_create(sc, NULL, &err);
    assert_int_equal(mft_study_open(st, dir, &err), MFT_ERR_IO);
    support_check_contains(err.message, "holds 3 finished unit(s)");
    support_check_contains(err.message, "--resume");
    support_check_contains(err.message, "--force");
    mft_study_free(st);
    assert_true(support_exists(work));

    /* resuming with another scenario is refused, naming what differs */
    mft_scenario *changed = scenario("protocol.max_load=20 mN, 30 mN");
    const mft_run_options resume = {.resume = 1};
    st = mft_study_create(changed, &resume, &err);
    assert_int_equal(mft_study_open(st, dir, &err), MFT_ERR_INVALID);
    support_check_contains(err.message, "scenario.protocol.max_load_N[1] differs");
    mft_study_free(st);
    free(changed);

    struct stat before;
    char unit5[700];
    snprintf(unit5, sizeof unit5, "%s/r2_F1.unit", work);
    assert_int_equal(stat(unit5, &before), 0);
    st = mft_study_create(sc, &resume, &err);
    assert_int_equal(mft_study_open(st, dir, &err), MFT_OK);
    assert_int_equal(mft_study_cycles_done(st), 6);
    for (size_t u = 0; u < 6; ++u) assert_int_equal(mft_study_unit_done(st, u), u >= 3);
    compute_missing(st, SIZE_MAX);
    struct stat after;
    assert_int_equal(stat(unit5, &after), 0); /* not written again */
    assert_true(after.st_ino == before.st_ino && after.st_mtime == before.st_mtime);
    assert_int_equal(mft_study_assemble(st, &err), MFT_OK);
    mft_study_free(st);
    assert_same_tree("whole", "resumed");
    assert_false(support_exists(work));

    /* force discards a leftover and starts afresh */
    st = mft_study_create(sc, NULL, &err);
    path_of(dir, sizeof dir, "forced");
    assert_int_equal(mft_study_open(st, dir, &err), MFT_OK);
    compute_missing(st, 2);
    mft_study_free(st);
    const mft_run_options force = {.force = 1};
    st = mft_study_create(sc, &force, &err);
    assert_int_equal(mft_study_open(st, dir, &err), MFT_OK);
    assert_int_equal(mft_study_cycles_done(st), 0);
    mft_study_free(st); /* nothing done: the work folder goes too */
    snprintf(work, sizeof work, "%s.resume", dir);
    assert_false(support_exists(work));
    free(sc);
}

/* A unit file damaged on disk: assembly refuses it, removes it, and a resume recomputes it. */
static void test_damaged_unit_file_is_recomputed(void **state) {
    (void)state;
    mft_scenario *sc = scenario(NULL);
    mft_error err = {0};
    char dir[512], unit[700];
    path_of(dir, sizeof dir, "damaged");
    mft_study *st = mft_study_create(sc, NULL, &err);
    assert_int_equal(mft_study_open(st, dir, &err), MFT_OK);
    compute_missing(st, SIZE_MAX);
    snprintf(unit, sizeof unit, "%s.resume/r1_F0.unit", dir);
    FILE *f = fopen(unit, "r+b");
    assert_non_null(f);
    fseek(f, 200, SEEK_SET);
    const int c = fgetc(f);
    fseek(f, 200, SEEK_SET);
    fputc(c ^ 1, f);
    fclose(f);
    assert_int_equal(mft_study_assemble(st, &err), MFT_ERR_IO);
    support_check_contains(err.message, "r1_F0.unit is damaged");
    support_check_contains(err.message, "--resume");
    assert_false(support_exists(unit));
    assert_false(mft_study_unit_done(st, 2));
    assert_false(support_exists(dir));
    mft_study_free(st);
    const mft_run_options resume = {.resume = 1};
    assert_int_equal(mft_run_scenario(sc, dir, &resume, &err), MFT_OK);
    assert_same_tree("whole", "damaged");
    free(sc);
}

/* A unit computed as the one part of a split (no block sum: it adds its blocks itself) is the
 * same blob as the unit computed alone; another block size is another study (its blobs are
 * refused), as its results differ in the last bits. */
static void test_split_unit_and_block_size(void **state) {
    (void)state;
    mft_scenario *sc = scenario(NULL);
    mft_error err = {0};
    const mft_run_options small_blocks = {.block_asperities = 16};
    mft_study *st = mft_study_create(sc, NULL, &err), *other = mft_study_create(sc, &small_blocks, &err);
    assert_non_null(st);
    assert_non_null(other);
    assert_true(mft_study_asperities(st) > 16);
    void *alone = NULL, *part = NULL, *blocks = NULL;
    size_t n_alone = 0, n_part = 0, n_blocks = 0;
    const mft_contact_split one = {0, 1, 0, NULL, NULL};
    assert_int_equal(mft_study_compute_unit(st, 2, NULL, NULL, &alone, &n_alone, &err), MFT_OK);
    assert_int_equal(mft_study_compute_unit_split(st, 2, &one, NULL, NULL, &part, &n_part, &err),
                     MFT_OK);
    assert_int_equal(n_alone, n_part);
    assert_memory_equal(alone, part, n_alone);
    assert_int_equal(mft_study_compute_unit_split(st, 2, NULL, NULL, NULL, &blocks, &n_blocks, &err),
                     MFT_ERR_INVALID);
    char dir[512];
    path_of(dir, sizeof dir, "blocks");
    assert_int_equal(mft_study_open(st, dir, &err), MFT_OK);
    assert_int_equal(mft_study_compute_unit(other, 2, NULL, NULL, &blocks, &n_blocks, &err), MFT_OK);
    assert_int_equal(mft_study_store_unit(st, blocks, n_blocks, NULL, &err), MFT_ERR_INVALID);
    support_check_contains(err.message, "another study");
    free(alone);
    free(part);
    free(blocks);
    mft_study_free(st);
    mft_study_free(other);
    free(sc);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_units_in_any_order_equal_the_serial_run),
        cmocka_unit_test(test_blobs_of_another_study_or_damaged_are_refused),
        cmocka_unit_test(test_resume_computes_only_the_rest),
        cmocka_unit_test(test_damaged_unit_file_is_recomputed),
        cmocka_unit_test(test_split_unit_and_block_size),
    };
    return cmocka_run_group_tests(tests, support_tmp_setup, support_tmp_teardown);
}
