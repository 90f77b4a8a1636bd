/* tests/test_surface.c: placeholder replaced by the surface generators' tests. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "mft/surface.h"

static void test_kind_names(void **state) {
    (void)state;
    assert_string_equal(mft_surface_kind_name(MFT_SURFACE_RANDOM), "random");
}

int main(void) {
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_kind_names)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
