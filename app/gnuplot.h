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

/* gnuplot processes (one per core) that draw figures while the rest is computed: each reads
 * `load` lines from a pipe and starts once, which costs more (cairo, fontconfig: ~40 ms) than
 * drawing a simple figure. Writes to a gnuplot that died fail without killing mft (SIGPIPE is
 * ignored while the pool is open). */
typedef struct cli_gnuplot_pool cli_gnuplot_pool;

/* Starts `jobs` gnuplots: 0, -1 when gnuplot is missing (why says how to install it), 1 when
 * one could not be started (why says why). */
int cli_gnuplot_pool_open(cli_gnuplot_pool **pool, size_t jobs, char *why, size_t why_size);

/* Hands a written script to the next gnuplot, in turn; 1 with why when its path cannot be
 * resolved or sent. The figure is drawn some time before the pool closes. */
int cli_gnuplot_pool_add(cli_gnuplot_pool *pool, const char *script, char *why,
                         size_t why_size);

/* Waits for every figure and frees the pool: 0 when every gnuplot succeeded, else 1 with
 * "SCRIPT: gnuplot's message" in why (the failed gnuplot's scripts are run again one at a
 * time to find the first that fails). When interrupted (may be NULL) answers non-zero, before
 * or while it waits, the gnuplots are stopped (SIGTERM), nothing is drawn again, and it
 * returns 1 with "interrupted". */
int cli_gnuplot_pool_close(cli_gnuplot_pool *pool, int (*interrupted)(void), char *why,
                           size_t why_size);

#endif
