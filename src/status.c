/* src/status.c: status strings (from the X-macro list in mft/status.h) and error messages. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"

#ifndef MFT_VERSION_STRING
#define MFT_VERSION_STRING "unknown"
#endif

const char *mft_strerror(mft_status status) {
    switch (status) {
#define MFT_STATUS_CASE(name, value, text) \
    case name:                             \
        return text;
        MFT_STATUS_LIST(MFT_STATUS_CASE)
#undef MFT_STATUS_CASE
    }
    return "unknown status";
}

const char *mft_version(void) { return MFT_VERSION_STRING; }

mft_status mft__error_setv(mft_error *err, mft_status status, const char *fmt, va_list ap) {
    if (err != NULL) {
        err->status = status;
        vsnprintf(err->message, sizeof err->message, fmt, ap);
    }
    return status;
}

mft_status mft__error_set(mft_error *err, mft_status status, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    mft__error_setv(err, status, fmt, ap);
    va_end(ap);
    return status;
}

void mft__error_clear(mft_error *err) {
    if (err != NULL) {
        err->status = MFT_OK;
        err->message[0] = '\0';
    }
}

int mft__is_positive(double x) { return isfinite(x) && x > 0.0; }
