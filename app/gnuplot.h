/* app/gnuplot.h: running gnuplot for figures (the application is the only code that starts
 * other programs). */
#ifndef MFT_APP_GNUPLOT_H
#define MFT_APP_GNUPLOT_H

#include <stddef.h>

/* Whether a gnuplot executable is on PATH. */
int cli_gnuplot_available(void);

/* Runs `gnuplot SCRIPT` (no shell, standard input from /dev/null); its standard error is
 * captured into why (NUL-terminated, truncated to why_size) on failure. Returns 0 on success,
 * -1 when gnuplot is missing (why says so and how to install it), 1 when it failed. */
int cli_gnuplot_run(const char *script_path, char *why, size_t why_size);

/* Runs gnuplot on count scripts: one gnuplot process per job (up to `jobs`, the machine's
 * cores), each running a contiguous share of the scripts one after the other. The same returns
 * as cli_gnuplot_run; on failure *failed is the index of the first script that fails (a failed
 * process's scripts are run again one at a time to find it) and why holds its output. */
int cli_gnuplot_run_all(const char *const *scripts, size_t count, size_t jobs, size_t *failed,
                        char *why, size_t why_size);

#endif
