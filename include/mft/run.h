/* mft/run.h: a scenario's whole study — every combination of its list keys and every
 * realization — and its results on disk (the contract of docs/cli.md).
 *
 * For each realization k (seed + k) the surface is built, then for each max_load the lens is
 * loaded once, probed when probe_load is set, and unloaded in every requested mode: elastic
 * once, viscoelastic once per velocity (or per beta when beta is given). Files written into the
 * output folder, as a whole (see mft_run_scenario):
 *   summary.json             inputs in SI, reference values, one object per run, statistics
 *   curves/<run>.csv         phase,delta_m,force_N,area_m2,contact_line_m,contacts
 * Thread safety: independent calls on different folders may run concurrently. */
#ifndef MFT_RUN_H
#define MFT_RUN_H

#include <stddef.h>

#include "mft/scenario.h"
#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Called after each finished cycle with the number done and the total; a non-zero return
 * asks the run to stop (it then fails with MFT_ERR_INTERRUPTED and writes no summary). */
typedef int (*mft_progress_fn)(size_t done, size_t total, void *user);

/* Options of a run; zero-initialise and set what you need. */
typedef struct {
    double muller_tolerance;   /* 0: MFT_MULLER_DEFAULT_TOLERANCE */
    int force;                 /* replace an output folder that already holds results */
    mft_progress_fn progress;  /* may be NULL */
    void *progress_user;
} mft_run_options;

/* Number of cycles the scenario asks for: realizations × max_loads × unloadings. */
size_t mft_run_cycle_count(const mft_scenario *scenario);

/* Runs the study and writes its results into out_dir. out_dir must be absent, empty, or hold
 * the results of an earlier run (summary.json) — those are replaced only with options->force.
 * Everything is written into a staging folder beside out_dir (out_dir.partial-XXXXXX) and moved
 * into place at the end, so a failure, a full disk or an interruption (the progress callback
 * returning non-zero) leaves out_dir exactly as it was; err then says so. */
mft_status mft_run_scenario(const mft_scenario *scenario, const char *out_dir,
                            const mft_run_options *options, mft_error *err);

#ifdef __cplusplus
}
#endif

#endif
