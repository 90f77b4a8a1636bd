/* src/internal.h: helpers shared by the library's modules, not part of the public API. */
#ifndef MFT_INTERNAL_H
#define MFT_INTERNAL_H

#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h> /* __GLIBC__, for MFT__AVX2_CLONES */

#include "mft/muller.h"
#include "mft/status.h"
#include "mft/surface.h"

#if defined(__GNUC__)
#define MFT__PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define MFT__PRINTF(f, a)
#endif

/* Fills err (when not NULL) with status and a formatted message; returns status. */
mft_status mft__error_set(mft_error *err, mft_status status, const char *fmt, ...)
    MFT__PRINTF(3, 4);
mft_status mft__error_setv(mft_error *err, mft_status status, const char *fmt, va_list ap)
    MFT__PRINTF(3, 0);
/* Clears err (when not NULL). */
void mft__error_clear(mft_error *err);

/* Early return on failure with a message: RETURN_IF(cond, err, code, "fmt", ...). */
#define MFT__RETURN_IF(cond, err, code, ...)                  \
    do {                                                      \
        if (cond) return mft__error_set((err), (code), __VA_ARGS__); \
    } while (0)

/* Propagates a failed status. */
#define MFT__TRY(expr)                       \
    do {                                     \
        mft_status mft__s = (expr);          \
        if (mft__s != MFT_OK) return mft__s; \
    } while (0)

/* A function compiled twice, for AVX2 and for the base instruction set, the one the processor
 * has chosen when the program loads (GCC's target_clones, on x86-64 with glibc: it needs
 * ifunc, which musl lacks). AVX2 without FMA: the same operations in the same order, so the
 * same bits either way. */
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 6 && defined(__x86_64__) && \
    defined(__GLIBC__)
#define MFT__AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MFT__AVX2_CLONES
#endif

/* π (M_PI is not in strict C11). */
#define MFT__PI 3.14159265358979323846

/* The calling thread's number in its OpenMP team (0 without OpenMP): the index of its work
 * objects (one Muller solver per thread). In src/contact.c, the module that runs the teams. */
int mft__thread_index(void);

/* Large arrays (src/memory.c): huge pages where the system has them, released with free.
 * mft__alloc_large: like malloc, on a 64-byte boundary. mft__alloc_arrays:
 * one allocation (returned, for free; NULL when out of memory) for `count` arrays of n
 * elements, those of array k size[k] bytes; array k starts offset[k] bytes into it, on a
 * 64-byte boundary. */
void *mft__alloc_large(size_t bytes);
void *mft__alloc_arrays(size_t n, size_t count, const size_t size[], size_t offset[]);

/* True for a finite, strictly positive double. */
int mft__is_positive(double x);

/* The rate law of one Muller path (src/muller.c): what its nodes' derivatives follow from. */
typedef struct {
    double n, inv_n, K;
    int int_exponent; /* 1/n when it is a small integer (n = 1, 1/2, 1/4, ...), else 0 */
    double tol;       /* the path's tolerance: it chooses between two derivative formulas */
} mft__muller_law;
mft__muller_law mft__muller_law_make(double n, double K, double tol); /* tol 0: the default */

/* Read-only view of a Muller path's nodes (ā, δ̄) and its law: the dense output is a septic
 * Hermite interpolant (quintic where a node has no third derivative) of ā(δ̄) before
 * switch_index and of δ̄(ā) from it on, with the nodes' first to third derivatives recomputed
 * from the law, bit for bit those of the solve. Lets a
 * caller keep many paths in a compact store (two doubles a node). */
typedef struct mft_muller_path mft_muller_path;
typedef struct {
    size_t count, switch_index;
    const double *a, *d;
    mft__muller_law law;
    size_t base; /* a[0] is the path's node `base`: a view of a stretch of the nodes answers
                  * only within them; switch_index counts from the path's first node */
} mft__path_view;
void mft__muller_path_view(const mft_muller_path *path, mft__path_view *view);
/* mft_muller_path_solve stopped at the first node with δ̄ < delta_bar_stop (or at detachment,
 * if that comes first): the same nodes as the full solve up to there, no summary beyond the
 * start (NaN) unless it reached detachment. For evaluating a path near one approach without
 * keeping all of it. The path's own pull-off is not located (NaN in the summary): a contact's
 * is not needed for the pull-off of a sum of contacts, and locating it was a tenth of a rough
 * cycle. With delta_bar_stop = −∞ it is the full solve less the pull-off. */
mft_status mft__muller_path_solve_until(mft_muller_path *path, double n, double K,
                                        double a_bar_start, double delta_bar_start, double tol,
                                        double delta_bar_stop);
/* ā at δ̄ on the path; ā_start above the start, 0 past detachment. */
double mft__path_view_a_bar(const mft__path_view *path, double delta_bar);
/* The same with a cursor (zero-initialised, then kept): for monotone sequences of δ̄ it finds
 * the interval in a step or two and computes each node's derivatives once. A fresh cursor's k
 * (valid 0) is where the search for the first interval starts: a similar path's interval at
 * the same δ̄ spares the bisection's cache misses; any k gives the same value. */
typedef struct {
    size_t k;
    int valid;
    double y1[2], y2[2], y3[2]; /* derivatives at nodes k and k + 1 for interval k's phase */
    int septic;                 /* both have a third derivative: c holds the septic's terms */
    double c[8];
    double inv_h, inv_dy; /* 1/(the interval's width in its variable), 1/(its rise in the other) */
    double guess[4];      /* a septic phase A interval: its inverse's slopes and curvatures at
                           * its ends, for Newton's first guess (src/muller.c, cursor_move) */
    size_t inversions, evaluations; /* phase A samples on septic intervals, and the septic
                                     * evaluations their Newton iterations took (tests) */
} mft__path_cursor;
double mft__path_view_a_bar_at(const mft__path_view *path, double delta_bar,
                               mft__path_cursor *cursor);

/* True where paths are integrated by the implicit stepper (the quasi-elastic limit of large K). */
int mft__muller_is_stiff(double n, double K);
/* δ̄ where the path's ā equals a_bar in [0, ā_start] (NaN outside): the dense output δ̄(ā) on
 * phase A intervals, a bisection of ā(δ̄) on phase D ones. */
double mft__path_view_delta_bar_at_a(const mft__path_view *path, double a_bar,
                                     mft__path_cursor *cursor);
/* Where a complete path's rate q crosses 1 (the switch of variables, located on the dense
 * output inside the interval before the switch node, not at the node): 0 if it cannot. */
int mft__muller_path_exact_switch(const mft_muller_path *path, double *a_bar,
                                  double *delta_bar);
/* A path filled from elsewhere (src/path_table.c): prepare resets it with the law (n, K, tol)
 * and room for count nodes, written through *a_bar and *delta_bar; finish sets how many there
 * are, the first of phase A, whether the path is a stopped stretch, and its summary. */
int mft__muller_path_prepare(mft_muller_path *path, double n, double K, double tol,
                             size_t count, double **a_bar, double **delta_bar);
void mft__muller_path_finish(mft_muller_path *path, size_t count, size_t switch_index,
                             int stopped, const mft_muller_summary *summary);

/* ---- tabulated Muller paths (src/path_table.c) ---- */

/* Muller paths of one law (n, tolerance) for every K in [K_lo, K_hi] and every equilibrium
 * start with ā_s in [a_lo, a_hi], interpolated from reference paths on Chebyshev grids in
 * (ln K, ā_s^(1/2)): a contact's path costs a few thousand multiply-adds instead of an
 * integration. Built and checked against direct integrations by mft__path_table_build. */
typedef struct mft__path_table mft__path_table;
typedef struct {
    size_t reference_paths, checked_paths; /* integrated to build and to check it */
    size_t panels;
    double max_node_error;  /* at the check paths: |ā| or |δ̄| at the grid, the switch, δ̄_d */
    double max_dense_error; /* the dense output between synthesised nodes, against theirs */
    double max_work_error;  /* relative */
} mft__path_table_info;
/* NULL when the law or the ranges are not tabulated (stiff, tolerance below 1e-12), or when the
 * check paths miss by more than the tolerance allows (why in *why, a static string); the
 * solvers (threads of them) do the integrations. */
mft__path_table *mft__path_table_build(double n, double K_lo, double K_hi, double a_lo,
                                       double a_hi, double tol, mft_muller_path **solvers,
                                       int threads, mft__path_table_info *info,
                                       const char **why);
void mft__path_table_free(mft__path_table *table);
/* The paths a table for these ranges integrates when its first checks pass (to weigh it
 * against the integrations it would replace). */
size_t mft__path_table_paths(double K_lo, double K_hi, double a_lo, double a_hi);
/* The Lagrange basis of the count Chebyshev–Lobatto points `points` (either order) at x, into
 * w[0 .. count): the barycentric form, weights (−1)^j halved at the ends (Berrut & Trefethen
 * 2004, eq. 5.4); at one of the points, that point's basis function. Shared by the path table
 * and the clustered sums (src/contact.c). */
void mft__lobatto_basis(const double *points, int count, double x, double *w);
/* Contact path for K and an equilibrium start (ā_s, δ̄_s) into path, as
 * mft__muller_path_solve_until would give it (stopped at the first node below stop_bar):
 * MFT_ERR_RANGE outside the table's ranges or for a start off the equilibrium. steps in the
 * summary is 0. The path then serves its nodes, summary and dense output (mft__path_view); its
 * solver's own arrays (node derivatives, pull-off search) are not filled. */
mft_status mft__path_table_path(const mft__path_table *table, mft_muller_path *path, double K,
                                double a_bar_start, double delta_bar_start, double stop_bar);
/* Where a path lies in the table: its panel and the weights of the panel's reference paths. */
#define MFT__PATH_TABLE_REFS 36
typedef struct {
    const struct mft__path_table_panel *panel;
    double w[MFT__PATH_TABLE_REFS];
} mft__path_spot;
/* The spot of the path for K and an equilibrium start (ā_s, δ̄_s), and how many nodes it has;
 * 0 where mft__path_table_path is MFT_ERR_RANGE. */
size_t mft__path_table_locate(const mft__path_table *table, double K, double a_bar_start,
                              double delta_bar_start, mft__path_spot *spot);
/* Its nodes written into a_bar[] and delta_bar[] (room for as many as mft__path_table_locate
 * said) from the last one at or above keep_bar (*first; the nodes before it are not made:
 * NaN) to the first below stop_bar (*kept: one past it; nothing after it is made nor checked),
 * the first node of phase A and the summary (the detachment and work NaN for a stopped
 * stretch): what a window of the path needs (the pull-off's, src/contact.c) for a few of its
 * ~80 nodes' cost, made where the caller keeps it (a store of paths) instead of copied there.
 * With keep_bar above the start, from the first node (*first = 0), the nodes
 * mft__path_table_path gives, bit for bit; a made node is the same bits in any window.
 * MFT_ERR_NUMERIC when the made nodes are not in a path's order. */
mft_status mft__path_table_fill(const mft__path_table *table, const mft__path_spot *spot,
                                double a_bar_start, double delta_bar_start, double keep_bar,
                                double stop_bar, double *a_bar, double *delta_bar,
                                size_t *first, size_t *kept, size_t *switch_index,
                                mft_muller_summary *summary);

/* Stable-branch s = ā^(1/2) for δ̄ >= δ̄_c (ā = s², as mft_jkr_a_bar_from_delta_bar) without
 * iterating to convergence: a cubic Hermite table of s in t = (δ̄ − δ̄_c)^(1/2), where s is
 * analytic through the fold (s − s_c ∝ t), gives a start within ~6e-12, and one Newton step
 * takes it to rounding. No evaluation depends on the one before, so a run of them pipelines
 * (the curve sums: src/contact.c). Beyond the table (δ̄ > MFT__JKR_TABLE_T_MAX² + δ̄_c), the
 * cold inversion. */
#define MFT__JKR_TABLE_STEPS 1280
#define MFT__JKR_TABLE_T_MAX 10.0
typedef struct {
    double s[MFT__JKR_TABLE_STEPS + 1], ds_dt[MFT__JKR_TABLE_STEPS + 1];
} mft__jkr_table;
void mft__jkr_table_init(mft__jkr_table *table);
double mft__jkr_s_from_table(const mft__jkr_table *table, double delta_bar);

/* ---- surfaces (src/surface.c) ---- */

/* mft_surface_generate with the random placement's tie margin (RSA_CLEARANCE_MARGIN, 1e-9 of
 * the largest base) given: tests widen it so that the exact test of near ties runs often. Any
 * margin gives the same pattern. */
mft_surface *mft__surface_generate_margin(const mft_surface_spec *spec, double lens_radius_m,
                                          unsigned long seed, double tie_margin,
                                          mft_error *err);

/* ---- contacts (src/contact.c) ---- */

/* For tests: moves the last release that streamed paths find first (last_release) by shift_m,
 * as if its bound had missed, so that the unloading must notice and sample its grid again. */
struct mft_contact;
void mft__contact_shift_last_release(struct mft_contact *c, double shift_m);
/* For tests: every curve sample summed contact by contact (direct != 0), without the proxies
 * of the aggregated sums (src/contact.c, sample_partials). */
void mft__contact_sample_directly(struct mft_contact *c, int direct);
/* Values with their indices, given in index order, sorted by value and then index (ties keep
 * their order): by a radix sort when every value is finite and without sign bit (a 10^6-cap
 * pattern's gaps: ~0.4 s with qsort, a few tens of ms so), else by qsort. */
typedef struct {
    double value;
    size_t index;
} mft__sort_key;
void mft__sort_keys(mft__sort_key *keys, size_t n);
/* Tests: how many own blocks the last loading or elastic curve summed by clusters (not its
 * pull-off search's grids; src/contact.c). */
size_t mft__contact_clustered_blocks(const struct mft_contact *c);
/* Tests: how many stretches of samples viscoelastic clusters stood for on the last unloading. */
size_t mft__contact_visco_cluster_proxies(const struct mft_contact *c);
/* ... and the samples release groups stood for directly, and the stretches they stood for by
 * their proxies; the groups' span of u in samples' spacings and their fewest contacts (tests;
 * src/contact.c, visco_groups_make). */
size_t mft__contact_visco_group_samples(const struct mft_contact *c);
size_t mft__contact_visco_group_proxies(const struct mft_contact *c);
void mft__contact_visco_groups(struct mft_contact *c, double span, size_t min);
/* Tests: the paths (or windows) the stores hold after the last viscoelastic unloading, each
 * against the same path made whole again on thread 0's solver (mft__path_table_path, or
 * integrated): how many differ in a node, an interval's phase or the stretch; *windows gets
 * how many are windows (from a node after the first). */
size_t mft__contact_stored_paths_differ(struct mft_contact *c, size_t *windows);
/* Totals the last unloading's pull-off search took with its far contacts interpolated (zoom
 * points and Brent's probes; src/contact.c, near_totals). */
size_t mft__contact_far_evaluations(const struct mft_contact *c);
/* Tests: each such zoom level's totals compared with the exact sums (a pass per point), and the
 * largest deviation, relative, of the load, area or contact line (1 if a count differs). */
void mft__contact_verify_far(struct mft_contact *c, int verify);
/* Tests: the passes over the contacts (load and slope) the last search for a load's approach
 * made: its bracket's and Newton's (src/contact.c, first_approach_at_load). */
size_t mft__contact_search_passes(const struct mft_contact *c);
double mft__contact_far_deviation(const struct mft_contact *c);

/* ---- figures (src/plot.c) ---- */

/* gnuplot's selection of each phase of a curve file (a header line, then the loading rows,
 * then the unloading ones): "every ::1::N" and "every ::N+1" (gnuplot counts the header as
 * point 0), each of at most size bytes. Reading only its rows costs gnuplot much less than a
 * strcol test on every row of the file. An error names the file and line. */
mft_status mft__curve_phase_every(const char *path, char *loading, char *unloading, size_t size,
                                  mft_error *err);

/* ---- output helpers (src/output.c) ---- */

/* A growing text buffer. */
typedef struct {
    char *data;
    size_t length, capacity;
    int failed; /* out of memory at some append: the content is incomplete */
} mft__text;
void mft__text_appendf(mft__text *t, const char *fmt, ...) MFT__PRINTF(2, 3);
/* Makes room for at least `room` more bytes (one allocation for what is known to come). */
void mft__text_reserve(mft__text *t, size_t room);
/* Appends len raw bytes (any of them may be NUL). */
void mft__text_append(mft__text *t, const void *data, size_t len);
void mft__text_free(mft__text *t);
/* x as "%.17g" writes it in the C locale (round trip exact), into buf of MFT__DOUBLE_TEXT
 * bytes, NUL-terminated; returns the length. Exact and several times faster than snprintf. */
#define MFT__DOUBLE_TEXT 32
size_t mft__format_double(double x, char *buf);
/* The decimal text of v into buf (at least 21 bytes), NUL-terminated; returns the length. */
size_t mft__format_size(size_t v, char *buf);
/* Appends a CSV row: head, then the n values (mft__format_double) each after a comma (the
 * first without one when head is empty), then tail, e.g. ",12\n". */
void mft__text_append_row(mft__text *t, const char *head, const double *v, size_t n,
                          const char *tail);

/* Writes len bytes to path atomically: a temporary file in the same folder, flushed and
 * fsync'ed, then renamed over path. On failure nothing is left at path that was not there. */
mft_status mft__write_file_atomic(const char *path, const char *data, size_t len,
                                  mft_error *err);
/* The whole of a file, binary-safe, *size bytes (free it); NULL with err on failure. */
void *mft__read_file(const char *path, size_t *size, mft_error *err);
/* The whole of a text file, NUL-terminated (free it); NULL with err on failure. */
char *mft__read_text_file(const char *path, mft_error *err);
/* An output folder is written as a whole: mft__output_begin checks out_dir (absent, empty, or
 * an mft output folder — then only with force) and creates a staging folder beside it, where
 * every file is written; mft__output_commit moves it into place (the previous results, if any,
 * moved aside first and removed after); on failure the caller removes the staging folder with
 * mft__remove_tree and out_dir is unchanged. */
mft_status mft__output_begin(const char *out_dir, int force, char *staging, size_t size,
                             mft_error *err);
/* The check of mft__output_begin alone (nothing is created): MFT_OK when out_dir may be
 * written as a whole now. */
mft_status mft__output_check(const char *out_dir, int force, mft_error *err);
mft_status mft__output_commit(const char *staging, const char *out_dir, mft_error *err);
void mft__remove_tree(const char *path);

/* The text of an asperity CSV (src/surface.c): header and one row per cap, %.17g in the "C"
 * locale, appended to t; what names the file in messages. */
struct mft_surface;
mft_status mft__surface_csv_text(const struct mft_surface *s, mft__text *t, const char *what,
                                 mft_error *err);

/* Creates a folder (and its parents) if missing. */
mft_status mft__make_dirs(const char *path, mft_error *err);


#endif
