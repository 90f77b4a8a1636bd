/* src/output.c: text buffers and atomic file writes.
 *
 * Results are never written in place: a temporary file in the target's folder is written,
 * flushed, fsync'ed and renamed over the target, so a reader sees either the old file or the
 * complete new one, and a failure (full disk, I/O error) leaves the old one intact. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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
