/* tests/test_output.c: the text of doubles against glibc's "%.17g", byte for byte. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>
#include <gsl/gsl_rng.h>

#include "../src/internal.h" /* mft__format_double */

/* Compares one value; counts it, and fails naming the value's bits on a difference. */
static void check(double x, size_t *checked) {
    char want[64], got[MFT__DOUBLE_TEXT + 8];
    memset(got, 'X', sizeof got);
    const int n = snprintf(want, sizeof want, "%.17g", x);
    const size_t len = mft__format_double(x, got);
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    if (len != (size_t)n || strcmp(got, want) != 0)
        fail_msg("x = %s (bits %016llx): got \"%s\" (%zu chars)", want, (unsigned long long)bits,
                 got, len);
    assert_true(len < MFT__DOUBLE_TEXT);
    ++*checked;
}

static double random_bits(gsl_rng *r) {
    const uint64_t b = ((uint64_t)gsl_rng_get(r) << 32) | (uint64_t)gsl_rng_get(r);
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* Log-uniform magnitudes over 1e-25 .. 1e25 (the fast range and both sides of it) with random
 * mantissa bits and signs. */
static void test_random_magnitudes(void **state) {
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    size_t checked = 0;
    for (int i = 0; i < 2000000; ++i) {
        const double base = pow(10.0, -25.0 + 50.0 * gsl_rng_uniform(r));
        /* replace the low 40 bits of the mantissa by random ones */
        uint64_t b;
        memcpy(&b, &base, sizeof b);
        const uint64_t low40 = (UINT64_C(1) << 40) - 1;
        b = (b & ~low40) | (((uint64_t)gsl_rng_get(r) << 8) & low40);
        double x;
        memcpy(&x, &b, sizeof x);
        check(gsl_rng_uniform(r) < 0.5 ? x : -x, &checked);
    }
    assert_int_equal(checked, 2000000);
    gsl_rng_free(r);
}

/* Any bit pattern: subnormals, huge values, NaN and infinities take the fallback. */
static void test_random_bit_patterns(void **state) {
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 7);
    size_t checked = 0;
    for (int i = 0; i < 300000; ++i) check(random_bits(r), &checked);
    const double special[] = {0.0, -0.0, INFINITY, -INFINITY, NAN, 1.0, -1.0, 0.1, 0.5, 2.5e-7,
                              5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
                              9007199254740992.0, 9007199254740993.0, 1e16, 1e17, 1e-16,
                              1e-17, 1e-4, 1e-5, 123456789012345678.0};
    for (size_t i = 0; i < sizeof special / sizeof special[0]; ++i) check(special[i], &checked);
    gsl_rng_free(r);
}

/* Next to powers of ten, where log10 and the rounding carry can put the exponent one off. */
static void test_near_powers_of_ten(void **state) {
    (void)state;
    size_t checked = 0;
    for (int k = -22; k <= 22; ++k) {
        const double p = pow(10.0, k);
        const double seeds[] = {p, 0.5 * p, 9.9999999999999995 * p, 9.99999999999999999 * p};
        for (size_t s = 0; s < sizeof seeds / sizeof seeds[0]; ++s) {
            double lo = seeds[s], hi = seeds[s];
            for (int u = 0; u < 40; ++u) {
                check(lo, &checked);
                check(hi, &checked);
                lo = nextafter(lo, 0.0);
                hi = nextafter(hi, INFINITY);
            }
        }
    }
    assert_true(checked > 10000);
}

/* Exact ties (the decimal expansion ends in a 5 right after the 17th digit): rounded to even,
 * as glibc does. Values a 2^-p with a odd have p decimals ending in 5; among many, the ties are
 * recognised by their exact 40-digit text, and the test insists that some were seen. */
static void test_exact_ties_round_to_even(void **state) {
    (void)state;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(r, 11);
    size_t checked = 0, ties = 0;
    for (int i = 0; i < 400000; ++i) {
        const int bits = 1 + (int)gsl_rng_uniform_int(r, 53);
        const int p = 1 + (int)gsl_rng_uniform_int(r, 60);
        uint64_t a = (((uint64_t)gsl_rng_get(r) << 32) | (uint64_t)gsl_rng_get(r)) >> (64 - bits);
        a |= 1;
        const double x = ldexp((double)a, -p);
        char exact[128];
        snprintf(exact, sizeof exact, "%.40e", x); /* d.ddd (40 decimals) e±XX: exact here */
        /* 18 significant digits exactly, the last a 5: digits 2..18 of the mantissa text */
        const char *dig = exact + 2;
        int zeros = 1;
        for (int j = 17; j < 40; ++j) zeros &= dig[j] == '0';
        if (zeros && dig[16] == '5') ++ties;
        check(x, &checked);
    }
    gsl_rng_free(r);
    assert_true(ties > 100);
}

/* Rows of a CSV: the same text as snprintf, commas where they belong, and the integers. */
static void test_text_rows(void **state) {
    (void)state;
    mft__text t = {0};
    const double v[3] = {0.1, -1.0 / 3.0e9, 2.0};
    char tail[32] = ",";
    const size_t len = 1 + mft__format_size(12345678901234567890u, tail + 1);
    memcpy(tail + len, "\n", 2);
    mft__text_append_row(&t, "loading", v, 3, tail);
    mft__text_append_row(&t, "", v, 2, "\n");
    for (int k = 0; k < 2000; ++k) mft__text_append_row(&t, "", v + 2, 1, "\n"); /* growth */
    mft__text_append(&t, "", 1);
    assert_false(t.failed);
    const char *want = "loading,0.10000000000000001,-3.3333333333333332e-10,2,12345678901234567890\n"
                       "0.10000000000000001,-3.3333333333333332e-10\n2\n2\n";
    assert_memory_equal(t.data, want, strlen(want));
    assert_int_equal(t.length, strlen(want) + 2 * 1998 + 1);
    char buf[24];
    assert_int_equal(mft__format_size(0, buf), 1);
    assert_string_equal(buf, "0");
    mft__text_free(&t);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_magnitudes),
        cmocka_unit_test(test_random_bit_patterns),
        cmocka_unit_test(test_near_powers_of_ten),
        cmocka_unit_test(test_exact_ties_round_to_even),
        cmocka_unit_test(test_text_rows),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
