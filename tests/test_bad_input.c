/* tests/test_bad_input.c: malformed input through the mft command, table-driven.
 *
 * Every case must give a non-zero exit, a message on standard error naming what is wrong
 * (file, line, key or value), and leave no output behind: neither the output folder nor a
 * staging folder beside it. */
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

#include <cmocka.h>

static char tmp_dir[256];

/* A valid random-surface scenario, one line per entry; a case replaces one line (by its key
 * prefix) or appends lines. */
static const char *const BASE[] = {
    "[material]",
    "reduced_modulus = 0.83 MPa",
    "work_of_adhesion = 0.037 J/m^2",
    "gent_schultz_c = 31",
    "gent_schultz_n = 0.25",
    "[indenter]",
    "radius = 70 mm",
    "[surface]",
    "kind = random",
    "side = 3 mm",
    "density = 2e7 1/m^2",
    "height_mean = 40 um",
    "height_sigma = 5 um",
    "radius_min = 100 um",
    "radius_max = 110 um",
    "realizations = 1",
    "[protocol]",
    "max_load = 5 mN",
    "velocity = 2 um/s",
    "velocity_factor = 0.8",
    "unloading = elastic, viscoelastic",
    "[output]",
    "curve_points = 100",
};
#define BASE_LINES (sizeof BASE / sizeof BASE[0])

/* binary garbage with NUL bytes inside: written by its size, not up to the first NUL */
static const char GARBAGE[] = "\x7f" "ELF\x02\x01\x01\x00\x00\x00\xff\xfe garbage";

typedef struct {
    const char *name;
    const char *replace; /* "key = value" replacing the line starting with "key " (or NULL) */
    const char *append;  /* lines appended at the end (or NULL) */
    const char *raw;     /* the whole scenario file instead of BASE (or NULL) */
    const char *csv;     /* content of surf.csv next to the scenario (or NULL) */
    const char *args;    /* extra arguments; %S = the scenario path, %T = the temp folder */
    int rc;              /* expected exit status */
    const char *fragments[3];
} bad_case;

#define SC "run '%S' -o '%T/out'"
static const bad_case CASES[] = {
    {"truncated file", NULL, NULL, "[material]\nreduced_modulus = 0.83 MPa\nwork_of_adh", NULL, SC, 1, {"scenario.ini:3", "work_of_adh"}},
    {"binary garbage", NULL, NULL, GARBAGE, NULL, SC, 1, {"scenario.ini:1"}},
    {"empty file", NULL, NULL, "", NULL, SC, 1, {"scenario.ini", "missing required key"}},
    {"missing section", NULL, NULL, "[indenter]\nradius = 70 mm\n[protocol]\nmax_load = 5 mN\nunloading = elastic\n", NULL, SC, 1, {"missing required keys [material] reduced_modulus"}},
    {"duplicate key", NULL, "[output]\ncurve_points = 100", NULL, NULL, SC, 1, {"scenario.ini:24", "appears twice"}},
    {"duplicate key in a section", "radius = 70 mm\nradius = 80 mm", NULL, NULL, NULL, SC, 1, {"scenario.ini:8", "radius is given twice"}},
    {"unit of the wrong dimension", "radius = 3 N", NULL, NULL, NULL, SC, 1, {"scenario.ini:7", "radius = '3 N'", "not a length"}},
    {"unknown unit", "radius = 3 furlongz", NULL, NULL, NULL, SC, 1, {"scenario.ini:7", "furlongz"}},
    {"NaN", "radius = nan", NULL, NULL, NULL, SC, 1, {"scenario.ini:7", "radius = 'nan'"}},
    {"1e400", "reduced_modulus = 1e400 Pa", NULL, NULL, NULL, SC, 1, {"scenario.ini:2", "1e400"}},
    {"negative radius", "radius = -70 mm", NULL, NULL, NULL, SC, 1, {"scenario.ini:7", "-70 mm", "> 0"}},
    {"zero modulus", "reduced_modulus = 0 Pa", NULL, NULL, NULL, SC, 1, {"scenario.ini:2", "reduced_modulus"}},
    {"n = 0", "gent_schultz_n = 0", NULL, NULL, NULL, SC, 1, {"scenario.ini:5", "gent_schultz_n", "(0, 1]"}},
    {"n = 1.5", "gent_schultz_n = 1.5", NULL, NULL, NULL, SC, 1, {"scenario.ini:5", "1.5", "(0, 1]"}},
    {"negative c", "gent_schultz_c = -31", NULL, NULL, NULL, SC, 1, {"scenario.ini:4", "gent_schultz_c"}},
    {"c with a unit", "gent_schultz_c = 31 s/m", NULL, NULL, NULL, SC, 1, {"scenario.ini:4", "bare"}},
    {"velocity_factor = 0", "velocity_factor = 0", NULL, NULL, NULL, SC, 1, {"scenario.ini:20", "velocity_factor"}},
    {"negative beta", NULL, NULL, NULL, NULL, SC " --set protocol.beta=-1", 1, {"--set protocol.beta=-1"}},
    {"zero max_load", "max_load = 0 mN", NULL, NULL, NULL, SC, 1, {"scenario.ini:18", "max_load"}},
    {"mixed units in a list", "velocity = 0.2, 2, 20 um/s", NULL, NULL, NULL, SC, 1, {"scenario.ini:19", "unit on each value"}},
    {"empty list element", "max_load = 5 mN, , 7 mN", NULL, NULL, NULL, SC, 1, {"scenario.ini:18", "empty"}},
    {"repeated list value", "max_load = 5 mN, 0.005 N", NULL, NULL, NULL, SC, 1, {"scenario.ini:18", "equal"}},
    {"non-integer realizations", "realizations = 2.5", NULL, NULL, NULL, SC, 1, {"scenario.ini:16", "realizations"}},
    {"zero realizations", "realizations = 0", NULL, NULL, NULL, SC, 1, {"scenario.ini:16", "realizations"}},
    {"too few curve points", "curve_points = 5", NULL, NULL, NULL, SC, 1, {"scenario.ini:23", "curve_points"}},
    {"unknown surface kind", "kind = fractal", NULL, NULL, NULL, SC, 1, {"scenario.ini:9", "fractal"}},
    {"unknown unloading", "unloading = plastic", NULL, NULL, NULL, SC, 1, {"scenario.ini:21", "plastic"}},
    {"viscoelastic without rate", NULL, NULL, "[material]\nreduced_modulus = 0.83 MPa\nwork_of_adhesion = 0.037 J/m^2\ngent_schultz_c = 31\ngent_schultz_n = 0.25\n[indenter]\nradius = 70 mm\n[protocol]\nmax_load = 5 mN\nunloading = viscoelastic\n", NULL, SC, 1, {"scenario.ini", "velocity or beta"}},
    {"empty value", "velocity = ", NULL, NULL, NULL, SC, 1, {"scenario.ini:19", "velocity", "empty"}},
    {"unknown section", NULL, "[lens]\nradius = 1 m", NULL, NULL, SC, 1, {"scenario.ini:24", "unknown section [lens]"}},
    {"unknown key", NULL, "curvepoints = 10", NULL, NULL, SC, 1, {"scenario.ini:24", "curvepoints"}},
    {"line without '='", NULL, "just some words", NULL, NULL, SC, 1, {"scenario.ini:24", "just some words"}},
    {"over-long line", NULL, "; aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa", NULL, NULL, SC, 1, {"scenario.ini:24", "long"}},
    {"radius_max below radius_min", "radius_max = 90 um", NULL, NULL, NULL, SC, 1, {"radius_max", "radius_min"}},
    {"negative height sigma", "height_sigma = -5 um", NULL, NULL, NULL, SC, 1, {"scenario.ini:13", "height_sigma"}},
    {"density too high for the caps", "density = 2e9 1/m^2", NULL, NULL, NULL, SC, 1, {"density", "cannot be reached"}},
    {"lattice caps that overlap", NULL, NULL, NULL, NULL, SC " --set surface.kind=lattice --set surface.density='1e8 1/m^2'", 1, {"overlap"}},
    {"probe above the maximum load", NULL, "probe_load = 50 mN", NULL, NULL, SC, 1, {"probe_load = 0.05 N exceeds"}},
    {"missing asperity file", "kind = file\nfile = nothere.csv", NULL, NULL, NULL, SC, 1, {"nothere.csv"}},
    {"empty asperity file", "kind = file\nfile = surf.csv", NULL, NULL, "", SC, 1, {"surf.csv"}},
    {"asperity file with a header only", "kind = file\nfile = surf.csv", NULL, NULL, "x_m,y_m,height_m,radius_m\n", SC, 1, {"surf.csv", "no asperity"}},
    {"asperity row with 3 fields", "kind = file\nfile = surf.csv", NULL, NULL, "x_m,y_m,height_m,radius_m\n0,0,4e-5,1e-4\n0,1e-3,4e-5\n", SC, 1, {"surf.csv:3", "3 fields"}},
    {"asperity row with NaN", "kind = file\nfile = surf.csv", NULL, NULL, "x_m,y_m,height_m,radius_m\n0,0,nan,1e-4\n", SC, 1, {"surf.csv:2", "height_m"}},
    {"asperity with a negative radius", "kind = file\nfile = surf.csv", NULL, NULL, "x_m,y_m,height_m,radius_m\n0,0,4e-5,-1e-4\n", SC, 1, {"surf.csv:2", "radius_m"}},
    {"asperity taller than its sphere", "kind = file\nfile = surf.csv", NULL, NULL, "x_m,y_m,height_m,radius_m\n0,0,3e-4,1e-4\n", SC, 1, {"surf.csv:2", "height_m"}},
    {"asperity file with a wrong header", "kind = file\nfile = surf.csv", NULL, NULL, "x,y,h,r\n0,0,4e-5,1e-4\n", SC, 1, {"surf.csv:1", "header"}},
    {"scenario path is a folder", NULL, NULL, NULL, NULL, "run '%T' -o '%T/out'", 1, {"mft_bad_"}},
    {"missing scenario", NULL, NULL, NULL, NULL, "run '%T/none.ini' -o '%T/out'", 1, {"none.ini"}},
    {"output below a regular file", NULL, NULL, NULL, NULL, "run '%S' -o '%S/out'", 1, {"scenario.ini' is not a folder"}},
    {"unwritable output folder", NULL, NULL, NULL, NULL, "run '%S' -o /proc/mft_cannot_write_here", 1, {"/proc/mft_cannot_write_here"}},
    {"malformed --set", NULL, NULL, NULL, NULL, SC " --set radius=70mm", 1, {"--set radius=70mm"}},
    {"--set of an unknown key", NULL, NULL, NULL, NULL, SC " --set indenter.diameter=1mm", 1, {"--set indenter.diameter", "diameter"}},
    {"--set with the wrong dimension", NULL, NULL, NULL, NULL, SC " --set indenter.radius='3 N'", 1, {"--set indenter.radius=3 N", "not a length"}},
    {"unknown option", NULL, NULL, NULL, NULL, SC " --frobnicate", 2, {"--frobnicate"}},
    {"-o without a folder", NULL, NULL, NULL, NULL, "run '%S' -o", 2, {"-o needs"}},
    {"zero asperities per block", NULL, NULL, NULL, NULL, SC " --block-asperities 0", 2, {"--block-asperities needs a positive integer"}},
    {"a block size that is not a number", NULL, NULL, NULL, NULL, SC " --block-asperities 6.5e4", 2, {"--block-asperities needs"}},
    {"a negative path memory", NULL, NULL, NULL, NULL, SC " --path-memory -5", 2, {"--path-memory needs a non-negative integer"}},
    {"a path memory with a unit", NULL, NULL, NULL, NULL, SC " --path-memory 512MB", 2, {"--path-memory needs"}},
    {"no path memory", NULL, NULL, NULL, NULL, SC " --path-memory", 2, {"--path-memory needs"}},
    {"two scenarios", NULL, NULL, NULL, NULL, "run '%S' '%S' -o '%T/out'", 2, {"unexpected argument"}},
    {"no command", NULL, NULL, NULL, NULL, "frob", 2, {"unknown command 'frob'"}},
    {"surface: realization out of range", NULL, NULL, NULL, NULL, "surface '%S' -o '%T/out/s.csv' --realization 9", 2, {"--realization 9"}},
};
#define CASE_COUNT (sizeof CASES / sizeof CASES[0])

static int setup(void **state) {
    (void)state;
    snprintf(tmp_dir, sizeof tmp_dir, "/tmp/mft_bad_XXXXXX");
    return mkdtemp(tmp_dir) ? 0 : -1;
}

static int teardown(void **state) {
    (void)state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp_dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void write_text(const char *path, const char *text, size_t len) {
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, len, f), len);
    fclose(f);
}

/* BASE with one line replaced (lines of the replacement with the same keys) and lines
 * appended. */
static void write_scenario(const bad_case *c, const char *path) {
    if (c->raw) {
        const size_t len = c->raw == GARBAGE ? sizeof GARBAGE - 1 : strlen(c->raw);
        write_text(path, c->raw, len);
        return;
    }
    char text[8192] = "";
    for (size_t k = 0; k < BASE_LINES; ++k) {
        const char *line = BASE[k];
        if (c->replace) {
            /* the replacement's first key decides the line it replaces */
            const char *sp = strchr(c->replace, ' ');
            const size_t key = sp ? (size_t)(sp - c->replace) : strlen(c->replace);
            if (strncmp(line, c->replace, key) == 0 && line[key] == ' ') {
                strcat(text, c->replace);
                strcat(text, "\n");
                /* a two-line replacement (kind = file\nfile = ...) removes nothing else */
                continue;
            }
        }
        strcat(text, line);
        strcat(text, "\n");
    }
    if (c->append) {
        strcat(text, c->append);
        strcat(text, "\n");
    }
    write_text(path, text, strlen(text));
}

/* args with %S and %T expanded */
static void expand(const char *fmt, const char *scenario, char *out, size_t size) {
    size_t n = 0;
    for (const char *p = fmt; *p && n + 1 < size; ++p) {
        if (p[0] == '%' && (p[1] == 'S' || p[1] == 'T')) {
            const char *v = p[1] == 'S' ? scenario : tmp_dir;
            n += (size_t)snprintf(out + n, size - n, "%s", v);
            ++p;
        } else {
            out[n++] = *p;
        }
    }
    out[n < size ? n : size - 1] = '\0';
}

static int leftovers(void) {
    char cmd[600];
    snprintf(cmd, sizeof cmd,
             "test -e '%s/out' || ls -a '%s' | grep -q -e '\\.partial-' -e '\\.previous-'",
             tmp_dir, tmp_dir);
    return system(cmd) == 0;
}

static void test_bad_inputs(void **state) {
    (void)state;
    assert_true(CASE_COUNT >= 40);
    char scenario[512], csv[512];
    snprintf(scenario, sizeof scenario, "%s/scenario.ini", tmp_dir);
    snprintf(csv, sizeof csv, "%s/surf.csv", tmp_dir);
    int failures = 0;
    for (size_t k = 0; k < CASE_COUNT; ++k) {
        const bad_case *c = &CASES[k];
        unlink(csv);
        write_scenario(c, scenario);
        if (c->csv) write_text(csv, c->csv, strlen(c->csv));
        char args[4096], cmd[8192];
        expand(c->args, scenario, args, sizeof args);
        snprintf(cmd, sizeof cmd, "'%s' %s >'%s/stdout' 2>'%s/stderr' </dev/null", MFT_CLI, args,
                 tmp_dir, tmp_dir);
        const int st = system(cmd);
        const int rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
        char path[600], msg[8192] = "";
        snprintf(path, sizeof path, "%s/stderr", tmp_dir);
        FILE *f = fopen(path, "r");
        if (f) {
            msg[fread(msg, 1, sizeof msg - 1, f)] = '\0';
            fclose(f);
        }
        int ok = rc == c->rc;
        for (int q = 0; q < 3 && c->fragments[q]; ++q) ok = ok && strstr(msg, c->fragments[q]);
        const int left = leftovers();
        if (!ok || left) {
            print_error("case '%s': exit %d (want %d), %s; message: %s\n", c->name, rc, c->rc,
                        left ? "output left behind" : "no output left", msg);
            ++failures;
        }
        char clean[700];
        snprintf(clean, sizeof clean, "rm -rf '%s/out'", tmp_dir);
        assert_int_equal(system(clean), 0);
    }
    print_message("%zu malformed inputs, %d failed\n", CASE_COUNT, failures);
    assert_int_equal(failures, 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_bad_inputs)};
    return cmocka_run_group_tests(tests, setup, teardown);
}
