/* src/output.c: text buffers and atomic file writes.
 *
 * Results are never written in place: a temporary file in the target's folder is written,
 * flushed, fsync'ed and renamed over the target, so a reader sees either the old file or the
 * complete new one, and a failure (full disk, I/O error) leaves the old one intact. */
/* nftw and mkdtemp: XSI in glibc's headers */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include "internal.h"

void mft__text_appendf(mft__text *t, const char *fmt, ...) {
    if (t->failed) return;
    va_list ap;
    for (;;) {
        const size_t room = t->capacity - t->length;
        va_start(ap, fmt);
        const int n = vsnprintf(t->data ? t->data + t->length : NULL, room, fmt, ap);
        va_end(ap);
        if (n < 0) {
            t->failed = 1;
            return;
        }
        if ((size_t)n < room) {
            t->length += (size_t)n;
            return;
        }
        size_t cap = t->capacity ? t->capacity : 4096;
        while (cap - t->length <= (size_t)n) cap *= 2;
        char *grown = realloc(t->data, cap);
        if (grown == NULL) {
            t->failed = 1;
            return;
        }
        t->data = grown;
        t->capacity = cap;
    }
}

void mft__text_reserve(mft__text *t, size_t room) {
    if (t->failed || t->capacity - t->length >= room) return;
    if (room > SIZE_MAX - t->length) {
        t->failed = 1;
        return;
    }
    char *grown = realloc(t->data, t->length + room);
    if (grown == NULL) {
        t->failed = 1;
        return;
    }
    t->data = grown;
    t->capacity = t->length + room;
}

/* Room for len more bytes, the capacity doubled as often as needed (amortised growth);
 * 0 with t->failed set when there is none. */
static int text_make_room(mft__text *t, size_t len) {
    if (t->failed) return 0;
    if (t->capacity - t->length < len) {
        size_t cap = t->capacity ? t->capacity : 4096;
        while (cap - t->length < len) {
            if (cap > SIZE_MAX / 2) {
                t->failed = 1;
                return 0;
            }
            cap *= 2;
        }
        mft__text_reserve(t, cap - t->length);
    }
    return !t->failed;
}

void mft__text_append(mft__text *t, const void *data, size_t len) {
    if (len == 0 || !text_make_room(t, len)) return;
    memcpy(t->data + t->length, data, len);
    t->length += len;
}

/* ---- doubles as text ------------------------------------------------------------------ */

/* glibc's printf computes every digit of "%.17g" in multiple precision, which was a fifth of a
 * paper run's CPU. For the usual magnitudes the 17 digits are found here exactly with 128-bit
 * integers: x = m 2^e (m < 2^53), and x 10^k = (m 5^k) 2^(e+k) with k <= 32 keeps m 5^k below
 * 2^128. The shift's remainder gives the exact rounding, to nearest with ties to even as glibc
 * does. Other magnitudes, zeros and non-finite values go through snprintf. The text is the
 * same byte for byte (test_output compares the two on millions of values). */
__extension__ typedef unsigned __int128 u128;

/* The 17 significant digits of x = m 2^e > 0 for the decimal exponent E (x ~ D 10^(E-16)):
 * 0 with *D in [1e16, 1e17] when E is right (1e17 when the rounding carries into the next
 * power of ten), -1 when E is too large, +1 when too small, 2 when out of the exact reach. */
static int digits17(uint64_t m, int e, int E, uint64_t *D) {
    static const uint64_t pow5[28] = {
        1ull, 5ull, 25ull, 125ull, 625ull, 3125ull, 15625ull, 78125ull, 390625ull,
        1953125ull, 9765625ull, 48828125ull, 244140625ull, 1220703125ull, 6103515625ull,
        30517578125ull, 152587890625ull, 762939453125ull, 3814697265625ull,
        19073486328125ull, 95367431640625ull, 476837158203125ull, 2384185791015625ull,
        11920928955078125ull, 59604644775390625ull, 298023223876953125ull,
        1490116119384765625ull, 7450580596923828125ull};
    const int k = 16 - E;
    if (k < 0 || k > 32) return 2;
    u128 p = (u128)m * pow5[k < 27 ? k : 27];
    if (k > 27) p *= pow5[k - 27];
    const int s = e + k;
    u128 d;
    int up = 0;
    if (s >= 0) {
        if (s > 60) return 2;
        d = p << s;
    } else {
        const int sh = -s;
        if (sh >= 127) return 2;
        d = p >> sh;
        const u128 rem = p & (((u128)1 << sh) - 1), half = (u128)1 << (sh - 1);
        up = rem > half || (rem == half && (d & 1));
    }
    if (d < (u128)10000000000000000ull) return -1;
    if (d >= (u128)100000000000000000ull) return 1;
    *D = (uint64_t)d + (uint64_t)up;
    return 0;
}

size_t mft__format_double(double x, char *buf) {
    if (isfinite(x) && x != 0.0) {
        const double ax = fabs(x);
        int e2;
        const double fr = frexp(ax, &e2);
        const uint64_t m = (uint64_t)ldexp(fr, 53);
        const int e = e2 - 53;
        int E = (int)floor(log10(ax)), r = 2;
        uint64_t d = 0;
        /* log10 may be one off next to a power of ten */
        for (int t = 0; t < 3; ++t) {
            r = digits17(m, e, E, &d);
            if (r == 0 || r == 2) break;
            E += r;
        }
        if (r == 0 && d == 100000000000000000ull) { /* rounded up into the next decade */
            d = 10000000000000000ull;
            ++E;
        }
        if (r == 0 && E >= -16 && E <= 16) {
            char dig[17];
            for (int i = 16; i >= 0; --i) {
                dig[i] = (char)('0' + d % 10);
                d /= 10;
            }
            int nd = 17;
            while (nd > 1 && dig[nd - 1] == '0') --nd;
            char *p = buf;
            if (x < 0) *p++ = '-';
            if (E < -4) { /* %e style: d.ddde-XX */
                *p++ = dig[0];
                if (nd > 1) {
                    *p++ = '.';
                    memcpy(p, dig + 1, (size_t)nd - 1);
                    p += nd - 1;
                }
                const int ex = -E;
                *p++ = 'e';
                *p++ = '-';
                *p++ = (char)('0' + ex / 10);
                *p++ = (char)('0' + ex % 10);
            } else if (E < 0) { /* 0.000ddd */
                *p++ = '0';
                *p++ = '.';
                for (int i = 0; i < -E - 1; ++i) *p++ = '0';
                memcpy(p, dig, (size_t)nd);
                p += nd;
            } else { /* ddd.ddd, the integer part padded with zeros */
                for (int i = 0; i <= E; ++i) *p++ = i < nd ? dig[i] : '0';
                if (nd > E + 1) {
                    *p++ = '.';
                    memcpy(p, dig + E + 1, (size_t)(nd - E - 1));
                    p += nd - E - 1;
                }
            }
            *p = '\0';
            return (size_t)(p - buf);
        }
    }
    /* %g writes the decimal point of LC_NUMERIC: the text must have '.' */
    const int n = snprintf(buf, MFT__DOUBLE_TEXT, "%.17g", x);
    const char *dp = localeconv()->decimal_point;
    if (dp != NULL && dp[0] != '.' && dp[0] != '\0') {
        char *q = strchr(buf, dp[0]);
        if (q) *q = '.';
    }
    return n > 0 ? (size_t)n : 0;
}

size_t mft__format_size(size_t v, char *buf) {
    char rev[24];
    size_t n = 0;
    do {
        rev[n++] = (char)('0' + v % 10);
        v /= 10;
    } while (v > 0);
    for (size_t k = 0; k < n; ++k) buf[k] = rev[n - 1 - k];
    buf[n] = '\0';
    return n;
}

void mft__text_append_row(mft__text *t, const char *head, const double *v, size_t n,
                          const char *tail) {
    const size_t head_len = strlen(head), tail_len = strlen(tail);
    if (n > (SIZE_MAX - head_len - tail_len) / (MFT__DOUBLE_TEXT + 1)) {
        t->failed = 1;
        return;
    }
    if (!text_make_room(t, head_len + n * (MFT__DOUBLE_TEXT + 1) + tail_len)) return;
    /* formatted in place: no copy per value */
    char *p = t->data + t->length;
    memcpy(p, head, head_len);
    p += head_len;
    for (size_t k = 0; k < n; ++k) {
        if (k > 0 || head_len > 0) *p++ = ',';
        p += mft__format_double(v[k], p);
    }
    memcpy(p, tail, tail_len);
    p += tail_len;
    t->length = (size_t)(p - t->data);
}

void mft__text_free(mft__text *t) {
    free(t->data);
    *t = (mft__text){0};
}

mft_status mft__make_dirs(const char *path, mft_error *err) {
    char buf[4096];
    const size_t len = strlen(path);
    MFT__RETURN_IF(len == 0 || len >= sizeof buf, err, MFT_ERR_IO, "output: bad folder name '%s'",
                   path);
    memcpy(buf, path, len + 1);
    for (size_t i = 1; i <= len; ++i) {
        if (buf[i] != '/' && buf[i] != '\0') continue;
        const char saved = buf[i];
        buf[i] = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return mft__error_set(err, MFT_ERR_IO, "output: cannot create folder '%s': %s", buf,
                                  strerror(errno));
        buf[i] = saved;
    }
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode))
        return mft__error_set(err, MFT_ERR_IO, "output: '%s' is not a folder", path);
    return MFT_OK;
}

mft_status mft__write_file_atomic(const char *path, const char *data, size_t len,
                                  mft_error *err) {
    char tmp[4200];
    const int n = snprintf(tmp, sizeof tmp, "%s.tmp.XXXXXX", path);
    MFT__RETURN_IF(n < 0 || (size_t)n >= sizeof tmp, err, MFT_ERR_IO,
                   "output: file name too long: '%s'", path);
    const int fd = mkstemp(tmp);
    if (fd < 0)
        return mft__error_set(err, MFT_ERR_IO, "output: cannot create a file next to '%s': %s",
                              path, strerror(errno));
    size_t done = 0;
    while (done < len) {
        const ssize_t w = write(fd, data + done, len - done);
        if (w < 0) {
            if (errno == EINTR) continue;
            const int e = errno;
            close(fd);
            unlink(tmp);
            return mft__error_set(err, MFT_ERR_IO, "output: writing '%s' failed: %s", path,
                                  strerror(e));
        }
        done += (size_t)w;
    }
    if (fsync(fd) != 0 || fchmod(fd, 0644) != 0) {
        const int e = errno;
        close(fd);
        unlink(tmp);
        return mft__error_set(err, MFT_ERR_IO, "output: flushing '%s' failed: %s", path,
                              strerror(e));
    }
    if (close(fd) != 0) {
        const int e = errno;
        unlink(tmp);
        return mft__error_set(err, MFT_ERR_IO, "output: closing '%s' failed: %s", path,
                              strerror(e));
    }
    if (rename(tmp, path) != 0) {
        const int e = errno;
        unlink(tmp);
        return mft__error_set(err, MFT_ERR_IO, "output: cannot move the new '%s' in place: %s",
                              path, strerror(e));
    }
    return MFT_OK;
}

void *mft__read_file(const char *path, size_t *size, mft_error *err) {
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        mft__error_set(err, MFT_ERR_IO, "cannot open %s: %s", path, strerror(errno));
        return NULL;
    }
    mft__text t = {0};
    struct stat sb; /* one allocation of the right size when the size is known */
    if (fstat(fileno(f), &sb) == 0 && S_ISREG(sb.st_mode) && sb.st_size > 0)
        mft__text_reserve(&t, (size_t)sb.st_size + 1);
    for (;;) {
        mft__text_reserve(&t, 65536);
        if (t.failed) break;
        const size_t n = fread(t.data + t.length, 1, t.capacity - t.length, f);
        t.length += n;
        if (n == 0) break;
    }
    const int bad = ferror(f) || t.failed;
    fclose(f);
    if (bad) {
        mft__text_free(&t);
        mft__error_set(err, MFT_ERR_IO, "cannot read %s", path);
        return NULL;
    }
    *size = t.length;
    return t.data;
}

char *mft__read_text_file(const char *path, mft_error *err) {
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        mft__error_set(err, MFT_ERR_IO, "cannot open %s: %s", path, strerror(errno));
        return NULL;
    }
    mft__text t = {0};
    char buf[65536];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) mft__text_appendf(&t, "%.*s", (int)n, buf);
    const int bad = ferror(f) || t.failed;
    fclose(f);
    if (bad || t.data == NULL) {
        mft__text_free(&t);
        mft__error_set(err, MFT_ERR_IO, "cannot read %s", path);
        return NULL;
    }
    return t.data;
}

/* ---- output folders replaced as a whole ---- */

static int remove_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw) {
    (void)sb;
    (void)ftw;
    return flag == FTW_DP ? rmdir(path) : unlink(path);
}

void mft__remove_tree(const char *path) { nftw(path, remove_entry, 16, FTW_DEPTH | FTW_PHYS); }

/* What a folder holds: 0 absent, 1 empty, 2 an mft output (summary.json), 3 something else. */
static int folder_state(const char *path) {
    struct stat st;
    if (stat(path, &st) != 0) return 0;
    if (!S_ISDIR(st.st_mode)) return 3;
    char summary[4200];
    snprintf(summary, sizeof summary, "%s/summary.json", path);
    if (stat(summary, &st) == 0) return 2;
    DIR *d = opendir(path);
    if (d == NULL) return 3;
    int entries = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) ++entries;
    closedir(d);
    return entries ? 3 : 1;
}

mft_status mft__output_check(const char *out_dir, int force, mft_error *err) {
    const int state = folder_state(out_dir);
    MFT__RETURN_IF(state == 2 && !force, err, MFT_ERR_IO,
                   "output: %s already holds results (summary.json); use --force to replace "
                   "them, or choose another folder",
                   out_dir);
    MFT__RETURN_IF(state == 3, err, MFT_ERR_IO,
                   "output: %s exists and is not an mft output folder (not empty, no "
                   "summary.json); choose another folder",
                   out_dir);
    return MFT_OK;
}

mft_status mft__output_begin(const char *out_dir, int force, char *staging, size_t size,
                             mft_error *err) {
    const size_t len = strlen(out_dir);
    MFT__RETURN_IF(len == 0 || len + 32 > size, err, MFT_ERR_INVALID,
                   "output: bad folder name '%s'", out_dir);
    MFT__TRY(mft__output_check(out_dir, force, err));
    /* the staging folder is a sibling, on the same file system, so the final move is a rename */
    char base[4096];
    memcpy(base, out_dir, len + 1);
    for (size_t n = len; n > 1 && base[n - 1] == '/'; --n) base[n - 1] = '\0';
    char parent[4096];
    memcpy(parent, base, strlen(base) + 1);
    char *slash = strrchr(parent, '/');
    if (slash != NULL) {
        if (slash == parent)
            slash[1] = '\0';
        else
            *slash = '\0';
        MFT__TRY(mft__make_dirs(parent, err));
    }
    snprintf(staging, size, "%s.partial-XXXXXX", base);
    if (mkdtemp(staging) == NULL)
        return mft__error_set(err, MFT_ERR_IO, "output: cannot create a folder next to %s: %s",
                              out_dir, strerror(errno));
    return MFT_OK;
}

mft_status mft__output_commit(const char *staging, const char *out_dir_given, mft_error *err) {
    char out_dir[4096];
    snprintf(out_dir, sizeof out_dir, "%s", out_dir_given);
    for (size_t n = strlen(out_dir); n > 1 && out_dir[n - 1] == '/'; --n) out_dir[n - 1] = '\0';
    const int state = folder_state(out_dir);
    char previous[4200] = "";
    if (state == 1) {
        rmdir(out_dir);
    } else if (state == 2) {
        snprintf(previous, sizeof previous, "%s.previous-XXXXXX", out_dir);
        if (mkdtemp(previous) == NULL || rmdir(previous) != 0 || rename(out_dir, previous) != 0) {
            const int e = errno;
            mft__remove_tree(staging);
            return mft__error_set(err, MFT_ERR_IO,
                                  "output: cannot move the previous %s aside: %s (it is unchanged)",
                                  out_dir, strerror(e));
        }
    }
    if (rename(staging, out_dir) != 0) {
        const int e = errno;
        if (previous[0]) rename(previous, out_dir); /* put the old results back */
        mft__remove_tree(staging);
        return mft__error_set(err, MFT_ERR_IO, "output: cannot move the new results to %s: %s",
                              out_dir, strerror(e));
    }
    if (previous[0]) mft__remove_tree(previous);
    return MFT_OK;
}
