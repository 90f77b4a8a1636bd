/* mft/run.h: a scenario's whole study — every combination of its list keys and every
 * realization — and its results on disk (the contract of docs/cli.md).
 *
 * For each realization k (seed + k) the surface is built, then for each max_load the lens is
 * loaded once, probed when probe_load is set, and unloaded in every requested mode: elastic
 * once, viscoelastic once per velocity (or per beta when beta is given). Files written into the
 * output folder, as a whole (see mft_run_scenario):
 *   summary.json             inputs in SI, reference values, one object per run, statistics
 *   curves/<run>.csv         phase,delta_m,force_N,area_m2,contact_line_m,contacts
 *
 * The study is made of independent units of work (mft_study below): unit u = (realization k,
 * max_load index i), u = k × max_load_count + i, with all its unloadings. A unit's results are
 * a self-contained byte blob; each finished unit is kept in a work folder beside the output
 * folder (out_dir.resume/), so an interrupted study can be resumed, and the output folder is
 * assembled from the blobs in unit order. Whoever computes the units (this process in order,
 * threads, MPI ranks in any order), the folder is the same, byte for byte.
 * Thread safety: independent calls on different folders may run concurrently; see each
 * mft_study function for one study. */
#ifndef MFT_RUN_H
#define MFT_RUN_H

#include <stddef.h>

#include "mft/contact.h"
#include "mft/scenario.h"
#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Called with the number of cycles done and the total; a non-zero return asks the run to stop
 * (it then fails with MFT_ERR_INTERRUPTED and writes no summary). mft_run_scenario calls it
 * once before the first cycle (done = the cycles a resumed run found finished) and after each
 * cycle. */
typedef int (*mft_progress_fn)(size_t done, size_t total, void *user);

/* Options of a run; zero-initialise and set what you need. */
typedef struct {
    double muller_tolerance;   /* 0: MFT_MULLER_DEFAULT_TOLERANCE */
    int force;                 /* replace an output folder that already holds results, and
                                * discard a work folder left by an interrupted run */
    mft_progress_fn progress;  /* may be NULL */
    void *progress_user;
    int resume;                /* keep the finished units of out_dir.resume, compute the rest */
    mft_progress_fn path_progress; /* may be NULL: called during each viscoelastic unloading
                                * with the Muller path integrations done and their number
                                * (mft_contact_set_progress); non-zero stops the run as
                                * progress does. Not used for the parts of a split cycle; with
                                * mft_study_compute_unit on several threads it is called from
                                * each of them */
    void *path_progress_user;
    size_t path_memory_bytes;  /* with path_memory_given: the Muller paths' budget of a cycle
                                * (mft_contact_set_path_budget; 0: always streamed); else
                                * MFT_CONTACT_PATH_BUDGET. The results do not depend on it */
    int path_memory_given;
    mft_paths_mode paths;      /* how the Muller paths are obtained (mft_contact_set_paths; 0:
                                * MFT_PATHS_AUTO). Results differ by about the tolerance */
    size_t block_asperities;   /* asperities per summation block of a cycle (mft/contact.h);
                                * 0: MFT_CONTACT_BLOCK_ASPERITIES. Results depend on it in the
                                * last bits only; a cycle split over parts equals the unsplit
                                * one with the same value */
} mft_run_options;

/* Number of cycles the scenario asks for: realizations × max_loads × unloadings. */
size_t mft_run_cycle_count(const mft_scenario *scenario);

/* Runs the study and writes its results into out_dir: mft_study_create, mft_study_open, every
 * unit not yet done computed in order and stored, mft_study_assemble.
 * out_dir must be absent, empty, or hold the results of an earlier run (summary.json) — those
 * are replaced only with options->force. Everything is written into a staging folder beside
 * out_dir (out_dir.partial-XXXXXX) and moved into place at the end, so a failure, a full disk
 * or an interruption (the progress callback returning non-zero) leaves out_dir exactly as it
 * was; err then says so. The finished units stay in out_dir.resume/ (see mft_study_open);
 * a successful run removes it. */
mft_status mft_run_scenario(const mft_scenario *scenario, const char *out_dir,
                            const mft_run_options *options, mft_error *err);

/* ---- the study as units of work ------------------------------------------------------------
 * A driver (mft_run_scenario, the mft command's MPI driver) does:
 *   study = mft_study_create(sc, opts)        every process that computes
 *   mft_study_open(study, out_dir)            the one process that writes
 *   for each unit not mft_study_unit_done:  mft_study_compute_unit (anywhere, any order)
 *                                           then mft_study_store_unit (the writing process)
 *   mft_study_assemble(study)                 the writing process
 *   mft_study_free(study)
 * The unit blob format is private to the library and checked when stored (a version, the
 * study's fingerprint, a checksum); it is only meant for the same mft build on the same kind
 * of machine (native byte order, refused otherwise). */
typedef struct mft_study mft_study;

/* Plans the study of scenario (copied) with options (copied; progress is not used): checks
 * everything that can be checked before a file is written (at least one cycle, valid rates,
 * the probe load against every max_load, the lens, the surface of realization 0) and computes
 * the study's fingerprint: the scenario in SI (its source path aside), the mft version, the
 * Muller tolerance and, for a [surface] file, a hash of the file's bytes. Reads the surface
 * file, writes nothing. NULL with err on failure. */
mft_study *mft_study_create(const mft_scenario *scenario, const mft_run_options *options,
                            mft_error *err);

/* Frees a study; accepts NULL. Its work folder stays with its finished units (for a later
 * resume), unless it holds none: then it is removed. */
void mft_study_free(mft_study *study);

/* Number of units (realizations × max_loads) and of cycles in each (the unloadings). */
size_t mft_study_unit_count(const mft_study *study);
size_t mft_study_unit_cycles(const mft_study *study);

/* Computes unit `unit` (< mft_study_unit_count) into *blob (malloc'ed, *size bytes; free it
 * with free()). cycle_done (may be NULL) is called after each of its cycles with (cycles done
 * in this unit, cycles in the unit, user); a non-zero return stops the unit: MFT_ERR_INTERRUPTED,
 * no blob. Needs only mft_study_create: safe to call concurrently on one study from several
 * threads (each call builds its own surface and contact). On failure *blob is NULL and err
 * says why, naming the unit's realization and load. */
mft_status mft_study_compute_unit(const mft_study *study, size_t unit,
                                  mft_progress_fn cycle_done, void *user, void **blob,
                                  size_t *size, mft_error *err);

/* The same unit computed jointly by the parts of a split (mft/contact.h: e.g. every MPI rank,
 * in lockstep, each with its share of the asperity blocks). split->block_asperities is
 * ignored: the study's options.block_asperities is used. Every part must make the same call;
 * every part gets the same blob, byte for byte, which equals mft_study_compute_unit's, and
 * cycle_done is called on every part at the same points (a driver may agree there on
 * stopping). */
mft_status mft_study_compute_unit_split(const mft_study *study, size_t unit,
                                        const mft_contact_split *split,
                                        mft_progress_fn cycle_done, void *user, void **blob,
                                        size_t *size, mft_error *err);

/* Asperities of realization 0's surface (to decide whether its cycles are worth splitting). */
size_t mft_study_asperities(const mft_study *study);

/* Prepares writing into out_dir: checks it as mft_run_scenario says (nothing is created when
 * refused), then the work folder out_dir.resume/ (name: out_dir without trailing slashes, plus
 * ".resume"):
 *  - absent: created, with fingerprint.json (the study's fingerprint) — atomically;
 *  - present, options.resume: its fingerprint.json must equal the study's (else MFT_ERR_INVALID
 *    naming the first differing key); its valid unit files count as done; stale temporary
 *    files are removed;
 *  - present, not resume: refused (MFT_ERR_IO: add resume, or force to discard it), or with
 *    options.force removed and created anew;
 *  - not an mft work folder (no fingerprint.json): refused, even with force.
 * The work folder is locked (fcntl) while the study is open: a second study on it is refused.
 * Not thread-safe with the study's other calls except mft_study_compute_unit. */
mft_status mft_study_open(mft_study *study, const char *out_dir, mft_error *err);

/* After mft_study_open: whether unit is done (kept in the work folder), the cycles done, and
 * the work folder's path. */
int mft_study_unit_done(const mft_study *study, size_t unit);
size_t mft_study_cycles_done(const mft_study *study);
const char *mft_study_work_dir(const mft_study *study);

/* Checks a blob made by mft_study_compute_unit (of a study with the same fingerprint: another
 * process's is fine) and writes it atomically into the work folder as r<k>_F<i>.unit;
 * *unit (may be NULL) gets its unit index. A blob of another study, of another format or
 * damaged is refused (MFT_ERR_INVALID) and nothing is written. Not thread-safe with the
 * study's other calls, except mft_study_compute_unit (which may run meanwhile). */
mft_status mft_study_store_unit(mft_study *study, const void *blob, size_t size, size_t *unit,
                                mft_error *err);

/* When every unit is done: reads them in unit order and writes out_dir as a whole (staging
 * folder, moved into place; options.force as in mft_run_scenario), then removes the work
 * folder. A unit file found damaged (checksum) is removed and the call fails saying so: a
 * resumed run computes it again. On failure out_dir is as it was and the work folder kept. */
mft_status mft_study_assemble(mft_study *study, mft_error *err);

/* Appends to err's message what a failure after mft_study_open left: "nothing was written to
 * out_dir (its previous content is intact)" and, when units are done, where they are kept and
 * that resume computes only the rest. Does nothing before mft_study_open, for NULL arguments,
 * or for MFT_ERR_NOMEM. */
void mft_study_explain_failure(const mft_study *study, mft_error *err);

#ifdef __cplusplus
}
#endif

#endif
