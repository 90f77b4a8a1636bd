/* tests/test_fit_cli.c: `mft fit` end to end — each subcommand on small data files in a
 * temporary folder: exit status, the JSON contract, --write-scenario read back, figures (or the
 * message when gnuplot is missing), and the usage and data errors. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>

#include "mft/mft.h"
#include "support.h"

#define PI 3.14159265358979323846
#define SMOOTH_INI MFT_SOURCE_DIR "/examples/paper/smooth.ini"

/* `ENV mft ARGS` run in the temporary folder */
static int run_mft_env(const char *env, const char *args, char *out, size_t out_size) {
    return support_run_mft(support_tmp, env, args, out, out_size);
}

static int run_mft(const char *args, char *out, size_t out_size) {
    return run_mft_env("", args, out, out_size);
}

static void write_file(const char *name, const char *text) {
    char path[512];
    snprintf(path, sizeof path, "%s/%s", support_tmp, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static int exists(const char *name) {
    char path[512];
    struct stat st;
    snprintf(path, sizeof path, "%s/%s", support_tmp, name);
    return stat(path, &st) == 0 && st.st_size > 0;
}

static cJSON *read_json(const char *name) {
    char path[512];
    snprintf(path, sizeof path, "%s/%s", support_tmp, name);
    FILE *f = fopen(path, "r");
    if (f == NULL) fail_msg("%s was not written", name);
    static char buf[1 << 16];
    const size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = '\0';
    fclose(f);
    cJSON *root = cJSON_Parse(buf);
    if (root == NULL) fail_msg("%s is not JSON", name);
    return root;
}

static double num(const cJSON *o, const char *key) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(v)) fail_msg("'%s' is not a number", key);
    return v->valuedouble;
}

/* The contract: parameters {NAME: {value, std_error}} with exactly the names given,
 * residual_norm, points, converged true. Returns the parameters object. */
static const cJSON *check_contract(const cJSON *root, const char *const *names, int count,
                                   int points) {
    const cJSON *params = cJSON_GetObjectItemCaseSensitive(root, "parameters");
    assert_true(cJSON_IsObject(params));
    assert_int_equal(cJSON_GetArraySize(params), count);
    for (int i = 0; i < count; ++i) {
        const cJSON *p = cJSON_GetObjectItemCaseSensitive(params, names[i]);
        if (!cJSON_IsObject(p)) fail_msg("parameters.%s missing", names[i]);
        assert_true(num(p, "value") > 0.0);
        assert_true(num(p, "std_error") >= 0.0);
    }
    assert_true(num(root, "residual_norm") >= 0.0);
    assert_int_equal((int)num(root, "points"), points);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(root, "converged")));
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(root, "residuals")),
                     points);
    return params;
}

static double param(const cJSON *params, const char *name, const char *field) {
    return num(cJSON_GetObjectItemCaseSensitive(params, name), field);
}

/* Exact JKR data for the paper's material on the 70 mm lens. */
static void write_jkr_data(const char *name) {
    const double R = 0.07, E = 0.83e6, dg = 0.037, F0 = 1.5 * PI * R * dg;
    char text[4096];
    size_t used = (size_t)snprintf(text, sizeof text, "force_N,contact_radius_m\n");
    for (int i = 0; i < 10; ++i) {
        const double F = F0 * (-0.8 + 2.8 * i / 9.0);
        used += (size_t)snprintf(text + used, sizeof text - used, "%.17g,%.17g\n", F,
                                 mft_fit_jkr_contact_radius_m(R, E, dg, F));
    }
    write_file(name, text);
}

static void test_help(void **state) {
    (void)state;
    char out[16384];
    assert_int_equal(run_mft("--help", out, sizeof out), 0);
    support_check_contains(out, "fit jkr|gent-schultz|rate");
    assert_int_equal(run_mft("fit --help", out, sizeof out), 0);
    support_check_contains(out, "mft fit rate DATA.csv SCENARIO");
    const char *subs[][2] = {{"jkr", "force_N,contact_radius_m"},
                             {"gent-schultz", "velocity_m_s,energy_release_rate_J_m2"},
                             {"rate", "velocity_m_s,pull_off_N"}};
    for (int k = 0; k < 3; ++k) {
        char args[128];
        snprintf(args, sizeof args, "fit %s --help", subs[k][0]);
        assert_int_equal(run_mft(args, out, sizeof out), 0);
        support_check_contains(out, subs[k][1]);
    }
    assert_int_equal(run_mft("fit", out, sizeof out), 2);
    assert_int_equal(run_mft("fit frobnicate x.csv", out, sizeof out), 2);
    support_check_contains(out, "unknown fit 'frobnicate'");
}

static void test_jkr_end_to_end(void **state) {
    (void)state;
    char out[16384], args[2048];
    write_jkr_data("jkr.csv");
    snprintf(args, sizeof args,
             "fit jkr jkr.csv --radius 70mm --json jkr.json --scenario '%s' "
             "--write-scenario fitted.ini",
             SMOOTH_INI);
    if (run_mft(args, out, sizeof out) != 0) fail_msg("%s", out);
    support_check_contains(out, "E* = 0.83");
    support_check_contains(out, "MPa, Δγ0 = 37.0");
    support_check_contains(out, "10 points");
    cJSON *root = read_json("jkr.json");
    static const char *const names[] = {"reduced_modulus_Pa", "work_of_adhesion_J_m2"};
    const cJSON *params = check_contract(root, names, 2, 10);
    const double E = param(params, "reduced_modulus_Pa", "value");
    const double dg = param(params, "work_of_adhesion_J_m2", "value");
    support_assert_rel(E, 0.83e6, 1e-8, "E* from the CLI");
    support_assert_rel(dg, 0.037, 1e-8, "work of adhesion from the CLI");
    cJSON_Delete(root);
    /* the written scenario loads and carries the fitted values, the rest of the base kept */
    char path[512];
    snprintf(path, sizeof path, "%s/fitted.ini", support_tmp);
    mft_scenario *sc = malloc(sizeof *sc);
    assert_non_null(sc);
    mft_error err;
    if (mft_scenario_load(path, NULL, 0, sc, &err) != MFT_OK) fail_msg("%s", err.message);
    assert_true(sc->material.reduced_modulus_Pa == E);
    assert_true(sc->material.work_of_adhesion_J_m2 == dg);
    assert_true(sc->material.gent_schultz_c == 31.0 && sc->material.gent_schultz_n == 0.25);
    assert_true(sc->indenter_radius_m == 0.07);
    assert_int_equal(sc->protocol.velocity_count, 3);
    free(sc);
}

static void test_gs_end_to_end(void **state) {
    (void)state;
    char text[4096], out[16384];
    size_t used = (size_t)snprintf(text, sizeof text, "velocity_m_s,energy_release_rate_J_m2\n");
    for (int i = 0; i < 11; ++i) {
        const double v = 1e-9 * pow(10.0, 0.5 * i);
        used += (size_t)snprintf(text + used, sizeof text - used, "%.17g,%.17g\n", v,
                                 mft_fit_gent_schultz_G_J_m2(0.037, 31.0, 0.25, v));
    }
    write_file("gs.csv", text);
    /* Δγ0 given (with a unit) */
    if (run_mft("fit gent-schultz gs.csv --work-of-adhesion 0.037J/m^2 --json gs2.json", out,
                sizeof out) != 0)
        fail_msg("%s", out);
    support_check_contains(out, "given");
    cJSON *root = read_json("gs2.json");
    static const char *const two[] = {"gent_schultz_c", "gent_schultz_n"};
    const cJSON *params = check_contract(root, two, 2, 11);
    support_assert_rel(param(params, "gent_schultz_c", "value"), 31.0, 1e-8, "c");
    support_assert_rel(param(params, "gent_schultz_n", "value"), 0.25, 1e-8, "n");
    cJSON_Delete(root);
    /* Δγ0 fitted, and a scenario written from the paper's */
    char args[2048];
    snprintf(args, sizeof args,
             "fit gent-schultz gs.csv --json gs3.json --scenario '%s' --write-scenario gs.ini",
             SMOOTH_INI);
    if (run_mft(args, out, sizeof out) != 0) fail_msg("%s", out);
    root = read_json("gs3.json");
    static const char *const three[] = {"gent_schultz_c", "gent_schultz_n",
                                        "work_of_adhesion_J_m2"};
    params = check_contract(root, three, 3, 11);
    support_assert_rel(param(params, "work_of_adhesion_J_m2", "value"), 0.037, 1e-8, "fitted dg0");
    char path[512];
    snprintf(path, sizeof path, "%s/gs.ini", support_tmp);
    mft_scenario *sc = malloc(sizeof *sc);
    assert_non_null(sc);
    mft_error err;
    if (mft_scenario_load(path, NULL, 0, sc, &err) != MFT_OK) fail_msg("%s", err.message);
    assert_true(sc->material.gent_schultz_c == param(params, "gent_schultz_c", "value"));
    assert_true(sc->material.gent_schultz_n == param(params, "gent_schultz_n", "value"));
    assert_true(sc->material.work_of_adhesion_J_m2 ==
                param(params, "work_of_adhesion_J_m2", "value"));
    free(sc);
    cJSON_Delete(root);
}

/* Pull-offs from `mft run` itself on the smooth paper scenario, fitted from c = 10, n = 0.4. */
static void test_rate_end_to_end(void **state) {
    (void)state;
    char out[16384], args[4096];
    snprintf(args, sizeof args,
             "run '%s' -q -o run --set protocol.unloading=viscoelastic "
             "--set 'protocol.velocity=2e-8, 2e-7, 2e-6, 2e-5, 2e-4'",
             SMOOTH_INI);
    if (run_mft(args, out, sizeof out) != 0) fail_msg("%s", out);
    cJSON *summary = read_json("run/summary.json");
    char text[4096];
    size_t used = (size_t)snprintf(text, sizeof text, "velocity_m_s,pull_off_N\n");
    const cJSON *run;
    int count = 0;
    cJSON_ArrayForEach(run, cJSON_GetObjectItemCaseSensitive(summary, "runs")) {
        used += (size_t)snprintf(text + used, sizeof text - used, "%.17g,%.17g\n",
                                 num(run, "velocity_m_s"), num(run, "pull_off_N"));
        ++count;
    }
    cJSON_Delete(summary);
    assert_int_equal(count, 5);
    write_file("rate.csv", text);
    snprintf(args, sizeof args,
             "fit rate rate.csv '%s' --set material.gent_schultz_c=10 "
             "--set material.gent_schultz_n=0.4 --json rate.json --write-scenario rate.ini",
             SMOOTH_INI);
    if (run_mft(args, out, sizeof out) != 0) fail_msg("%s", out);
    /* the printed value (12 digits) is the data's c = 31 to the fit's precision */
    const char *printed = strstr(out, "c = ");
    assert_non_null(printed);
    assert_true(fabs(strtod(printed + 4, NULL) - 31.0) < 31.0 * 1e-6);
    cJSON *root = read_json("rate.json");
    static const char *const two[] = {"gent_schultz_c", "gent_schultz_n"};
    const cJSON *params = check_contract(root, two, 2, 5);
    const double c = param(params, "gent_schultz_c", "value");
    const double n = param(params, "gent_schultz_n", "value");
    support_assert_rel(c, 31.0, 1e-8, "c from mft run's pull-offs");
    support_assert_rel(n, 0.25, 1e-8, "n from mft run's pull-offs");
    cJSON_Delete(root);
    char path[512];
    snprintf(path, sizeof path, "%s/rate.ini", support_tmp);
    mft_scenario *sc = malloc(sizeof *sc);
    assert_non_null(sc);
    mft_error err;
    if (mft_scenario_load(path, NULL, 0, sc, &err) != MFT_OK) fail_msg("%s", err.message);
    assert_true(sc->material.gent_schultz_c == c && sc->material.gent_schultz_n == n);
    assert_true(sc->material.reduced_modulus_Pa == 0.83e6);
    assert_true(sc->protocol.velocity_factor == 0.8);
    free(sc);
    /* pull-offs decreasing with the rate: no fit, a clear message, exit 1, no JSON */
    write_file("down.csv", "velocity_m_s,pull_off_N\n1e-7,0.06\n1e-6,0.05\n1e-5,0.04\n"
                           "1e-4,0.03\n");
    snprintf(args, sizeof args, "fit rate down.csv '%s' --json down.json", SMOOTH_INI);
    assert_int_equal(run_mft(args, out, sizeof out), 1);
    support_check_contains(out, "did not converge");
    support_check_contains(out, "pull-off grows with the velocity");
    assert_false(exists("down.json"));
}

/* --plot: a PNG and a PDF with gnuplot, and the .dat and .gp beside them; without gnuplot on
 * PATH, exit 1 with a message, everything else written. */
static void test_figures(void **state) {
    (void)state;
    char out[16384];
    write_jkr_data("fig.csv");
    const int have_gnuplot = system("command -v gnuplot >/dev/null 2>&1") == 0;
    const int rc = run_mft("fit jkr fig.csv --radius 0.07 --plot jkr.png --json fig.json", out,
                           sizeof out);
    assert_true(exists("jkr.dat") && exists("jkr.gp") && exists("fig.json"));
    if (have_gnuplot) {
        if (rc != 0) fail_msg("%s", out);
        char path[512];
        snprintf(path, sizeof path, "%s/jkr.png", support_tmp);
        FILE *f = fopen(path, "rb");
        assert_non_null(f);
        unsigned char magic[4] = {0};
        assert_int_equal(fread(magic, 1, 4, f), 4);
        fclose(f);
        assert_memory_equal(magic, "\x89PNG", 4);
        assert_true(exists("jkr.pdf"));
    } else {
        assert_int_equal(rc, 1);
        support_check_contains(out, "gnuplot");
    }
    /* gnuplot hidden from PATH */
    const int rc2 = run_mft_env("PATH=/nonexistent", "fit jkr fig.csv --radius 70mm --plot "
                                "nogp.png --json nogp.json", out, sizeof out);
    assert_int_equal(rc2, 1);
    support_check_contains(out, "gnuplot was not found");
    assert_true(exists("nogp.json") && exists("nogp.dat") && exists("nogp.gp"));
    assert_false(exists("nogp.png"));
}

static void test_usage_errors(void **state) {
    (void)state;
    char out[16384];
    write_jkr_data("u.csv");
    assert_int_equal(run_mft("fit jkr u.csv", out, sizeof out), 2);
    support_check_contains(out, "--radius R is required");
    assert_int_equal(run_mft("fit jkr u.csv --radius", out, sizeof out), 2);
    support_check_contains(out, "--radius needs a value");
    assert_int_equal(run_mft("fit jkr u.csv --radius 70N", out, sizeof out), 2);
    support_check_contains(out, "unit 'N' is not a length");
    assert_int_equal(run_mft("fit jkr u.csv --radius 70mm --bogus", out, sizeof out), 2);
    support_check_contains(out, "unknown option '--bogus'");
    assert_int_equal(run_mft("fit jkr u.csv --radius 70mm --write-scenario x.ini", out,
                             sizeof out),
                     2);
    support_check_contains(out, "--write-scenario needs --scenario BASE.ini");
    assert_int_equal(run_mft("fit jkr u.csv --radius 70mm --plot x.jpg", out, sizeof out), 2);
    support_check_contains(out, "ending in .png");
    assert_int_equal(run_mft("fit gent-schultz", out, sizeof out), 2);
    support_check_contains(out, "no data file");
    assert_int_equal(run_mft("fit gent-schultz u.csv --work-of-adhesion 3m", out, sizeof out), 2);
    assert_int_equal(run_mft("fit rate u.csv", out, sizeof out), 2);
    support_check_contains(out, "no scenario file");
    assert_int_equal(run_mft("fit rate u.csv s.ini --scenario b.ini", out, sizeof out), 2);
}

/* Bad data: exit 1, the message names file:line; nothing written. */
static void test_data_errors(void **state) {
    (void)state;
    char out[16384];
    write_file("nan.csv", "force_N,contact_radius_m\n0.001,1e-3\n0.002,nan\n0.003,1.2e-3\n");
    assert_int_equal(run_mft("fit jkr nan.csv --radius 70mm --json nan.json", out, sizeof out),
                     1);
    support_check_contains(out, "nan.csv:3: contact_radius_m = 'nan' is not a finite number");
    assert_false(exists("nan.json"));
    write_file("dup.csv", "velocity_m_s,energy_release_rate_J_m2\n1e-6,0.05\n1e-5,0.06\n"
                          "1e-6,0.07\n1e-4,0.08\n");
    assert_int_equal(run_mft("fit gent-schultz dup.csv", out, sizeof out), 1);
    support_check_contains(out, "dup.csv:4: duplicate row: velocity_m_s = 1e-06 is also at line 2");
    write_file("neg.csv", "velocity_m_s,pull_off_N\n1e-6,0.05\n-1e-5,0.06\n1e-4,0.08\n");
    char args[1024];
    snprintf(args, sizeof args, "fit rate neg.csv '%s'", SMOOTH_INI);
    assert_int_equal(run_mft(args, out, sizeof out), 1);
    support_check_contains(out, "neg.csv:3: velocity_m_s = -1e-5 must be > 0");
    write_file("hdr.csv", "velocity,G\n1e-6,0.05\n");
    assert_int_equal(run_mft("fit gent-schultz hdr.csv", out, sizeof out), 1);
    support_check_contains(out, "hdr.csv:1: header 'velocity,G'");
    write_file("few.csv", "velocity_m_s,energy_release_rate_J_m2\n1e-6,0.05\n1e-5,0.06\n"
                          "1e-4,0.08\n");
    assert_int_equal(run_mft("fit gent-schultz few.csv", out, sizeof out), 1);
    support_check_contains(out, "few.csv: 3 data points, but this fit needs at least 4");
    assert_int_equal(run_mft("fit jkr missing.csv --radius 70mm", out, sizeof out), 1);
    support_check_contains(out, "missing.csv: cannot open");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help),
        cmocka_unit_test(test_jkr_end_to_end),
        cmocka_unit_test(test_gs_end_to_end),
        cmocka_unit_test(test_rate_end_to_end),
        cmocka_unit_test(test_figures),
        cmocka_unit_test(test_usage_errors),
        cmocka_unit_test(test_data_errors),
    };
    return cmocka_run_group_tests(tests, support_tmp_setup, support_tmp_teardown);
}
