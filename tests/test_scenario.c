/* tests/test_scenario.c: scenario files (src/scenario.c): the paper's scenario read to SI
 * values, defaults, unit forms, --set overrides, surface-file resolution, reading from disk, and
 * a table of malformed inputs, each checked for its status and for a message that names the
 * file:line (or the override), the key and the value. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "mft/scenario.h"

/* Unit conversions are a multiplication by a decimal factor: one or two roundings. */
#define RTOL 1e-12

static void check_rel(double actual, double expected, const char *what) {
    const double scale = fabs(expected) > 0.0 ? fabs(expected) : 1.0;
    if (!(fabs(actual - expected) <= RTOL * scale))
        fail_msg("%s: got %.17g, expected %.17g", what, actual, expected);
}

static void check_contains(const char *message, const char *fragment) {
    if (strstr(message, fragment) == NULL)
        fail_msg("message \"%s\" lacks \"%s\"", message, fragment);
}

static void parse_ok(const char *text, const char *const *overrides, size_t count,
                     mft_scenario *s) {
    mft_error err;
    const mft_status status =
        mft_scenario_parse(text, strlen(text), "ok.ini", "/base", overrides, count, s, &err);
    if (status != MFT_OK) fail_msg("unexpected failure %d: %s", (int)status, err.message);
    assert_int_equal(err.status, MFT_OK);
    assert_string_equal(err.message, "");
}

/* The paper's scenario (smooth sphere on a rough substrate), with every key given. */
static const char paper_text[] =
    "; paper scenario\n"
    "[material]\n"
    "reduced_modulus = 0.83 MPa\n"
    "work_of_adhesion = 0.037 J/m^2\n"
    "gent_schultz_c = 31\n"
    "gent_schultz_n = 0.25\n"
    "\n"
    "[indenter]\n"
    "radius = 70 mm\n"
    "\n"
    "[surface]\n"
    "kind = lattice\n"
    "side = 2 mm\n"
    "density = 2e7 1/m^2\n"
    "height_mean = 105 um\n"
    "height_sigma = 3 um\n"
    "radius_min = 80 um\n"
    "radius_max = 100 um\n"
    "seed = 42\n"
    "realizations = 3\n"
    "\n"
    "[protocol]\n"
    "max_load = 12 mN, 25 mN, 35 mN\n"
    "velocity = 0.2 um/s, 2 um/s, 20 um/s\n"
    "velocity_factor = 0.8\n"
    "unloading = elastic, viscoelastic\n"
    "\n"
    "[output]\n"
    "probe_load = 5 mN\n"
    "curve_points = 500\n";

static void test_paper_scenario(void **state) {
    (void)state;
    mft_scenario s;
    parse_ok(paper_text, NULL, 0, &s);
    assert_string_equal(s.source, "ok.ini");
    check_rel(s.material.reduced_modulus_Pa, 0.83e6, "reduced_modulus");
    check_rel(s.material.work_of_adhesion_J_m2, 0.037, "work_of_adhesion");
    check_rel(s.material.gent_schultz_c, 31.0, "gent_schultz_c");
    check_rel(s.material.gent_schultz_n, 0.25, "gent_schultz_n");
    check_rel(s.indenter_radius_m, 0.070, "radius");
    assert_int_equal(s.surface.kind, MFT_SURFACE_LATTICE);
    assert_string_equal(s.surface.file, "");
    check_rel(s.surface.side_m, 2e-3, "side");
    check_rel(s.surface.density_m2, 2e7, "density");
    check_rel(s.surface.height_mean_m, 105e-6, "height_mean");
    check_rel(s.surface.height_sigma_m, 3e-6, "height_sigma");
    check_rel(s.surface.radius_min_m, 80e-6, "radius_min");
    check_rel(s.surface.radius_max_m, 100e-6, "radius_max");
    assert_int_equal(s.surface.seed, 42);
    assert_int_equal(s.surface.realizations, 3);
    assert_int_equal(s.protocol.max_load_count, 3);
    check_rel(s.protocol.max_load_N[0], 12e-3, "max_load[0]");
    check_rel(s.protocol.max_load_N[1], 25e-3, "max_load[1]");
    check_rel(s.protocol.max_load_N[2], 35e-3, "max_load[2]");
    assert_int_equal(s.protocol.velocity_count, 3);
    check_rel(s.protocol.velocity_m_s[0], 0.2e-6, "velocity[0]");
    check_rel(s.protocol.velocity_m_s[1], 2e-6, "velocity[1]");
    check_rel(s.protocol.velocity_m_s[2], 20e-6, "velocity[2]");
    check_rel(s.protocol.velocity_factor, 0.8, "velocity_factor");
    assert_int_equal(s.protocol.beta_count, 0);
    assert_int_equal(s.protocol.unloading, MFT_UNLOADING_ELASTIC | MFT_UNLOADING_VISCOELASTIC);
    assert_int_equal(s.output.has_probe_load, 1);
    check_rel(s.output.probe_load_N, 5e-3, "probe_load");
    assert_int_equal(s.output.curve_points, 500);
}

/* Only the required keys: everything else takes its documented default. */
static const char minimal_text[] = "[material]\n"
                                   "reduced_modulus = 830000\n"
                                   "work_of_adhesion = 0.037\n"
                                   "gent_schultz_c = 31\n"
                                   "gent_schultz_n = 0.25\n"
                                   "[indenter]\n"
                                   "radius = 0.07\n"
                                   "[protocol]\n"
                                   "max_load = 0.012, 0.025\n"
                                   "velocity = 2e-6\n";

static void test_defaults(void **state) {
    (void)state;
    mft_scenario s;
    parse_ok(minimal_text, NULL, 0, &s);
    check_rel(s.material.reduced_modulus_Pa, 830000.0, "bare reduced_modulus is SI");
    check_rel(s.indenter_radius_m, 0.07, "bare radius is SI");
    assert_int_equal(s.surface.kind, MFT_SURFACE_SMOOTH);
    assert_string_equal(s.surface.file, "");
    check_rel(s.surface.height_sigma_m, 0.0, "height_sigma default");
    check_rel(s.surface.radius_min_m, 0.0, "radius_min not given");
    check_rel(s.surface.radius_max_m, 0.0, "radius_max default = radius_min");
    assert_int_equal(s.surface.seed, 1);
    assert_int_equal(s.surface.realizations, 1);
    assert_int_equal(s.protocol.max_load_count, 2);
    check_rel(s.protocol.max_load_N[1], 0.025, "bare max_load[1]");
    assert_int_equal(s.protocol.velocity_count, 1);
    check_rel(s.protocol.velocity_factor, 1.0, "velocity_factor default");
    assert_int_equal(s.protocol.beta_count, 0);
    assert_int_equal(s.protocol.unloading, MFT_UNLOADING_ELASTIC | MFT_UNLOADING_VISCOELASTIC);
    assert_int_equal(s.output.has_probe_load, 0);
    assert_int_equal(s.output.curve_points, 1000);
    assert_int_equal(s.output.write_surfaces, 1);
    /* write_surfaces takes true or false, nothing else */
    const char *off[] = {"output.write_surfaces=false"};
    parse_ok(minimal_text, off, 1, &s);
    assert_int_equal(s.output.write_surfaces, 0);
    const char *on[] = {"output.write_surfaces=false", "output.write_surfaces=true"};
    parse_ok(minimal_text, on, 2, &s);
    assert_int_equal(s.output.write_surfaces, 1);
    const char *bad[] = {"output.write_surfaces=yes"};
    mft_error err = {0};
    assert_int_equal(mft_scenario_parse(minimal_text, strlen(minimal_text), "m.ini", NULL, bad, 1,
                                        &s, &err),
                     MFT_ERR_PARSE);
    assert_non_null(strstr(err.message, "must be true or false"));
}

/* radius_max defaults to radius_min when only radius_min is given. */
static void test_radius_max_default(void **state) {
    (void)state;
    static const char *const sets[] = {"surface.kind=random", "surface.side=1 mm",
                                       "surface.density=1e8 1/m^2", "surface.height_mean=50 um",
                                       "surface.radius_min=20 um"};
    mft_scenario s;
    parse_ok(minimal_text, sets, 5, &s);
    assert_int_equal(s.surface.kind, MFT_SURFACE_RANDOM);
    check_rel(s.surface.radius_max_m, 20e-6, "radius_max = radius_min");
}

static void test_unit_forms(void **state) {
    (void)state;
    static const struct {
        const char *text, *si_unit;
        double expected;
    } cases[] = {
        {"25 mN", "N", 25e-3},
        {"0.83 MPa", "Pa", 0.83e6},
        {"105 um", "m", 105e-6},
        {"105 \xC2\xB5m", "m", 105e-6}, /* U+00B5 micro sign */
        {"105 \xCE\xBCm", "m", 105e-6}, /* U+03BC Greek mu */
        {"2 um/s", "m/s", 2e-6},
        {"2e7 1/m^2", "1/m^2", 2e7},
        {"2e7 m^-2", "1/m^2", 2e7},
        {"0.037 J/m^2", "J/m^2", 0.037},
        {"37 mJ/m^2", "J/m^2", 0.037},
        {"70mm", "m", 0.070},
        {"  3 m  ", "m", 3.0},
        {"1.5", "m", 1.5},
        {"-2 mm", "m", -2e-3},
        {"+4 cm", "m", 0.04},
        {".5 km", "m", 500.0},
        {"1 in", "m", 0.0254},
        {"5E-1 N", "N", 0.5},
        {"3 kPa", "Pa", 3000.0},
        {"3 N/(mm)^2", "Pa", 3e6},
        {"0.8", "1", 0.8},
        {"50 %", "1", 0.5},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double v = NAN;
        mft_error err;
        const mft_status status = mft_quantity_parse(cases[i].text, cases[i].si_unit, &v, &err);
        if (status != MFT_OK) fail_msg("'%s': %s", cases[i].text, err.message);
        check_rel(v, cases[i].expected, cases[i].text);
    }
}

static void test_quantity_errors(void **state) {
    (void)state;
    static const struct {
        const char *text, *si_unit;
        mft_status status;
        const char *fragment;
    } cases[] = {
        {"3 N", "m", MFT_ERR_UNITS, "'3 N': unit 'N' is not a length (expected m)"},
        {"2 um", "m/s", MFT_ERR_UNITS, "unit 'um' is not a velocity (expected m/s)"},
        {"2 mm", "1", MFT_ERR_UNITS, "unit 'mm' is not dimensionless"},
        {"20 degC", "K", MFT_ERR_UNITS, "offset"},
        {"nan", "m", MFT_ERR_PARSE, "'nan': not a finite number"},
        {"-inf", "m", MFT_ERR_PARSE, "not a finite number"},
        {"1e400", "m", MFT_ERR_RANGE, "overflow"},
        {"1e-400 m", "m", MFT_ERR_RANGE, "underflow"},
        {"1e308 km", "m", MFT_ERR_RANGE, "out of range"},
        {"", "m", MFT_ERR_PARSE, "empty"},
        {"   ", "m", MFT_ERR_PARSE, "empty"},
        {"abc", "m", MFT_ERR_PARSE, "not a number"},
        {"0x10", "m", MFT_ERR_UNITS, "unknown unit 'x10'"},
        {"3 furlongz", "m", MFT_ERR_UNITS, "unknown unit 'furlongz'"},
        {"5 2", "m", MFT_ERR_UNITS, "'2' is not a unit"},
        {"1, 2", "m", MFT_ERR_PARSE, "not a list"},
        {"3 \xFF", "m", MFT_ERR_UNITS, "UTF-8"},
        {"70 m)", "m", MFT_ERR_UNITS, "unbalanced parentheses"},
        {"70 )m(", "m", MFT_ERR_UNITS, "unbalanced parentheses"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double v = 42.0;
        mft_error err;
        const mft_status status = mft_quantity_parse(cases[i].text, cases[i].si_unit, &v, &err);
        if (status != cases[i].status)
            fail_msg("'%s': status %d, expected %d (%s)", cases[i].text, (int)status,
                     (int)cases[i].status, err.message);
        assert_int_equal(err.status, status);
        check_contains(err.message, cases[i].fragment);
        check_rel(v, 42.0, "value untouched on failure");
    }
    double v;
    mft_error err;
    assert_int_equal(mft_quantity_parse(NULL, "m", &v, &err), MFT_ERR_INVALID);
    assert_int_equal(mft_quantity_parse("1 m", NULL, &v, &err), MFT_ERR_INVALID);
    assert_int_equal(mft_quantity_parse("1 m", "m", NULL, NULL), MFT_ERR_INVALID);
}

/* The exact messages of the issue, for a file and for an override. */
static void test_exact_messages(void **state) {
    (void)state;
    static const char text[] = "[material]\n"
                               "reduced_modulus = 0.83 MPa\n"
                               "work_of_adhesion = 0.037 J/m^2\n"
                               "gent_schultz_c = 31\n"
                               "gent_schultz_n = 0.25\n"
                               "[indenter]\n"
                               "radius = 3 N\n";
    mft_scenario s;
    mft_error err;
    assert_int_equal(mft_scenario_parse(text, strlen(text), "examples/a.ini", NULL, NULL, 0, &s,
                                        &err),
                     MFT_ERR_UNITS);
    assert_string_equal(err.message,
                        "examples/a.ini:7: [indenter] radius = '3 N': unit 'N' is not a length "
                        "(expected m)");

    static const char *const sets[] = {"indenter.radius=3 N"};
    assert_int_equal(mft_scenario_parse(minimal_text, strlen(minimal_text), "m.ini", NULL, sets,
                                        1, &s, &err),
                     MFT_ERR_UNITS);
    assert_string_equal(err.message,
                        "--set indenter.radius=3 N: unit 'N' is not a length (expected m)");

    /* err may be NULL: the status alone still tells the failure. */
    assert_int_equal(
        mft_scenario_parse(text, strlen(text), "examples/a.ini", NULL, NULL, 0, &s, NULL),
        MFT_ERR_UNITS);
}

static void test_overrides(void **state) {
    (void)state;
    static const char *const sets[] = {
        "indenter.radius=5 mm",                   /* replaces a file key */
        " output.probe_load = 2 mN ",             /* adds a key, spaces around */
        "protocol.velocity=1 um/s, 3 um/s",       /* replaces a list */
        "protocol.beta=679, 67.9, 6.79",          /* adds a list */
        "surface.seed=7",                         /* adds an integer */
        "surface.seed=8",                         /* a later override wins */
        "protocol.unloading=viscoelastic",
        "material.gent_schultz_n=1",
    };
    mft_scenario s;
    parse_ok(minimal_text, sets, sizeof sets / sizeof sets[0], &s);
    check_rel(s.indenter_radius_m, 5e-3, "radius replaced");
    assert_int_equal(s.output.has_probe_load, 1);
    check_rel(s.output.probe_load_N, 2e-3, "probe_load added");
    assert_int_equal(s.protocol.velocity_count, 2);
    check_rel(s.protocol.velocity_m_s[0], 1e-6, "velocity[0]");
    check_rel(s.protocol.velocity_m_s[1], 3e-6, "velocity[1]");
    assert_int_equal(s.protocol.beta_count, 3);
    check_rel(s.protocol.beta[0], 679.0, "beta[0]");
    check_rel(s.protocol.beta[2], 6.79, "beta[2]");
    assert_int_equal(s.surface.seed, 8);
    assert_int_equal(s.protocol.unloading, MFT_UNLOADING_VISCOELASTIC);
    check_rel(s.material.gent_schultz_n, 1.0, "n = 1 is allowed");
    /* Keys not overridden keep the file's values. */
    assert_int_equal(s.protocol.max_load_count, 2);
    check_rel(s.material.reduced_modulus_Pa, 830000.0, "reduced_modulus kept");
}

/* An override can supply a required key the file lacks, and fix what the file leaves out. */
static void test_override_supplies_required(void **state) {
    (void)state;
    static const char text[] = "[material]\n"
                               "reduced_modulus = 0.83 MPa\n"
                               "work_of_adhesion = 0.037 J/m^2\n"
                               "gent_schultz_c = 31\n"
                               "gent_schultz_n = 0.25\n"
                               "[protocol]\n"
                               "max_load = 12 mN\n"
                               "unloading = elastic\n";
    static const char *const sets[] = {"indenter.radius = 70 mm"};
    mft_scenario s;
    parse_ok(text, sets, 1, &s);
    check_rel(s.indenter_radius_m, 0.07, "radius from --set");
    /* Elastic unloading only needs no rate. */
    assert_int_equal(s.protocol.unloading, MFT_UNLOADING_ELASTIC);
    assert_int_equal(s.protocol.velocity_count, 0);
}

static void test_beta_without_velocity(void **state) {
    (void)state;
    static const char text[] = "[material]\n"
                               "reduced_modulus = 0.83 MPa\n"
                               "work_of_adhesion = 37 mJ/m^2\n"
                               "gent_schultz_c = 31\n"
                               "gent_schultz_n = 0.25\n"
                               "[indenter]\n"
                               "radius = 7 cm\n"
                               "[protocol]\n"
                               "max_load = 35 mN\n"
                               "beta = 679, 67.9\n"
                               "unloading = viscoelastic, elastic\n";
    mft_scenario s;
    parse_ok(text, NULL, 0, &s);
    assert_int_equal(s.protocol.beta_count, 2);
    check_rel(s.protocol.beta[1], 67.9, "beta[1]");
    assert_int_equal(s.protocol.velocity_count, 0);
    assert_int_equal(s.protocol.unloading, MFT_UNLOADING_ELASTIC | MFT_UNLOADING_VISCOELASTIC);
    check_rel(s.material.work_of_adhesion_J_m2, 0.037, "mJ/m^2");

    /* A velocity with elastic unloading only is accepted (and kept). */
    static const char *const sets[] = {"protocol.unloading=elastic"};
    parse_ok(minimal_text, sets, 1, &s);
    assert_int_equal(s.protocol.unloading, MFT_UNLOADING_ELASTIC);
    assert_int_equal(s.protocol.velocity_count, 1);
}

/* kind = smooth ignores the other [surface] keys, which are still checked and kept. */
static void test_smooth_ignores_surface_keys(void **state) {
    (void)state;
    static const char *const sets[] = {"surface.side=3 mm", "surface.radius_max=9 um"};
    mft_scenario s;
    parse_ok(minimal_text, sets, 2, &s);
    assert_int_equal(s.surface.kind, MFT_SURFACE_SMOOTH);
    check_rel(s.surface.side_m, 3e-3, "side kept");
    check_rel(s.surface.radius_max_m, 9e-6, "radius_max kept");
    static const char *const bad[] = {"surface.side=-3 mm"};
    mft_error err;
    assert_int_equal(mft_scenario_parse(minimal_text, strlen(minimal_text), "m.ini", NULL, bad,
                                        1, &s, &err),
                     MFT_ERR_RANGE);
    check_contains(err.message, "--set surface.side=-3 mm: must be > 0");
}

static void test_surface_file_resolution(void **state) {
    (void)state;
    static const struct {
        const char *base_dir, *file, *expected;
    } cases[] = {
        {"/data/run", "s.csv", "/data/run/s.csv"},
        {"/data/run/", "sub/s.csv", "/data/run/sub/s.csv"},
        {"/data/run", "/abs/s.csv", "/abs/s.csv"},
        {NULL, "s.csv", "s.csv"},
        {"", "s.csv", "s.csv"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char kind[] = "surface.kind=file";
        char file[128];
        snprintf(file, sizeof file, "surface.file=%s", cases[i].file);
        const char *const sets[] = {kind, file};
        mft_scenario s;
        mft_error err;
        const mft_status status = mft_scenario_parse(minimal_text, strlen(minimal_text), "x.ini",
                                                     cases[i].base_dir, sets, 2, &s, &err);
        if (status != MFT_OK) fail_msg("%s", err.message);
        assert_int_equal(s.surface.kind, MFT_SURFACE_FILE);
        assert_string_equal(s.surface.file, cases[i].expected);
    }
}

/* Comments, CRLF, a BOM, indentation, ':' separators and inline comments. */
static void test_syntax_variants(void **state) {
    (void)state;
    static const char text[] = "\xEF\xBB\xBF# comment\r\n"
                               "  [material]\r\n"
                               "\treduced_modulus: 0.83 MPa ; inline comment\r\n"
                               "  work_of_adhesion = 0.037 J/m^2\r\n"
                               "  gent_schultz_c = 31\r\n"
                               "  gent_schultz_n = 0.25\r\n"
                               "[ indenter ]\r\n"
                               "radius=70mm\r\n"
                               "[protocol]\r\n"
                               "max_load = 12 mN,25 mN\r\n"
                               "velocity = 2 um/s"; /* no final newline */
    mft_scenario s;
    parse_ok(text, NULL, 0, &s);
    check_rel(s.material.reduced_modulus_Pa, 0.83e6, "':' and inline comment");
    check_rel(s.indenter_radius_m, 0.07, "70mm");
    assert_int_equal(s.protocol.max_load_count, 2);
    check_rel(s.protocol.velocity_m_s[0], 2e-6, "last line without newline");

    /* Line numbers survive CRLF and the BOM. */
    static const char bad[] = "\xEF\xBB\xBF[material]\r\n"
                              "reduced_modulus = 0.83 MPa\r\n"
                              "\r\n"
                              "work_of_adhesion = 0.037 N\r\n";
    mft_error err;
    assert_int_equal(mft_scenario_parse(bad, strlen(bad), "crlf.ini", NULL, NULL, 0, &s, &err),
                     MFT_ERR_UNITS);
    check_contains(err.message, "crlf.ini:4: [material] work_of_adhesion = '0.037 N'");
}

/* inih's limit: a line may hold 197 characters (its 200-byte buffer less '\r', '\n', NUL). */
static void test_line_length_limit(void **state) {
    (void)state;
    char text[1024];
    char line[256];
    memset(line, 'x', sizeof line);
    line[0] = ';';
    mft_scenario s;
    mft_error err;

    line[197] = '\0';
    snprintf(text, sizeof text, "%s\n%s", line, minimal_text);
    parse_ok(text, NULL, 0, &s);
    snprintf(text, sizeof text, "%s\r\n%s", line, minimal_text);
    parse_ok(text, NULL, 0, &s);

    line[197] = 'x';
    line[198] = '\0';
    snprintf(text, sizeof text, "%s\n%s", line, minimal_text);
    assert_int_equal(mft_scenario_parse(text, strlen(text), "long.ini", NULL, NULL, 0, &s, &err),
                     MFT_ERR_PARSE);
    check_contains(err.message, "long.ini:1: line is longer than 197 characters");
}

static void test_nul_byte(void **state) {
    (void)state;
    static const char text[] = "[material]\nreduced_modulus = 1\0 MPa\n";
    mft_scenario s;
    mft_error err;
    assert_int_equal(
        mft_scenario_parse(text, sizeof text - 1, "nul.ini", NULL, NULL, 0, &s, &err),
        MFT_ERR_PARSE);
    check_contains(err.message, "nul.ini:2: line contains a NUL byte");
}

/* Numbers are read in the C locale whatever LC_NUMERIC the application set. */
static void test_locale_independent(void **state) {
    (void)state;
    static const char *const candidates[] = {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8",
                                             "fr_FR.utf8"};
    const char *set = NULL;
    for (size_t i = 0; i < sizeof candidates / sizeof candidates[0] && set == NULL; i++)
        set = setlocale(LC_NUMERIC, candidates[i]);
    if (set == NULL) skip(); /* no locale with a decimal comma installed */
    mft_scenario s;
    parse_ok(paper_text, NULL, 0, &s);
    setlocale(LC_NUMERIC, "C");
    check_rel(s.material.reduced_modulus_Pa, 0.83e6, "0.83 MPa under a decimal-comma locale");
}

static void test_kind_names(void **state) {
    (void)state;
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_SMOOTH), "smooth");
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_LATTICE), "lattice");
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_RANDOM), "random");
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_FILE), "file");
}

static void test_null_arguments(void **state) {
    (void)state;
    mft_scenario s;
    mft_error err;
    assert_int_equal(mft_scenario_parse(minimal_text, strlen(minimal_text), "n", NULL, NULL, 0,
                                        NULL, &err),
                     MFT_ERR_INVALID);
    assert_int_equal(mft_scenario_parse(NULL, 5, "n", NULL, NULL, 0, &s, &err), MFT_ERR_INVALID);
    assert_int_equal(mft_scenario_parse(minimal_text, strlen(minimal_text), "n", NULL, NULL, 2,
                                        &s, &err),
                     MFT_ERR_INVALID);
    assert_int_equal(mft_scenario_load(NULL, NULL, 0, &s, &err), MFT_ERR_INVALID);
    const char *const sets[] = {NULL};
    assert_int_equal(mft_scenario_parse(minimal_text, strlen(minimal_text), "n", NULL, sets, 1,
                                        &s, &err),
                     MFT_ERR_INVALID);
    /* An empty text is a scenario without its required keys; a NULL name is tolerated. */
    assert_int_equal(mft_scenario_parse(NULL, 0, NULL, NULL, NULL, 0, &s, &err), MFT_ERR_PARSE);
    check_contains(err.message, "(scenario): missing required keys");
}

/* ----------------------------------------------------------------------------------------- */
/* Files on disk                                                                              */

typedef struct {
    char dir[64];
    char path[128];
} temp_files;

static void write_file(const char *path, const char *text) {
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    assert_int_equal(fputs(text, f) >= 0, 1);
    assert_int_equal(fclose(f), 0);
}

static int temp_setup(void **state) {
    temp_files *t = calloc(1, sizeof *t);
    if (t == NULL) return -1;
    strcpy(t->dir, "/tmp/test_scenario_XXXXXX");
    if (mkdtemp(t->dir) == NULL) {
        free(t);
        return -1;
    }
    snprintf(t->path, sizeof t->path, "%s/a.ini", t->dir);
    *state = t;
    return 0;
}

static int temp_teardown(void **state) {
    temp_files *t = *state;
    chmod(t->path, 0600);
    unlink(t->path);
    rmdir(t->dir);
    free(t);
    return 0;
}

static void test_load_file(void **state) {
    temp_files *t = *state;
    char text[2048];
    snprintf(text, sizeof text, "%s[surface]\nkind = file\nfile = surf.csv\n", minimal_text);
    write_file(t->path, text);
    static const char *const sets[] = {"indenter.radius=1 cm"};
    mft_scenario s;
    mft_error err;
    const mft_status status = mft_scenario_load(t->path, sets, 1, &s, &err);
    if (status != MFT_OK) fail_msg("%s", err.message);
    assert_string_equal(s.source, t->path);
    char expected[256];
    snprintf(expected, sizeof expected, "%s/surf.csv", t->dir);
    assert_string_equal(s.surface.file, expected);
    check_rel(s.indenter_radius_m, 0.01, "radius from --set over the file");
    check_rel(s.material.gent_schultz_n, 0.25, "n from the file");
}

static void test_load_error_names_file_line(void **state) {
    temp_files *t = *state;
    char text[2048];
    snprintf(text, sizeof text, "%s[output]\ncurve_points = 5\n", minimal_text);
    write_file(t->path, text);
    mft_scenario s;
    mft_error err;
    assert_int_equal(mft_scenario_load(t->path, NULL, 0, &s, &err), MFT_ERR_RANGE);
    char expected[256];
    snprintf(expected, sizeof expected, "%s:12: [output] curve_points = '5'", t->path);
    check_contains(err.message, expected);
    check_contains(err.message, "[10, 10000000]");
}

static void test_load_empty_file(void **state) {
    temp_files *t = *state;
    write_file(t->path, "");
    mft_scenario s;
    mft_error err;
    assert_int_equal(mft_scenario_load(t->path, NULL, 0, &s, &err), MFT_ERR_PARSE);
    check_contains(err.message, t->path);
    check_contains(err.message, "missing required keys [material] reduced_modulus");
    check_contains(err.message, "[indenter] radius");
}

static void test_load_missing_file(void **state) {
    temp_files *t = *state;
    mft_scenario s;
    mft_error err;
    assert_int_equal(mft_scenario_load(t->path, NULL, 0, &s, &err), MFT_ERR_IO);
    char expected[256];
    snprintf(expected, sizeof expected, "%s: cannot open: No such file or directory", t->path);
    assert_string_equal(err.message, expected);
}

static void test_load_directory(void **state) {
    temp_files *t = *state;
    mft_scenario s;
    mft_error err;
    assert_int_equal(mft_scenario_load(t->dir, NULL, 0, &s, &err), MFT_ERR_IO);
    check_contains(err.message, t->dir);
    check_contains(err.message, "Is a directory");
}

static void test_load_unreadable(void **state) {
    temp_files *t = *state;
    if (geteuid() == 0) skip(); /* root reads a mode-000 file */
    write_file(t->path, minimal_text);
    assert_int_equal(chmod(t->path, 0), 0);
    mft_scenario s;
    mft_error err;
    assert_int_equal(mft_scenario_load(t->path, NULL, 0, &s, &err), MFT_ERR_IO);
    check_contains(err.message, t->path);
    check_contains(err.message, "Permission denied");
}

/* ----------------------------------------------------------------------------------------- */
/* Malformed inputs: the base below with one line replaced and/or text appended, or a --set.  */

static const char *const base_lines[] = {
    NULL,
    "[material]",                             /* 1 */
    "reduced_modulus = 0.83 MPa",             /* 2 */
    "work_of_adhesion = 0.037 J/m^2",         /* 3 */
    "gent_schultz_c = 31",                    /* 4 */
    "gent_schultz_n = 0.25",                  /* 5 */
    "[indenter]",                             /* 6 */
    "radius = 70 mm",                         /* 7 */
    "[protocol]",                             /* 8 */
    "max_load = 12 mN, 25 mN, 35 mN",         /* 9 */
    "velocity = 0.2 um/s, 2 um/s, 20 um/s",   /* 10 */
    "velocity_factor = 0.8",                  /* 11 */
};
#define BASE_LINE_COUNT 11

typedef struct {
    const char *name;
    int line;                /* line of the base to replace, 0 for none */
    const char *replacement; /* "" leaves the line empty (numbering is kept) */
    const char *append;      /* appended after line 11 (so it starts at line 12) */
    const char *override;    /* one --set, or NULL */
    mft_status status;
    const char *fragments[3];
} bad_case;

#define X10 "xxxxxxxxxx"
#define X100 X10 X10 X10 X10 X10 X10 X10 X10 X10 X10
#define SIXTY_FIVE_VALUES                                                                       \
    "1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21,22,23,24,25,26,27,28,29,30,31,32,33," \
    "34,35,36,37,38,39,40,41,42,43,44,45,46,47,48,49,50,51,52,53,54,55,56,57,58,59,60,61,62,63," \
    "64,65"
#define LATTICE_OK "[surface]\nkind = lattice\nside = 1 mm\ndensity = 2e7 1/m^2\n" \
                   "height_mean = 100 um\n"

static const bad_case bad_cases[] = {
    {"wrong_dimension", 7, "radius = 3 N", NULL, NULL, MFT_ERR_UNITS,
     {"bad.ini:7: [indenter] radius = '3 N': unit 'N' is not a length (expected m)"}},
    {"wrong_dimension_density", 0, NULL, "[surface]\ndensity = 2e7 m^2\n", NULL, MFT_ERR_UNITS,
     {"bad.ini:13: [surface] density = '2e7 m^2': unit 'm^2' is not a number per area "
      "(expected 1/m^2)"}},
    {"unknown_key_in_surface", 0, NULL, LATTICE_OK "radius_min = 80 um\ndensity2 = 1\n", NULL,
     MFT_ERR_PARSE, {"bad.ini:18: [surface] unknown key 'density2'", "known: kind, file"}},
    {"wrong_dimension_list", 9, "max_load = 12 mN, 25 mm", NULL, NULL, MFT_ERR_UNITS,
     {"bad.ini:9: [protocol] max_load = '12 mN, 25 mm'", "value 2 '25 mm'",
      "unit 'mm' is not a force (expected N)"}},
    {"unknown_unit", 7, "radius = 70 furlongz", NULL, NULL, MFT_ERR_UNITS,
     {"bad.ini:7:", "radius = '70 furlongz'", "unknown unit 'furlongz'"}},
    {"unknown_key", 7, "radiu = 70 mm", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:7: [indenter] unknown key 'radiu'", "(known: radius)"}},
    {"unknown_section", 6, "[indentor]", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:6: unknown section [indentor]", "[indenter]"}},
    {"unknown_empty_section", 0, NULL, "[outputs]\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:12: unknown section [outputs]"}},
    {"duplicate_key", 0, NULL, "max_load = 1 mN\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:12: [protocol] max_load is given twice (first at line 9)"}},
    {"duplicate_section", 0, NULL, "[material]\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:12: section [material] appears twice (first at line 1)"}},
    {"missing_required_key", 7, "", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini: missing required key [indenter] radius"}},
    {"nan", 7, "radius = nan", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:7: [indenter] radius = 'nan': not a finite number"}},
    {"inf", 7, "radius = inf mm", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:7:", "radius = 'inf mm'", "not a finite number"}},
    {"overflow", 2, "reduced_modulus = 1e400 Pa", NULL, NULL, MFT_ERR_RANGE,
     {"bad.ini:2: [material] reduced_modulus = '1e400 Pa'", "overflow"}},
    {"empty_value", 7, "radius =", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:7: [indenter] radius = '': empty value"}},
    {"garbage", 7, "radius = seventy mm", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:7:", "radius = 'seventy mm'", "not a number"}},
    {"missing_comma", 7, "radius = 70 2", NULL, NULL, MFT_ERR_UNITS,
     {"bad.ini:7:", "'2' is not a unit"}},
    {"scalar_given_a_list", 7, "radius = 70 mm, 80 mm", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:7:", "takes one value, not a list"}},
    {"negative_radius", 7, "radius = -70 mm", NULL, NULL, MFT_ERR_RANGE,
     {"bad.ini:7: [indenter] radius = '-70 mm': must be > 0", "-0.07 m"}},
    {"zero_modulus", 2, "reduced_modulus = 0 MPa", NULL, NULL, MFT_ERR_RANGE,
     {"bad.ini:2:", "reduced_modulus = '0 MPa'", "must be > 0"}},
    {"n_zero", 5, "gent_schultz_n = 0", NULL, NULL, MFT_ERR_RANGE,
     {"bad.ini:5: [material] gent_schultz_n = '0': must be in (0, 1]"}},
    {"n_too_big", 5, "gent_schultz_n = 1.5", NULL, NULL, MFT_ERR_RANGE,
     {"bad.ini:5: [material] gent_schultz_n = '1.5': must be in (0, 1]"}},
    {"c_with_unit", 4, "gent_schultz_c = 31 s/m", NULL, NULL, MFT_ERR_UNITS,
     {"bad.ini:4: [material] gent_schultz_c = '31 s/m'", "bare SI number"}},
    {"c_negative", 4, "gent_schultz_c = -31", NULL, NULL, MFT_ERR_RANGE,
     {"bad.ini:4:", "must be > 0"}},
    {"velocity_factor_zero", 11, "velocity_factor = 0", NULL, NULL, MFT_ERR_RANGE,
     {"bad.ini:11: [protocol] velocity_factor = '0': must be > 0"}},
    {"mixed_list", 10, "velocity = 0.2, 2, 20 um/s", NULL, NULL, MFT_ERR_UNITS,
     {"bad.ini:10: [protocol] velocity = '0.2, 2, 20 um/s'", "write a unit on each value",
      "'0.2 um/s, 2 um/s, 20 um/s'"}},
    {"empty_list_element", 9, "max_load = 12 mN, , 35 mN", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:9:", "max_load = '12 mN, , 35 mN'", "value 2 is empty"}},
    {"trailing_comma", 9, "max_load = 12 mN, 25 mN,", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:9:", "value 3 is empty"}},
    {"duplicate_list_value", 9, "max_load = 12 mN, 25 mN, 0.012 N", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:9:", "values 1 and 3 are equal"}},
    {"negative_list_value", 10, "velocity = 2 um/s, -2 um/s", NULL, NULL, MFT_ERR_RANGE,
     {"bad.ini:10:", "value 2 '-2 um/s': must be > 0"}},
    {"list_too_long", 0, NULL, NULL, "protocol.beta=" SIXTY_FIVE_VALUES, MFT_ERR_RANGE,
     {"--set protocol.beta=1,2,3", "more than 64 values"}},
    {"bad_integer", 0, NULL, "[output]\ncurve_points = 2.5\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:13: [output] curve_points = '2.5'", "integer"}},
    {"integer_with_exponent", 0, NULL, "[surface]\nrealizations = 1e3\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:13: [surface] realizations = '1e3'", "digits only"}},
    {"realizations_zero", 0, NULL, "[surface]\nrealizations = 0\n", NULL, MFT_ERR_RANGE,
     {"bad.ini:13:", "realizations = '0'", "[1, 1000000]"}},
    {"curve_points_too_many", 0, NULL, "[output]\ncurve_points = 10000001\n", NULL,
     MFT_ERR_RANGE, {"bad.ini:13:", "[10, 10000000]"}},
    {"negative_seed", 0, NULL, "[surface]\nseed = -1\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:13: [surface] seed = '-1'", "integer"}},
    {"seed_overflow", 0, NULL, "[surface]\nseed = 99999999999999999999999\n", NULL,
     MFT_ERR_RANGE, {"bad.ini:13:", "seed = '99999999999999999999999'"}},
    {"bad_kind", 0, NULL, "[surface]\nkind = hexagonal\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:13: [surface] kind = 'hexagonal'", "smooth, lattice, random, file"}},
    {"bad_unloading", 0, NULL, "unloading = plastic\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:12: [protocol] unloading = 'plastic'", "elastic or viscoelastic"}},
    {"unloading_twice", 0, NULL, "unloading = elastic, elastic\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:12:", "'elastic' is given twice"}},
    {"viscoelastic_without_rate", 10, "", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini: [protocol] unloading (default: elastic, viscoelastic)", "velocity or beta"}},
    {"viscoelastic_without_rate_explicit", 10, "unloading = viscoelastic", NULL, NULL,
     MFT_ERR_PARSE, {"bad.ini:10: [protocol] unloading = 'viscoelastic'", "velocity or beta"}},
    {"lattice_missing_keys", 0, NULL, "[surface]\nkind = lattice\nside = 1 mm\n", NULL,
     MFT_ERR_PARSE,
     {"bad.ini:13: [surface] kind = 'lattice'", "needs [surface] density, height_mean, "
                                                "radius_min"}},
    {"file_kind_without_file", 0, NULL, "[surface]\nkind = file\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:13: [surface] kind = 'file'", "needs [surface] file"}},
    {"radius_max_below_min", 0, NULL, LATTICE_OK "radius_min = 80 um\nradius_max = 50 um\n",
     NULL, MFT_ERR_RANGE, {"bad.ini:18: [surface] radius_max = '50 um'", "radius_min"}},
    {"negative_height_sigma", 0, NULL, "[surface]\nheight_sigma = -1 um\n", NULL, MFT_ERR_RANGE,
     {"bad.ini:13:", "height_sigma = '-1 um'", "must be >= 0"}},
    {"negative_probe_load", 0, NULL, "[output]\nprobe_load = -1 mN\n", NULL, MFT_ERR_RANGE,
     {"bad.ini:13: [output] probe_load = '-1 mN'", "must be > 0"}},
    {"syntax_no_equals", 7, "radius 70 mm", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:7:", "expected 'key = value'", "'radius 70 mm'"}},
    {"section_without_bracket", 6, "[indenter", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:6: section header '[indenter' has no closing ']'"}},
    {"key_outside_section", 1, "", NULL, NULL, MFT_ERR_PARSE,
     {"bad.ini:2:", "outside any section"}},
    {"continuation_line", 0, NULL, "   45 mN\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:12:", "expected 'key = value'"}},
    {"over_long_line", 0, NULL, "; " X100 X100 "\n", NULL, MFT_ERR_PARSE,
     {"bad.ini:12: line is longer than 197 characters"}},
    {"override_wrong_dimension", 0, NULL, NULL, "indenter.radius=3 N", MFT_ERR_UNITS,
     {"--set indenter.radius=3 N: unit 'N' is not a length (expected m)"}},
    {"override_no_equals", 0, NULL, NULL, "indenter.radius", MFT_ERR_PARSE,
     {"--set indenter.radius: expected section.key=value"}},
    {"override_no_dot", 0, NULL, NULL, "radius=3 mm", MFT_ERR_PARSE,
     {"--set radius=3 mm: expected section.key=value"}},
    {"override_unknown_section", 0, NULL, NULL, "indentor.radius=3 mm", MFT_ERR_PARSE,
     {"--set indentor.radius=3 mm: unknown section [indentor]"}},
    {"override_unknown_key", 0, NULL, NULL, "indenter.diameter=3 mm", MFT_ERR_PARSE,
     {"--set indenter.diameter=3 mm: unknown key 'diameter' in [indenter]"}},
    {"override_empty_value", 0, NULL, NULL, "protocol.max_load=", MFT_ERR_PARSE,
     {"--set protocol.max_load=: empty value"}},
    {"override_bad_kind", 0, NULL, NULL, "surface.kind=lattice", MFT_ERR_PARSE,
     {"--set surface.kind=lattice: needs [surface] side"}},
};
#define BAD_CASE_COUNT (sizeof bad_cases / sizeof bad_cases[0])

static void test_bad(void **state) {
    const bad_case *c = *state;
    char text[4096];
    size_t used = 0;
    for (int i = 1; i <= BASE_LINE_COUNT; i++) {
        const char *line = i == c->line ? c->replacement : base_lines[i];
        used += (size_t)snprintf(text + used, sizeof text - used, "%s\n", line);
    }
    if (c->append != NULL)
        used += (size_t)snprintf(text + used, sizeof text - used, "%s", c->append);
    assert_true(used < sizeof text);

    const char *const sets[] = {c->override};
    mft_scenario s;
    mft_error err;
    const mft_status status = mft_scenario_parse(text, used, "bad.ini", NULL, sets,
                                                 c->override != NULL ? 1 : 0, &s, &err);
    if (status != c->status)
        fail_msg("%s: status %d (%s), expected %d; message: %s", c->name, (int)status,
                 mft_strerror(status), (int)c->status, err.message);
    assert_int_equal(err.status, status);
    for (size_t i = 0; i < 3 && c->fragments[i] != NULL; i++)
        check_contains(err.message, c->fragments[i]);
}

int main(void) {
    static const struct CMUnitTest fixed[] = {
        cmocka_unit_test(test_paper_scenario),
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_radius_max_default),
        cmocka_unit_test(test_unit_forms),
        cmocka_unit_test(test_quantity_errors),
        cmocka_unit_test(test_exact_messages),
        cmocka_unit_test(test_overrides),
        cmocka_unit_test(test_override_supplies_required),
        cmocka_unit_test(test_beta_without_velocity),
        cmocka_unit_test(test_smooth_ignores_surface_keys),
        cmocka_unit_test(test_surface_file_resolution),
        cmocka_unit_test(test_syntax_variants),
        cmocka_unit_test(test_line_length_limit),
        cmocka_unit_test(test_nul_byte),
        cmocka_unit_test(test_locale_independent),
        cmocka_unit_test(test_kind_names),
        cmocka_unit_test(test_null_arguments),
        cmocka_unit_test_setup_teardown(test_load_file, temp_setup, temp_teardown),
        cmocka_unit_test_setup_teardown(test_load_error_names_file_line, temp_setup,
                                        temp_teardown),
        cmocka_unit_test_setup_teardown(test_load_empty_file, temp_setup, temp_teardown),
        cmocka_unit_test_setup_teardown(test_load_missing_file, temp_setup, temp_teardown),
        cmocka_unit_test_setup_teardown(test_load_directory, temp_setup, temp_teardown),
        cmocka_unit_test_setup_teardown(test_load_unreadable, temp_setup, temp_teardown),
    };
    enum { FIXED_COUNT = sizeof fixed / sizeof fixed[0] };
    /* One named test per malformed input, so a failure says which one. */
    struct CMUnitTest tests[FIXED_COUNT + BAD_CASE_COUNT];
    memcpy(tests, fixed, sizeof fixed);
    for (size_t i = 0; i < BAD_CASE_COUNT; i++) {
        const struct CMUnitTest t = {bad_cases[i].name, test_bad, NULL, NULL,
                                     (void *)(uintptr_t)&bad_cases[i]};
        tests[FIXED_COUNT + i] = t;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
