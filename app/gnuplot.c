/* app/gnuplot.c: start gnuplot on a script, without a shell, and report its errors. */
/* realpath is XSI in glibc headers */
#define _XOPEN_SOURCE 700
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

/* A started gnuplot: its process, the temporary file that collects its output, and the
 * scripts it runs (one after the other, `reset` between them). */
typedef struct {
    pid_t pid;
    int log_fd;
    const char *const *scripts;
    size_t count;
} gnuplot_job;

static int gnuplot_start(const char *const *scripts, size_t count, gnuplot_job *job, char *why,
                         size_t why_size) {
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
    /* gnuplot A.gp -e reset B.gp -e reset C.gp: each script sets its own terminal, output and
     * folder (cd), so the paths are made absolute; reset clears the rest between figures */
    char **argv = malloc((3 * count + 2) * sizeof *argv);
    char **absolute = calloc(count, sizeof *absolute);
    int rc = argv == NULL || absolute == NULL ? ENOMEM : 0;
    size_t argc = 0;
    if (rc == 0) argv[argc++] = "gnuplot";
    for (size_t k = 0; rc == 0 && k < count; ++k) {
        absolute[k] = realpath(scripts[k], NULL);
        if (absolute[k] == NULL) {
            rc = errno;
            snprintf(why, why_size, "%s: %s", scripts[k], strerror(rc));
            break;
        }
        if (k > 0) {
            argv[argc++] = "-e";
            argv[argc++] = "reset";
        }
        argv[argc++] = absolute[k];
    }
    if (rc == 0) {
        argv[argc] = NULL;
        rc = posix_spawnp(&job->pid, "gnuplot", &fa, NULL, argv, environ);
        if (rc != 0) snprintf(why, why_size, "cannot start gnuplot: %s", strerror(rc));
    } else if (rc == ENOMEM) {
        snprintf(why, why_size, "out of memory");
    }
    for (size_t k = 0; absolute != NULL && k < count; ++k) free(absolute[k]);
    free(absolute);
    free(argv);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        close(log_fd);
        return 1;
    }
    job->log_fd = log_fd;
    job->scripts = scripts;
    job->count = count;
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
        if (n <= 0) snprintf(why, why_size, "gnuplot failed on %s", job->scripts[0]);
    }
    close(job->log_fd);
    return result;
}

/* Runs count scripts in one gnuplot and waits: 0 on success, else 1 with its output in why. */
static int gnuplot_run_batch(const char *const *scripts, size_t count, char *why,
                             size_t why_size) {
    gnuplot_job job;
    if (gnuplot_start(scripts, count, &job, why, why_size) != 0) return 1;
    int status = 0;
    while (waitpid(job.pid, &status, 0) < 0) {
        if (errno != EINTR) {
            snprintf(why, why_size, "waiting for gnuplot: %s", strerror(errno));
            close(job.log_fd);
            return 1;
        }
    }
    return gnuplot_finish(&job, status, why, why_size);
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
    if (count == 0) return 0;
    /* one gnuplot per core, each on every jobs-th script (figures of one kind are listed
     * together, so dealing them out balances the processes): a gnuplot's start-up (cairo,
     * fontconfig: about 40 ms) costs more than drawing a simple figure */
    if (jobs < 1) jobs = 1;
    if (jobs > MAX_JOBS) jobs = MAX_JOBS;
    if (jobs > count) jobs = count;
    const char **dealt = malloc(count * sizeof *dealt);
    size_t *from = malloc(count * sizeof *from); /* dealt[k] is scripts[from[k]] */
    if (dealt == NULL || from == NULL) {
        free(dealt);
        free(from);
        snprintf(why, why_size, "out of memory");
        return 1;
    }
    size_t first[MAX_JOBS + 1], n_dealt = 0;
    for (size_t b = 0; b < jobs; ++b) {
        first[b] = n_dealt;
        for (size_t k = b; k < count; k += jobs) {
            from[n_dealt] = k;
            dealt[n_dealt++] = scripts[k];
        }
    }
    first[jobs] = n_dealt;
    gnuplot_job running[MAX_JOBS];
    size_t n_running = 0;
    int result = 0;
    for (size_t b = 0; b < jobs; ++b) {
        if (gnuplot_start(dealt + first[b], first[b + 1] - first[b], &running[n_running], why,
                          why_size) != 0) {
            *failed = from[first[b]];
            result = 1;
            break;
        }
        ++n_running;
    }
    /* wait for every process; a failed one's scripts are run again one at a time, to name
     * the first that fails with its own message */
    const char *const *failed_batch = NULL;
    size_t failed_count = 0;
    char batch_why[2048] = "";
    while (n_running > 0) {
        int status = 0;
        const pid_t pid = waitpid(-1, &status, 0);
        if (pid < 0) {
            if (errno == EINTR) continue;
            snprintf(why, why_size, "waiting for gnuplot: %s", strerror(errno));
            result = 1;
            break;
        }
        for (size_t k = 0; k < n_running; ++k) {
            if (running[k].pid != pid) continue;
            char job_why[2048];
            if (gnuplot_finish(&running[k], status, job_why, sizeof job_why) != 0 &&
                (failed_batch == NULL || running[k].scripts < failed_batch)) {
                failed_batch = running[k].scripts;
                failed_count = running[k].count;
                snprintf(batch_why, sizeof batch_why, "%s", job_why);
            }
            running[k] = running[--n_running];
            break;
        }
    }
    if (result == 0 && failed_batch != NULL) {
        const size_t at = (size_t)(failed_batch - dealt);
        result = 1;
        /* if every script succeeds alone, the process's own failure is reported */
        *failed = from[at];
        snprintf(why, why_size, "%s", batch_why);
        for (size_t k = 0; k < failed_count; ++k) {
            char job_why[2048];
            if (gnuplot_run_batch(failed_batch + k, 1, job_why, sizeof job_why) != 0) {
                *failed = from[at + k];
                snprintf(why, why_size, "%s", job_why);
                break;
            }
        }
    }
    free(dealt);
    free(from);
    return result;
}
