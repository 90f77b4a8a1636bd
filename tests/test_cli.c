/* tests/test_cli.c: the mft command end to end — outputs, contract, errors. */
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

#include "support.h"

#define PI 3.14159265358979323846

/* `ENV mft ARGS` from the source tree */
static int run_env(const char *env, const char *args, char *out, size_t out_size) {
    return support_run_mft(NULL, env, args, out, out_size);
}

static int run_mft(const char *args, char *out, size_t out_size) {
    return support_run_mft(NULL, "", args, out, out_size);
}

static double num(const cJSON *o, const char *key) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(v)) fail_msg("'%s' is not a number", key);
    return v->valuedouble;
}

static void test_help_and_version(void **state) {
    (void)state;
    char out[8192];
    assert_int_equal(run_mft("--version", out, sizeof out), 0);
    assert_non_null(strstr(out, "mft 0."));
    assert_int_equal(run_mft("--help", out, sizeof out), 0);
    assert_non_null(strstr(out, "run SCENARIO"));
    assert_int_equal(run_mft("run --help", out, sizeof out), 0);
    assert_non_null(strstr(out, "summary.json"));
    assert_non_null(strstr(out, "--resume"));
    assert_non_null(strstr(out, "mpirun -n N mft run"));
    assert_int_equal(run_mft("frobnicate", out, sizeof out), 2);
    assert_non_null(strstr(out, "unknown command"));
    assert_int_equal(run_mft("run examples/paper/smooth.ini --bogus", out, sizeof out), 2);
    assert_non_null(strstr(out, "--bogus"));
    assert_int_equal(run_mft("run", out, sizeof out), 2);
}

/* The smooth paper scenario: the output contract and its numbers. */
static void test_run_smooth_scenario(void **state) {
    (void)state;
    char args[1024], out[8192], path[1024];
    snprintf(args, sizeof args, "run examples/paper/smooth.ini -o '%s/res'", support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    snprintf(path, sizeof path, "%s/res/summary.json", support_tmp);
    char *text = support_read_file(path);
    assert_non_null(text);
    cJSON *root = cJSON_Parse(text);
    free(text);
    assert_non_null(root);
    assert_true(cJSON_IsString(cJSON_GetObjectItem(root, "mft_version")));
    const cJSON *sc = cJSON_GetObjectItem(root, "scenario");
    const double R = num(cJSON_GetObjectItem(sc, "indenter"), "radius_m");
    const double E = num(cJSON_GetObjectItem(sc, "material"), "reduced_modulus_Pa");
    const double dg = num(cJSON_GetObjectItem(sc, "material"), "work_of_adhesion_J_m2");
    assert_true(fabs(R - 0.07) < 1e-15 && fabs(E - 0.83e6) < 1e-6 && fabs(dg - 0.037) < 1e-15);
    const cJSON *ref = cJSON_GetObjectItem(root, "reference");
    const double F0 = num(ref, "pull_off_jkr_N"), eah = num(ref, "eah_smooth_J");
    assert_true(fabs(F0 - 1.5 * PI * R * dg) < 1e-15);
    /* EAH = 0.7722405329 F0 δ0 with δ0 = a0²/(3R), a0³ = 9πΔγR²/(2E*) */
    const double a0 = cbrt(9.0 * PI * dg * R * R / (2.0 * E));
    assert_true(fabs(eah - 0.7722405329 * F0 * a0 * a0 / (3 * R)) < 1e-9 * eah);

    const cJSON *runs = cJSON_GetObjectItem(root, "runs");
    assert_int_equal(cJSON_GetArraySize(runs), 4); /* elastic + 3 velocities */
    double prev = 0.0;
    const cJSON *run;
    int elastic = 0;
    cJSON_ArrayForEach(run, runs) {
        const char *mode = cJSON_GetObjectItem(run, "unloading")->valuestring;
        assert_true(fabs(num(run, "max_load_N") - 0.025) < 1e-15);
        assert_int_equal((int)num(run, "contacts_at_max"), 1);
        const cJSON *probe = cJSON_GetObjectItem(run, "probe");
        assert_true(fabs(num(probe, "area_m2") - num(probe, "smooth_area_m2")) <
                    1e-12 * num(probe, "area_m2"));
        if (strcmp(mode, "elastic") == 0) {
            ++elastic;
            assert_true(cJSON_IsNull(cJSON_GetObjectItem(run, "beta")));
            assert_true(cJSON_IsNull(cJSON_GetObjectItem(run, "velocity_m_s")));
            assert_true(fabs(num(run, "pull_off_N") - F0) < 1e-12 * F0);
            assert_true(fabs(num(run, "hysteresis_J") - eah) < 1e-12 * eah);
        } else {
            assert_string_equal(mode, "viscoelastic");
            assert_true(num(run, "beta") > 0.0);
            assert_true(num(run, "pull_off_N") > prev); /* velocities listed increasing */
            prev = num(run, "pull_off_N");
            assert_true(num(run, "hysteresis_J") > eah);
        }
        snprintf(path, sizeof path, "%s/res/%s", support_tmp,
                 cJSON_GetObjectItem(run, "curve_csv")->valuestring);
        char *csv = support_read_file(path);
        assert_non_null(csv);
        assert_memory_equal(csv, "phase,delta_m,force_N,area_m2,contact_line_m,contacts\n", 54);
        assert_non_null(strstr(csv, "\nloading,"));
        assert_non_null(strstr(csv, "\nunloading,"));
        free(csv);
    }
    assert_int_equal(elastic, 1);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(root, "statistics")), 4);
    const cJSON *st = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "statistics"), 0);
    assert_true(num(cJSON_GetObjectItem(st, "pull_off_N"), "std") == 0.0); /* 1 realization */
    cJSON_Delete(root);
    /* no temporary files left behind */
    snprintf(args, sizeof args, "find '%s/res' -name '*.tmp.*' | wc -l", support_tmp);
    FILE *p = popen(args, "r");
    int count = -1;
    assert_int_equal(fscanf(p, "%d", &count), 1);
    pclose(p);
    assert_int_equal(count, 0);
}

static void test_set_override(void **state) {
    (void)state;
    char args[1024], out[8192], path[1024];
    snprintf(args, sizeof args,
             "run examples/paper/smooth.ini -q -o '%s/ov' --set protocol.max_load='12 mN' "
             "--set protocol.unloading=elastic --set output.probe_load='10 mN'",
             support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    snprintf(path, sizeof path, "%s/ov/summary.json", support_tmp);
    char *text = support_read_file(path);
    cJSON *root = cJSON_Parse(text);
    free(text);
    const cJSON *runs = cJSON_GetObjectItem(root, "runs");
    assert_int_equal(cJSON_GetArraySize(runs), 1);
    assert_true(fabs(num(cJSON_GetArrayItem(runs, 0), "max_load_N") - 0.012) < 1e-15);
    cJSON_Delete(root);
    /* a probe above the maximum load is refused, naming both */
    snprintf(args, sizeof args,
             "run examples/paper/smooth.ini -q -o '%s/ov2' --set protocol.max_load='12 mN'", support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 1);
    assert_non_null(strstr(out, "probe_load = 0.02 N exceeds [protocol] max_load = 0.012 N"));
    snprintf(path, sizeof path, "%s/ov2", support_tmp);
    assert_false(support_exists(path)); /* refused before anything is written */
}

/* A bad scenario: non-zero exit, a message naming file, line and key, and no summary. */
static void test_bad_scenario(void **state) {
    (void)state;
    char path[1024], args[2048], out[8192];
    snprintf(path, sizeof path, "%s/bad.ini", support_tmp);
    FILE *f = fopen(path, "w");
    fputs("[material]\nreduced_modulus = 0.83 MPa\nwork_of_adhesion = 0.037 J/m^2\n"
          "gent_schultz_c = 31\ngent_schultz_n = 0.25\n[indenter]\nradius = 3 N\n"
          "[protocol]\nmax_load = 25 mN\nunloading = elastic\n",
          f);
    fclose(f);
    snprintf(args, sizeof args, "run '%s' -o '%s/badres'", path, support_tmp);
    assert_int_not_equal(run_mft(args, out, sizeof out), 0);
    assert_non_null(strstr(out, "bad.ini:7"));
    assert_non_null(strstr(out, "radius"));
    snprintf(path, sizeof path, "%s/badres", support_tmp);
    assert_false(support_exists(path));
    snprintf(args, sizeof args, "run '%s/missing.ini' -o '%s/x'", support_tmp, support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 1);
    assert_non_null(strstr(out, "missing.ini"));
}

/* A rough scenario (sigma5, shrunk for speed): surfaces, statistics over realizations, the
 * elastic/viscous split, mean curves; and byte-identical outputs for 1 and 2 threads. */
static void test_run_rough_scenario(void **state) {
    (void)state;
    char args[2048], out[8192], path[1024];
    const char *shrink = "--set surface.side='5 mm' --set surface.realizations=3 -q";
    snprintf(args, sizeof args, "run examples/paper/sigma5.ini %s -o '%s/t1'", shrink, support_tmp);
    assert_int_equal(run_env("OMP_NUM_THREADS=1", args, out, sizeof out), 0);
    snprintf(args, sizeof args, "run examples/paper/sigma5.ini %s -o '%s/t2'", shrink, support_tmp);
    assert_int_equal(run_env("OMP_NUM_THREADS=2", args, out, sizeof out), 0);
    snprintf(args, sizeof args, "diff -r '%s/t1' '%s/t2' >/dev/null", support_tmp, support_tmp);
    assert_int_equal(system(args), 0);
    /* and with the Muller paths streamed instead of kept */
    snprintf(args, sizeof args, "run examples/paper/sigma5.ini %s --path-memory 0 -o '%s/t3'",
             shrink, support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    snprintf(args, sizeof args, "diff -r '%s/t1' '%s/t3' >/dev/null", support_tmp, support_tmp);
    assert_int_equal(system(args), 0);

    snprintf(path, sizeof path, "%s/t1/summary.json", support_tmp);
    char *text = support_read_file(path);
    cJSON *root = cJSON_Parse(text);
    free(text);
    assert_non_null(root);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(root, "runs")), 12);
    const cJSON *run;
    cJSON_ArrayForEach(run, cJSON_GetObjectItem(root, "runs")) {
        const int visco = strcmp(cJSON_GetObjectItem(run, "unloading")->valuestring, "viscoelastic") == 0;
        const cJSON *hv = cJSON_GetObjectItem(run, "hysteresis_viscous_J");
        const cJSON *paths = cJSON_GetObjectItem(run, "muller_paths");
        if (visco) {
            assert_true(fabs(num(run, "hysteresis_J") - num(run, "hysteresis_elastic_J") -
                             num(run, "hysteresis_viscous_J")) < 1e-12 * num(run, "hysteresis_J"));
            assert_true(num(run, "hysteresis_viscous_J") > num(run, "hysteresis_elastic_J"));
            /* too few contacts for a table (auto): each path integrated */
            assert_true(cJSON_IsString(paths));
            assert_string_equal(paths->valuestring, "integrated");
            assert_true(num(run, "muller_table_paths") == 0.0);
            assert_true(num(run, "muller_integration_steps") > 10.0 * num(run, "contacts_at_max"));
        } else {
            assert_true(cJSON_IsNull(hv));
            assert_true(cJSON_IsNull(paths));
            assert_true(cJSON_IsNull(cJSON_GetObjectItem(run, "muller_integration_steps")));
        }
        assert_true(num(run, "contacts_at_max") > 5);
    }
    const cJSON *st;
    int count = 0;
    cJSON_ArrayForEach(st, cJSON_GetObjectItem(root, "statistics")) {
        ++count;
        assert_int_equal((int)num(st, "realizations"), 3);
        assert_true(num(cJSON_GetObjectItem(st, "pull_off_N"), "std") > 0.0);
        assert_true(num(cJSON_GetObjectItem(st, "area_at_max_m2"), "std") > 0.0);
        snprintf(path, sizeof path, "%s/t1/%s", support_tmp,
                 cJSON_GetObjectItem(st, "mean_curve_csv")->valuestring);
        char *csv = support_read_file(path);
        assert_non_null(csv);
        assert_non_null(strstr(csv, "phase,delta_minus_max_m,force_mean_N,force_std_N,"));
        free(csv);
    }
    assert_int_equal(count, 4);
    cJSON_Delete(root);
    for (int k = 0; k < 3; ++k) {
        snprintf(path, sizeof path, "%s/t1/surfaces/r%d.csv", support_tmp, k);
        assert_true(support_exists(path));
    }
    /* mft surface writes the same file as the run did */
    snprintf(args, sizeof args, "surface examples/paper/sigma5.ini %s --realization 2 -o '%s/s2.csv'",
             shrink, support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    snprintf(args, sizeof args, "cmp -s '%s/s2.csv' '%s/t1/surfaces/r2.csv'", support_tmp, support_tmp);
    assert_int_equal(system(args), 0);
    /* and a run on that file as [surface] kind = file gives realization 2's results */
    snprintf(args, sizeof args,
             "run examples/paper/sigma5.ini -q --set surface.kind=file --set surface.file='%s/s2.csv' "
             "--set surface.realizations=1 -o '%s/f'", support_tmp, support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    snprintf(path, sizeof path, "%s/f/summary.json", support_tmp);
    text = support_read_file(path);
    cJSON *from_file = cJSON_Parse(text);
    free(text);
    snprintf(path, sizeof path, "%s/t1/summary.json", support_tmp);
    text = support_read_file(path);
    root = cJSON_Parse(text);
    free(text);
    int compared = 0;
    const cJSON *r2;
    cJSON_ArrayForEach(r2, cJSON_GetObjectItem(root, "runs")) {
        if ((int)num(r2, "realization") != 2) continue;
        const cJSON *rf;
        cJSON_ArrayForEach(rf, cJSON_GetObjectItem(from_file, "runs")) {
            if (strcmp(cJSON_GetObjectItem(rf, "curve_csv")->valuestring + 10,
                       cJSON_GetObjectItem(r2, "curve_csv")->valuestring + 10) != 0)
                continue; /* same load and unloading: r0_F0_x vs r2_F0_x */
            assert_true(num(rf, "pull_off_N") == num(r2, "pull_off_N"));
            assert_true(num(rf, "hysteresis_J") == num(r2, "hysteresis_J"));
            ++compared;
        }
    }
    assert_int_equal(compared, 4);
    cJSON_Delete(root);
    cJSON_Delete(from_file);
}

/* mft plot on a run folder: every figure as PNG and PDF, and its script; without gnuplot on
 * PATH a clear message and a non-zero exit, the scripts written anyway. */
/* --paths tabulated: summary.json says the paths came from a table, how many paths the table
 * integrated, and that no contact's own path was; its results within the tolerance's reach of
 * --paths direct. */
static void test_run_paths_reported(void **state) {
    (void)state;
    char args[2048], out[8192], path[1024];
    const char *shrink = "--set surface.side='5 mm' --set protocol.unloading=viscoelastic -q";
    cJSON *runs[2];
    const char *modes[2] = {"tabulated", "direct"};
    for (int m = 0; m < 2; ++m) {
        snprintf(args, sizeof args, "run examples/paper/sigma5.ini %s --paths %s -o '%s/pm%d'",
                 shrink, modes[m], support_tmp, m);
        assert_int_equal(run_mft(args, out, sizeof out), 0);
        snprintf(path, sizeof path, "%s/pm%d/summary.json", support_tmp, m);
        char *text = support_read_file(path);
        runs[m] = cJSON_Parse(text);
        free(text);
        assert_non_null(runs[m]);
    }
    const cJSON *t = cJSON_GetArrayItem(cJSON_GetObjectItem(runs[0], "runs"), 0);
    const cJSON *d = cJSON_GetArrayItem(cJSON_GetObjectItem(runs[1], "runs"), 0);
    assert_string_equal(cJSON_GetObjectItem(t, "muller_paths")->valuestring, "tabulated");
    assert_true(num(t, "muller_table_paths") >= 37.0); /* a panel's references at least */
    assert_true(num(t, "muller_integration_steps") == 0.0);
    assert_string_equal(cJSON_GetObjectItem(d, "muller_paths")->valuestring, "integrated");
    assert_true(num(d, "muller_table_paths") == 0.0);
    assert_true(num(d, "muller_integration_steps") > 10.0 * num(d, "contacts_at_max"));
    assert_true(fabs(num(t, "pull_off_N") - num(d, "pull_off_N")) <= 1e-8 * num(d, "pull_off_N"));
    cJSON_Delete(runs[0]);
    cJSON_Delete(runs[1]);
    /* auto below the table's tightest tolerance integrates every path, and says so first; at
     * the default tolerance, with -q, or without a viscoelastic cycle it says nothing */
    const char *shrink_loud = "--set surface.side='5 mm'";
    const char *extra[4] = {"--tolerance 1e-13 --set protocol.unloading=viscoelastic", "",
                            "--tolerance 1e-13 -q",
                            "--tolerance 1e-13 --set protocol.unloading=elastic"};
    for (int k = 0; k < 4; ++k) {
        snprintf(args, sizeof args, "run examples/paper/sigma5.ini %s %s -o '%s/pn%d'",
                 shrink_loud, extra[k], support_tmp, k);
        assert_int_equal(run_mft(args, out, sizeof out), 0);
        const char *note = strstr(out, "mft: note: --tolerance below 1e-12: no table");
        if (k == 0) {
            assert_non_null(note);
            assert_true(note == out); /* before any progress */
        } else {
            assert_null(note);
        }
    }
}

static void test_plot(void **state) {
    (void)state;
    char args[2048], out[8192], path[1024];
    snprintf(args, sizeof args, "run examples/paper/sigma5.ini -q --set surface.side='4 mm' "
             "--set surface.realizations=2 -o '%s/pl'", support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    snprintf(args, sizeof args, "plot '%s/pl'", support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    const char *figures[] = {"af_loops", "f_delta", "pull_off_vs_velocity", "hysteresis_vs_velocity"};
    for (int k = 0; k < 4; ++k) {
        const char *ext[] = {"png", "pdf", "gp"};
        for (int e = 0; e < 3; ++e) {
            snprintf(path, sizeof path, "%s/pl/figures/%s.%s", support_tmp, figures[k], ext[e]);
            struct stat st;
            assert_int_equal(stat(path, &st), 0);
            assert_true(st.st_size > 500);
        }
    }
    snprintf(path, sizeof path, "%s/pl/figures/af_loops.png", support_tmp);
    char *png = support_read_file(path);
    assert_memory_equal(png + 1, "PNG", 3);
    free(png);
    /* the scripts read each phase's own rows (gnuplot's point 0 is the header line) */
    snprintf(path, sizeof path, "%s/pl/figures/f_delta.gp", support_tmp);
    char *gp = support_read_file(path);
    snprintf(path, sizeof path, "%s/pl/curves/r0_F0_elastic.csv", support_tmp);
    char *csv = support_read_file(path);
    size_t loading = 0;
    for (const char *p = strstr(csv, "\nloading,"); p != NULL; p = strstr(p + 1, "\nloading,"))
        ++loading;
    char want[128];
    snprintf(want, sizeof want, "'../curves/r0_F0_elastic.csv' every ::1::%zu using", loading);
    assert_non_null(strstr(gp, want));
    snprintf(want, sizeof want, "'../curves/r0_F0_elastic.csv' every ::%zu using", loading + 1);
    assert_non_null(strstr(gp, want));
    free(gp);
    /* a curve file whose phases are out of order is refused, naming the file and line */
    const size_t len = strlen(csv);
    char *bad = malloc(len + 64);
    snprintf(bad, len + 64, "%sloading,0,0,0,0,0\n", csv);
    support_write_file(path, bad);
    snprintf(args, sizeof args, "plot '%s/pl'", support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 1);
    assert_non_null(strstr(out, "r0_F0_elastic.csv, line"));
    assert_non_null(strstr(out, "a loading row after the unloading ones"));
    support_write_file(path, csv);
    free(bad);
    free(csv);
    /* no gnuplot on PATH */
    snprintf(args, sizeof args, "plot '%s/pl'", support_tmp);
    assert_int_equal(run_env("PATH=/nonexistent", args, out, sizeof out), 1);
    assert_non_null(strstr(out, "gnuplot was not found"));
    snprintf(args, sizeof args, "plot '%s/missing'", support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 1);
    assert_non_null(strstr(out, "missing/summary.json"));
    /* figures render in parallel, fed to gnuplots on their standard input: a gnuplot that
     * fails on one script (piped or alone on the command line) is reported by name, with its
     * message, and the command fails */
    char fake[512], env[1200];
    snprintf(fake, sizeof fake, "%s/fakebin", support_tmp);
    mkdir(fake, 0755);
    snprintf(path, sizeof path, "%s/gnuplot", fake);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "#!/bin/sh\nif [ $# -eq 0 ]; then in=$(cat); case \"$in\" in *f_delta.gp*) "
               "echo \"fake failure\" >&2; exit 1;; esac; printf '%%s\\n' \"$in\" | "
               "exec /usr/bin/gnuplot; fi\n"
               "for a in \"$@\"; do case \"$a\" in *f_delta.gp) "
               "echo \"fake failure\" >&2; exit 1;; esac; done\nexec /usr/bin/gnuplot \"$@\"\n");
    fclose(f);
    chmod(path, 0755);
    snprintf(env, sizeof env, "PATH=%s:/usr/bin:/bin", fake);
    snprintf(args, sizeof args, "plot '%s/pl'", support_tmp);
    assert_int_equal(run_env(env, args, out, sizeof out), 1);
    assert_non_null(strstr(out, "f_delta.gp: fake failure"));
    /* a gnuplot that exits 0 before reading its input is caught too (no end mark in its
     * log), though every script succeeds alone */
    f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "#!/bin/sh\nif [ $# -eq 0 ]; then exit 0; fi\nexec /usr/bin/gnuplot \"$@\"\n");
    fclose(f);
    assert_int_equal(run_env(env, args, out, sizeof out), 1);
    assert_non_null(strstr(out, "stopped before the end of its input"));
}

/* mft paper end to end: every run, the cross-run figures and the report. */
static void test_paper(void **state) {
    (void)state;
    char args[2048], out[8192], path[1024];
    snprintf(args, sizeof args, "paper -q -o '%s/paper'", support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    snprintf(path, sizeof path, "%s/paper/report.md", support_tmp);
    char *report = support_read_file(path);
    assert_non_null(report);
    const char *sections[] = {"## smooth", "## sigma5 ", "## sigma5_max_load", "## sigma0",
                              "## sigma10", "| 5A: smooth lens"};
    for (int k = 0; k < 6; ++k) assert_non_null(strstr(report, sections[k]));
    free(report);
    const char *figures[] = {"fig4_af_sigma", "fig4_f_delta_sigma", "fig4_pull_off_vs_sigma",
                             "fig5a_smooth_loops", "fig6_pull_off_vs_velocity",
                             "fig6_hysteresis_vs_velocity"};
    for (int k = 0; k < 6; ++k) {
        snprintf(path, sizeof path, "%s/paper/figures/%s.png", support_tmp, figures[k]);
        assert_true(support_exists(path));
        snprintf(path, sizeof path, "%s/paper/figures/%s.pdf", support_tmp, figures[k]);
        assert_true(support_exists(path));
    }
    snprintf(path, sizeof path, "%s/paper/sigma5_max_load/figures/pull_off_vs_max_load.png", support_tmp);
    assert_true(support_exists(path));
}

/* The output folder is replaced as a whole or not at all. */
static int count_partials(void) {
    char cmd[600];
    snprintf(cmd, sizeof cmd, "ls -a '%s' | grep -c -e '\\.partial-' -e '\\.previous-'", support_tmp);
    FILE *p = popen(cmd, "r");
    int n = -1;
    if (fscanf(p, "%d", &n) != 1) n = -1;
    pclose(p);
    return n;
}

static void test_output_folder_safety(void **state) {
    (void)state;
    char args[2048], out[8192], path[1024];
    const char *quick = "--set protocol.unloading=elastic --set output.curve_points=50 -q";
    snprintf(args, sizeof args, "run examples/paper/smooth.ini %s -o '%s/keep'", quick, support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    snprintf(path, sizeof path, "%s/keep/summary.json", support_tmp);
    char *before = support_read_file(path);
    /* results are not overwritten silently */
    assert_int_equal(run_mft(args, out, sizeof out), 1);
    assert_non_null(strstr(out, "already holds results"));
    assert_non_null(strstr(out, "--force"));
    /* a folder with other things in it is refused */
    snprintf(args, sizeof args, "mkdir -p '%s/other' && touch '%s/other/notes.txt'", support_tmp, support_tmp);
    assert_int_equal(system(args), 0);
    snprintf(args, sizeof args, "run examples/paper/smooth.ini %s -o '%s/other'", quick, support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 1);
    assert_non_null(strstr(out, "not an mft output folder"));
    snprintf(path, sizeof path, "%s/other/notes.txt", support_tmp);
    assert_true(support_exists(path));
    /* a failing write (file-size limit: the curve files do not fit) leaves the old results */
    snprintf(args, sizeof args,
             "run examples/paper/smooth.ini -q --force --set output.curve_points=5000 -o '%s/keep'",
             support_tmp);
    assert_int_equal(run_env("ulimit -f 8;", args, out, sizeof out), 1);
    assert_non_null(strstr(out, "failed"));
    assert_non_null(strstr(out, "previous content is intact"));
    snprintf(path, sizeof path, "%s/keep/summary.json", support_tmp);
    char *after = support_read_file(path);
    assert_string_equal(before, after);
    free(after);
    assert_int_equal(count_partials(), 0);
    /* an interrupted run (SIGTERM mid-way) leaves the old results */
    snprintf(args, sizeof args,
             "cd '%s' && { '%s' run examples/paper/sigma5.ini -q --force --set surface.realizations=40 "
             "-o '%s/keep' 2>'%s/stderr' & pid=$!; sleep 0.4; kill -TERM $pid; wait $pid; echo $? "
             ">'%s/rc'; }",
             MFT_SOURCE_DIR, MFT_CLI, support_tmp, support_tmp, support_tmp);
    assert_int_equal(system(args), 0);
    snprintf(path, sizeof path, "%s/rc", support_tmp);
    char *rc = support_read_file(path);
    assert_int_equal(atoi(rc), 1);
    free(rc);
    snprintf(path, sizeof path, "%s/stderr", support_tmp);
    char *msg = support_read_file(path);
    assert_non_null(strstr(msg, "interrupted after"));
    assert_non_null(strstr(msg, "nothing was written"));
    free(msg);
    snprintf(path, sizeof path, "%s/keep/summary.json", support_tmp);
    after = support_read_file(path);
    assert_string_equal(before, after);
    free(after);
    assert_int_equal(count_partials(), 0);
    /* --force replaces them, as a whole */
    snprintf(args, sizeof args, "run examples/paper/smooth.ini %s --force --set protocol.max_load='20 mN' "
             "--set output.probe_load='10 mN' -o '%s/keep'", quick, support_tmp);
    assert_int_equal(run_mft(args, out, sizeof out), 0);
    after = support_read_file(path);
    assert_true(strcmp(before, after) != 0);
    assert_non_null(strstr(after, "0.02"));
    free(after);
    free(before);
    assert_int_equal(count_partials(), 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help_and_version),
        cmocka_unit_test(test_run_smooth_scenario),
        cmocka_unit_test(test_set_override),
        cmocka_unit_test(test_bad_scenario),
        cmocka_unit_test(test_run_rough_scenario),
        cmocka_unit_test(test_run_paths_reported),
        cmocka_unit_test(test_plot),
        cmocka_unit_test(test_output_folder_safety),
        cmocka_unit_test(test_paper),
    };
    return cmocka_run_group_tests(tests, support_tmp_setup, support_tmp_teardown);
}
