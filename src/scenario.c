/* src/scenario.c: scenario files (INI with units) read into an mft_scenario (mft/scenario.h,
 * keys and units in docs/cli.md).
 *
 * Reading. inih parses the INI syntax, but every line goes through our own reader
 * (read_line), because this inih is built without INI_HANDLER_LINENO and because inih alone
 * would hide several mistakes:
 *   - line numbers: inih calls the reader once per line and the handler for that line before
 *     asking for the next one, so the reader's counter is the handler's line;
 *   - a line longer than inih's buffer would be split silently into two "lines", and a NUL byte
 *     would truncate one: both are refused with the line number;
 *   - leading whitespace is stripped, so an indented line is never taken for an inih
 *     "continuation line" (which would reach us as a puzzling second value of the previous key;
 *     continuation lines are thus not supported, and an indented value fragment becomes a
 *     syntax error that shows the line);
 *   - inih reports no event for a section header, so an empty unknown or repeated section would
 *     go unnoticed: the reader checks headers itself, and also recognises the lines inih would
 *     reject, to report them with their text (inih only returns the first bad line's number).
 * The classification mirrors inih's defaults (';' and '#' start a comment line, an inline
 * comment is ';' after whitespace, "name = value" or "name: value").
 *
 * Values. A value is a decimal number, optionally followed by a unit that UDUNITS-2 converts to
 * the key's SI unit; a bare number is SI. Numbers are scanned by hand (so that "70mm" splits,
 * and hex floats, "nan" and "inf" are refused) and converted with strtod under a thread-local
 * "C" locale (uselocale), so an application that calls setlocale() cannot turn "0.83" into 0.
 * Each value is converted and range-checked when its line (or --set override) is read, so the
 * message names that line; checks involving several keys (required keys, what a surface kind
 * needs, radius_max >= radius_min, a rate for viscoelastic unloading) run once at the end.
 *
 * Resources: the UDUNITS-2 database is loaded at most once per call, lazily (a scenario written
 * in bare SI numbers never loads it), and freed before returning; nothing is printed. */
#include <errno.h>
#include <limits.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <ini.h>
#include <udunits2.h>

#include "internal.h"
#include "mft/scenario.h"

/* Longest single value or list element we accept, in bytes. A file line is shorter anyway
 * (inih's line buffer); this bounds --set values, whose length nothing else limits. */
#define ELEMENT_MAX 256
/* Room for the "why" part of a message (what is wrong with a value). */
#define WHY_MAX 640
/* How much of a value's text is kept to quote it in messages of the final checks. */
#define VALUE_TEXT_MAX 200
/* Two list values closer than this (relative) are the same run: "12 mN, 0.012 N" are equal even
 * though the unit conversion may leave them one rounding apart. */
#define LIST_DUPLICATE_RTOL 1e-12

/* Integer ranges and defaults (mft/scenario.h). */
#define CURVE_POINTS_MIN 10UL
#define CURVE_POINTS_MAX 10000000UL
#define CURVE_POINTS_DEFAULT 1000
#define REALIZATIONS_MIN 1UL
#define REALIZATIONS_MAX 1000000UL
#define REALIZATIONS_DEFAULT 1u
#define SEED_DEFAULT 1UL
#define VELOCITY_FACTOR_DEFAULT 1.0

/* Name used in messages for a scenario parsed from memory without a name. */
#define UNNAMED_SCENARIO "(scenario)"

/* ----------------------------------------------------------------------------------------- */
/* Sections and keys                                                                          */

typedef enum {
    SEC_MATERIAL,
    SEC_INDENTER,
    SEC_SURFACE,
    SEC_PROTOCOL,
    SEC_OUTPUT,
    SECTION_COUNT
} section_id;

#define SEC_NONE (-1)

static const char *const section_names[SECTION_COUNT] = {"material", "indenter", "surface",
                                                         "protocol", "output"};

typedef enum {
    K_REDUCED_MODULUS,
    K_WORK_OF_ADHESION,
    K_GENT_SCHULTZ_C,
    K_GENT_SCHULTZ_N,
    K_RADIUS,
    K_KIND,
    K_FILE,
    K_SIDE,
    K_DENSITY,
    K_HEIGHT_MEAN,
    K_HEIGHT_SIGMA,
    K_RADIUS_MIN,
    K_RADIUS_MAX,
    K_SEED,
    K_REALIZATIONS,
    K_MAX_LOAD,
    K_VELOCITY,
    K_VELOCITY_FACTOR,
    K_BETA,
    K_UNLOADING,
    K_PROBE_LOAD,
    K_CURVE_POINTS,
    K_WRITE_SURFACES,
    KEY_COUNT
} key_id;

typedef enum {
    V_QUANTITY, /* one number, optional unit converted to si_unit */
    V_BARE,     /* one number, no unit allowed (its SI unit is not a fixed unit) */
    V_LIST,     /* comma-separated quantities, each with its own unit or all bare */
    V_INTEGER,  /* decimal digits only, in [int_min, int_max] */
    V_KIND,     /* smooth | lattice | random | file */
    V_PATH,     /* a file path, resolved against the scenario's folder */
    V_UNLOADING, /* comma-separated elastic | viscoelastic */
    V_BOOL       /* true | false */
} value_type;

typedef enum {
    R_ANY,
    R_POSITIVE,    /* > 0 */
    R_NONNEGATIVE, /* >= 0 */
    R_EXPONENT     /* in (0, 1]: the Gent-Schultz exponent n */
} range_rule;

typedef struct {
    section_id section;
    const char *name;
    value_type type;
    const char *si_unit; /* quantities and lists */
    range_rule range;
    unsigned long int_min, int_max; /* integers */
    int required;
} key_spec;

static const key_spec keys[KEY_COUNT] = {
    [K_REDUCED_MODULUS] = {SEC_MATERIAL, "reduced_modulus", V_QUANTITY, "Pa", R_POSITIVE, 0, 0, 1},
    [K_WORK_OF_ADHESION] = {SEC_MATERIAL, "work_of_adhesion", V_QUANTITY, "J/m^2", R_POSITIVE, 0,
                            0, 1},
    /* c is in (m/s)^-n: its unit depends on n, so only a bare SI number is meaningful. */
    [K_GENT_SCHULTZ_C] = {SEC_MATERIAL, "gent_schultz_c", V_BARE, NULL, R_POSITIVE, 0, 0, 1},
    [K_GENT_SCHULTZ_N] = {SEC_MATERIAL, "gent_schultz_n", V_QUANTITY, "1", R_EXPONENT, 0, 0, 1},
    [K_RADIUS] = {SEC_INDENTER, "radius", V_QUANTITY, "m", R_POSITIVE, 0, 0, 1},
    [K_KIND] = {SEC_SURFACE, "kind", V_KIND, NULL, R_ANY, 0, 0, 0},
    [K_FILE] = {SEC_SURFACE, "file", V_PATH, NULL, R_ANY, 0, 0, 0},
    [K_SIDE] = {SEC_SURFACE, "side", V_QUANTITY, "m", R_POSITIVE, 0, 0, 0},
    [K_DENSITY] = {SEC_SURFACE, "density", V_QUANTITY, "1/m^2", R_POSITIVE, 0, 0, 0},
    [K_HEIGHT_MEAN] = {SEC_SURFACE, "height_mean", V_QUANTITY, "m", R_POSITIVE, 0, 0, 0},
    [K_HEIGHT_SIGMA] = {SEC_SURFACE, "height_sigma", V_QUANTITY, "m", R_NONNEGATIVE, 0, 0, 0},
    [K_RADIUS_MIN] = {SEC_SURFACE, "radius_min", V_QUANTITY, "m", R_POSITIVE, 0, 0, 0},
    [K_RADIUS_MAX] = {SEC_SURFACE, "radius_max", V_QUANTITY, "m", R_POSITIVE, 0, 0, 0},
    [K_SEED] = {SEC_SURFACE, "seed", V_INTEGER, NULL, R_ANY, 0, ULONG_MAX, 0},
    [K_REALIZATIONS] = {SEC_SURFACE, "realizations", V_INTEGER, NULL, R_ANY, REALIZATIONS_MIN,
                        REALIZATIONS_MAX, 0},
    [K_MAX_LOAD] = {SEC_PROTOCOL, "max_load", V_LIST, "N", R_POSITIVE, 0, 0, 1},
    [K_VELOCITY] = {SEC_PROTOCOL, "velocity", V_LIST, "m/s", R_POSITIVE, 0, 0, 0},
    [K_VELOCITY_FACTOR] = {SEC_PROTOCOL, "velocity_factor", V_QUANTITY, "1", R_POSITIVE, 0, 0, 0},
    [K_BETA] = {SEC_PROTOCOL, "beta", V_LIST, "1", R_POSITIVE, 0, 0, 0},
    [K_UNLOADING] = {SEC_PROTOCOL, "unloading", V_UNLOADING, NULL, R_ANY, 0, 0, 0},
    [K_PROBE_LOAD] = {SEC_OUTPUT, "probe_load", V_QUANTITY, "N", R_POSITIVE, 0, 0, 0},
    [K_CURVE_POINTS] = {SEC_OUTPUT, "curve_points", V_INTEGER, NULL, R_ANY, CURVE_POINTS_MIN,
                        CURVE_POINTS_MAX, 0},
    [K_WRITE_SURFACES] = {SEC_OUTPUT, "write_surfaces", V_BOOL, NULL, R_ANY, 0, 0, 0},
};

/* Keys a surface kind needs besides itself (the others in [surface] are checked and ignored). */
static const key_id lattice_needs[] = {K_SIDE, K_DENSITY, K_HEIGHT_MEAN, K_RADIUS_MIN};
static const key_id file_needs[] = {K_FILE};

#define KIND_COUNT ((size_t)MFT_SURFACE_FILE + 1) /* names: mft_surface_kind_name */

/* How a dimension is named in "unit 'N' is not a length (expected m)". */
static const struct {
    const char *si_unit;
    const char *what;
} dimension_names[] = {
    {"m", "a length"},           {"N", "a force"},
    {"Pa", "a pressure"},        {"J/m^2", "an energy per area"},
    {"m/s", "a velocity"},       {"1/m^2", "a number per area"},
    {"1", "dimensionless"},
};

/* ----------------------------------------------------------------------------------------- */
/* Small string helpers (ASCII only: the parse must not depend on the locale)                 */

static int is_space(int c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

static int is_digit(int c) { return c >= '0' && c <= '9'; }

static int is_alpha(int c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }

/* Trims whitespace around [s, s + *len); returns the new start and updates *len. */
static const char *trim_span(const char *s, size_t *len) {
    size_t n = *len;
    while (n > 0 && is_space((unsigned char)*s)) {
        s++;
        n--;
    }
    while (n > 0 && is_space((unsigned char)s[n - 1])) n--;
    *len = n;
    return s;
}

static int span_equals(const char *s, size_t len, const char *word) {
    return strlen(word) == len && memcmp(s, word, len) == 0;
}

/* inih's ini_find_chars_or_comment with its defaults: the first of chars, or an inline ';'
 * comment (a ';' after whitespace), or the end of the string. */
static const char *find_chars_or_comment(const char *s, const char *chars) {
    int was_space = 0;
    while (*s && strchr(chars, *s) == NULL && !(was_space && *s == ';')) {
        was_space = is_space((unsigned char)*s);
        s++;
    }
    return s;
}

/* Checks that s is well-formed UTF-8 (UDUNITS-2 reads an invalid byte as the unit "1"). */
static int utf8_valid(const char *s) {
    const unsigned char *p = (const unsigned char *)s;
    while (*p) {
        size_t follow;
        if (*p < 0x80)
            follow = 0;
        else if (*p >= 0xC2 && *p <= 0xDF)
            follow = 1;
        else if (*p >= 0xE0 && *p <= 0xEF)
            follow = 2;
        else if (*p >= 0xF0 && *p <= 0xF4)
            follow = 3;
        else
            return 0;
        p++;
        for (size_t i = 0; i < follow; i++, p++)
            if ((*p & 0xC0) != 0x80) return 0;
    }
    return 1;
}

/* Formats the "why" of a message; truncation is acceptable (messages are bounded anyway), and
 * going through vsnprintf keeps -Wformat-truncation from flagging each bounded call. */
static void why_set(char *why, size_t why_size, const char *fmt, ...) MFT__PRINTF(3, 4);
static void why_set(char *why, size_t why_size, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, why_size, fmt, ap);
    va_end(ap);
}

/* Thread-safe strerror (XSI strerror_r under _POSIX_C_SOURCE). */
static void describe_errno(int errnum, char *buf, size_t size) {
    if (strerror_r(errnum, buf, size) != 0) snprintf(buf, size, "error %d", errnum);
}

static int section_find(const char *name, size_t len) {
    name = trim_span(name, &len);
    for (int i = 0; i < SECTION_COUNT; i++)
        if (span_equals(name, len, section_names[i])) return i;
    return SEC_NONE;
}

static int key_find(int section, const char *name, size_t len) {
    name = trim_span(name, &len);
    for (int k = 0; k < KEY_COUNT; k++)
        if ((int)keys[k].section == section && span_equals(name, len, keys[k].name)) return k;
    return -1;
}

static void list_sections(char *buf, size_t size) {
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < SECTION_COUNT && used < size; i++) {
        int n = snprintf(buf + used, size - used, "%s[%s]", i ? ", " : "", section_names[i]);
        if (n < 0) break;
        used += (size_t)n;
    }
}

static void list_keys(int section, char *buf, size_t size) {
    size_t used = 0;
    buf[0] = '\0';
    for (int k = 0; k < KEY_COUNT && used < size; k++) {
        if ((int)keys[k].section != section) continue;
        int n = snprintf(buf + used, size - used, "%s%s", used ? ", " : "", keys[k].name);
        if (n < 0) break;
        used += (size_t)n;
    }
}

/* ----------------------------------------------------------------------------------------- */
/* Numbers and units                                                                          */

/* The UDUNITS-2 unit system, loaded on first use. */
typedef struct {
    ut_system *system;
} unit_db;

static mft_status unit_db_get(unit_db *db, ut_system **system, char *why, size_t why_size) {
    if (db->system == NULL) {
        /* UDUNITS prints its diagnostics to stderr by default; the library never prints. The
         * handler is process-wide in UDUNITS: setting it to the same value from every call is
         * the least intrusive way to keep it quiet (documented in mft/scenario.h). */
        ut_set_error_message_handler(ut_ignore);
        db->system = ut_read_xml(NULL);
        if (db->system == NULL) {
            why_set(why, why_size,
                    "cannot load the UDUNITS-2 unit database (ut_read_xml status %d)",
                    (int)ut_get_status());
            return MFT_ERR_UNITS;
        }
    }
    *system = db->system;
    return MFT_OK;
}

static void unit_db_free(unit_db *db) {
    if (db->system != NULL) ut_free_system(db->system);
    db->system = NULL;
}

/* Length of the decimal number [+-]digits[.digits][(e|E)[+-]digits] at the start of s, 0 if
 * there is none. An 'e' not followed by digits is left to the unit ("3 e" is not "3e"). */
static size_t scan_decimal(const char *s) {
    size_t i = 0, digits = 0;
    if (s[i] == '+' || s[i] == '-') i++;
    while (is_digit((unsigned char)s[i])) {
        i++;
        digits++;
    }
    if (s[i] == '.') {
        i++;
        while (is_digit((unsigned char)s[i])) {
            i++;
            digits++;
        }
    }
    if (digits == 0) return 0;
    if (s[i] == 'e' || s[i] == 'E') {
        size_t j = i + 1;
        if (s[j] == '+' || s[j] == '-') j++;
        if (is_digit((unsigned char)s[j])) {
            while (is_digit((unsigned char)s[j])) j++;
            i = j;
        }
    }
    return i;
}

static const char *dimension_name(const char *si_unit) {
    for (size_t i = 0; i < sizeof dimension_names / sizeof dimension_names[0]; i++)
        if (strcmp(dimension_names[i].si_unit, si_unit) == 0) return dimension_names[i].what;
    return NULL;
}

/* Converts value [unit_text] to si_unit. */
static mft_status convert_to_si(unit_db *db, double value, const char *unit_text,
                                const char *si_unit, double *value_si, char *why,
                                size_t why_size) {
    ut_system *system = NULL;
    mft_status status = unit_db_get(db, &system, why, why_size);
    if (status != MFT_OK) return status;

    ut_unit *from = ut_parse(system, unit_text, UT_UTF8);
    if (from == NULL) {
        why_set(why, why_size, "unknown unit '%s'", unit_text);
        return MFT_ERR_UNITS;
    }
    ut_unit *to = ut_parse(system, si_unit, UT_ASCII);
    if (to == NULL) {
        ut_free(from);
        why_set(why, why_size, "'%s' is not a unit UDUNITS-2 knows (expected SI unit)",
                si_unit);
        return MFT_ERR_INVALID;
    }
    /* ut_are_convertible also accepts reciprocal units (m^2 -> 1/m^2 through 1/x): demand the
     * same dimension, i.e. a dimensionless quotient (UDUNITS ignores offsets in ut_divide). */
    ut_unit *quotient = ut_divide(from, to);
    const int same_dimension =
        quotient != NULL && ut_are_convertible(from, to) && ut_is_dimensionless(quotient);
    ut_free(quotient);
    if (!same_dimension) {
        const char *what = dimension_name(si_unit);
        if (what != NULL)
            why_set(why, why_size, "unit '%s' is not %s (expected %s)", unit_text, what,
                    si_unit);
        else
            why_set(why, why_size, "unit '%s' is not convertible to %s", unit_text, si_unit);
        status = MFT_ERR_UNITS;
    } else {
        cv_converter *converter = ut_get_converter(from, to);
        if (converter == NULL) {
            why_set(why, why_size, "cannot convert unit '%s' to %s (UDUNITS-2 status %d)",
                    unit_text, si_unit, (int)ut_get_status());
            status = MFT_ERR_UNITS;
        } else {
            /* An offset unit (degC, "s since ...") maps 0 elsewhere than 0: a value in it is
             * not a magnitude, and none of our quantities is a temperature or a date. */
            if (cv_convert_double(converter, 0.0) != 0.0) {
                why_set(why, why_size, "unit '%s' has an offset; offset units are not supported",
                        unit_text);
                status = MFT_ERR_UNITS;
            } else {
                *value_si = cv_convert_double(converter, value);
                if (!isfinite(*value_si)) {
                    why_set(why, why_size, "out of range of a double once converted to %s",
                            si_unit);
                    status = MFT_ERR_RANGE;
                }
            }
            cv_free(converter);
        }
    }
    ut_free(to);
    ut_free(from);
    return status;
}

/* One parsed quantity. */
typedef struct {
    double value_si;
    int has_unit;
    size_t number_len; /* length of the number at the start of the trimmed text */
    size_t unit_start; /* offset of the unit in the trimmed text (when has_unit) */
} quantity;

/* Parses "number [unit]" in [s, s + len) into si_unit. The message in why does not repeat the
 * text (callers quote it in their prefix). */
static mft_status parse_quantity(unit_db *db, const char *s, size_t len, const char *si_unit,
                                 quantity *q, char *why, size_t why_size) {
    char buf[ELEMENT_MAX];
    char number[ELEMENT_MAX];
    char *end = NULL;

    s = trim_span(s, &len);
    if (len == 0) {
        why_set(why, why_size, "empty value");
        return MFT_ERR_PARSE;
    }
    if (len >= sizeof buf) {
        why_set(why, why_size, "value longer than %d characters", ELEMENT_MAX - 1);
        return MFT_ERR_PARSE;
    }
    memcpy(buf, s, len);
    buf[len] = '\0';

    const size_t number_len = scan_decimal(buf);
    if (number_len == 0) {
        /* strtod would read "nan", "inf" or "infinity": say so rather than "not a number". */
        errno = 0;
        const double v = strtod(buf, &end);
        if (end != buf && !isfinite(v)) {
            why_set(why, why_size, "not a finite number");
            return MFT_ERR_PARSE;
        }
        why_set(why, why_size, "not a number (expected a decimal number, optionally a unit)");
        return MFT_ERR_PARSE;
    }
    memcpy(number, buf, number_len);
    number[number_len] = '\0';
    errno = 0;
    const double v = strtod(number, &end);
    if (end != number + number_len) {
        why_set(why, why_size, "not a number");
        return MFT_ERR_PARSE;
    }
    if (errno == ERANGE) {
        why_set(why, why_size, "%s is %s", number,
                isinf(v) ? "out of range of a double (overflow)"
                : "too small for a double (underflow)");
        return MFT_ERR_RANGE;
    }

    size_t unit_start = number_len;
    while (is_space((unsigned char)buf[unit_start])) unit_start++;
    q->number_len = number_len;
    q->unit_start = unit_start;
    if (buf[unit_start] == '\0') {
        q->has_unit = 0;
        q->value_si = v;
        return MFT_OK;
    }

    const char *unit_text = buf + unit_start;
    q->has_unit = 1;
    if (si_unit == NULL) {
        why_set(why, why_size, "takes a bare number, without a unit");
        return MFT_ERR_UNITS;
    }
    /* UDUNITS reads a bare number as a scale factor ("5 2" would be 10): demand a symbol, which
     * also catches a forgotten comma in a list. */
    int has_symbol = 0;
    for (const char *p = unit_text; *p; p++)
        if (is_alpha((unsigned char)*p) || (unsigned char)*p >= 0x80 || *p == '%') has_symbol = 1;
    if (!has_symbol) {
        why_set(why, why_size, "'%s' is not a unit (a missing comma?)", unit_text);
        return MFT_ERR_UNITS;
    }
    /* UDUNITS-2 quietly accepts a stray ')' ("70 m)" reads as 70 m). */
    long depth = 0;
    for (const char *p = unit_text; *p && depth >= 0; p++) depth += (*p == '(') - (*p == ')');
    if (depth != 0) {
        why_set(why, why_size, "unit '%s' has unbalanced parentheses", unit_text);
        return MFT_ERR_UNITS;
    }
    if (!utf8_valid(unit_text)) {
        why_set(why, why_size, "unit '%s' is not valid UTF-8", unit_text);
        return MFT_ERR_UNITS;
    }
    return convert_to_si(db, v, unit_text, si_unit, &q->value_si, why, why_size);
}

static void unit_suffix(const char *si_unit, char *buf, size_t size) {
    if (si_unit == NULL || strcmp(si_unit, "1") == 0)
        buf[0] = '\0';
    else
        snprintf(buf, size, " %s", si_unit);
}

static mft_status check_range(range_rule rule, double v, const char *si_unit, char *why,
                              size_t why_size) {
    char unit[32];
    unit_suffix(si_unit, unit, sizeof unit);
    switch (rule) {
    case R_POSITIVE:
        if (v > 0.0) return MFT_OK;
        why_set(why, why_size, "must be > 0 (read as %g%s)", v, unit);
        return MFT_ERR_RANGE;
    case R_NONNEGATIVE:
        if (v >= 0.0) return MFT_OK;
        why_set(why, why_size, "must be >= 0 (read as %g%s)", v, unit);
        return MFT_ERR_RANGE;
    case R_EXPONENT:
        if (v > 0.0 && v <= 1.0) return MFT_OK;
        why_set(why, why_size, "must be in (0, 1] (read as %g)", v);
        return MFT_ERR_RANGE;
    case R_ANY:
        break;
    }
    return MFT_OK;
}

/* Splits a comma-separated list into trimmed element spans; an empty element is an error. */
typedef struct {
    const char *begin;
    size_t len;
} span;

static mft_status split_list(const char *value, span *items, size_t *count, char *why,
                             size_t why_size) {
    size_t len = strlen(value);
    const char *s = trim_span(value, &len);
    if (len == 0) {
        why_set(why, why_size, "empty value");
        return MFT_ERR_PARSE;
    }
    size_t n = 0;
    const char *p = s, *end = s + len;
    for (;;) {
        const char *comma = memchr(p, ',', (size_t)(end - p));
        const char *stop = comma ? comma : end;
        if (n == MFT_SCENARIO_LIST_MAX) {
            why_set(why, why_size, "more than %d values", MFT_SCENARIO_LIST_MAX);
            return MFT_ERR_RANGE;
        }
        size_t item_len = (size_t)(stop - p);
        items[n].begin = trim_span(p, &item_len);
        items[n].len = item_len;
        n++;
        if (item_len == 0) {
            why_set(why, why_size, "value %zu is empty", n);
            return MFT_ERR_PARSE;
        }
        if (comma == NULL) break;
        p = comma + 1;
    }
    *count = n;
    return MFT_OK;
}

/* Parses a list of quantities into values[MFT_SCENARIO_LIST_MAX]. */
static mft_status parse_quantity_list(unit_db *db, const char *value, const key_spec *spec,
                                      double *values, size_t *count, char *why,
                                      size_t why_size) {
    span items[MFT_SCENARIO_LIST_MAX];
    quantity q[MFT_SCENARIO_LIST_MAX];
    size_t n = 0, with_unit = 0, first_unit = 0;
    char inner[WHY_MAX];

    mft_status status = split_list(value, items, &n, why, why_size);
    if (status != MFT_OK) return status;
    for (size_t i = 0; i < n; i++) {
        status = parse_quantity(db, items[i].begin, items[i].len, spec->si_unit, &q[i], inner,
                                sizeof inner);
        if (status == MFT_OK) status = check_range(spec->range, q[i].value_si, spec->si_unit,
                                                   inner, sizeof inner);
        if (status != MFT_OK) {
            why_set(why, why_size, "value %zu '%.*s': %s", i + 1, (int)items[i].len,
                    items[i].begin, inner);
            return status;
        }
        if (q[i].has_unit && with_unit++ == 0) first_unit = i;
    }
    if (with_unit > 0 && with_unit < n) {
        /* "0.2, 2, 20 um/s" could mean um/s for all or SI for the first two: refuse, and show
         * the unambiguous spelling with the first unit written. */
        char example[WHY_MAX / 2];
        size_t used = 0;
        const span *u = &items[first_unit];
        const char *unit = u->begin + q[first_unit].unit_start;
        const int unit_len = (int)(u->len - q[first_unit].unit_start);
        example[0] = '\0';
        for (size_t i = 0; i < n && used < sizeof example; i++) {
            int w;
            if (q[i].has_unit)
                w = snprintf(example + used, sizeof example - used, "%s%.*s", i ? ", " : "",
                             (int)items[i].len, items[i].begin);
            else
                w = snprintf(example + used, sizeof example - used, "%s%.*s %.*s",
                             i ? ", " : "", (int)items[i].len, items[i].begin, unit_len, unit);
            if (w < 0) break;
            used += (size_t)w;
        }
        why_set(why, why_size,
                "some values have a unit and others not, which is ambiguous; write a unit on "
                "each value (e.g. '%s') or none (SI)",
                example);
        return MFT_ERR_UNITS;
    }
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++) {
            const double a = q[i].value_si, b = q[j].value_si;
            if (fabs(a - b) <= LIST_DUPLICATE_RTOL * fmax(fabs(a), fabs(b))) {
                why_set(why, why_size,
                        "values %zu and %zu are equal ('%.*s' and '%.*s'); each value is a "
                        "separate run, give it once",
                        i + 1, j + 1, (int)items[i].len, items[i].begin, (int)items[j].len,
                        items[j].begin);
                return MFT_ERR_PARSE;
            }
        }
    for (size_t i = 0; i < n; i++) values[i] = q[i].value_si;
    *count = n;
    return MFT_OK;
}

/* An integer written with decimal digits only (no sign, point or exponent). */
static mft_status parse_integer(const char *value, unsigned long lo, unsigned long hi,
                                unsigned long *out, char *why, size_t why_size) {
    size_t len = strlen(value);
    const char *s = trim_span(value, &len);
    if (len == 0) {
        why_set(why, why_size, "empty value");
        return MFT_ERR_PARSE;
    }
    for (size_t i = 0; i < len; i++)
        if (!is_digit((unsigned char)s[i])) {
            why_set(why, why_size, "must be an integer in [%lu, %lu], written with digits only",
                    lo, hi);
            return MFT_ERR_PARSE;
        }
    char buf[ELEMENT_MAX];
    if (len >= sizeof buf) {
        why_set(why, why_size, "must be an integer in [%lu, %lu]", lo, hi);
        return MFT_ERR_RANGE;
    }
    memcpy(buf, s, len);
    buf[len] = '\0';
    errno = 0;
    const unsigned long v = strtoul(buf, NULL, 10);
    if (errno == ERANGE || v < lo || v > hi) {
        why_set(why, why_size, "must be an integer in [%lu, %lu]", lo, hi);
        return MFT_ERR_RANGE;
    }
    *out = v;
    return MFT_OK;
}

/* ----------------------------------------------------------------------------------------- */
/* The parse                                                                                  */

/* Where a key's value came from, for the messages of the final checks. */
typedef struct {
    int line;             /* line in the file, 0 if not there */
    const char *override; /* the --set string that set it last, NULL if none */
    char text[VALUE_TEXT_MAX];
} key_origin;

typedef struct {
    /* The input: a FILE or a memory block. */
    FILE *file;
    const char *text;
    size_t text_len, text_pos;

    const char *name;                 /* the scenario's name in messages */
    char base[MFT_SCENARIO_PATH_MAX]; /* prefix of relative [surface] files ("" or ".../") */
    int lineno;                       /* current line (1-based) */
    int section;                      /* current section_id or SEC_NONE */
    int section_line[SECTION_COUNT];  /* line of each section's header, 0 if not seen */
    key_origin origin[KEY_COUNT];
    unit_db units;
    mft_scenario *out;
    mft_error *err;
    mft_status status; /* first failure; the parse stops there */
} parse_ctx;

static int key_given(const parse_ctx *ctx, key_id k) {
    return ctx->origin[k].line > 0 || ctx->origin[k].override != NULL;
}

static void fail(parse_ctx *ctx, mft_status status, const char *fmt, ...) MFT__PRINTF(3, 4);
static void fail(parse_ctx *ctx, mft_status status, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    ctx->status = mft__error_setv(ctx->err, status, fmt, ap);
    va_end(ap);
}

static double *scalar_slot(mft_scenario *s, key_id k) {
    switch (k) {
    case K_REDUCED_MODULUS: return &s->material.reduced_modulus_Pa;
    case K_WORK_OF_ADHESION: return &s->material.work_of_adhesion_J_m2;
    case K_GENT_SCHULTZ_C: return &s->material.gent_schultz_c;
    case K_GENT_SCHULTZ_N: return &s->material.gent_schultz_n;
    case K_RADIUS: return &s->indenter_radius_m;
    case K_SIDE: return &s->surface.side_m;
    case K_DENSITY: return &s->surface.density_m2;
    case K_HEIGHT_MEAN: return &s->surface.height_mean_m;
    case K_HEIGHT_SIGMA: return &s->surface.height_sigma_m;
    case K_RADIUS_MIN: return &s->surface.radius_min_m;
    case K_RADIUS_MAX: return &s->surface.radius_max_m;
    case K_VELOCITY_FACTOR: return &s->protocol.velocity_factor;
    case K_PROBE_LOAD: return &s->output.probe_load_N;
    default: return NULL;
    }
}

static double *list_slot(mft_scenario *s, key_id k, size_t **count) {
    switch (k) {
    case K_MAX_LOAD: *count = &s->protocol.max_load_count; return s->protocol.max_load_N;
    case K_VELOCITY: *count = &s->protocol.velocity_count; return s->protocol.velocity_m_s;
    case K_BETA: *count = &s->protocol.beta_count; return s->protocol.beta;
    default: return NULL;
    }
}

static mft_status assign_kind(parse_ctx *ctx, const char *value, char *why, size_t why_size) {
    size_t len = strlen(value);
    const char *s = trim_span(value, &len);
    for (size_t i = 0; i < KIND_COUNT; i++)
        if (span_equals(s, len, mft_surface_kind_name((mft_surface_kind)i))) {
            ctx->out->surface.kind = (mft_surface_kind)i;
            return MFT_OK;
        }
    why_set(why, why_size, "must be one of smooth, lattice, random, file");
    return MFT_ERR_PARSE;
}

static mft_status assign_path(parse_ctx *ctx, const char *value, char *why, size_t why_size) {
    size_t len = strlen(value);
    const char *s = trim_span(value, &len);
    if (len == 0) {
        why_set(why, why_size, "empty value");
        return MFT_ERR_PARSE;
    }
    /* An absolute path stands; a relative one is relative to the scenario's folder, so that a
     * scenario and its surface file move together. */
    const char *base = s[0] == '/' ? "" : ctx->base;
    const size_t base_len = strlen(base);
    if (base_len + len >= sizeof ctx->out->surface.file) {
        why_set(why, why_size, "resolved path longer than %d bytes", MFT_SCENARIO_PATH_MAX - 1);
        return MFT_ERR_RANGE;
    }
    memcpy(ctx->out->surface.file, base, base_len);
    memcpy(ctx->out->surface.file + base_len, s, len);
    ctx->out->surface.file[base_len + len] = '\0';
    return MFT_OK;
}

static mft_status assign_unloading(parse_ctx *ctx, const char *value, char *why,
                                   size_t why_size) {
    span items[MFT_SCENARIO_LIST_MAX];
    size_t n = 0;
    unsigned modes = 0;
    mft_status status = split_list(value, items, &n, why, why_size);
    if (status != MFT_OK) return status;
    for (size_t i = 0; i < n; i++) {
        unsigned bit;
        if (span_equals(items[i].begin, items[i].len, "elastic"))
            bit = MFT_UNLOADING_ELASTIC;
        else if (span_equals(items[i].begin, items[i].len, "viscoelastic"))
            bit = MFT_UNLOADING_VISCOELASTIC;
        else {
            why_set(why, why_size, "value %zu '%.*s': must be elastic or viscoelastic", i + 1,
                    (int)items[i].len, items[i].begin);
            return MFT_ERR_PARSE;
        }
        if (modes & bit) {
            why_set(why, why_size, "'%.*s' is given twice", (int)items[i].len, items[i].begin);
            return MFT_ERR_PARSE;
        }
        modes |= bit;
    }
    ctx->out->protocol.unloading = modes;
    return MFT_OK;
}

/* Parses value for key k and stores it in ctx->out; on failure why says what is wrong. */
static mft_status assign_value(parse_ctx *ctx, key_id k, const char *value, char *why,
                               size_t why_size) {
    const key_spec *spec = &keys[k];
    mft_scenario *out = ctx->out;
    mft_status status = MFT_OK;

    switch (spec->type) {
    case V_QUANTITY:
    case V_BARE: {
        quantity q;
        if (strchr(value, ',') != NULL) {
            why_set(why, why_size, "takes one value, not a list");
            return MFT_ERR_PARSE;
        }
        status = parse_quantity(&ctx->units, value, strlen(value),
                                spec->type == V_BARE ? NULL : spec->si_unit, &q, why, why_size);
        if (status == MFT_ERR_UNITS && spec->type == V_BARE) {
            why_set(why, why_size,
                    "takes a bare SI number, in (m/s)^-n, without a unit (its unit depends on "
                    "gent_schultz_n)");
            return status;
        }
        if (status != MFT_OK) return status;
        status = check_range(spec->range, q.value_si, spec->si_unit, why, why_size);
        if (status != MFT_OK) return status;
        *scalar_slot(out, k) = q.value_si;
        if (k == K_PROBE_LOAD) out->output.has_probe_load = 1;
        return MFT_OK;
    }
    case V_LIST: {
        double values[MFT_SCENARIO_LIST_MAX];
        size_t n = 0, *count = NULL;
        status = parse_quantity_list(&ctx->units, value, spec, values, &n, why, why_size);
        if (status != MFT_OK) return status;
        double *slot = list_slot(out, k, &count);
        memcpy(slot, values, n * sizeof values[0]);
        *count = n;
        return MFT_OK;
    }
    case V_INTEGER: {
        unsigned long v = 0;
        status = parse_integer(value, spec->int_min, spec->int_max, &v, why, why_size);
        if (status != MFT_OK) return status;
        if (k == K_SEED)
            out->surface.seed = v;
        else if (k == K_REALIZATIONS)
            out->surface.realizations = (unsigned)v;
        else
            out->output.curve_points = (size_t)v;
        return MFT_OK;
    }
    case V_KIND: return assign_kind(ctx, value, why, why_size);
    case V_PATH: return assign_path(ctx, value, why, why_size);
    case V_UNLOADING: return assign_unloading(ctx, value, why, why_size);
    case V_BOOL: {
        size_t len = strlen(value);
        const char *v = trim_span(value, &len);
        if (span_equals(v, len, "true")) {
            out->output.write_surfaces = 1;
            return MFT_OK;
        }
        if (span_equals(v, len, "false")) {
            out->output.write_surfaces = 0;
            return MFT_OK;
        }
        why_set(why, why_size, "must be true or false");
        return MFT_ERR_PARSE;
    }
    }
    return MFT_ERR_INVALID;
}

static void remember_text(key_origin *o, const char *value) {
    size_t len = strlen(value);
    const char *s = trim_span(value, &len);
    if (len >= sizeof o->text) len = sizeof o->text - 1;
    memcpy(o->text, s, len);
    o->text[len] = '\0';
}

/* "a.ini:7: [indenter] radius = '70 mm'", "--set indenter.radius=70 mm" or, for a default,
 * "a.ini: [protocol] unloading (default: elastic, viscoelastic)". */
static void describe_key(const parse_ctx *ctx, key_id k, const char *default_text, char *buf,
                         size_t size) {
    const key_origin *o = &ctx->origin[k];
    if (o->override != NULL)
        snprintf(buf, size, "--set %s", o->override);
    else if (o->line > 0)
        snprintf(buf, size, "%s:%d: [%s] %s = '%s'", ctx->name, o->line,
                 section_names[keys[k].section], keys[k].name, o->text);
    else
        snprintf(buf, size, "%s: [%s] %s (default: %s)", ctx->name,
                 section_names[keys[k].section], keys[k].name, default_text);
}

/* inih handler: one "name = value" line of the current section. */
static int on_pair(void *user, const char *section, const char *name, const char *value) {
    parse_ctx *ctx = user;
    char why[WHY_MAX];
    (void)section; /* the reader tracks the section, with its line */

    if (ctx->status != MFT_OK) return 0;
    if (ctx->section == SEC_NONE) {
        fail(ctx, MFT_ERR_PARSE, "%s:%d: '%s = %s' is outside any section", ctx->name,
             ctx->lineno, name, value);
        return 0;
    }
    const char *sec = section_names[ctx->section];
    const int k = key_find(ctx->section, name, strlen(name));
    if (k < 0) {
        char known[WHY_MAX];
        list_keys(ctx->section, known, sizeof known);
        fail(ctx, MFT_ERR_PARSE, "%s:%d: [%s] unknown key '%s' (known: %s)", ctx->name,
             ctx->lineno, sec, name, known);
        return 0;
    }
    key_origin *o = &ctx->origin[k];
    if (o->line > 0) {
        fail(ctx, MFT_ERR_PARSE, "%s:%d: [%s] %s is given twice (first at line %d)", ctx->name,
             ctx->lineno, sec, keys[k].name, o->line);
        return 0;
    }
    const mft_status status = assign_value(ctx, (key_id)k, value, why, sizeof why);
    if (status != MFT_OK) {
        fail(ctx, status, "%s:%d: [%s] %s = '%s': %s", ctx->name, ctx->lineno, sec,
             keys[k].name, value, why);
        return 0;
    }
    o->line = ctx->lineno;
    remember_text(o, value);
    return 1;
}

/* Next byte of the input, EOF at the end or on a read error (reported here). */
static int next_byte(parse_ctx *ctx) {
    if (ctx->file != NULL) {
        const int c = getc(ctx->file);
        if (c == EOF && ferror(ctx->file)) {
            char msg[256];
            describe_errno(errno, msg, sizeof msg);
            fail(ctx, MFT_ERR_IO, "%s: cannot read: %s", ctx->name, msg);
        }
        return c;
    }
    if (ctx->text_pos < ctx->text_len) return (unsigned char)ctx->text[ctx->text_pos++];
    return EOF;
}

/* Checks a stripped line the way inih will read it: section headers are recorded here. */
static void classify_line(parse_ctx *ctx, const char *line) {
    if (line[0] == '\0' || line[0] == ';' || line[0] == '#') return;
    if (line[0] == '[') {
        const char *end = find_chars_or_comment(line + 1, "]");
        if (*end != ']') {
            fail(ctx, MFT_ERR_PARSE, "%s:%d: section header '%s' has no closing ']'", ctx->name,
                 ctx->lineno, line);
            return;
        }
        const size_t len = (size_t)(end - (line + 1));
        const int id = section_find(line + 1, len);
        if (id == SEC_NONE) {
            char known[WHY_MAX];
            list_sections(known, sizeof known);
            fail(ctx, MFT_ERR_PARSE, "%s:%d: unknown section [%.*s] (known: %s)", ctx->name,
                 ctx->lineno, (int)len, line + 1, known);
            return;
        }
        if (ctx->section_line[id] > 0) {
            fail(ctx, MFT_ERR_PARSE,
                 "%s:%d: section [%s] appears twice (first at line %d); merge them", ctx->name,
                 ctx->lineno, section_names[id], ctx->section_line[id]);
            return;
        }
        ctx->section_line[id] = ctx->lineno;
        ctx->section = id;
        return;
    }
    const char *end = find_chars_or_comment(line, "=:");
    if (*end != '=' && *end != ':')
        fail(ctx, MFT_ERR_PARSE,
             "%s:%d: expected 'key = value', '[section]' or a comment, got '%s'", ctx->name,
             ctx->lineno, line);
}

/* inih reader (fgets-like): hands inih one whole line per call, or stops it (NULL) at the end
 * of the input or at the first error. */
static char *read_line(char *str, int num, void *stream) {
    parse_ctx *ctx = stream;
    if (ctx->status != MFT_OK || num < 4) return NULL;
    const size_t capacity = (size_t)num;
    /* inih documents its buffer as 3 more than the longest line: '\r', '\n' and NUL. */
    const size_t max_content = capacity - 3;
    size_t len = 0, raw = 0;
    int c;

    ctx->lineno++;
    while ((c = next_byte(ctx)) != EOF) {
        if (c == '\n') break;
        if (c == '\0') {
            fail(ctx, MFT_ERR_PARSE, "%s:%d: line contains a NUL byte", ctx->name, ctx->lineno);
            return NULL;
        }
        /* One more than max_content may still be a '\r' before the '\n'. */
        if (++raw > max_content + 1) break;
        str[len++] = (char)c;
    }
    if (ctx->status != MFT_OK) return NULL;
    if (c == EOF && raw == 0 && len == 0) {
        /* The end, unless the last line was empty and ended with '\n' (handled above). */
        ctx->lineno--;
        return NULL;
    }
    if (len > 0 && str[len - 1] == '\r') len--;
    if (raw > max_content + 1 || len > max_content) {
        fail(ctx, MFT_ERR_PARSE,
             "%s:%d: line is longer than %zu characters (the INI reader's limit); split it or "
             "shorten it",
             ctx->name, ctx->lineno, max_content);
        return NULL;
    }

    /* inih would skip a UTF-8 BOM on line 1; we strip it before stripping the indentation. */
    size_t start = 0;
    if (ctx->lineno == 1 && len >= 3 && memcmp(str, "\xEF\xBB\xBF", 3) == 0) start = 3;
    while (start < len && is_space((unsigned char)str[start])) start++;
    memmove(str, str + start, len - start);
    len -= start;
    str[len] = '\0';
    classify_line(ctx, str);
    if (ctx->status != MFT_OK) return NULL;
    str[len] = '\n';
    str[len + 1] = '\0';
    return str;
}

/* The checks that involve several keys, and the defaults that depend on other keys. */
static void finish(parse_ctx *ctx) {
    mft_scenario *out = ctx->out;
    char list[WHY_MAX];
    char where[WHY_MAX];
    size_t used = 0, missing = 0;

    list[0] = '\0';
    for (int k = 0; k < KEY_COUNT; k++) {
        if (!keys[k].required || key_given(ctx, (key_id)k)) continue;
        const int n = snprintf(list + used, sizeof list - used, "%s[%s] %s", missing ? ", " : "",
                               section_names[keys[k].section], keys[k].name);
        missing++;
        if (n > 0 && used + (size_t)n < sizeof list) used += (size_t)n;
    }
    if (missing > 0) {
        fail(ctx, MFT_ERR_PARSE, "%s: missing required key%s %s", ctx->name,
             missing > 1 ? "s" : "", list);
        return;
    }

    const key_id *needs = NULL;
    size_t need_count = 0;
    if (out->surface.kind == MFT_SURFACE_LATTICE || out->surface.kind == MFT_SURFACE_RANDOM) {
        needs = lattice_needs;
        need_count = sizeof lattice_needs / sizeof lattice_needs[0];
    } else if (out->surface.kind == MFT_SURFACE_FILE) {
        needs = file_needs;
        need_count = sizeof file_needs / sizeof file_needs[0];
    }
    used = 0;
    missing = 0;
    list[0] = '\0';
    for (size_t i = 0; i < need_count; i++) {
        if (key_given(ctx, needs[i])) continue;
        const int n = snprintf(list + used, sizeof list - used, "%s%s", missing ? ", " : "",
                               keys[needs[i]].name);
        missing++;
        if (n > 0 && used + (size_t)n < sizeof list) used += (size_t)n;
    }
    if (missing > 0) {
        describe_key(ctx, K_KIND, "smooth", where, sizeof where);
        fail(ctx, MFT_ERR_PARSE, "%s: needs [surface] %s (not given)", where, list);
        return;
    }

    if (!key_given(ctx, K_RADIUS_MAX)) {
        out->surface.radius_max_m = out->surface.radius_min_m;
    } else if (key_given(ctx, K_RADIUS_MIN) &&
               out->surface.radius_max_m < out->surface.radius_min_m) {
        describe_key(ctx, K_RADIUS_MAX, "radius_min", where, sizeof where);
        fail(ctx, MFT_ERR_RANGE, "%s: must be >= radius_min (%g m, '%s')", where,
             out->surface.radius_min_m, ctx->origin[K_RADIUS_MIN].text);
        return;
    }

    if ((out->protocol.unloading & MFT_UNLOADING_VISCOELASTIC) &&
        out->protocol.velocity_count == 0 && out->protocol.beta_count == 0) {
        describe_key(ctx, K_UNLOADING, "elastic, viscoelastic", where, sizeof where);
        fail(ctx, MFT_ERR_PARSE,
             "%s: viscoelastic unloading needs [protocol] velocity or beta, and neither is "
             "given",
             where);
        return;
    }
}

/* Applies one "section.key=value" override. */
static void apply_override(parse_ctx *ctx, const char *override) {
    char why[WHY_MAX];
    if (override == NULL) {
        fail(ctx, MFT_ERR_INVALID, "--set: override is NULL");
        return;
    }
    const char *eq = strchr(override, '=');
    const char *dot = eq ? memchr(override, '.', (size_t)(eq - override)) : NULL;
    if (eq == NULL || dot == NULL) {
        fail(ctx, MFT_ERR_PARSE, "--set %s: expected section.key=value", override);
        return;
    }
    const int sec = section_find(override, (size_t)(dot - override));
    if (sec == SEC_NONE) {
        char known[WHY_MAX];
        size_t len = (size_t)(dot - override);
        const char *s = trim_span(override, &len);
        list_sections(known, sizeof known);
        fail(ctx, MFT_ERR_PARSE, "--set %s: unknown section [%.*s] (known: %s)", override,
             (int)len, s, known);
        return;
    }
    const int k = key_find(sec, dot + 1, (size_t)(eq - (dot + 1)));
    if (k < 0) {
        char known[WHY_MAX];
        size_t len = (size_t)(eq - (dot + 1));
        const char *s = trim_span(dot + 1, &len);
        list_keys(sec, known, sizeof known);
        fail(ctx, MFT_ERR_PARSE, "--set %s: unknown key '%.*s' in [%s] (known: %s)", override,
             (int)len, s, section_names[sec], known);
        return;
    }
    const mft_status status = assign_value(ctx, (key_id)k, eq + 1, why, sizeof why);
    if (status != MFT_OK) {
        fail(ctx, status, "--set %s: %s", override, why);
        return;
    }
    ctx->origin[k].override = override;
    remember_text(&ctx->origin[k], eq + 1);
}

static void set_defaults(mft_scenario *out) {
    memset(out, 0, sizeof *out);
    out->surface.kind = MFT_SURFACE_SMOOTH;
    out->surface.seed = SEED_DEFAULT;
    out->surface.realizations = REALIZATIONS_DEFAULT;
    out->protocol.velocity_factor = VELOCITY_FACTOR_DEFAULT;
    out->protocol.unloading = MFT_UNLOADING_ELASTIC | MFT_UNLOADING_VISCOELASTIC;
    out->output.curve_points = CURVE_POINTS_DEFAULT;
    out->output.write_surfaces = 1;
}

/* The common part of load and parse: INI, overrides, final checks, under the C locale. */
static mft_status run_parse(parse_ctx *ctx, const char *const *overrides,
                            size_t override_count) {
    /* strtod (ours and UDUNITS') follows LC_NUMERIC: read numbers in the "C" locale, for this
     * thread only, whatever the application set. */
    locale_t c_locale = newlocale(LC_ALL_MASK, "C", (locale_t)0);
    if (c_locale == (locale_t)0)
        return mft__error_set(ctx->err, MFT_ERR_NOMEM, "%s: cannot create the C locale",
                              ctx->name);
    const locale_t previous = uselocale(c_locale);

    const int rc = ini_parse_stream(read_line, ctx, on_pair, ctx);
    if (ctx->status == MFT_OK && rc == -2)
        fail(ctx, MFT_ERR_NOMEM, "%s: the INI parser ran out of memory", ctx->name);
    else if (ctx->status == MFT_OK && rc != 0)
        /* Not expected: the reader refuses the lines inih would reject. */
        fail(ctx, MFT_ERR_PARSE, "%s:%d: syntax error", ctx->name, rc);
    for (size_t i = 0; i < override_count && ctx->status == MFT_OK; i++)
        apply_override(ctx, overrides[i]);
    if (ctx->status == MFT_OK) finish(ctx);

    unit_db_free(&ctx->units);
    uselocale(previous);
    freelocale(c_locale);
    return ctx->status;
}

/* A parse context for a scenario named name, its result filled with the defaults. */
static void ctx_init(parse_ctx *ctx, const char *name, mft_scenario *out, mft_error *err) {
    memset(ctx, 0, sizeof *ctx);
    ctx->name = name;
    ctx->section = SEC_NONE;
    ctx->out = out;
    ctx->err = err;
    set_defaults(out);
}

static mft_status check_common_args(const char *const *overrides, size_t override_count,
                                    mft_scenario *out, mft_error *err) {
    MFT__RETURN_IF(out == NULL, err, MFT_ERR_INVALID, "scenario: out is NULL");
    MFT__RETURN_IF(overrides == NULL && override_count > 0, err, MFT_ERR_INVALID,
                   "scenario: overrides is NULL but override_count is %zu", override_count);
    return MFT_OK;
}

mft_status mft_scenario_load(const char *path, const char *const *overrides,
                             size_t override_count, mft_scenario *out, mft_error *err) {
    mft__error_clear(err);
    MFT__TRY(check_common_args(overrides, override_count, out, err));
    MFT__RETURN_IF(path == NULL, err, MFT_ERR_INVALID, "scenario: path is NULL");
    const size_t path_len = strlen(path);
    MFT__RETURN_IF(path_len >= sizeof out->source, err, MFT_ERR_INVALID,
                   "scenario: path longer than %d bytes", MFT_SCENARIO_PATH_MAX - 1);

    parse_ctx ctx_storage;
    parse_ctx *ctx = &ctx_storage;
    ctx_init(ctx, path, out, err);
    /* The folder of the scenario, with its '/', is the prefix of relative surface files. */
    const char *slash = strrchr(path, '/');
    const size_t base_len = slash ? (size_t)(slash - path) + 1 : 0;
    memcpy(ctx->base, path, base_len);
    ctx->base[base_len] = '\0';

    memcpy(out->source, path, path_len + 1);

    ctx->file = fopen(path, "r");
    if (ctx->file == NULL) {
        char msg[256];
        describe_errno(errno, msg, sizeof msg);
        return mft__error_set(err, MFT_ERR_IO, "%s: cannot open: %s", path, msg);
    }
    const mft_status status = run_parse(ctx, overrides, override_count);
    fclose(ctx->file); /* read-only: nothing to flush, nothing to report */
    return status;
}

mft_status mft_scenario_parse(const char *text, size_t len, const char *name,
                              const char *base_dir, const char *const *overrides,
                              size_t override_count, mft_scenario *out, mft_error *err) {
    mft__error_clear(err);
    MFT__TRY(check_common_args(overrides, override_count, out, err));
    MFT__RETURN_IF(text == NULL && len > 0, err, MFT_ERR_INVALID,
                   "scenario: text is NULL but len is %zu", len);
    const char *shown = name != NULL ? name : UNNAMED_SCENARIO;
    const size_t name_len = name != NULL ? strlen(name) : 0;
    MFT__RETURN_IF(name_len >= sizeof out->source, err, MFT_ERR_INVALID,
                   "scenario: name longer than %d bytes", MFT_SCENARIO_PATH_MAX - 1);
    size_t dir_len = base_dir != NULL ? strlen(base_dir) : 0;
    /* +2: the '/' we may add and the NUL. */
    MFT__RETURN_IF(dir_len + 2 > MFT_SCENARIO_PATH_MAX, err, MFT_ERR_INVALID,
                   "scenario: base_dir longer than %d bytes", MFT_SCENARIO_PATH_MAX - 2);

    parse_ctx ctx_storage;
    parse_ctx *ctx = &ctx_storage;
    ctx_init(ctx, shown, out, err);
    ctx->text = text;
    ctx->text_len = len;
    if (dir_len > 0) {
        memcpy(ctx->base, base_dir, dir_len);
        if (base_dir[dir_len - 1] != '/') ctx->base[dir_len++] = '/';
        ctx->base[dir_len] = '\0';
    }

    if (name != NULL) memcpy(out->source, name, name_len + 1);

    return run_parse(ctx, overrides, override_count);
}

mft_status mft_quantity_parse(const char *text, const char *si_unit, double *value_si,
                              mft_error *err) {
    char why[WHY_MAX];
    quantity q = {0.0, 0, 0, 0};
    mft__error_clear(err);
    MFT__RETURN_IF(text == NULL || si_unit == NULL || value_si == NULL, err, MFT_ERR_INVALID,
                   "quantity: NULL argument");

    locale_t c_locale = newlocale(LC_ALL_MASK, "C", (locale_t)0);
    MFT__RETURN_IF(c_locale == (locale_t)0, err, MFT_ERR_NOMEM,
                   "quantity: cannot create the C locale");
    const locale_t previous = uselocale(c_locale);
    unit_db units = {NULL};

    mft_status status = MFT_OK;
    if (strchr(text, ',') != NULL) {
        why_set(why, sizeof why, "one value expected, not a list");
        status = MFT_ERR_PARSE;
    } else {
        status = parse_quantity(&units, text, strlen(text), si_unit, &q, why, sizeof why);
    }
    if (status == MFT_OK)
        *value_si = q.value_si;
    else
        mft__error_set(err, status, "'%s': %s", text, why);

    unit_db_free(&units);
    uselocale(previous);
    freelocale(c_locale);
    return status;
}

/* ----------------------------------------------------------------------------------------- */
/* Writing a scenario back (mft_scenario_write_ini)                                           */

/* The reader's longest line (inih's buffer less '\r', '\n' and NUL; see read_line). */
#define WRITE_LINE_MAX 197

/* Shortest "%.*g" of v that strtod reads back to v (at most 17 digits), under the C locale
 * that the caller has installed. */
static void format_shortest(double v, char *buf, size_t size) {
    for (int prec = 1; prec <= 17; ++prec) {
        snprintf(buf, size, "%.*g", prec, v);
        if (strtod(buf, NULL) == v) return;
    }
    snprintf(buf, size, "%.17g", v);
}

typedef struct {
    mft__text text;
    mft_status status;
    mft_error *err;
    const char *path;
} ini_writer;

static void ini_fail(ini_writer *w, mft_status status, const char *fmt, ...) MFT__PRINTF(3, 4);
static void ini_fail(ini_writer *w, mft_status status, const char *fmt, ...) {
    if (w->status != MFT_OK) return;
    va_list ap;
    va_start(ap, fmt);
    mft__error_setv(w->err, status, fmt, ap);
    va_end(ap);
    w->status = status;
}

/* "key = value\n", refused when the reader could not take the line back. */
static void ini_line(ini_writer *w, const char *section, const char *key, const char *value) {
    if (w->status != MFT_OK) return;
    const size_t len = strlen(key) + 3 + strlen(value);
    if (len > WRITE_LINE_MAX) {
        ini_fail(w, MFT_ERR_RANGE,
                 "%s: [%s] %s would be a line of %zu characters, more than the scenario "
                 "reader's %d: the file could not be read back",
                 w->path, section, key, len, WRITE_LINE_MAX);
        return;
    }
    mft__text_appendf(&w->text, "%s = %s\n", key, value);
}

static void ini_number(ini_writer *w, const char *section, const char *key, double v) {
    char buf[40];
    if (!isfinite(v)) {
        ini_fail(w, MFT_ERR_RANGE, "%s: [%s] %s = %g is not finite", w->path, section, key, v);
        return;
    }
    format_shortest(v, buf, sizeof buf);
    ini_line(w, section, key, buf);
}

static void ini_list(ini_writer *w, const char *section, const char *key, const double *v,
                     size_t count) {
    char line[MFT_SCENARIO_LIST_MAX * 32];
    size_t used = 0;
    line[0] = '\0';
    for (size_t i = 0; i < count; ++i) {
        char buf[40];
        if (!isfinite(v[i])) {
            ini_fail(w, MFT_ERR_RANGE, "%s: [%s] %s: value %zu (%g) is not finite", w->path,
                     section, key, i + 1, v[i]);
            return;
        }
        format_shortest(v[i], buf, sizeof buf);
        const int n = snprintf(line + used, sizeof line - used, "%s%s", i ? ", " : "", buf);
        if (n > 0) used += (size_t)n;
        if (used >= sizeof line) used = sizeof line - 1;
    }
    ini_line(w, section, key, line);
}

/* Whether the INI syntax can carry s as a value (see read_line and find_chars_or_comment). */
static int ini_value_ok(const char *s) {
    const size_t len = strlen(s);
    if (len == 0 || is_space((unsigned char)s[0]) || is_space((unsigned char)s[len - 1]))
        return 0;
    for (size_t i = 0; i < len; ++i) {
        if (s[i] == '\n' || s[i] == '\r') return 0;
        if (s[i] == ';' && i > 0 && is_space((unsigned char)s[i - 1])) return 0;
    }
    return utf8_valid(s);
}

mft_status mft_scenario_write_ini(const mft_scenario *sc, const char *path, mft_error *err) {
    mft__error_clear(err);
    MFT__RETURN_IF(sc == NULL || path == NULL, err, MFT_ERR_INVALID,
                   "scenario: write: NULL argument");
    mft_error why = {0};
    if (mft_material_check(&sc->material, &why) != MFT_OK)
        return mft__error_set(err, why.status, "%s: %s", path, why.message);
    MFT__RETURN_IF(!mft__is_positive(sc->indenter_radius_m), err, MFT_ERR_RANGE,
                   "%s: [indenter] radius = %g m must be finite and > 0", path,
                   sc->indenter_radius_m);
    MFT__RETURN_IF(sc->protocol.max_load_count == 0 ||
                       sc->protocol.max_load_count > MFT_SCENARIO_LIST_MAX ||
                       sc->protocol.velocity_count > MFT_SCENARIO_LIST_MAX ||
                       sc->protocol.beta_count > MFT_SCENARIO_LIST_MAX,
                   err, MFT_ERR_RANGE,
                   "%s: [protocol] needs 1 to %d max_load values and at most %d velocity and "
                   "beta values",
                   path, MFT_SCENARIO_LIST_MAX, MFT_SCENARIO_LIST_MAX);
    MFT__RETURN_IF((size_t)sc->surface.kind >= KIND_COUNT, err, MFT_ERR_INVALID,
                   "%s: [surface] kind %d is not a surface kind", path, (int)sc->surface.kind);
    MFT__RETURN_IF(sc->surface.file[0] != '\0' && !ini_value_ok(sc->surface.file), err,
                   MFT_ERR_RANGE,
                   "%s: [surface] file '%s' cannot be written in a scenario file (empty, a "
                   "newline, surrounding spaces, ' ;' or invalid UTF-8)",
                   path, sc->surface.file);

    /* %g writes the decimal point of LC_NUMERIC and strtod reads it: the "C" locale, for this
     * thread only, so the file reads back whatever locale the application set. */
    locale_t c_locale = newlocale(LC_ALL_MASK, "C", (locale_t)0);
    MFT__RETURN_IF(c_locale == (locale_t)0, err, MFT_ERR_NOMEM,
                   "%s: cannot create the C locale", path);
    const locale_t previous = uselocale(c_locale);

    ini_writer w = {{0}, MFT_OK, err, path};
    mft__text_appendf(&w.text,
                      "; written by mft %s: every value in SI (a bare number is SI)\n"
                      "\n[material]\n",
                      mft_version());
    ini_number(&w, "material", "reduced_modulus", sc->material.reduced_modulus_Pa);
    ini_number(&w, "material", "work_of_adhesion", sc->material.work_of_adhesion_J_m2);
    ini_number(&w, "material", "gent_schultz_c", sc->material.gent_schultz_c);
    ini_number(&w, "material", "gent_schultz_n", sc->material.gent_schultz_n);
    mft__text_appendf(&w.text, "\n[indenter]\n");
    ini_number(&w, "indenter", "radius", sc->indenter_radius_m);

    mft__text_appendf(&w.text, "\n[surface]\n");
    ini_line(&w, "surface", "kind", mft_surface_kind_name(sc->surface.kind));
    if (sc->surface.file[0] != '\0') ini_line(&w, "surface", "file", sc->surface.file);
    /* 0 means "not given" for these (the reader refuses 0 as a value) */
    if (sc->surface.side_m != 0.0) ini_number(&w, "surface", "side", sc->surface.side_m);
    if (sc->surface.density_m2 != 0.0)
        ini_number(&w, "surface", "density", sc->surface.density_m2);
    if (sc->surface.height_mean_m != 0.0)
        ini_number(&w, "surface", "height_mean", sc->surface.height_mean_m);
    ini_number(&w, "surface", "height_sigma", sc->surface.height_sigma_m);
    if (sc->surface.radius_min_m != 0.0)
        ini_number(&w, "surface", "radius_min", sc->surface.radius_min_m);
    if (sc->surface.radius_max_m != 0.0)
        ini_number(&w, "surface", "radius_max", sc->surface.radius_max_m);
    mft__text_appendf(&w.text, "seed = %lu\nrealizations = %u\n", sc->surface.seed,
                      sc->surface.realizations);

    mft__text_appendf(&w.text, "\n[protocol]\n");
    ini_list(&w, "protocol", "max_load", sc->protocol.max_load_N, sc->protocol.max_load_count);
    if (sc->protocol.velocity_count > 0)
        ini_list(&w, "protocol", "velocity", sc->protocol.velocity_m_s,
                 sc->protocol.velocity_count);
    ini_number(&w, "protocol", "velocity_factor", sc->protocol.velocity_factor);
    if (sc->protocol.beta_count > 0)
        ini_list(&w, "protocol", "beta", sc->protocol.beta, sc->protocol.beta_count);
    const unsigned modes = sc->protocol.unloading;
    if (modes == 0 || (modes & ~(MFT_UNLOADING_ELASTIC | MFT_UNLOADING_VISCOELASTIC)) != 0)
        ini_fail(&w, MFT_ERR_RANGE, "%s: [protocol] unloading flags %u are not a set of modes",
                 path, modes);
    ini_line(&w, "protocol", "unloading",
             modes == MFT_UNLOADING_ELASTIC        ? "elastic"
             : modes == MFT_UNLOADING_VISCOELASTIC ? "viscoelastic"
                                                   : "elastic, viscoelastic");

    mft__text_appendf(&w.text, "\n[output]\n");
    if (sc->output.has_probe_load)
        ini_number(&w, "output", "probe_load", sc->output.probe_load_N);
    mft__text_appendf(&w.text, "curve_points = %zu\n", sc->output.curve_points);
    mft__text_appendf(&w.text, "write_surfaces = %s\n", sc->output.write_surfaces ? "true" : "false");

    uselocale(previous);
    freelocale(c_locale);
    if (w.status == MFT_OK && w.text.failed)
        ini_fail(&w, MFT_ERR_NOMEM, "%s: out of memory", path);
    if (w.status == MFT_OK) w.status = mft__write_file_atomic(path, w.text.data, w.text.length, err);
    mft__text_free(&w.text);
    return w.status;
}
