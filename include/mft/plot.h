/* mft/plot.h: figures of run folders, as gnuplot scripts over the run's own data files.
 *
 * The library writes the scripts (and the small tables they need); running gnuplot on them is
 * the application's business, so the data stay usable without it. Every script renders the
 * same figure twice, FOLDER/NAME.png and FOLDER/NAME.pdf, sized for a journal column, with
 * quantities in the units people use (mN, mm², µm, µm/s). */
#ifndef MFT_PLOT_H
#define MFT_PLOT_H

#include <stddef.h>

#include "mft/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MFT_PLOT_MAX_SCRIPTS 32
#define MFT_PLOT_PATH_MAX 4096

/* Scripts written, for the caller to render. */
typedef struct {
    size_t count;
    char path[MFT_PLOT_MAX_SCRIPTS][MFT_PLOT_PATH_MAX];
} mft_plot_scripts;

/* Writes FOLDER/NAME.gp: terminal and output lines for the PNG and the PDF around body (the
 * gnuplot commands that draw the figure, with paths relative to FOLDER), and appends it to
 * out. The script changes into FOLDER itself, so it can be run from anywhere. */
mft_status mft_plot_script(const char *folder, const char *name, const char *body,
                           mft_plot_scripts *out, mft_error *err);

/* The figures of one run folder (DIR/summary.json and its curves), into DIR/figures:
 *   af_loops     real contact area A (mm²) against force F (mN): loading dashed, unloading
 *                solid, one colour per rate or load, elastic unloading dotted;
 *   f_delta      force F (mN) against the approach Δ (µm), same styles;
 *   pull_off_vs_<velocity|max_load>, hysteresis_vs_<...>   when a rate or a load varies:
 *                F_po/F_po,JKR and H/EAH against it, ±1 std over realizations (stats_*.dat).
 * Mean curves are drawn when the run has several realizations, realization 0 otherwise. */
mft_status mft_plot_run_folder(const char *dir, mft_plot_scripts *out, mft_error *err);

#ifdef __cplusplus
}
#endif

#endif
