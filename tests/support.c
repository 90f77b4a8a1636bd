/* tests/support.c: see support.h. */
#include "support.h"

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cmocka.h>

char support_tmp[256];

int support_tmp_setup(void **state) {
    (void)state;
    snprintf(support_tmp, sizeof support_tmp, "/tmp/mft_test_XXXXXX");
    return mkdtemp(support_tmp) ? 0 : -1;
}

int support_tmp_teardown(void **state) {
    (void)state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", support_tmp);
    return system(cmd) == 0 ? 0 : -1;
}

void support_assert_rel(double got, double want, double tol, const char *what) {
    const double err = fabs(got - want) / fmax(fabs(want), 1e-300);
    if (!(err <= tol))
        fail_msg("%s: got %.17g want %.17g (rel err %.3g > %.3g)", what, got, want, err, tol);
}

void support_check_contains(const char *text, const char *fragment) {
    if (text == NULL || strstr(text, fragment) == NULL)
        fail_msg("\"%s\" lacks \"%s\"", text ? text : "(nothing)", fragment);
}

char *support_read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    for (size_t got; buf && (got = fread(buf + n, 1, cap - n - 1, f)) > 0;) {
        n += got;
        if (cap - n <= 1) {
            char *grown = realloc(buf, cap *= 2);
            if (grown == NULL) {
                free(buf);
                buf = NULL;
            } else {
                buf = grown;
            }
        }
    }
    fclose(f);
    if (buf) buf[n] = '\0';
    return buf;
}

void support_write_file(const char *path, const char *text) {
    FILE *f = fopen(path, "wb");
    if (f == NULL) fail_msg("cannot write %s", path);
    fputs(text, f);
    fclose(f);
}

int support_exists(const char *path) {
    struct stat st;
    return stat(path, &st) == 0;
}

int support_run_mft(const char *cwd, const char *env, const char *args, char *out,
                    size_t out_size) {
    char cmd[16384];
    snprintf(cmd, sizeof cmd, "cd '%s' && %s '%s' %s >'%s/stdout' 2>'%s/stderr' </dev/null",
             cwd ? cwd : MFT_SOURCE_DIR, env, MFT_CLI, args, support_tmp, support_tmp);
    const int st = system(cmd);
    if (out) {
        size_t n = 0;
        out[0] = '\0';
        const char *names[] = {"stdout", "stderr"};
        for (int k = 0; k < 2; ++k) {
            char path[512];
            snprintf(path, sizeof path, "%s/%s", support_tmp, names[k]);
            FILE *f = fopen(path, "r");
            if (f) {
                n += fread(out + n, 1, out_size - 1 - n, f);
                fclose(f);
            }
            out[n] = '\0';
        }
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
