/* mft/status.h: status codes and error messages shared by the whole library.
 *
 * Every fallible function returns an mft_status: MFT_OK (0) on success, a negative code on
 * failure. Functions that can say more fill an mft_error (when the caller passes one) with a
 * message that names the object, the value and, for input files, the file and line.
 * Thread safety: mft_strerror is reentrant; an mft_error belongs to its caller. */
#ifndef MFT_STATUS_H
#define MFT_STATUS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* X-macro list: the one place where codes and their strings are defined. */
#define MFT_STATUS_LIST(X)                                                        \
    X(MFT_OK, 0, "success")                                                       \
    X(MFT_ERR_INVALID, -1, "invalid argument")                                    \
    X(MFT_ERR_NOMEM, -2, "out of memory")                                         \
    X(MFT_ERR_IO, -3, "input/output error")                                       \
    X(MFT_ERR_PARSE, -4, "malformed input")                                       \
    X(MFT_ERR_UNITS, -5, "unit error")                                            \
    X(MFT_ERR_RANGE, -6, "value out of range")                                    \
    X(MFT_ERR_NUMERIC, -7, "numerical failure")                                   \
    X(MFT_ERR_NOCONV, -8, "no convergence")                                       \
    X(MFT_ERR_INTERRUPTED, -9, "interrupted")

typedef enum {
#define MFT_STATUS_ENUM(name, value, text) name = value,
    MFT_STATUS_LIST(MFT_STATUS_ENUM)
#undef MFT_STATUS_ENUM
} mft_status;

/* Capacity of an error message, including the terminating NUL. */
#define MFT_ERROR_MESSAGE_MAX 1024

/* Context of a failure: the status and a human-readable message ("" when none). */
typedef struct {
    mft_status status;
    char message[MFT_ERROR_MESSAGE_MAX];
} mft_error;

/* Static string describing a status code (never NULL; "unknown status" for foreign values). */
const char *mft_strerror(mft_status status);

/* Version of the library, "MAJOR.MINOR.PATCH". */
const char *mft_version(void);

#ifdef __cplusplus
}
#endif

#endif
