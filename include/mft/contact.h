/* mft/contact.h: one loading–unloading cycle of the lens on a surface of asperities.
 *
 * MODEL.md sections 5–7. The lens axis passes through the pattern centre; the gap of asperity i
 * at Δ = 0 is g_i = (h_max − h_i) + r_i²/(2R_L), shifted so that min g_i = 0 (Δ = 0 at first
 * touch), and its local approach is δ_i = Δ − g_i. Each asperity is an independent JKR contact
 * of radius R_i (no elastic interaction).
 *  - Loading (equilibrium): asperity i is in contact iff δ_i >= 0, on the stable JKR branch
 *    (jump-in at δ_i = 0). Δ_max is the first approach where the total load reaches F_max.
 *  - Unloading from Δ_max, each contact starting at its JKR equilibrium:
 *    elastic: the JKR branch down to δ̄_c, then release (fixed grip);
 *    viscoelastic: Muller's path (mft/muller.h) down to ā = 0, with K_i = [Δγ0/(R_i E*)]^(1/3)/β.
 * Curves are sums of the per-asperity contributions at every sample; on a stretch of samples
 * where a contribution is smooth it enters through its Chebyshev interpolant (within ~1e-12 of
 * it on the JKR branches, ~10 tol on a Muller path), and a block of contacts dense on the scale
 * of the samples enters through clusters of them, interpolated in their events (or gaps) and
 * radii (within ~1e-12 of the sum on the JKR branches, checked to ~10 tol on tabulated Muller
 * paths: docs/model.md, "Totals"). The pull-off is
 * located by minimising the exact total load between samples, not read off the grid (viscoelastic:
 * over a grid resolving every release near the lowest sample, then Brent's method). The hysteresis
 * is the loop area from the per-contact works (closed form on the JKR branch, the Muller path's
 * integrated work), so it does not depend on the sampling.
 *
 * A contact object holds the surface's asperities sorted by gap (structure of arrays), the
 * loading state and the last unloading, plus their curves. Not thread-safe per object.
 *
 * Every total over asperities is summed in fixed blocks of MFT_CONTACT_BLOCK_ASPERITIES
 * consecutive asperities (in gap order): each block's partial sum runs in index order, then the
 * blocks are added in block order. The result therefore does not depend on the number of
 * threads, and a cycle can be split into parts (e.g. MPI ranks) that each own a range of whole
 * blocks (mft_contact_create_split): the parts run the same calls in lockstep, each computes
 * only its blocks (its Muller paths among them), and a caller-supplied block sum combines them
 * in block order, so every part gets the serial result to the last bit. */
#ifndef MFT_CONTACT_H
#define MFT_CONTACT_H

#include <stddef.h>

#include "mft/material.h"
#include "mft/status.h"
#include "mft/surface.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Unloading modes (also used as bit flags in a scenario's list of modes). */
#define MFT_UNLOADING_ELASTIC 1u
#define MFT_UNLOADING_VISCOELASTIC 2u

typedef struct mft_contact mft_contact;

/* Asperities per summation block (see above). A surface of up to this many asperities is one
 * block: its totals are plain sums in index order. 4096 gives 245 blocks to share out for 10⁶
 * asperities, and keeps the per-block vectors (4 doubles per curve sample) small. */
#define MFT_CONTACT_BLOCK_ASPERITIES 4096

/* How a cycle is split into parts. Part `part` of `parts` owns the blocks
 * [part·B/parts, (part+1)·B/parts) of the B = ⌈N / block_asperities⌉ blocks of an N-asperity
 * surface (a part may own none). sum_blocks is called by every part at the same
 * points of the computation with `count` vectors of `width` doubles, one per block it owns (in
 * block order, contiguous); it must write into out[width], on every part, the sum of the vectors
 * of all blocks of all parts, added in increasing block order starting from 0.0 (that is what
 * makes the result equal to the unsplit one). It must not fail (an MPI implementation aborts). */
typedef struct {
    size_t part, parts;
    size_t block_asperities; /* 0: MFT_CONTACT_BLOCK_ASPERITIES; the same on every part (the
                                unsplit result it equals is the one with this block size) */
    void (*sum_blocks)(const double *vectors, size_t count, size_t width, double *out,
                       void *user);
    void *user;
} mft_contact_split;

/* A sampled curve, ordered along the phase (Δ increasing on loading, decreasing on unloading).
 * At a release on elastic unloading two rows share the same Δ: before and after it. */
typedef struct {
    size_t count;
    const double *delta_m, *force_N, *area_m2, *contact_line_m;
    const size_t *contacts;
} mft_curve;

typedef struct {
    double max_load_N;
    double delta_max_m;    /* first Δ with F(Δ) = F_max */
    double load_at_max_N;  /* F(Δ_max): F_max to ~1e-12 relative */
    size_t contacts_at_max;
    double area_at_max_m2;        /* Σ π a_i² */
    double contact_line_at_max_m; /* Σ 2π a_i */
    double work_J;                /* ∫ F dΔ over the loading branch */
} mft_loading_result;

typedef struct {
    unsigned mode;      /* MFT_UNLOADING_ELASTIC or MFT_UNLOADING_VISCOELASTIC */
    double beta;        /* Muller's β (NaN for elastic) */
    double pull_off_N;  /* magnitude of the most tensile total load (> 0) */
    double delta_at_pull_off_m;
    double delta_at_release_m; /* Δ where the last contact releases */
    double work_J;             /* ∫ F dΔ over the unloading branch (same orientation as loading) */
    double hysteresis_J;       /* loading work − unloading work: the loop area */
    size_t integration_steps;  /* accepted ODE steps over all contacts' paths (0 for elastic
                                * and for tabulated paths) */
    int paths_tabulated;       /* the contacts' Muller paths came from a table (below) */
    size_t reference_paths;    /* paths integrated to build and check that table (0: none) */
} mft_unloading_result;

typedef struct {
    double load_N;           /* the requested load on the loading branch */
    double delta_m;          /* first Δ where it is reached */
    double area_m2, contact_line_m;
    size_t contacts;
    double smooth_area_m2, smooth_contact_line_m; /* smooth JKR contact of the lens, same load */
} mft_probe_result;

/* Prepares the cycle of a lens of radius lens_radius_m [m] on surface (copied; the surface may
 * be freed afterwards) with curve_points >= 10 samples per branch. NULL with err on failure. */
mft_contact *mft_contact_create(const mft_surface *surface, const mft_material *material,
                                double lens_radius_m, size_t curve_points, mft_error *err);
/* The same for one part of a split cycle (split->parts >= 1, split->part < split->parts,
 * sum_blocks non-NULL when parts > 1; one part without it sums its blocks itself, which is the
 * unsplit cycle with blocks of split->block_asperities). Every part passes the same surface and arguments and makes the same
 * sequence of calls; results, curves and errors are the same on every part (a failing Muller
 * path is reported in full by the part that owns it, by position on the others). */
mft_contact *mft_contact_create_split(const mft_surface *surface, const mft_material *material,
                                      double lens_radius_m, size_t curve_points,
                                      const mft_contact_split *split, mft_error *err);
/* Frees a contact; accepts NULL. */
void mft_contact_free(mft_contact *contact);

/* Loads at equilibrium to max_load_N > 0 and samples the loading curve on [0, Δ_max]. Resets any
 * previous unloading. */
mft_status mft_contact_load(mft_contact *contact, double max_load_N, mft_loading_result *out,
                            mft_error *err);

/* State of the loading branch at load_N (after mft_contact_load; load_N <= max load). */
mft_status mft_contact_probe(mft_contact *contact, double load_N, mft_probe_result *out,
                             mft_error *err);

/* Unloads from the loaded state (mft_contact_load first). beta is used for the viscoelastic
 * mode only (> 0); tol is the Muller integration tolerance (0: MFT_MULLER_DEFAULT_TOLERANCE). */
mft_status mft_contact_unload(mft_contact *contact, unsigned mode, double beta, double tol,
                              mft_unloading_result *out, mft_error *err);

/* Curves of the last load and unload; valid until the next call on the contact or its free. */
mft_curve mft_contact_loading_curve(const mft_contact *contact);
mft_curve mft_contact_unloading_curve(const mft_contact *contact);

/* Progress of a viscoelastic unloading, the long part of a large cycle: called with the Muller
 * paths done (integrated or interpolated) and their number (this part's contacts, on a split cycle; twice them
 * when the paths are streamed, see mft_contact_set_path_budget), from
 * one thread at a time (any of the cycle's threads), about every 1 % and at the end; a non-zero return stops the unloading, which then
 * fails with MFT_ERR_INTERRUPTED (the loaded state stays: unload again or load anew). fn NULL:
 * none. On a split cycle every part would have to stop together: give it no progress. */
typedef int (*mft_contact_progress_fn)(size_t done, size_t total, void *user);
void mft_contact_set_progress(mft_contact *contact, mft_contact_progress_fn fn, void *user);

/* Total load [N] on the last unloading branch at approach delta_m (0 when no contact is left).
 * Lets a caller check the curve or the pull-off at points of its choice. With streamed paths
 * (below) an approach outside the pull-off's neighbourhood integrates every path again. */
double mft_contact_unloading_load_N(const mft_contact *contact, double delta_m);

/* Memory for the Muller paths of a viscoelastic unloading. While the contacts at Δ_max times a
 * nominal 256 nodes of 16 bytes fit in this many bytes, every path is kept whole; beyond, they
 * are streamed: the last release is found first from a bound (only the few contacts that can
 * release last are integrated), then each block of asperities has its paths integrated, its
 * samples summed and its paths dropped, and at the end each path is integrated again only down
 * to the pull-off's neighbourhood, whose nodes are kept for locating it. That costs a second,
 * partial integration and leaves about 200 bytes per contact. Both ways give the same bits.
 * Tabulated paths (mft_contact_set_paths) are always streamed: interpolating one again costs
 * less than keeping it. Every part of a split cycle must be given the same budget. */
#define MFT_CONTACT_PATH_BUDGET ((size_t)512 << 20)
void mft_contact_set_path_budget(mft_contact *contact, size_t bytes);

/* How a viscoelastic unloading obtains its contacts' Muller paths.
 * - DIRECT: each path is integrated (the reference).
 * - TABULATED: the paths are interpolated from a table of reference paths on Chebyshev grids of
 *   the start ā_s^(1/2) and of ln K, built for the unloading's ranges and checked against direct
 *   integrations between its points (src/path_table.c, docs/model.md); a contact's path then
 *   costs a few microseconds instead of an integration. Where no table can be built (a stiff
 *   law, a tolerance below MFT_CONTACT_TABLE_MIN_TOLERANCE, checks that miss) the unloading
 *   fails with MFT_ERR_RANGE.
 * - AUTO (the default): TABULATED from MFT_CONTACT_TABLE_CONTACTS contacts at Δ_max on, when
 *   the table's own integrations (estimated from the ranges of radii and starts) are at most an
 *   eighth of the contacts and one can be built; DIRECT otherwise.
 * Every part of a split cycle must be given the same mode. */
typedef enum { MFT_PATHS_AUTO = 0, MFT_PATHS_DIRECT = 1, MFT_PATHS_TABULATED = 2 } mft_paths_mode;
#define MFT_CONTACT_TABLE_CONTACTS 4096
/* The tightest Muller tolerance a table is built for (its reference paths are integrated 100
 * times more tightly): below it, AUTO integrates every path and TABULATED fails. */
#define MFT_CONTACT_TABLE_MIN_TOLERANCE 1e-12
void mft_contact_set_paths(mft_contact *contact, mft_paths_mode mode);

#ifdef __cplusplus
}
#endif

#endif
