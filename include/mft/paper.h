/* mft/paper.h: the source paper's numerical figures as a set of runs, figures and a report.
 *
 * Violano, Chateauminois & Afferrante (2020), Part II (MODEL.md section 8). Each run is one
 * scenario of examples/paper/; the figures that compare runs (σ = 0, 5, 10 µm; rough against
 * smooth; the smooth JKR and Muller loops with their areas) and report.md are written from the
 * runs' summary.json files, so they can be redrawn without running anything again. */
#ifndef MFT_PAPER_H
#define MFT_PAPER_H

#include <stddef.h>

#include "mft/plot.h"
#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const char *name;     /* subfolder of the output folder, and scenario file name + ".ini" */
    const char *figures;  /* the paper's figures it feeds */
    const char *what;     /* one line for the report */
    int compared;         /* 1 when the figures that compare runs (mft_paper_figures) read it */
} mft_paper_run;

/* The runs, in the order of the report; *count receives their number. */
const mft_paper_run *mft_paper_runs(size_t *count);

/* The cross-run figures into OUT/figures (appended to scripts):
 *   fig4_f_delta_sigma, fig4_af_sigma, fig4_pull_off_vs_sigma   σ = 0, 5, 10 µm at 0.2 µm/s
 *   fig5a_smooth_loops   the smooth lens, JKR against Muller at 2 µm/s, with the elastic (EAH)
 *                        and viscous (VAH) areas filled
 *   fig6_pull_off_vs_velocity, fig6_hysteresis_vs_velocity   rough (σ = 5 µm) and smooth.
 * They read the runs marked `compared` only. */
mft_status mft_paper_figures(const char *out_dir, mft_plot_scripts *scripts, mft_error *err);

/* OUT/report.md: the scalar results (mean ± std over realizations) of every run, per figure,
 * with the figures' files. */
mft_status mft_paper_report(const char *out_dir, mft_error *err);

#ifdef __cplusplus
}
#endif

#endif
