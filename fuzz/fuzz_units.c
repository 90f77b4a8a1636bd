/* fuzz/fuzz_units.c: libFuzzer harness for unit strings (mft_quantity_parse, src/scenario.c).
 *
 * The input, cut at its first NUL byte (the API takes a C string), is parsed once into each SI
 * unit a scenario uses. Checked beyond the sanitizers: the status and err agree; a success gives
 * a finite value; a failure leaves the output untouched and says why. No size cap: values
 * longer than the parser's element limit are refused before any unit is looked at. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_common.h"
#include "mft/scenario.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const char *const si_units[] = {"m", "N", "Pa", "J/m^2", "m/s", "1/m^2", "1"};
#define UNTOUCHED (-12345.678)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const uint8_t *nul = memchr(data, 0, size);
    char *text = fuzz_strndup(data, nul ? (size_t)(nul - data) : size);
    for (size_t u = 0; u < sizeof si_units / sizeof si_units[0]; ++u) {
        mft_error err;
        memset(&err, 0x5a, sizeof err); /* the call must fill it either way */
        double v = UNTOUCHED;
        const mft_status st = mft_quantity_parse(text, si_units[u], &v, &err);
        FUZZ_CHECK(st == err.status, "status %d, err.status %d", (int)st, (int)err.status);
        if (st == MFT_OK) {
            FUZZ_CHECK(isfinite(v), "'%s' in %s gave %g", text, si_units[u], v);
            FUZZ_CHECK(err.message[0] == '\0', "success with message '%s'", err.message);
        } else {
            FUZZ_CHECK(st < 0, "status %d", (int)st);
            FUZZ_CHECK(v == UNTOUCHED, "output changed to %g on failure", v);
            FUZZ_CHECK(fuzz_message_ok(err.message, sizeof err.message), "bad message");
        }
    }
    /* the documented NULL argument path */
    mft_error err;
    double v = UNTOUCHED;
    FUZZ_CHECK(mft_quantity_parse(text, NULL, &v, &err) == MFT_ERR_INVALID && v == UNTOUCHED,
               "NULL unit accepted");
    free(text);
    return 0;
}
