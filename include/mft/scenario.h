/* mft/scenario.h: scenario files (INI) with units.
 *
 * A scenario is an INI file read with inih; every dimensional value may carry a unit that
 * UDUNITS-2 understands ("25 mN", "0.83 MPa", "105 um", "2 um/s", "2e7 1/m^2"); a bare number is
 * SI. List keys take comma-separated values, each with its own unit ("12 mN, 25 mN") or all bare;
 * a list mixing the two is refused as ambiguous. Sections and keys (docs/cli.md):
 *
 *   [material]  reduced_modulus (Pa), work_of_adhesion (J/m^2), gent_schultz_c (bare SI number,
 *               (m/s)^-n), gent_schultz_n (in (0, 1])                             all required
 *   [indenter]  radius (m)                                                            required
 *   [surface]   kind = smooth | lattice | random | file (default smooth), file (path, relative to
 *               the scenario's folder), side (m), density (1/m^2), height_mean (m),
 *               height_sigma (m, default 0), radius_min (m), radius_max (m, default radius_min),
 *               seed (default 1), realizations (default 1)
 *   [protocol]  max_load (N, list, required), velocity (m/s, list, imposed), velocity_factor
 *               (default 1), beta (list, dimensionless; overrides velocity),
 *               unloading (list of elastic | viscoelastic, default both)
 *   [output]    probe_load (N, optional), curve_points (default 1000),
 *               write_surfaces (true | false, default true)
 *
 * Syntax: inih's, with ';' or '#' comment lines, inline "; comment" after whitespace, and
 * "key = value" or "key: value". Leading whitespace is ignored, so INI continuation lines are
 * not supported; a line holds at most 197 characters (inih's buffer); a section appears once,
 * a key once per file. Numbers are decimal (no hex, nan or inf) and read in the "C" locale
 * whatever the application's locale. Units must have the key's dimension (offset units such as
 * degC are refused); gent_schultz_c takes no unit. Integers (seed, realizations, curve_points)
 * are written with digits only. A list holds at most MFT_SCENARIO_LIST_MAX distinct values.
 * Surface kinds: lattice and random need side, density, height_mean and radius_min; file needs
 * file; smooth needs nothing. [surface] keys a kind does not use are still range-checked and
 * stored, but ignored (so that "--set surface.kind=smooth" works on a rough scenario).
 *
 * The plain struct below is the parsed result: all values SI after defaults. */
#ifndef MFT_SCENARIO_H
#define MFT_SCENARIO_H

#include <stddef.h>

#include "mft/contact.h" /* MFT_UNLOADING_* */
#include "mft/material.h"
#include "mft/status.h"
#include "mft/surface.h" /* mft_surface_kind */

#ifdef __cplusplus
extern "C" {
#endif

#define MFT_SCENARIO_LIST_MAX 64   /* most values in one list key */
#define MFT_SCENARIO_PATH_MAX 4096 /* longest file path */



typedef struct {
    char source[MFT_SCENARIO_PATH_MAX]; /* the scenario file's path as given */
    mft_material material;
    double indenter_radius_m;
    struct {
        mft_surface_kind kind;
        char file[MFT_SCENARIO_PATH_MAX]; /* resolved against the scenario's folder; "" if none */
        double side_m;                    /* 0 when not given */
        double density_m2;                /* 1/m^2; 0 when not given */
        double height_mean_m;             /* 0 when not given */
        double height_sigma_m;            /* default 0 */
        double radius_min_m;              /* 0 when not given */
        double radius_max_m;              /* default radius_min_m */
        unsigned long seed;               /* default 1 */
        unsigned realizations;            /* default 1, >= 1 */
    } surface;
    struct {
        size_t max_load_count;
        double max_load_N[MFT_SCENARIO_LIST_MAX];
        size_t velocity_count; /* 0 when not given */
        double velocity_m_s[MFT_SCENARIO_LIST_MAX];
        double velocity_factor; /* default 1, > 0 */
        size_t beta_count;      /* 0 when not given; when > 0 it replaces velocity */
        double beta[MFT_SCENARIO_LIST_MAX];
        unsigned unloading; /* MFT_UNLOADING_* bits, default both */
    } protocol;
    struct {
        int has_probe_load;
        double probe_load_N;
        size_t curve_points; /* default 1000, in [10, 10^7] */
        int write_surfaces;  /* default 1: DIR/surfaces/r<k>.csv for every realization */
    } output;
} mft_scenario;

/* Reads a scenario file, then applies overrides "section.key=value" (the CLI's --set), in order,
 * then fills defaults and checks ranges and required keys. Errors name the file and line (or the
 * override), the key and the value, e.g.
 *   "examples/a.ini:7: [indenter] radius = '3 N': unit 'N' is not a length (expected m)".
 * A viscoelastic unloading needs velocity or beta. Overrides may replace a key of the file or
 * add one, a later override replacing an earlier one; a relative [surface] file from an
 * override is resolved against the scenario's folder too. On failure *out is unspecified and
 * err (when not NULL) holds the first error found.
 * The UDUNITS database is loaded (at most once per call, only if a value has a unit) and freed
 * before returning. Thread safety: this library keeps no shared state, but UDUNITS-2's XML
 * reader and unit parser do (global flex/bison state), so do not call these functions, or
 * mft_quantity_parse, concurrently from several threads, nor alongside other UDUNITS-2 use.
 * Side effect: UDUNITS-2's process-wide error-message handler is set to ut_ignore. */
mft_status mft_scenario_load(const char *path, const char *const *overrides,
                             size_t override_count, mft_scenario *out, mft_error *err);

/* Same as mft_scenario_load for a scenario held in memory (text of length len, not necessarily
 * NUL-terminated; a NUL byte in it is an error); name is used in messages and copied to
 * out->source (NULL: "(scenario)" in messages, "" in source) and base_dir resolves a relative
 * [surface] file (NULL or "": the current directory). */
mft_status mft_scenario_parse(const char *text, size_t len, const char *name,
                              const char *base_dir, const char *const *overrides,
                              size_t override_count, mft_scenario *out, mft_error *err);

/* Parses one quantity "value [unit]" (a bare number is SI) into the SI unit si_unit ("m", "N",
 * "Pa", "J/m^2", "m/s", "1/m^2", "1" for dimensionless). Errors say what the text was and which
 * dimension was expected. Non-finite, overflowing or underflowing values are refused; *value_si
 * is left untouched on failure. Same thread-safety note and side effect as mft_scenario_load. */
mft_status mft_quantity_parse(const char *text, const char *si_unit, double *value_si,
                              mft_error *err);

/* Writes sc as a complete scenario file at path (atomically: a temporary file renamed into
 * place), every key of the struct in SI as a bare number with the shortest decimal that reads
 * back to the same double (at most 17 digits, "C" locale), so that mft_scenario_load gives the
 * same struct back (except source). Lists are comma-separated; unloading as names; probe_load
 * only when set; [surface] keys that are 0 ("not given") are left out; the surface file path
 * is written as stored — already resolved against the original scenario's folder, so a relative
 * one reads back right only when path is in the current directory (pass an absolute one
 * otherwise). A value line longer than the reader's limit (197 characters: a long list), or a
 * file path the INI syntax cannot hold (a newline, " ;" or surrounding spaces), is
 * MFT_ERR_RANGE and nothing is written. The struct is checked as the reader would (material,
 * radius, max_load) before anything is written. */
mft_status mft_scenario_write_ini(const mft_scenario *sc, const char *path, mft_error *err);


#ifdef __cplusplus
}
#endif

#endif
