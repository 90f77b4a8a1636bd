/* mft/run.h: a scenario's whole study — every combination of its list keys and every
 * realization — and its results on disk (the contract of docs/cli.md).
 *
 * For each realization k (seed + k) the surface is built, then for each max_load the lens is
 * loaded once, probed when probe_load is set, and unloaded in every requested mode: elastic
 * once, viscoelastic once per velocity (or per beta when beta is given). Files written into the
 * output folder, each to a temporary name first and renamed into place (summary.json last):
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
    mft_progress_fn progress;  /* may be NULL */
    void *progress_user;
} mft_run_options;

/* Number of cycles the scenario asks for: realizations × max_loads × unloadings. */
size_t mft_run_cycle_count(const mft_scenario *scenario);

/* Runs the study and writes its results into out_dir (created if missing). On failure err
 * says what and where; files already renamed into place stay (each is complete), the summary
 * is not written. */
mft_status mft_run_scenario(const mft_scenario *scenario, const char *out_dir,
                            const mft_run_options *options, mft_error *err);

#ifdef __cplusplus
}
#endif

#endif
