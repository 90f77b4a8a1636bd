/* tests/support.h: helpers shared by the test programs (temporary folders, files, running the
 * mft command, relative comparisons). Failures go through cmocka's fail_msg. */
#ifndef MFT_TESTS_SUPPORT_H
#define MFT_TESTS_SUPPORT_H

#include <stddef.h>

/* The test program's temporary folder, made by support_tmp_setup (cmocka group setup) and
 * removed with everything in it by support_tmp_teardown. */
extern char support_tmp[256];
int support_tmp_setup(void **state);
int support_tmp_teardown(void **state);

/* Fails unless |got − want| <= tol |want|. */
void support_assert_rel(double got, double want, double tol, const char *what);
/* Fails unless text contains fragment. */
void support_check_contains(const char *text, const char *fragment);

/* The whole file (malloc'ed, NUL-terminated; free it), or NULL when it cannot be read. */
char *support_read_file(const char *path);
/* Writes text to path; fails the test when it cannot. */
void support_write_file(const char *path, const char *text);
int support_exists(const char *path);

/* Runs `cd CWD && ENV mft ARGS` (the build's mft, no standard input), with its standard output
 * then standard error captured into out (when not NULL); returns its exit status. cwd NULL:
 * the source tree; env may be "". */
int support_run_mft(const char *cwd, const char *env, const char *args, char *out,
                    size_t out_size);

#endif
