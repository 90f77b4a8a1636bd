/* app/mpi_run.c: `mpirun -n N mft run SCENARIO ...` — a study's units shared over MPI ranks.
 * The only code of the project that calls MPI (built with MFT_WITH_MPI).
 *
 * Rank 0 loads the scenario and sends it to every rank; every rank plans the same study
 * (mft_study_create); rank 0 opens the work folder (DIR.resume/: --resume, --force) and hands
 * out the units not done, in unit order, on demand: each other rank holds at most PREFETCH
 * units, and gets the next one when it sends a result, so fast ranks take more (dynamic load
 * balancing). Rank 0 computes units too, in a thread of its own, while its main thread does
 * all of the MPI (MPI_THREAD_FUNNELED) and stores every blob as it arrives (atomically, in
 * DIR.resume/). When all are done rank 0 assembles DIR from the blobs in unit order: the same
 * bytes as a serial run, whoever computed what.
 *
 * A failure anywhere (a unit that fails, a blob that cannot be stored, SIGINT/SIGTERM on any
 * rank) makes rank 0 send ABORT to every rank: each stops after its current cycle, sends what
 * it finished, says BYE; rank 0 stores what arrives, prints one message naming the rank, the
 * unit and the cause, and every rank exits 1. MPI errors are checked: the message, then
 * MPI_Abort (the finished units are on disk already). A rank killed outright is the
 * launcher's business: mpirun ends the job; what was stored stays for --resume.
 * Waits poll every POLL_NS instead of blocking in MPI, which OpenMPI does by spinning: an idle
 * rank leaves its core to the ranks that compute (mpirun --oversubscribe). */
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mpi.h>

#include "cli.h"
#include "mft/mft.h"

enum { TAG_WORK = 1, TAG_RESULT, TAG_FAILED, TAG_BYE };
#define WORK_STOP (-1)  /* no more units: finish your queue, then BYE */
#define WORK_ABORT (-2) /* stop after the current cycle, send nothing more but BYE */
#define PREFETCH 2      /* units queued on each other rank: one computing, one waiting */
#define POLL_NS 1000000L

/* A failure report, rank → rank 0. */
typedef struct {
    int32_t status;
    char message[MFT_ERROR_MESSAGE_MAX];
} failure_msg;

static void pause_briefly(void) {
    const struct timespec ts = {0, POLL_NS};
    nanosleep(&ts, NULL);
}

/* Every MPI call goes through here: on an error its message, then MPI_Abort. */
static void mpi_check(int rc, const char *what) {
    if (rc == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, text, &len);
    cli_error("run: MPI error in %s: %s (the finished units are kept; --resume continues)", what,
              text);
    MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
}
#define MPI_CHECK(call) mpi_check((call), #call)

static void send_work(int rank, int64_t v) {
    MPI_CHECK(MPI_Send(&v, 1, MPI_INT64_T, rank, TAG_WORK, MPI_COMM_WORLD));
}

static void wait_politely(MPI_Request *req) {
    for (int flag = 0;;) {
        MPI_CHECK(MPI_Test(req, &flag, MPI_STATUS_IGNORE));
        if (flag) return;
        pause_briefly();
    }
}

static void unit_name(const mft_scenario *sc, size_t unit, char *out, size_t size) {
    snprintf(out, size, "r%zu_F%zu", unit / sc->protocol.max_load_count,
             unit % sc->protocol.max_load_count);
}

/* ---- rank 0's own units, computed in a thread beside the MPI one ---- */

typedef struct {
    pthread_mutex_t lock;
    pthread_cond_t wake;
    const mft_study *study;
    long unit;     /* to compute next: >= 0; -1 none yet; -2 no more (the thread ends) */
    int has_result; /* a finished call waits to be taken */
    long result_unit;
    mft_status status;
    mft_error err;
    void *blob;
    size_t size;
    volatile int stop; /* set under lock, read by the cycle callback */
} local_worker;

static int local_cycle_done(size_t done, size_t total, void *user) {
    (void)done;
    (void)total;
    local_worker *lw = user;
    pthread_mutex_lock(&lw->lock);
    const int stop = lw->stop;
    pthread_mutex_unlock(&lw->lock);
    return stop || cli_interrupted();
}

static void *local_compute(void *arg) {
    local_worker *lw = arg;
    pthread_mutex_lock(&lw->lock);
    for (;;) {
        while (lw->unit == -1 || lw->has_result) pthread_cond_wait(&lw->wake, &lw->lock);
        if (lw->unit == -2) break;
        const long unit = lw->unit;
        lw->unit = -1;
        pthread_mutex_unlock(&lw->lock);
        mft_error err = {0};
        void *blob = NULL;
        size_t size = 0;
        const mft_status st = mft_study_compute_unit(lw->study, (size_t)unit, local_cycle_done,
                                                     lw, &blob, &size, &err);
        pthread_mutex_lock(&lw->lock);
        lw->result_unit = unit;
        lw->status = st;
        lw->err = err;
        lw->blob = blob;
        lw->size = size;
        lw->has_result = 1;
    }
    pthread_mutex_unlock(&lw->lock);
    return NULL;
}

/* ---- rank 0: hand out, store, assemble ---- */

typedef struct {
    mft_study *study;
    const mft_scenario *sc;
    int ranks;
    size_t *pending, n_pending, next; /* units not done, in order; the next to hand out */
    int *outstanding, *stop_sent, *bye;
    int byes, aborting;
    mft_error failure; /* the first one */
    size_t total, done;
    cli_progress *progress;
    local_worker *local;
} root_state;

static void root_fail(root_state *r, mft_status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void root_fail(root_state *r, mft_status status, const char *fmt, ...) {
    if (r->failure.status == MFT_OK) {
        va_list ap;
        va_start(ap, fmt);
        r->failure.status = status;
        vsnprintf(r->failure.message, sizeof r->failure.message, fmt, ap);
        va_end(ap);
    }
    if (r->aborting) return;
    r->aborting = 1;
    for (int k = 1; k < r->ranks; ++k)
        if (!r->bye[k]) send_work(k, WORK_ABORT);
    pthread_mutex_lock(&r->local->lock);
    r->local->stop = 1;
    pthread_mutex_unlock(&r->local->lock);
}

static long take_unit(root_state *r) {
    return !r->aborting && r->next < r->n_pending ? (long)r->pending[r->next++] : -1;
}

/* Tops up rank k's queue; STOP once there is nothing left for it. */
static void feed(root_state *r, int k) {
    while (!r->stop_sent[k] && !r->aborting && r->outstanding[k] < PREFETCH) {
        const long unit = take_unit(r);
        if (unit < 0) {
            send_work(k, WORK_STOP);
            r->stop_sent[k] = 1;
        } else {
            send_work(k, unit);
            ++r->outstanding[k];
        }
    }
}

static void store(root_state *r, const void *blob, size_t size, int from) {
    mft_error err = {0};
    if (mft_study_store_unit(r->study, blob, size, NULL, &err) != MFT_OK) {
        root_fail(r, err.status, "run: rank %d: %s", from, err.message);
        return;
    }
    r->done += mft_study_unit_cycles(r->study);
    cli_progress_report(r->done, r->total, r->progress);
}

static void handle_message(root_state *r, const MPI_Status *ps) {
    const int from = ps->MPI_SOURCE;
    if (ps->MPI_TAG == TAG_RESULT) {
        int n = 0;
        MPI_CHECK(MPI_Get_count(ps, MPI_BYTE, &n));
        void *blob = malloc(n > 0 ? (size_t)n : 1);
        if (blob == NULL) {
            cli_error("run: out of memory for a unit of %d bytes from rank %d", n, from);
            MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
        }
        MPI_CHECK(MPI_Recv(blob, n, MPI_BYTE, from, TAG_RESULT, MPI_COMM_WORLD,
                           MPI_STATUS_IGNORE));
        --r->outstanding[from];
        store(r, blob, (size_t)n, from);
        free(blob);
        feed(r, from);
    } else if (ps->MPI_TAG == TAG_FAILED) {
        failure_msg fm;
        MPI_CHECK(MPI_Recv(&fm, (int)sizeof fm, MPI_BYTE, from, TAG_FAILED, MPI_COMM_WORLD,
                           MPI_STATUS_IGNORE));
        fm.message[sizeof fm.message - 1] = '\0';
        root_fail(r, (mft_status)fm.status, "run: rank %d: %s", from, fm.message);
    } else if (ps->MPI_TAG == TAG_BYE) {
        int32_t code;
        MPI_CHECK(MPI_Recv(&code, 1, MPI_INT32_T, from, TAG_BYE, MPI_COMM_WORLD,
                           MPI_STATUS_IGNORE));
        r->bye[from] = 1;
        ++r->byes;
    } else {
        cli_error("run: unexpected MPI message (tag %d) from rank %d", ps->MPI_TAG, from);
        MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
    }
}

/* Takes the local thread's result, if any, and gives it its next unit; 0 once it has ended. */
static int poll_local(root_state *r, int running) {
    local_worker *lw = r->local;
    if (!running) return 0;
    pthread_mutex_lock(&lw->lock);
    if (!lw->has_result) {
        pthread_mutex_unlock(&lw->lock);
        return 1;
    }
    void *blob = lw->blob;
    const size_t size = lw->size;
    const mft_status st = lw->status;
    const long unit = lw->result_unit;
    mft_error err = lw->err;
    lw->blob = NULL;
    lw->has_result = 0;
    pthread_mutex_unlock(&lw->lock);
    if (st == MFT_OK) {
        store(r, blob, size, 0);
    } else if (!(st == MFT_ERR_INTERRUPTED && r->aborting)) {
        char name[64];
        unit_name(r->sc, (size_t)unit, name, sizeof name);
        if (st == MFT_ERR_INTERRUPTED)
            root_fail(r, st, "run: interrupted by a signal");
        else
            root_fail(r, st, "run: rank 0: unit %s: %s", name, err.message);
    }
    free(blob);
    const long next = take_unit(r);
    pthread_mutex_lock(&lw->lock);
    lw->unit = next >= 0 ? next : -2;
    pthread_cond_signal(&lw->wake);
    pthread_mutex_unlock(&lw->lock);
    return next >= 0;
}

static int run_root(mft_study *study, const mft_scenario *sc, int ranks, const char *out_dir,
                    int quiet) {
    const size_t n_units = mft_study_unit_count(study);
    root_state r = {0};
    r.study = study;
    r.sc = sc;
    r.ranks = ranks;
    r.pending = malloc((n_units ? n_units : 1) * sizeof *r.pending);
    r.outstanding = calloc((size_t)ranks, sizeof(int));
    r.stop_sent = calloc((size_t)ranks, sizeof(int));
    r.bye = calloc((size_t)ranks, sizeof(int));
    cli_progress progress;
    cli_progress_init(&progress, quiet);
    r.progress = &progress;
    local_worker lw = {.study = study, .unit = -1};
    pthread_mutex_init(&lw.lock, NULL);
    pthread_cond_init(&lw.wake, NULL);
    r.local = &lw;
    if (!r.pending || !r.outstanding || !r.stop_sent || !r.bye) {
        cli_error("run: out of memory");
        MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
    }
    for (size_t u = 0; u < n_units; ++u)
        if (!mft_study_unit_done(study, u)) r.pending[r.n_pending++] = u;
    r.total = n_units * mft_study_unit_cycles(study);
    r.done = mft_study_cycles_done(study);
    if (cli_progress_report(r.done, r.total, &progress))
        root_fail(&r, MFT_ERR_INTERRUPTED, "run: interrupted by a signal");

    const long first = take_unit(&r);
    lw.unit = first >= 0 ? first : -2;
    pthread_t thread;
    if (pthread_create(&thread, NULL, local_compute, &lw) != 0) {
        cli_error("run: cannot start rank 0's compute thread");
        MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
    }
    int local_running = first >= 0;
    for (int k = 1; k < ranks; ++k) feed(&r, k);
    while (r.byes < ranks - 1 || local_running) {
        int flag = 0;
        MPI_Status ps;
        MPI_CHECK(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &ps));
        if (flag) {
            handle_message(&r, &ps);
            continue;
        }
        local_running = poll_local(&r, local_running);
        if (cli_interrupted() && !r.aborting)
            root_fail(&r, MFT_ERR_INTERRUPTED, "run: interrupted by a signal");
        pause_briefly();
    }
    pthread_mutex_lock(&lw.lock);
    lw.unit = -2;
    pthread_cond_signal(&lw.wake);
    pthread_mutex_unlock(&lw.lock);
    pthread_join(thread, NULL);
    free(lw.blob);
    pthread_cond_destroy(&lw.wake);
    pthread_mutex_destroy(&lw.lock);

    if (r.failure.status == MFT_OK && r.done < r.total) /* a bug, were it to happen */
        root_fail(&r, MFT_ERR_INVALID, "run: %zu of %zu cycles were not computed",
                  r.total - r.done, r.total);
    mft_error err = r.failure;
    if (err.status == MFT_OK && mft_study_assemble(study, &err) == MFT_OK) {
        if (!quiet) fprintf(stderr, "mft: results in %s/summary.json\n", out_dir);
    } else {
        if (err.status == MFT_ERR_INTERRUPTED) {
            const size_t len = strlen(err.message);
            snprintf(err.message + len, sizeof err.message - len,
                     " after %zu of %zu cycles", r.done, r.total);
        }
        mft_study_explain_failure(study, &err);
        cli_error("%s", err.message);
    }
    free(r.pending);
    free(r.outstanding);
    free(r.stop_sent);
    free(r.bye);
    return err.status == MFT_OK ? EXIT_OK : EXIT_FAILURE_RUN;
}

/* ---- the other ranks: compute what rank 0 hands out ---- */

typedef struct {
    int64_t queue[PREFETCH + 1];
    size_t head, count;
    int stop, abort;
} worker_state;

static void drain(worker_state *w) {
    for (int flag = 1;;) {
        MPI_CHECK(MPI_Iprobe(0, TAG_WORK, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE));
        if (!flag) return;
        int64_t v;
        MPI_CHECK(MPI_Recv(&v, 1, MPI_INT64_T, 0, TAG_WORK, MPI_COMM_WORLD, MPI_STATUS_IGNORE));
        if (v >= 0 && w->count < PREFETCH + 1)
            w->queue[(w->head + w->count++) % (PREFETCH + 1)] = v;
        else if (v == WORK_STOP)
            w->stop = 1;
        else
            w->abort = 1;
    }
}

static int worker_cycle_done(size_t done, size_t total, void *user) {
    (void)done;
    (void)total;
    worker_state *w = user;
    drain(w);
    return w->abort || cli_interrupted();
}

static void send_failure(mft_status status, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void send_failure(mft_status status, const char *fmt, ...) {
    failure_msg fm = {(int32_t)status, ""};
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(fm.message, sizeof fm.message, fmt, ap);
    va_end(ap);
    MPI_CHECK(MPI_Send(&fm, (int)sizeof fm, MPI_BYTE, 0, TAG_FAILED, MPI_COMM_WORLD));
}

static void run_worker(const mft_study *study, const mft_scenario *sc) {
    worker_state w = {0};
    for (;;) {
        drain(&w);
        if (w.abort) break;
        if (cli_interrupted()) {
            send_failure(MFT_ERR_INTERRUPTED, "interrupted by a signal");
            break;
        }
        if (w.count == 0) {
            if (w.stop) break;
            pause_briefly();
            continue;
        }
        const size_t unit = (size_t)w.queue[w.head];
        w.head = (w.head + 1) % (PREFETCH + 1);
        --w.count;
        mft_error err = {0};
        void *blob = NULL;
        size_t size = 0;
        const mft_status st =
            mft_study_compute_unit(study, unit, worker_cycle_done, &w, &blob, &size, &err);
        char name[64];
        unit_name(sc, unit, name, sizeof name);
        if (st == MFT_OK && size <= INT_MAX) {
            MPI_CHECK(MPI_Send(blob, (int)size, MPI_BYTE, 0, TAG_RESULT, MPI_COMM_WORLD));
            free(blob);
            continue;
        }
        free(blob);
        if (st == MFT_OK)
            send_failure(MFT_ERR_RANGE, "unit %s: its %zu bytes are too many for one MPI "
                         "message (fewer [output] curve_points)", name, size);
        else if (st == MFT_ERR_INTERRUPTED && !w.abort)
            send_failure(st, "interrupted by a signal");
        else if (st != MFT_ERR_INTERRUPTED)
            send_failure(st, "unit %s: %s", name, err.message);
        break;
    }
    const int32_t code = 0;
    MPI_CHECK(MPI_Send(&code, 1, MPI_INT32_T, 0, TAG_BYE, MPI_COMM_WORLD));
}

/* ---- a pattern too large for one rank: each cycle split over all ranks ---- */

/* From this many asperities (in realization 0) a study's cycles are split over the ranks
 * instead of shared out whole: one such cycle is too large for one rank. */
#define SPLIT_ASPERITIES 1000000

typedef struct {
    int rank, ranks;
    int *counts, *displs; /* per rank, in doubles */
    double *gathered;
    size_t capacity;
    cli_progress *progress; /* rank 0 */
    size_t base, total;     /* cycles done before the current unit; in all */
} split_state;

/* mft_contact_split's block sum over MPI. Ranks own increasing ranges of blocks, so the
 * vectors gathered in rank order are in block order; every rank adds them in that order, from
 * 0.0: the same bits on every rank, and the same as one process summing its blocks. */
static void mpi_sum_blocks(const double *vectors, size_t count, size_t width, double *out,
                           void *user) {
    split_state *s = user;
    if (count * width > (size_t)INT_MAX) {
        cli_error("run: rank %d: a block sum of %zu values is too large for one MPI message",
                  s->rank, count * width);
        MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
    }
    const int mine = (int)(count * width);
    MPI_CHECK(MPI_Allgather(&mine, 1, MPI_INT, s->counts, 1, MPI_INT, MPI_COMM_WORLD));
    size_t total = 0;
    for (int r = 0; r < s->ranks; ++r) {
        if (total > (size_t)INT_MAX - (size_t)s->counts[r]) {
            cli_error("run: a block sum too large for one MPI message");
            MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
        }
        s->displs[r] = (int)total;
        total += (size_t)s->counts[r];
    }
    if (total > s->capacity) {
        double *grown = realloc(s->gathered, total * sizeof(double));
        if (grown == NULL) {
            cli_error("run: rank %d: out of memory for a block sum", s->rank);
            MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
        }
        s->gathered = grown;
        s->capacity = total;
    }
    MPI_CHECK(MPI_Allgatherv(vectors, mine, MPI_DOUBLE, s->gathered, s->counts, s->displs,
                             MPI_DOUBLE, MPI_COMM_WORLD));
    for (size_t k = 0; k < width; ++k) out[k] = 0.0;
    for (size_t v = 0; v < total / width; ++v)
        for (size_t k = 0; k < width; ++k) out[k] += s->gathered[v * width + k];
}

/* After each cycle, on every rank at once: all stop if a signal reached any of them. */
static int split_cycle_done(size_t done, size_t total, void *user) {
    (void)total;
    split_state *s = user;
    int stop = cli_interrupted(), any = 0;
    MPI_CHECK(MPI_Allreduce(&stop, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD));
    if (s->rank == 0) cli_progress_report(s->base + done, s->total, s->progress);
    return any;
}

/* Every rank computes every unit not done, together; rank 0 stores the blobs (the same on
 * every rank) and assembles DIR. The exit status is rank 0's. */
static int run_split(mft_study *study, const mft_scenario *sc, int rank, int ranks, size_t block,
                     const char *out_dir, int quiet) {
    const size_t n_units = mft_study_unit_count(study), cycles = mft_study_unit_cycles(study);
    split_state s = {.rank = rank, .ranks = ranks};
    s.counts = calloc((size_t)ranks, sizeof(int));
    s.displs = calloc((size_t)ranks, sizeof(int));
    unsigned char *todo = malloc(n_units ? n_units : 1);
    if (!s.counts || !s.displs || !todo || n_units > (size_t)INT_MAX) {
        cli_error("run: rank %d: out of memory", rank);
        MPI_Abort(MPI_COMM_WORLD, EXIT_FAILURE_RUN);
    }
    for (size_t u = 0; rank == 0 && u < n_units; ++u) todo[u] = !mft_study_unit_done(study, u);
    MPI_CHECK(MPI_Bcast(todo, (int)n_units, MPI_UNSIGNED_CHAR, 0, MPI_COMM_WORLD));
    cli_progress progress;
    cli_progress_init(&progress, quiet);
    s.progress = &progress;
    s.total = n_units * cycles;
    for (size_t u = 0; u < n_units; ++u) s.base += todo[u] ? 0 : cycles;
    if (rank == 0) {
        if (!quiet)
            fprintf(stderr, "mft: each cycle split over %d ranks (%zu asperities, blocks of %zu)\n",
                    ranks, mft_study_asperities(study), block);
        cli_progress_report(s.base, s.total, &progress);
    }
    mft_error failure = {0};
    for (size_t u = 0; u < n_units && failure.status == MFT_OK; ++u) {
        if (!todo[u]) continue;
        const mft_contact_split split = {(size_t)rank, (size_t)ranks, 0, mpi_sum_blocks, &s};
        void *blob = NULL;
        size_t size = 0;
        mft_error err = {0};
        mft_status st = mft_study_compute_unit_split(study, u, &split, split_cycle_done, &s,
                                                     &blob, &size, &err);
        /* the ranks compute the same thing, so they fail together; the first one's says why */
        int mine = st == MFT_OK ? ranks : rank, first = ranks;
        MPI_CHECK(MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD));
        if (first < ranks) {
            if (rank == first) {
                char name[64], where[96] = "";
                unit_name(sc, u, name, sizeof name);
                if (first != 0) snprintf(where, sizeof where, "rank %d: ", first);
                failure.status = st;
                if (st == MFT_ERR_INTERRUPTED)
                    snprintf(failure.message, sizeof failure.message,
                             "run: interrupted by a signal after %zu of %zu cycles", s.base,
                             s.total);
                else
                    snprintf(failure.message, sizeof failure.message, "run: %sunit %s: %.900s",
                             where, name, err.message);
            }
            MPI_CHECK(MPI_Bcast(&failure, (int)sizeof failure, MPI_BYTE, first, MPI_COMM_WORLD));
        } else {
            if (rank == 0 && mft_study_store_unit(study, blob, size, NULL, &err) != MFT_OK)
                failure = err;
            s.base += cycles;
        }
        free(blob);
        MPI_CHECK(MPI_Bcast(&failure.status, (int)sizeof failure.status, MPI_BYTE, 0,
                            MPI_COMM_WORLD));
    }
    int rc = EXIT_FAILURE_RUN;
    if (rank == 0) {
        mft_error err = failure;
        if (err.status == MFT_OK && mft_study_assemble(study, &err) == MFT_OK) {
            if (!quiet) fprintf(stderr, "mft: results in %s/summary.json\n", out_dir);
            rc = EXIT_OK;
        } else {
            mft_study_explain_failure(study, &err);
            cli_error("%s", err.message);
        }
    }
    free(todo);
    free(s.counts);
    free(s.displs);
    free(s.gathered);
    return rc;
}

/* ---- every rank ---- */

/* The rank with the smallest `ok` decides for all: 1 when every rank is ready. */
static int all_ok(int ok) {
    int all = 0;
    MPI_CHECK(MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD));
    return all;
}

int cli_run_mpi(const cli_scenario_args *args, const char *out_dir) {
    int provided = 0, rank = 0, ranks = 1;
    if (MPI_Init_thread(NULL, NULL, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        cli_error("run: MPI_Init failed");
        return EXIT_FAILURE_RUN;
    }
    MPI_CHECK(MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN));
    MPI_CHECK(MPI_Comm_rank(MPI_COMM_WORLD, &rank));
    MPI_CHECK(MPI_Comm_size(MPI_COMM_WORLD, &ranks));
    mft_scenario *sc = malloc(sizeof *sc);
    int ok = sc != NULL && provided >= MPI_THREAD_FUNNELED;
    if (!ok) cli_error("run: rank %d: %s", rank, sc ? "MPI has no MPI_THREAD_FUNNELED" : "out of memory");
    mft_error err = {0};
    if (all_ok(ok) && ranks == 1) { /* a PMIx launch of one task */
        free(sc);
        const int rc = cli_run_serial(args, out_dir);
        MPI_Finalize();
        return rc;
    }
    int rc = EXIT_FAILURE_RUN;
    mft_study *study = NULL;
    if (!all_ok(ok)) goto done;
    /* rank 0 reads the scenario (one message for a bad one), every rank gets the same struct */
    if (rank == 0 &&
        mft_scenario_load(args->scenario, args->overrides, args->override_count, sc, &err) !=
            MFT_OK) {
        cli_error("%s", err.message);
        ok = 0;
    }
    MPI_CHECK(MPI_Bcast(&ok, 1, MPI_INT, 0, MPI_COMM_WORLD));
    if (!ok) goto done;
    MPI_CHECK(MPI_Bcast(sc, (int)sizeof *sc, MPI_BYTE, 0, MPI_COMM_WORLD));
    if (rank == 0) cli_note_tolerance(args, sc);
    const mft_run_options opts = {.muller_tolerance = args->tolerance,
                                  .force = args->force,
                                  .resume = args->resume,
                                  .block_asperities = args->block_asperities,
                                  .path_memory_bytes = args->path_memory_bytes,
                                  .path_memory_given = args->path_memory_given,
                                  .paths = (mft_paths_mode)args->paths};
    study = mft_study_create(sc, &opts, &err);
    if (study == NULL) { /* the surface file, say, is not readable on that rank's node */
        if (rank == 0)
            cli_error("%s", err.message);
        else
            cli_error("run: rank %d: %s", rank, err.message);
    }
    if (!all_ok(study != NULL)) goto done;
    if (rank == 0 && mft_study_open(study, out_dir, &err) != MFT_OK) {
        cli_error("%s", err.message);
        ok = 0;
    }
    MPI_CHECK(MPI_Bcast(&ok, 1, MPI_INT, 0, MPI_COMM_WORLD));
    if (!ok) goto done;
    if (args->split || mft_study_asperities(study) >= SPLIT_ASPERITIES)
        rc = run_split(study, sc, rank, ranks,
                       args->block_asperities ? args->block_asperities
                                              : MFT_CONTACT_BLOCK_ASPERITIES,
                       out_dir, args->quiet);
    else if (rank == 0)
        rc = run_root(study, sc, ranks, out_dir, args->quiet);
    else
        run_worker(study, sc);
    /* every rank exits with rank 0's verdict (it may still be assembling: wait politely) */
    MPI_Request req;
    MPI_CHECK(MPI_Ibcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD, &req));
    wait_politely(&req);

done:
    mft_study_free(study);
    free(sc);
    MPI_Finalize();
    return rc;
}
