/* app/gnuplot.c: start gnuplot on a script, without a shell, and report its errors. */
/* realpath, pipe2 and mkostemp: GNU in glibc headers */
#define _GNU_SOURCE
#include "gnuplot.h"

#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <signal.h>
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

/* Starts gnuplot with argv, its standard input from in_fd (-1: /dev/null), its output into
 * an unlinked temporary file (*log_fd). 0, or 1 with why. */
static int gnuplot_spawn(char *const *argv, int in_fd, pid_t *pid, int *log_fd, char *why,
                         size_t why_size) {
    char log_path[] = "/tmp/mft_gnuplot_XXXXXX";
    const int fd = mkostemp(log_path, O_CLOEXEC);
    if (fd < 0) {
        snprintf(why, why_size, "cannot create a temporary file: %s", strerror(errno));
        return 1;
    }
    unlink(log_path); /* the descriptor keeps it while gnuplot writes */
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (in_fd >= 0)
        posix_spawn_file_actions_adddup2(&fa, in_fd, 0);
    else
        posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, fd, 1);
    posix_spawn_file_actions_adddup2(&fa, fd, 2);
    /* the pool ignores SIGPIPE while it is open; gnuplot gets the default back */
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t defaults;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGPIPE);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
    const int rc = posix_spawnp(pid, "gnuplot", &fa, &attr, argv, environ);
    posix_spawnattr_destroy(&attr);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        snprintf(why, why_size, "cannot start gnuplot: %s", strerror(rc));
        close(fd);
        return 1;
    }
    *log_fd = fd;
    return 0;
}

/* A finished gnuplot's exit status (from waitpid); closes its log: 0 when it succeeded, else 1
 * with its output in why. */
static int gnuplot_status(int status, int log_fd, char *why, size_t why_size) {
    int result = 0;
    if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
        result = 1;
        const ssize_t n = pread(log_fd, why, why_size ? why_size - 1 : 0, 0);
        if (why_size) why[n > 0 ? n : 0] = '\0';
        if (n <= 0 && WIFSIGNALED(status))
            snprintf(why, why_size, "gnuplot was killed by signal %d", WTERMSIG(status));
        else if (n <= 0)
            snprintf(why, why_size, "gnuplot failed");
    }
    close(log_fd);
    return result;
}

/* Whether a gnuplot's log ends with what its last command printed. */
static int log_ends_with(int log_fd, const char *mark) {
    char tail[256];
    struct stat st;
    if (fstat(log_fd, &st) != 0) return 0;
    const off_t from = st.st_size > (off_t)sizeof tail - 1 ? st.st_size - (off_t)sizeof tail + 1 : 0;
    const ssize_t n = pread(log_fd, tail, sizeof tail - 1, from);
    if (n <= 0) return 0;
    tail[n] = '\0';
    return strstr(tail, mark) != NULL;
}

/* Waits for a started gnuplot and closes its log: 0 when it succeeded, else 1 with its output
 * (or what went wrong) in why. */
static int gnuplot_wait(pid_t pid, int log_fd, char *why, size_t why_size) {
    int status = 0;
    pid_t got;
    while ((got = waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
    }
    if (got < 0) {
        snprintf(why, why_size, "waiting for gnuplot: %s", strerror(errno));
        close(log_fd);
        return 1;
    }
    return gnuplot_status(status, log_fd, why, why_size);
}

/* `gnuplot SCRIPT`, waited for: 0, or 1 with its output in why. */
static int gnuplot_run_one(const char *script, char *why, size_t why_size) {
    char *argv[] = {"gnuplot", (char *)script, NULL};
    pid_t pid;
    int log_fd;
    if (gnuplot_spawn(argv, -1, &pid, &log_fd, why, why_size) != 0) return 1;
    return gnuplot_wait(pid, log_fd, why, why_size);
}

int cli_gnuplot_run(const char *script_path, char *why, size_t why_size) {
    if (why_size) why[0] = '\0';
    if (!cli_gnuplot_available()) {
        snprintf(why, why_size, "%s", GNUPLOT_MISSING);
        return -1;
    }
    return gnuplot_run_one(script_path, why, why_size);
}

/* ---- a pool of gnuplots fed scripts as they are written ------------------------------ */

enum { POOL_MAX_JOBS = 16 };
#define END_MARK "mft: end of the figures"

/* One gnuplot reading `load '<script>'` and `reset` lines from a pipe on its standard input:
 * it starts once and draws figures while the rest is still being computed. Piped, gnuplot
 * goes on after an error and exits 1 at the end; its scripts are then run again one at a
 * time, to name the failing one. */
typedef struct {
    pid_t pid;
    int log_fd, in_fd; /* in_fd: the pipe's write end, -1 once closed */
    char **scripts;    /* absolute paths sent to it, in order */
    size_t count, cap;
    int broken;     /* a write to it failed: it has died */
    off_t assigned; /* bytes of the scripts sent to it: their cost grows with their plots */
    int status;     /* its exit status, once waited for */
} pool_proc;

struct cli_gnuplot_pool {
    pool_proc proc[POOL_MAX_JOBS];
    size_t jobs;
    struct sigaction old_pipe;
};

static int pool_proc_start(pool_proc *pp, char *why, size_t why_size) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) { /* the write end must not reach the other gnuplots */
        snprintf(why, why_size, "cannot create a pipe: %s", strerror(errno));
        return 1;
    }
    char *argv[] = {"gnuplot", NULL};
    const int rc = gnuplot_spawn(argv, fds[0], &pp->pid, &pp->log_fd, why, why_size);
    close(fds[0]);
    if (rc != 0) {
        close(fds[1]);
        return 1;
    }
    pp->in_fd = fds[1];
    return 0;
}

static int stop_now(void) { return 1; }

int cli_gnuplot_pool_open(cli_gnuplot_pool **out, size_t jobs, char *why, size_t why_size) {
    *out = NULL;
    if (why_size) why[0] = '\0';
    if (!cli_gnuplot_available()) {
        snprintf(why, why_size, "%s", GNUPLOT_MISSING);
        return -1;
    }
    cli_gnuplot_pool *p = calloc(1, sizeof *p);
    if (p == NULL) {
        snprintf(why, why_size, "out of memory");
        return 1;
    }
    if (jobs < 1) jobs = 1;
    if (jobs > POOL_MAX_JOBS) jobs = POOL_MAX_JOBS;
    /* a gnuplot that died makes writes to its pipe fail with EPIPE, not kill mft */
    struct sigaction ignore = {0};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    sigaction(SIGPIPE, &ignore, &p->old_pipe);
    for (; p->jobs < jobs; ++p->jobs) {
        if (pool_proc_start(&p->proc[p->jobs], why, why_size) != 0) {
            char ignored[64];
            cli_gnuplot_pool_close(p, stop_now, ignored, sizeof ignored);
            return 1;
        }
    }
    *out = p;
    return 0;
}

static int write_all(int fd, const char *text, size_t len) {
    while (len > 0) {
        const ssize_t n = write(fd, text, len);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return 1;
        text += n;
        len -= (size_t)n;
    }
    return 0;
}

int cli_gnuplot_pool_add(cli_gnuplot_pool *p, const char *script, char *why, size_t why_size) {
    char *absolute = realpath(script, NULL);
    if (absolute == NULL) {
        snprintf(why, why_size, "%s: %s", script, strerror(errno));
        return 1;
    }
    if (strpbrk(absolute, "'\n") != NULL) {
        snprintf(why, why_size, "%s: a path with a quote or a new line is not supported",
                 absolute);
        free(absolute);
        return 1;
    }
    /* to the gnuplot with the least work so far, by the scripts' sizes (a script's length
     * grows with its curves, and so does its drawing time) */
    pool_proc *pp = NULL; /* a gnuplot that died gets no more (unless all have) */
    for (size_t k = 0; k < p->jobs; ++k)
        if (pp == NULL || (pp->broken && !p->proc[k].broken) ||
            (pp->broken == p->proc[k].broken && p->proc[k].assigned < pp->assigned))
            pp = &p->proc[k];
    struct stat st;
    pp->assigned += stat(absolute, &st) == 0 ? st.st_size : 1024;
    if (pp->count == pp->cap) {
        const size_t cap = pp->cap ? 2 * pp->cap : 16;
        char **grown = realloc(pp->scripts, cap * sizeof *grown);
        if (grown == NULL) {
            free(absolute);
            snprintf(why, why_size, "out of memory");
            return 1;
        }
        pp->scripts = grown;
        pp->cap = cap;
    }
    pp->scripts[pp->count++] = absolute;
    /* each script sets its own terminal, output and folder (cd); reset clears the rest */
    char line[4200];
    const int n = snprintf(line, sizeof line, "load '%s'\nreset\n", absolute);
    if (!pp->broken && (n < 0 || (size_t)n >= sizeof line || write_all(pp->in_fd, line, (size_t)n)))
        pp->broken = 1; /* reported at close, by the scripts run again one at a time */
    return 0;
}

/* Frees a pool whose gnuplots have exited; returns result. */
static int pool_free(cli_gnuplot_pool *p, int result) {
    for (size_t k = 0; k < p->jobs; ++k) {
        for (size_t j = 0; j < p->proc[k].count; ++j) free(p->proc[k].scripts[j]);
        free(p->proc[k].scripts);
    }
    sigaction(SIGPIPE, &p->old_pipe, NULL);
    free(p);
    return result;
}

/* Stops the pool's gnuplots (SIGTERM), once. */
static void pool_kill(cli_gnuplot_pool *p, int *killed) {
    if (*killed) return;
    *killed = 1;
    for (size_t k = 0; k < p->jobs; ++k)
        if (p->proc[k].pid > 0) kill(p->proc[k].pid, SIGTERM); /* not the reaped ones */
}

int cli_gnuplot_pool_close(cli_gnuplot_pool *p, int (*interrupted)(void), char *why,
                           size_t why_size) {
    if (why_size) why[0] = '\0';
    int killed = 0;
    for (size_t k = 0; k < p->jobs; ++k) {
        pool_proc *pp = &p->proc[k];
        /* its last command prints a mark into its log: a gnuplot that exits 0 before reading
         * all of its input is caught too */
        static const char last[] = "print \"" END_MARK "\"\n";
        if (!pp->broken && write_all(pp->in_fd, last, sizeof last - 1)) pp->broken = 1;
        close(pp->in_fd); /* end of its input: it exits after the last figure */
        pp->in_fd = -1;
    }
    /* interrupted, now or while waiting (a signal ends waitpid with EINTR): the gnuplots are
     * stopped, and no figure is waited for or drawn again */
    for (size_t k = 0; k < p->jobs; ++k) {
        pool_proc *pp = &p->proc[k];
        int status = -1; /* a failure, if waitpid fails */
        for (;;) {
            if (interrupted != NULL && interrupted()) pool_kill(p, &killed);
            if (waitpid(pp->pid, &status, 0) >= 0 || errno != EINTR) break;
        }
        pp->status = status;
        pp->pid = 0; /* reaped: its pid may be another process's now */
    }
    if (interrupted != NULL && interrupted()) {
        for (size_t k = 0; k < p->jobs; ++k) close(p->proc[k].log_fd);
        snprintf(why, why_size, "interrupted");
        return pool_free(p, 1);
    }
    /* wait for every gnuplot; the first that failed has its scripts run again one at a time */
    pool_proc *failed = NULL;
    char failed_why[2048] = "";
    for (size_t k = 0; k < p->jobs; ++k) {
        pool_proc *pp = &p->proc[k];
        char job_why[2048] = "";
        const int complete = log_ends_with(pp->log_fd, END_MARK);
        const int bad = gnuplot_status(pp->status, pp->log_fd, job_why, sizeof job_why) != 0;
        if (!bad && (pp->broken || !complete))
            snprintf(job_why, sizeof job_why, "gnuplot stopped before the end of its input");
        if ((bad || pp->broken || !complete) && pp->count > 0 && failed == NULL) {
            failed = pp;
            snprintf(failed_why, sizeof failed_why, "%s", job_why);
        }
    }
    if (failed != NULL) {
        /* if every script succeeds alone, the process's own failure is reported */
        snprintf(why, why_size, "a gnuplot drawing %zu figures (the first %s) failed, though each "
                 "alone succeeds: %s", failed->count, failed->scripts[0], failed_why);
        char one_why[2048];
        for (size_t k = 0; k < failed->count; ++k) {
            const char *one = failed->scripts[k];
            if (gnuplot_run_one(one, one_why, sizeof one_why) != 0) {
                snprintf(why, why_size, "%s: %s", one, one_why);
                break;
            }
        }
    }
    return pool_free(p, failed != NULL);
}
