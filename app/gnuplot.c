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

/* A started gnuplot: its process and the temporary file that collects its output. */
typedef struct {
    pid_t pid;
    int log_fd;
    const char *script;
} gnuplot_job;

static int gnuplot_start(const char *script_path, gnuplot_job *job, char *why, size_t why_size) {
    char log_path[] = "/tmp/mft_gnuplot_XXXXXX";
    const int log_fd = mkstemp(log_path);
    if (log_fd < 0) {
        snprintf(why, why_size, "cannot create a temporary file: %s", strerror(errno));
        return 1;
    }
    unlink(log_path); /* the descriptor keeps it while gnuplot writes */
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, log_fd, 1);
    posix_spawn_file_actions_adddup2(&fa, log_fd, 2);
    char *const argv[] = {"gnuplot", (char *)script_path, NULL};
    const int rc = posix_spawnp(&job->pid, "gnuplot", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        close(log_fd);
        snprintf(why, why_size, "cannot start gnuplot: %s", strerror(rc));
        return 1;
    }
    job->log_fd = log_fd;
    job->script = script_path;
    return 0;
}

/* Collects a finished job (status from waitpid): 0 when gnuplot succeeded, else 1 with its
 * output in why. */
static int gnuplot_finish(const gnuplot_job *job, int status, char *why, size_t why_size) {
    int result = 0;
    if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
        result = 1;
        const ssize_t n = pread(job->log_fd, why, why_size ? why_size - 1 : 0, 0);
        if (why_size) why[n > 0 ? n : 0] = '\0';
        if (n <= 0) snprintf(why, why_size, "gnuplot failed on %s", job->script);
    }
    close(job->log_fd);
    return result;
}

int cli_gnuplot_run(const char *script_path, char *why, size_t why_size) {
    size_t failed;
    return cli_gnuplot_run_all(&script_path, 1, 1, &failed, why, why_size);
}

int cli_gnuplot_run_all(const char *const *scripts, size_t count, size_t jobs, size_t *failed,
                        char *why, size_t why_size) {
    enum { MAX_JOBS = 16 };
    if (why_size) why[0] = '\0';
    *failed = count;
    if (!cli_gnuplot_available()) {
        snprintf(why, why_size, "%s", GNUPLOT_MISSING);
        return -1;
    }
    if (jobs < 1) jobs = 1;
    if (jobs > MAX_JOBS) jobs = MAX_JOBS;
    gnuplot_job running[MAX_JOBS];
    size_t n_running = 0, next = 0;
    int result = 0;
    while (n_running > 0 || (next < count && result == 0)) {
        /* keep `jobs` going; after a failure start nothing new, only collect */
        while (result == 0 && next < count && n_running < jobs) {
            if (gnuplot_start(scripts[next], &running[n_running], why, why_size) != 0) {
                *failed = next;
                result = 1;
                break;
            }
            ++n_running;
            ++next;
        }
        if (n_running == 0) break;
        int status = 0;
        const pid_t pid = waitpid(-1, &status, 0);
        if (pid < 0) {
            if (errno == EINTR) continue;
            snprintf(why, why_size, "waiting for gnuplot: %s", strerror(errno));
            return 1;
        }
        for (size_t k = 0; k < n_running; ++k) {
            if (running[k].pid != pid) continue;
            char job_why[2048];
            if (gnuplot_finish(&running[k], status, job_why, sizeof job_why) != 0 &&
                result == 0) {
                result = 1;
                for (size_t q = 0; q < count; ++q)
                    if (scripts[q] == running[k].script) *failed = q;
                snprintf(why, why_size, "%s", job_why);
            }
            running[k] = running[--n_running];
            break;
        }
    }
    return result;
}
