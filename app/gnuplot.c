/* app/gnuplot.c: start gnuplot on a script, without a shell, and report its errors. */
#include "gnuplot.h"

#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

#define GNUPLOT_MISSING                                                                        \
    "gnuplot was not found on PATH: figures need it (Debian: apt-get install gnuplot-nox); "   \
    "the data files are written anyway"

int cli_gnuplot_available(void) {
    const char *path = getenv("PATH");
    if (path == NULL) return 0;
    char dir[4096];
    for (const char *p = path; *p;) {
        const char *end = strchr(p, ':');
        const size_t len = end ? (size_t)(end - p) : strlen(p);
        if (len > 0 && len + 9 < sizeof dir) {
            memcpy(dir, p, len);
            memcpy(dir + len, "/gnuplot", 9);
            if (access(dir, X_OK) == 0) return 1;
        }
        if (end == NULL) break;
        p = end + 1;
    }
    return 0;
}

int cli_gnuplot_run(const char *script_path, char *why, size_t why_size) {
    if (why_size) why[0] = '\0';
    if (!cli_gnuplot_available()) {
        snprintf(why, why_size, "%s", GNUPLOT_MISSING);
        return -1;
    }
    char log_path[] = "/tmp/mft_gnuplot_XXXXXX";
    const int log_fd = mkstemp(log_path);
    if (log_fd < 0) {
        snprintf(why, why_size, "cannot create a temporary file: %s", strerror(errno));
        return 1;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, log_fd, 1);
    posix_spawn_file_actions_adddup2(&fa, log_fd, 2);
    char *const argv[] = {"gnuplot", (char *)script_path, NULL};
    pid_t pid;
    const int rc = posix_spawnp(&pid, "gnuplot", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    int result = 1;
    if (rc != 0) {
        snprintf(why, why_size, "cannot start gnuplot: %s", strerror(rc));
    } else {
        int status = 0;
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
        if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
            result = 0;
        } else {
            const ssize_t n = pread(log_fd, why, why_size ? why_size - 1 : 0, 0);
            if (why_size) why[n > 0 ? n : 0] = '\0';
            if (n <= 0) snprintf(why, why_size, "gnuplot failed on %s", script_path);
        }
    }
    close(log_fd);
    unlink(log_path);
    return result;
}
