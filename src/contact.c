/* src/contact.c: the loading–unloading cycle over many asperities (MODEL.md sections 5–7).
 *
 * Asperities are kept sorted by gap in structures of arrays with their JKR scales. Every total
 * (load, area, contact line, number of contacts) is a plain sum of per-asperity contributions
 * F0_i F̄(ā_i, δ̄_i), evaluated by one function for the three branches (loading, elastic and
 * viscoelastic unloading); they differ only in how ā_i follows from δ̄_i.
 *
 * Sums run in fixed blocks of MFT_CONTACT_BLOCK_ASPERITIES asperities (mft/contact.h): a partial
 * per block, in index order, then the blocks in block order (sum_blocks). A part of a split
 * cycle computes the partials of its own blocks only; the caller's block sum combines them.
 *
 * Works are exact per contact: along the JKR branch ∫F̄ dδ̄ = P(ā₂) − P(ā₁) (mft/jkr.h), along a
 * Muller path the integrated work W_i. So the loop area H = Σ F0_i δ0_i [P(ā_max,i) − P(ā_in) −
 * W_i] needs no quadrature of samples; for elastic unloading it reduces to (contacts) × EAH. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_min.h>
#include <gsl/gsl_poly.h>
#include <gsl/gsl_roots.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "internal.h"
#include "mft/contact.h"
#include "mft/jkr.h"
#include "mft/muller.h"

#define ROOT_MAX_ITER 200
/* The pull-off's location is refined to this fraction of its bracket (two sample spacings),
 * or to this fraction of |Δ| (GSL's Brent resolves no less than √ε·|Δ|). */
#define PULL_OFF_X_TOLERANCE 1e-6
#define PULL_OFF_X_RELATIVE 1e-7
/* Elastic pull-off without release samples: points per zoom level, and the most releases a
 * bracket may hold before each of them is evaluated. */
#define PULL_OFF_ZOOM 32
/* Nodes a Muller path is assumed to have when deciding whether the paths fit the budget. */
#define PATH_NODES_NOMINAL 256
/* auto tabulates the paths when the table's paths times this are at most the contacts */
#define TABLE_COST_SHARE 8.0

enum branch { BRANCH_LOADING, BRANCH_ELASTIC, BRANCH_VISCOELASTIC };

/* A curve being filled: capacity fixed at create. */
typedef struct {
    size_t count, capacity;
    double *delta_m, *force_N, *area_m2, *contact_line_m;
    size_t *contacts;
} curve_buffer;

typedef struct {
    double F, A, L;
    size_t N;
} totals;

/* Nodes (ā, δ̄) of many Muller paths; their derivatives are recomputed from each path's law
 * (mft__path_view), so a node costs 16 bytes. */
typedef struct {
    size_t count, capacity;
    double *v[2];
} node_store;

static void node_store_free(node_store *st) {
    for (int k = 0; k < 2; ++k) free(st->v[k]);
}

/* A block's contacts as a tree of clusters, for the clustered sums (sample_partials): one work
 * tree per thread, sized at create for a full block. */
#define CLUSTER_QE 12 /* Chebyshev–Lobatto points in the event coordinate */
#define CLUSTER_QR 9  /* ... in ln R */
#define CLUSTER_V (CLUSTER_QE * CLUSTER_QR)
#define CLUSTER_LEAF 128 /* contacts a leaf holds at most */

typedef struct {
    size_t lo, hi;   /* its contacts: keys[lo .. hi) */
    int left, right; /* its children; −1: a leaf */
    int weights;     /* how many of w are not zero */
    double e_lo, e_hi;
    double e[CLUSTER_QE]; /* the Lobatto points of [e_lo, e_hi] */
    double w[CLUSTER_V];  /* W_jk at [j·CLUSTER_QR + k] */
} cluster_node;

/* Asperities sorted by a value (their gaps at create, their events in a cluster tree). */
typedef mft__sort_key sort_key;

static int compare_key(const void *pa, const void *pb) {
    const sort_key *a = pa, *b = pb;
    if (a->value < b->value) return -1;
    if (a->value > b->value) return 1;
    return (a->index > b->index) - (a->index < b->index); /* stable: same order everywhere */
}

/* A finite value's bit pattern, mapped so that unsigned order is the values' order (negative
 * ones complemented, the others with the sign bit set; −0 taken as +0, as compare_key does). */
static uint64_t key_bits(double value) {
    uint64_t bits;
    if (value == 0.0) value = 0.0;
    memcpy(&bits, &value, sizeof bits);
    return bits >> 63 ? ~bits : bits | ((uint64_t)1 << 63);
}

/* An LSD radix sort of finite values (key_bits), stable, so that equal values keep their input
 * (index) order: compare_key's order. 8-bit digits below 2^16 keys (a cluster tree's block of
 * releases, sorted on every elastic sampling: qsort was a third of its tree's build), else
 * 16-bit ones (the gaps of a whole surface); digits that all keys share move nothing. From
 * RADIX_PARALLEL keys on (outside a parallel region) the keys are cut into a chunk a thread
 * (RADIX_CHUNKS_MAX at most), each counted and moved in parallel, its keys of a digit placed
 * after those of the chunks before: the same stable order. Fewer keys are sorted with no
 * OpenMP construct at all: even a team of one cost ~28 µs a sort (16 regions), a tenth of a
 * 4096-key block's sort inside the blocks' parallel loops. */
#define RADIX_PARALLEL ((size_t)1 << 18)
#define RADIX_CHUNKS_MAX 8 /* each chunk's counts are 512 KiB */
static size_t chunk_start(size_t n, int t, int chunks) { return (size_t)t * n / (size_t)chunks; }

/* The counts of the digits at shift of keys [lo, hi) into ct (mask + 1 of them). */
static void radix_count(const sort_key *from, size_t lo, size_t hi, int shift, size_t mask,
                        size_t *ct) {
    memset(ct, 0, (mask + 1) * sizeof *ct);
    for (size_t i = lo; i < hi; ++i) ++ct[(key_bits(from[i].value) >> shift) & mask];
}

/* Keys [lo, hi) moved to the places ct gives their digits (advanced as it goes). */
static void radix_move(const sort_key *from, sort_key *to, size_t lo, size_t hi, int shift,
                       size_t mask, size_t *ct) {
    for (size_t i = lo; i < hi; ++i) to[ct[(key_bits(from[i].value) >> shift) & mask]++] = from[i];
}

static int radix_sort_keys(sort_key *keys, sort_key *tmp, size_t n) {
    const int radix = n < ((size_t)1 << 16) ? 8 : 16;
    const size_t digits = (size_t)1 << radix, mask = digits - 1;
    int threads = 1;
#ifdef _OPENMP
    if (n >= RADIX_PARALLEL && !omp_in_parallel()) threads = omp_get_max_threads();
    if (threads > RADIX_CHUNKS_MAX) threads = RADIX_CHUNKS_MAX;
#endif
    size_t small[256];
    size_t *count = radix == 8 && threads == 1 ? small
                                                : malloc((size_t)threads * digits * sizeof *count);
    if (count == NULL) return 0;
    sort_key *from = keys, *to = tmp;
    for (int shift = 0; shift < 64; shift += radix) {
        if (threads == 1) {
            radix_count(from, 0, n, shift, mask, count);
        } else {
#pragma omp parallel for schedule(static, 1) num_threads(threads)
            for (int t = 0; t < threads; ++t) /* chunk t */
                radix_count(from, chunk_start(n, t, threads), chunk_start(n, t + 1, threads),
                            shift, mask, count + (size_t)t * digits);
        }
        const size_t first = (key_bits(from[0].value) >> shift) & mask;
        size_t shared = 0;
        for (int t = 0; t < threads; ++t) shared += count[(size_t)t * digits + first];
        if (shared == n) continue; /* one digit */
        size_t at = 0;
        for (size_t d = 0; d <= mask; ++d)
            for (int t = 0; t < threads; ++t) {
                const size_t k = count[(size_t)t * digits + d];
                count[(size_t)t * digits + d] = at;
                at += k;
            }
        if (threads == 1) {
            radix_move(from, to, 0, n, shift, mask, count);
        } else {
#pragma omp parallel for schedule(static, 1) num_threads(threads)
            for (int t = 0; t < threads; ++t)
                radix_move(from, to, chunk_start(n, t, threads), chunk_start(n, t + 1, threads),
                           shift, mask, count + (size_t)t * digits);
        }
        sort_key *swap = from;
        from = to;
        to = swap;
    }
    if (from != keys) memcpy(keys, from, n * sizeof *keys);
    if (count != small) free(count);
    return 1;
}

/* keys[0 .. n) by value (then index), tmp[0 .. n) the sort's work space (NULL: qsort). */
static void sort_keys_with(sort_key *keys, sort_key *tmp, size_t n) {
    int sortable = n > 0; /* finite: the radix sort's domain */
    for (size_t i = 0; i < n; ++i) sortable &= isfinite(keys[i].value);
    if (!sortable || tmp == NULL || !radix_sort_keys(keys, tmp, n))
        qsort(keys, n, sizeof *keys, compare_key);
}

void mft__sort_keys(mft__sort_key *keys, size_t n) {
    sort_key *tmp = n > 0 ? mft__alloc_large(n * sizeof *tmp) : NULL;
    sort_keys_with(keys, tmp, n);
    free(tmp);
}

typedef struct cluster_tree {
    sort_key *keys_tmp;  /* the sort's work space */
    sort_key *keys;      /* the block's contacts by event (the gap on loading, the release on
                          * elastic unloading) */
    cluster_node *nodes; /* nodes[0]: the root */
    int count, capacity;
    double delta0_m[CLUSTER_QR], a0_m[CLUSTER_QR], F0_N[CLUSTER_QR]; /* at the t_k */
    double delta0_lo_m, delta0_hi_m;
} cluster_tree;

/* Nodes of the tree over n contacts (halved until at most CLUSTER_LEAF). */
static int cluster_nodes_for(size_t n) {
    return n <= CLUSTER_LEAF ? 1 : 1 + cluster_nodes_for(n / 2) + cluster_nodes_for(n - n / 2);
}

static int cluster_tree_alloc(cluster_tree *ct, size_t block) {
    ct->capacity = cluster_nodes_for(block);
    ct->keys = malloc(block * sizeof *ct->keys);
    ct->keys_tmp = malloc(block * sizeof *ct->keys_tmp);
    ct->nodes = malloc((size_t)ct->capacity * sizeof *ct->nodes);
    return ct->keys != NULL && ct->keys_tmp != NULL && ct->nodes != NULL;
}

static void cluster_tree_release(cluster_tree *ct) {
    free(ct->keys);
    free(ct->keys_tmp);
    free(ct->nodes);
}

/* A block of contacts on their Muller paths as one cluster: the weights W_jk of its contacts in
 * (g, ln R), and the virtual contacts' paths from the table (visco_cluster_prepare). */
typedef struct visco_cluster {
    size_t lo, hi; /* the block's contacts */
    /* a release group's contacts (ascending; see visco_groups_make), NULL for a block's */
    const size_t *members;
    size_t member_count;
    double width_m; /* the span of the gaps (a block's) or of u (a group's): see *_far */
    double w[CLUSTER_V];
    double g_m[CLUSTER_V]; /* the virtual contacts' gaps */
    double delta0_m[CLUSTER_QR], a0_m[CLUSTER_QR], F0_N[CLUSTER_QR];
    size_t offset[CLUSTER_V], count[CLUSTER_V], switch_index[CLUSTER_V];
    double K[CLUSTER_V], start_bar[CLUSTER_V], detach_bar[CLUSTER_V];
    node_store nodes; /* the virtual paths' nodes */
    double release_lo_m, release_hi_m, detach_hi_m; /* the contacts' and virtual releases */
    double checked_m; /* the lowest approach where its check passed on this sampling (+∞) */
    int weights;
    size_t proxies; /* stretches it stood for on the last unloading (tests) */
    size_t group_samples; /* samples a group stood for directly on the last unloading (tests) */
    int state; /* a group's: 0 not prepared yet, 1 ready, −1 not usable */
    /* a block's release groups on this sampling (NULL: none); a group's, its block's */
    struct visco_groups *groups;
} visco_cluster;

/* A block's contacts in release groups, one per thread (see visco_groups_make). */
typedef struct visco_groups {
    int count, capacity;
    int thread;             /* whose solver prepares them */
    visco_cluster *group;   /* [capacity] */
    size_t *members;        /* [block size]: the groups' contacts, group after group */
    sort_key *keys, *keys_tmp; /* [block size]: the contacts by u */
    double *t;              /* [block size]: ln R of the block's contacts */
    int *id;                /* [block size]: their groups */
    double slope_m;         /* b of u = g + b ln R */
    size_t samples, proxies; /* earlier samplings' groups' counts on this unloading (tests) */
} visco_groups;

/* A release group spans at most GROUP_SPAN samples' spacing of u and holds GROUP_MIN contacts at
 * least (see visco_groups_make). */
#define GROUP_SPAN 1.0
#define GROUP_MIN (3 * CLUSTER_V)

static int visco_groups_alloc(visco_groups *vg, size_t block) {
    vg->capacity = (int)(block / CLUSTER_V) + 2; /* groups of more than CLUSTER_V, the rest */
    vg->group = calloc((size_t)vg->capacity, sizeof *vg->group);
    vg->members = malloc(block * sizeof *vg->members);
    vg->keys = malloc(block * sizeof *vg->keys);
    vg->keys_tmp = malloc(block * sizeof *vg->keys_tmp);
    vg->t = malloc(block * sizeof *vg->t);
    vg->id = malloc(block * sizeof *vg->id);
    return vg->group != NULL && vg->members != NULL && vg->keys != NULL &&
           vg->keys_tmp != NULL && vg->t != NULL && vg->id != NULL;
}

static void visco_groups_release(visco_groups *vg) {
    for (int g = 0; vg->group != NULL && g < vg->capacity; ++g)
        node_store_free(&vg->group[g].nodes);
    free(vg->group);
    free(vg->members);
    free(vg->keys);
    free(vg->keys_tmp);
    free(vg->t);
    free(vg->id);
}

struct mft_contact {
    mft_material material;
    double lens_radius_m;
    size_t curve_points;

    /* asperities sorted by gap (SoA) */
    size_t count;
    double *gap_m, *radius_m, *a0_m, *delta0_m, *F0_N;
    void *arrays; /* the per-contact arrays' one allocation (contact_arrays_alloc) */

    /* summation blocks: all `blocks` of the surface, this part's [block_first, block_end) */
    size_t block_size, blocks, block_first, block_end;
    mft_contact_split split; /* sum_blocks NULL: unsplit, blocks added here */
    size_t sample_capacity;  /* samples per branch at most */
    size_t vector_width;     /* widest per-block vector (4 per sample) */
    double *partials;        /* work: one vector per own block ... */
    double *reduced;         /* ... and their sum */
    double *block_values;    /* work: one value per block of the surface, and its gathering */
    double *scalars;         /* work: a few values per own block (failures, works, steps) */

    /* loaded state */
    int loaded;
    mft_loading_result loading;
    size_t active;         /* contacts at Δ_max: indices 0 .. active−1 */
    double *a_max_bar;     /* ā_i at Δ_max */
    double *release_m;     /* Δ where contact i releases on the last unloading */

    /* last unloading */
    int unloaded;
    unsigned mode;
    double beta, tol; /* of the viscoelastic paths */
    mft__muller_law law; /* their law but K (law_of sets a path's) */
    /* viscoelastic paths: one solver and one compact node store per thread; path i has
     * path_count[i] nodes from path_offset[i] in store path_store[i] */
    int threads;
    mft_muller_path **solvers;
    node_store *stores;
    int *path_store;
    size_t *path_offset, *path_count, *path_switch, *path_base;
    /* kept: every node of every path; streamed (more than path_budget bytes estimated): only
     * one block's paths at a time, then the nodes around the pull-off (see unload_streamed) */
    size_t path_budget;
    mft_paths_mode paths_mode;
    mft__path_table *table; /* this unloading's, when its paths are tabulated */
    mft__path_table_info table_info;
    double last_release_shift_m; /* tests only (mft__contact_shift_last_release): 0 */
    int direct_samples;          /* tests only (mft__contact_sample_directly): 0 */
    size_t far_evaluations; /* the last pull-off search's totals with far contacts interpolated */
    size_t search_passes;   /* the last search for a load's approach: its bracket and Newton's */
    int far_verify;         /* tests only (mft__contact_verify_far): 0 */
    double far_deviation;   /* ... the interpolated totals' largest deviation from exact sums */
    int streamed;
    double bracket_lo_m, bracket_hi_m; /* streamed: the approaches the kept nodes cover */
    double *path_work_bar; /* per contact, summed in index order afterwards */
    size_t *path_steps;
    double *muller_K; /* K_i on the last viscoelastic unloading (a cbrt each: computed once) */

    mft_contact_progress_fn progress;
    void *progress_user;

    curve_buffer load_curve, unload_curve;
    mft__jkr_table *jkr_table; /* the JKR branch for the curve samples */
    struct cluster_tree *clusters; /* one per thread (clustered sums, sample_partials) */
    struct visco_cluster *visco_clusters; /* one per thread (the same on Muller paths) */
    struct visco_groups *visco_groups;    /* one per thread (a block's release groups) */
    double group_span;  /* a release group's span of u, in samples (GROUP_SPAN; tests) */
    size_t group_min;   /* ... its contacts at least (GROUP_MIN; tests) */
    unsigned char *clustered;      /* per own block: its samples are summed by clusters */
    /* per own block, its viscoelastic cluster's weights (CLUSTER_V) as last computed, for the
     * contacts [lo, hi) of visco_weights_range[2 lb ..]: the pull-off's window asks for them
     * again on every level, and they depend on the contacts' gaps and radii alone */
    double *visco_weights;
    size_t *visco_weights_range;
    size_t curve_clustered;        /* own blocks the last JKR curve summed by clusters (tests) */
    double *sample_m;        /* work arrays: sample abscissae ... */
    totals *sample_totals;   /* ... and the totals there */
};


/* ---- create / free --------------------------------------------------------------------- */

static int curve_alloc(curve_buffer *c, size_t capacity) {
    c->capacity = capacity;
    c->count = 0;
    c->delta_m = malloc(capacity * sizeof(double));
    c->force_N = malloc(capacity * sizeof(double));
    c->area_m2 = malloc(capacity * sizeof(double));
    c->contact_line_m = malloc(capacity * sizeof(double));
    c->contacts = malloc(capacity * sizeof(size_t));
    return c->delta_m && c->force_N && c->area_m2 && c->contact_line_m && c->contacts;
}

static void curve_release(curve_buffer *c) {
    free(c->delta_m);
    free(c->force_N);
    free(c->area_m2);
    free(c->contact_line_m);
    free(c->contacts);
}

void mft_contact_free(mft_contact *c) {
    if (c == NULL) return;
    free(c->arrays);
    free(c->scalars);
    for (int t = 0; c->solvers && t < c->threads; ++t) mft_muller_path_free(c->solvers[t]);
    mft__path_table_free(c->table);
    for (int t = 0; c->stores && t < c->threads; ++t) node_store_free(&c->stores[t]);
    free(c->solvers);
    free(c->stores);
    curve_release(&c->load_curve);
    curve_release(&c->unload_curve);
    free(c->sample_m);
    free(c->jkr_table);
    for (int t = 0; c->clusters && t < c->threads; ++t) cluster_tree_release(&c->clusters[t]);
    free(c->clusters);
    for (int t = 0; c->visco_clusters && t < c->threads; ++t)
        node_store_free(&c->visco_clusters[t].nodes);
    free(c->visco_clusters);
    for (int t = 0; c->visco_groups && t < c->threads; ++t) visco_groups_release(&c->visco_groups[t]);
    free(c->visco_groups);
    free(c->clustered);
    free(c->visco_weights);
    free(c->visco_weights_range);
    free(c->sample_totals);
    free(c->partials);
    free(c->reduced);
    free(c->block_values);
    free(c);
}

/* The per-contact arrays, in one large allocation (huge pages: they are gathered at random by
 * the sorted indices' blocks, and at 10^6 caps their first touch alone took ~20k page faults). */
static int contact_arrays_alloc(mft_contact *c, size_t n) {
    enum { ARRAYS = 15 };
    const size_t size[ARRAYS] = {sizeof(double), sizeof(double), sizeof(double), sizeof(double),
                                 sizeof(double), sizeof(double), sizeof(double), sizeof(double),
                                 sizeof(double), sizeof(int),    sizeof(size_t), sizeof(size_t),
                                 sizeof(size_t), sizeof(size_t), sizeof(size_t)};
    size_t at[ARRAYS];
    char *block = mft__alloc_arrays(n, ARRAYS, size, at);
    if (block == NULL) return 0;
    c->arrays = block;
    c->gap_m = (double *)(block + at[0]);
    c->radius_m = (double *)(block + at[1]);
    c->a0_m = (double *)(block + at[2]);
    c->delta0_m = (double *)(block + at[3]);
    c->F0_N = (double *)(block + at[4]);
    c->a_max_bar = (double *)(block + at[5]);
    c->release_m = (double *)(block + at[6]);
    c->path_work_bar = (double *)(block + at[7]);
    c->muller_K = (double *)(block + at[8]);
    c->path_store = (int *)(block + at[9]);
    c->path_offset = (size_t *)(block + at[10]);
    c->path_count = (size_t *)(block + at[11]);
    c->path_switch = (size_t *)(block + at[12]);
    c->path_base = (size_t *)(block + at[13]);
    c->path_steps = (size_t *)(block + at[14]);
    return 1;
}

static mft_contact *contact_create(const mft_surface *surface, const mft_material *material,
                                   double lens_radius_m, size_t curve_points,
                                   const mft_contact_split *split, mft_error *err) {
    if (surface == NULL || material == NULL) {
        mft__error_set(err, MFT_ERR_INVALID, "contact: NULL surface or material");
        return NULL;
    }
    if (mft_material_check(material, err) != MFT_OK) return NULL;
    if (!mft__is_positive(lens_radius_m)) {
        mft__error_set(err, MFT_ERR_RANGE, "contact: lens radius %g m must be finite and > 0",
                       lens_radius_m);
        return NULL;
    }
    const size_t n = mft_surface_count(surface);
    if (n == 0) {
        mft__error_set(err, MFT_ERR_RANGE, "contact: the surface has no asperity");
        return NULL;
    }
    if (curve_points < 10) {
        mft__error_set(err, MFT_ERR_RANGE, "contact: curve_points = %zu must be >= 10",
                       curve_points);
        return NULL;
    }
    if (split != NULL && !(split->parts >= 1 && split->part < split->parts &&
                           (split->sum_blocks != NULL || split->parts == 1))) {
        mft__error_set(err, MFT_ERR_INVALID, "contact: part %zu of %zu (or no block sum)",
                       split->part, split->parts);
        return NULL;
    }
    mft_contact *c = calloc(1, sizeof *c);
    sort_key *keys = mft__alloc_large(n * sizeof *keys);
    if (c == NULL || keys == NULL) goto nomem;
    c->block_size = split != NULL && split->block_asperities > 0 ? split->block_asperities
                                                                  : MFT_CONTACT_BLOCK_ASPERITIES;
    c->blocks = (n + c->block_size - 1) / c->block_size;
    if (split != NULL) {
        c->split = *split;
        c->block_first = split->part * c->blocks / split->parts;
        c->block_end = (split->part + 1) * c->blocks / split->parts;
    } else {
        c->split = (mft_contact_split){0, 1, 0, NULL, NULL};
        c->block_first = 0;
        c->block_end = c->blocks;
    }
    c->material = *material;
    c->lens_radius_m = lens_radius_m;
    c->curve_points = curve_points;
    c->count = n;
    if (!contact_arrays_alloc(c, n)) goto nomem;
    c->path_budget = MFT_CONTACT_PATH_BUDGET;
#ifdef _OPENMP
    c->threads = omp_get_max_threads();
#else
    c->threads = 1;
#endif
    c->solvers = calloc((size_t)c->threads, sizeof *c->solvers);
    c->stores = calloc((size_t)c->threads, sizeof *c->stores);
    int solvers_ok = c->solvers != NULL && c->stores != NULL;
    for (int t = 0; solvers_ok && t < c->threads; ++t)
        solvers_ok = (c->solvers[t] = mft_muller_path_create()) != NULL;
    /* samples: the uniform grid, plus one per release while there are no more releases than
     * grid points (mft_contact_unload), plus the pull-off */
    const size_t releases = n < curve_points ? n : curve_points;
    const size_t samples = curve_points + releases + 2;
    c->sample_capacity = samples;
    c->sample_m = malloc(samples * sizeof(double));
    c->sample_totals = malloc(samples * sizeof(totals));
    c->jkr_table = malloc(sizeof *c->jkr_table);
    if (c->jkr_table != NULL) mft__jkr_table_init(c->jkr_table);
    c->clusters = calloc((size_t)c->threads, sizeof *c->clusters);
    c->visco_clusters = calloc((size_t)c->threads, sizeof *c->visco_clusters);
    c->visco_groups = calloc((size_t)c->threads, sizeof *c->visco_groups);
    c->group_span = GROUP_SPAN;
    c->group_min = GROUP_MIN;
    c->clustered = calloc(c->block_end - c->block_first + 1, 1);
    const size_t own = c->block_end - c->block_first + 1;
    c->visco_weights = malloc(own * CLUSTER_V * sizeof(double));
    c->visco_weights_range = malloc(2 * own * sizeof(size_t));
    for (size_t lb = 0; c->visco_weights_range != NULL && lb < 2 * own; ++lb)
        c->visco_weights_range[lb] = SIZE_MAX; /* none yet */
    int clusters_ok = c->clusters != NULL && c->visco_clusters != NULL && c->clustered != NULL &&
                      c->visco_weights != NULL && c->visco_weights_range != NULL &&
                      c->visco_groups != NULL;
    for (int t = 0; clusters_ok && t < c->threads; ++t)
        clusters_ok = cluster_tree_alloc(&c->clusters[t], c->block_size < n ? c->block_size : n) &&
                      visco_groups_alloc(&c->visco_groups[t], c->block_size < n ? c->block_size : n);
    /* the widest block vector: 4 totals per sample (or zoom point), or one value per block */
    const size_t points = samples > PULL_OFF_ZOOM + 1 ? samples : PULL_OFF_ZOOM + 1;
    c->vector_width = 4 * points > c->blocks ? 4 * points : c->blocks;
    const size_t mine = c->block_end - c->block_first;
    c->partials = mft__alloc_large((mine ? mine : 1) * c->vector_width * sizeof(double));
    c->reduced = malloc(c->vector_width * sizeof(double));
    c->block_values = malloc((mine + 1) * c->blocks * sizeof(double));
    c->scalars = malloc(2 * (mine ? mine : 1) * sizeof(double));
    if (!c->scalars || !solvers_ok || !c->sample_m ||
        !c->sample_totals || !c->jkr_table || !clusters_ok || !c->partials || !c->reduced || !c->block_values ||
        !curve_alloc(&c->load_curve, curve_points + 1) ||
        !curve_alloc(&c->unload_curve, curve_points + 2 * releases + 2))
        goto nomem;

    /* gaps (MODEL.md section 5): g_i = (h_max − h_i) + r_i²/(2R_L), shifted to min 0 */
    const double *x = mft_surface_x_m(surface), *y = mft_surface_y_m(surface);
    const double *h = mft_surface_height_m(surface), *R = mft_surface_radius_m(surface);
    double h_max = h[0];
    for (size_t i = 1; i < n; ++i) h_max = fmax(h_max, h[i]);
    double g_min = INFINITY;
    for (size_t i = 0; i < n; ++i) {
        keys[i].value = (h_max - h[i]) + (x[i] * x[i] + y[i] * y[i]) / (2.0 * lens_radius_m);
        keys[i].index = i;
        g_min = fmin(g_min, keys[i].value);
    }
    for (size_t i = 0; i < n; ++i) keys[i].value -= g_min;
    mft__sort_keys(keys, n);
    /* the scales, in parallel; the first asperity (in gap order) without any is named */
    size_t bad = SIZE_MAX;
#pragma omp parallel for schedule(static) reduction(min : bad)
    for (long lk = 0; lk < (long)n; ++lk) {
        const size_t k = (size_t)lk, i = keys[k].index;
        mft_jkr_scales s;
        if (mft_jkr_scales_compute(R[i], material->reduced_modulus_Pa,
                                   material->work_of_adhesion_J_m2, &s) != MFT_OK) {
            bad = k < bad ? k : bad;
            continue;
        }
        c->gap_m[k] = keys[k].value;
        c->radius_m[k] = R[i];
        c->a0_m[k] = s.a0_m;
        c->delta0_m[k] = s.delta0_m;
        c->F0_N[k] = s.F0_N;
    }
    if (bad != SIZE_MAX) {
        const size_t i = keys[bad].index;
        mft__error_set(err, MFT_ERR_RANGE, "contact: asperity %zu has radius %g m", i, R[i]);
        free(keys);
        mft_contact_free(c);
        return NULL;
    }
    free(keys);
    return c;

nomem:
    free(keys);
    mft_contact_free(c);
    mft__error_set(err, MFT_ERR_NOMEM, "contact: out of memory for %zu asperities", n);
    return NULL;
}

mft_contact *mft_contact_create(const mft_surface *surface, const mft_material *material,
                                double lens_radius_m, size_t curve_points, mft_error *err) {
    return contact_create(surface, material, lens_radius_m, curve_points, NULL, err);
}

mft_contact *mft_contact_create_split(const mft_surface *surface, const mft_material *material,
                                      double lens_radius_m, size_t curve_points,
                                      const mft_contact_split *split, mft_error *err) {
    if (split == NULL) {
        mft__error_set(err, MFT_ERR_INVALID, "contact: NULL split");
        return NULL;
    }
    return contact_create(surface, material, lens_radius_m, curve_points, split, err);
}

int mft__thread_index(void) {
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
}

/* ---- block sums ------------------------------------------------------------------------ */

static size_t own_blocks(const mft_contact *c) { return c->block_end - c->block_first; }

/* Asperities [*lo, *hi) of own block lb (0-based among this part's blocks), cut at limit. */
static void block_range(const mft_contact *c, size_t lb, size_t limit, size_t *lo, size_t *hi) {
    const size_t b = c->block_first + lb;
    *lo = b * c->block_size;
    *hi = *lo + c->block_size;
    if (*hi > limit) *hi = limit;
    if (*lo > *hi) *lo = *hi;
}

/* out[width] = Σ over all blocks of the surface, in block order, of the vectors of width
 * doubles at vectors[lb·width] for this part's blocks. */
static void sum_blocks(const mft_contact *c, const double *vectors, size_t width, double *out) {
    if (c->split.sum_blocks != NULL) {
        c->split.sum_blocks(vectors, own_blocks(c), width, out, c->split.user);
        return;
    }
    for (size_t k = 0; k < width; ++k) out[k] = 0.0;
    for (size_t lb = 0; lb < own_blocks(c); ++lb)
        for (size_t k = 0; k < width; ++k) out[k] += vectors[lb * width + k];
}

/* One value per block of the surface, on every part: each own block puts values[lb] into its
 * own slot of a vector that is zero elsewhere, and the block sum gathers them exactly. */
static const double *gather_block_values(const mft_contact *c, const double *values) {
    double *vectors = c->block_values + c->blocks; /* own blocks × blocks */
    for (size_t lb = 0; lb < own_blocks(c); ++lb) {
        double *v = vectors + lb * c->blocks;
        for (size_t b = 0; b < c->blocks; ++b) v[b] = 0.0;
        v[c->block_first + lb] = values[lb];
    }
    sum_blocks(c, vectors, c->blocks, c->block_values);
    return c->block_values;
}

/* ---- per-asperity contributions -------------------------------------------------------- */

static void add_contact(const mft_contact *c, size_t i, double a_bar, double d_bar, totals *t) {
    const double a_m = c->a0_m[i] * a_bar;
    t->F += c->F0_N[i] * mft_jkr_load_bar(a_bar, d_bar);
    t->A += MFT__PI * a_m * a_m;
    t->L += 2.0 * MFT__PI * a_m;
    t->N += 1;
}

/* ā on the JKR branch at δ̄ (>= δ̄_c), from the table: its one Newton step puts it at
 * rounding (mft__jkr_s_from_table; test_jkr holds it to the closed inversion), at a few times
 * less cost. */
static double jkr_a_bar(const mft_contact *c, double d_bar) {
    const double s = mft__jkr_s_from_table(c->jkr_table, d_bar);
    return s * s;
}

/* Contact i's δ̄ at Δ_max: its path's start, with ā_max. */
static double start_bar(const mft_contact *c, size_t i) {
    return (c->loading.delta_max_m - c->gap_m[i]) / c->delta0_m[i];
}

/* The unloading's law with K (a division and a floor less a view than mft__muller_law_make,
 * the same values). */
static mft__muller_law law_of(const mft_contact *c, double K) {
    mft__muller_law law = c->law;
    law.K = K;
    return law;
}

/* Contact i's stored path (or window) on the last viscoelastic unloading. */
static mft__path_view path_of(const mft_contact *c, size_t i) {
    const size_t o = c->path_offset[i];
    double *const *v = c->stores[c->path_store[i]].v;
    return (mft__path_view){c->path_count[i], c->path_switch[i], v[0] + o, v[1] + o,
                            law_of(c, c->muller_K[i]), c->path_base[i]};
}

/* Asks for the lines of contact i's path that a walk starting near node `hint` reads first
 * (its ends and the hint's interval): the loops that start a walk per contact ask for the next
 * ones' ahead, so that their misses overlap (a fresh walk's first reads were a fifth of the
 * dense output's time). */
#define PATH_PREFETCH 2 /* contacts ahead */
static void prefetch_path(const mft_contact *c, size_t i, size_t hint) {
#if defined(__GNUC__)
    const size_t n = c->path_count[i];
    if (n == 0) return;
    /* the nodes' addresses only (path_of would make the law too) */
    double *const *v = c->stores[c->path_store[i]].v;
    const double *a = v[0] + c->path_offset[i], *d = v[1] + c->path_offset[i];
    const size_t k = hint + 1 < n ? hint : 0;
    __builtin_prefetch(d);
    __builtin_prefetch(d + n - 1);
    __builtin_prefetch(d + k);
    __builtin_prefetch(a + k);
#else
    (void)c;
    (void)i;
    (void)hint;
#endif
}

/* Sum over asperities [lo, hi) of their contributions at approach Δ on a branch: loading uses
 * those with g_i <= Δ, the unloading branches the contacts made at Δ_max (hi <= active). */
static totals range_totals(const mft_contact *c, enum branch b, double delta_m, size_t lo,
                           size_t hi) {
    totals t = {0.0, 0.0, 0.0, 0};
    switch (b) {
    case BRANCH_LOADING:
        for (size_t i = lo; i < hi && c->gap_m[i] <= delta_m; ++i) {
            const double d_bar = (delta_m - c->gap_m[i]) / c->delta0_m[i];
            add_contact(c, i, jkr_a_bar(c, d_bar), d_bar, &t);
        }
        break;
    case BRANCH_ELASTIC:
        for (size_t i = lo; i < hi; ++i) {
            if (delta_m < c->release_m[i]) continue;
            /* at the release point itself rounding may put δ̄ a hair below δ̄_c */
            const double d_bar =
                fmax((delta_m - c->gap_m[i]) / c->delta0_m[i], MFT_JKR_D_FIXED_GRIP);
            add_contact(c, i, jkr_a_bar(c, d_bar), d_bar, &t);
        }
        break;
    case BRANCH_VISCOELASTIC:
        for (size_t i = lo; i < hi; ++i) {
            if (!(delta_m > c->release_m[i])) continue;
            const double d_bar = (delta_m - c->gap_m[i]) / c->delta0_m[i];
            const mft__path_view v = path_of(c, i);
            const double a_bar = mft__path_view_a_bar(&v, d_bar);
            if (a_bar > 0.0) add_contact(c, i, a_bar, d_bar, &t);
        }
        break;
    }
    return t;
}

static void totals_to_vector(totals t, double *v) {
    v[0] = t.F;
    v[1] = t.A;
    v[2] = t.L;
    v[3] = (double)t.N;
}

static totals totals_from_vector(const double *v) {
    return (totals){v[0], v[1], v[2], (size_t)v[3]};
}

/* Totals at approach Δ on a branch over asperities 0 .. limit−1 (loading: those with g_i <= Δ;
 * the unloading branches: pass the number of contacts made at Δ_max or more). */
static totals totals_at(const mft_contact *c, enum branch b, double delta_m, size_t limit) {
    if (b != BRANCH_LOADING && limit > c->active) limit = c->active;
    const long blocks = (long)own_blocks(c);
#pragma omp parallel for schedule(dynamic, 1) if (blocks > 1)
    for (long lb = 0; lb < blocks; ++lb) {
        size_t lo, hi;
        block_range(c, (size_t)lb, limit, &lo, &hi);
        totals_to_vector(range_totals(c, b, delta_m, lo, hi), c->partials + 4 * lb);
    }
    double sum[4];
    sum_blocks(c, c->partials, 4, sum);
    return totals_from_vector(sum);
}

/* Totals at monotone samples xs[0 .. m): the sums of totals_at, organised for speed.
 *
 * Samples are cut into chunks of SAMPLE_CHUNK; for every pair (asperity block, sample chunk) the
 * block's contacts walk through the chunk in sample order (a Muller path's node cursor moving
 * on from one sample to the next). Pairs run in parallel, each into its own
 * partials, so the result is the same for any number of threads.
 *
 * Aggregated sums: on a stretch of samples where a contact is in contact throughout and its
 * contribution is analytic well around it, the contribution is replaced by its interpolant at
 * PROXY_DEGREE + 1 Chebyshev–Lobatto points of the stretch. The contacts' values at those points
 * are added up, and the sum's interpolant gives the stretch's samples: PROXY_DEGREE + 1
 * evaluations a contact instead of one a sample. The stretches are the chunk and its halves
 * down to sixteenths (a binary tree, PROXY_NODES of them, at least PROXY_MIN_SAMPLES samples
 * each; chunks of 512 rather than 256 take a contact's smooth stretch in fewer, longer
 * proxies: the viscoelastic samples of 10^6 contacts 6.66 -> 6.44 s, 1024 gave 6.30 s but one
 * task a block); a
 * contact takes the largest ones it qualifies for and is evaluated directly on the rest
 * (around its jump-in or release). It qualifies when
 *   - a priori, the nearest singularity of its contribution lies outside the Bernstein ellipse
 *     of parameter PROXY_RHO around the stretch: the JKR branch's three branch points
 *     δ̄ = δ̄_c e^(2πik/3) (where dδ̄/dā = 0; δ̄_c = −0.8255, the fixed-grip release), a Muller
 *     path's detachment (ā ∝ (δ̄ − δ̄_d)^(n/(n+1))) and, for a non-integer 1/n, its start;
 *   - a posteriori, the interpolant's last two Chebyshev coefficients are below PROXY_TOL of the
 *     contribution's size, for the load, the area and the contact line.
 * The interpolation error is then about PROXY_TOL of each contribution (tests: the curves
 * against direct sums, test_contact). sample_partials fills the partials of own blocks [lb0, lb1)
 * (4 doubles per sample at partials + lb·4m), sample_sums adds them up; totals_at_samples does
 * both for every own block. */
#define SAMPLE_CHUNK 512
#define PROXY_DEGREE 24
#define PROXY_MIN_SAMPLES 32
#define PROXY_NODES 31 /* the chunk, its halves, quarters, eighths and sixteenths */
#define PROXY_TOL 1e-12
/* A Muller path's dense output is accurate to ~100 tol (its steps keep septic − quintic below
 * 100 tol at mid-step, src/muller.c): the Chebyshev coefficients of its contribution level off
 * about there, so its proxies are asked for PROXY_PATH_FACTOR tol (if more than PROXY_TOL). */
#define PROXY_PATH_FACTOR 10.0
/* Chebyshev coefficients of a function analytic in the ellipse of parameter ρ decay like ρ^−k:
 * the last two below PROXY_TOL asks ρ^(1−PROXY_DEGREE) ≲ PROXY_TOL/20, ρ ≳ 3.8. (Measured on
 * the benchmark's 10^5 caps against degree 16 and ρ 7.7 on quarters: a third fewer
 * evaluations.) */
#define PROXY_RHO 3.8
/* The same rule for a looser tolerance (a Muller path's proxies, PROXY_PATH_FACTOR tol): at the
 * default 1e-11, ρ ≳ 3.1, so that a contact is proxied nearer its release (at 10^6 caps the
 * direct samples near the releases were 38 of a contact's ~53 evaluations). */
static double proxy_rho(double tol) {
    return tol > PROXY_TOL ? pow(20.0 / tol, 1.0 / (PROXY_DEGREE - 1)) : PROXY_RHO;
}

typedef struct {
    totals at[PROXY_DEGREE + 1]; /* the sum of the proxied contacts at the node's points */
    size_t contacts;
} proxy_sum;

/* A contact's walk through the samples: its Muller path and cursor. */
typedef struct {
    mft__path_cursor cursor;
    mft__path_view v;
} walker;

/* Adds contact i's contributions at x[0 .. count) (monotone) to acc[0 .. count). */
static void walk_contact(const mft_contact *c, enum branch b, size_t i, walker *w,
                         const double *x, size_t count, totals *acc) {
    for (size_t j = 0; j < count; ++j) {
        double d_bar, a_bar;
        if (b == BRANCH_LOADING) {
            if (c->gap_m[i] > x[j]) continue;
            d_bar = (x[j] - c->gap_m[i]) / c->delta0_m[i];
        } else if (b == BRANCH_ELASTIC) {
            if (x[j] < c->release_m[i]) continue;
            d_bar = (x[j] - c->gap_m[i]) / c->delta0_m[i];
            if (d_bar < MFT_JKR_D_FIXED_GRIP) d_bar = MFT_JKR_D_FIXED_GRIP;
        } else {
            if (!(x[j] > c->release_m[i])) continue;
            d_bar = (x[j] - c->gap_m[i]) / c->delta0_m[i];
        }
        if (b == BRANCH_VISCOELASTIC) {
            a_bar = mft__path_view_a_bar_at(&w->v, d_bar, &w->cursor);
        } else {
            a_bar = jkr_a_bar(c, d_bar);
        }
        if (!(a_bar > 0.0)) continue;
        add_contact(c, i, a_bar, d_bar, &acc[j]);
    }
}

/* Contact i is in contact at approach x on branch b. */
static int in_contact(const mft_contact *c, enum branch b, size_t i, double x) {
    return b == BRANCH_LOADING ? c->gap_m[i] <= x
           : b == BRANCH_ELASTIC ? x >= c->release_m[i]
                                 : x > c->release_m[i];
}

/* Whether the point (zr, zi) lies outside the Bernstein ellipse of parameter rho around
 * [centre − half, centre + half]: that ellipse has its foci at the ends and the sum of the
 * distances to them (ρ + 1/ρ)·half. */
static int outside_ellipse(double zr, double zi, double centre, double half, double rho) {
    const double u = zr - (centre - half), v = zr - (centre + half);
    const double a = sqrt(u * u + zi * zi), b = sqrt(v * v + zi * zi);
    return a + b >= (rho + 1.0 / rho) * half;
}

/* The JKR branch's branch points other than δ̄_c: δ̄_c e^(±2πi/3) (one of the conjugate pair
 * is enough, the ellipse being symmetric). */
#define JKR_BRANCH_RE (-0.5 * MFT_JKR_D_FIXED_GRIP)
#define JKR_BRANCH_IM (-0.8660254037844386 * MFT_JKR_D_FIXED_GRIP) /* √3/2 */

/* Whether the JKR branch is analytic well around [centre − half, centre + half] in δ̄. */
static int jkr_plausible(double centre, double half) {
    return outside_ellipse(MFT_JKR_D_FIXED_GRIP, 0.0, centre, half, PROXY_RHO) &&
           outside_ellipse(JKR_BRANCH_RE, JKR_BRANCH_IM, centre, half, PROXY_RHO);
}

/* Whether contact i's contribution on [x0, x1] (in contact throughout) is analytic well around
 * it: its singularities, in δ̄, outside the ellipse of parameter PROXY_RHO (the JKR branches)
 * or rho (a Muller path's, proxy_rho of its proxies' tolerance). start_singular: a
 * Muller path's start is one (q ∝ g^(1/n) with g from 0: a branch point unless 1/n is an
 * integer, as the law's integer exponent says). */
static int proxy_plausible(const mft_contact *c, enum branch b, size_t i, double x0, double x1,
                           int start_singular, double rho) {
    const double centre = (0.5 * (x0 + x1) - c->gap_m[i]) / c->delta0_m[i];
    const double half = 0.5 * fabs(x1 - x0) / c->delta0_m[i];
    if (b != BRANCH_VISCOELASTIC) return jkr_plausible(centre, half);
    const double detach = (c->release_m[i] - c->gap_m[i]) / c->delta0_m[i];
    if (!outside_ellipse(detach, 0.0, centre, half, rho)) return 0;
    if (start_singular) {
        const double start = start_bar(c, i);
        if (!outside_ellipse(start, 0.0, centre, half, rho)) return 0;
    }
    return 1;
}

/* Whether the last two Chebyshev coefficients of the interpolants through the load, area and
 * contact line at the Lobatto points are each below tol of the largest value. They are
 * c_P = Σ'' v_k (−1)^k / P and c_(P−1) = 2 Σ'' v_k (−1)^k cos(πk/P) / P (Σ'': the end terms
 * halved), the weights of which are last_w and before_w. */
static int tail_small(const totals *v, const double *last_w, const double *before_w, double tol) {
    double last[3] = {0.0, 0.0, 0.0}, before[3] = {0.0, 0.0, 0.0}, size[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k <= PROXY_DEGREE; ++k) {
        const double f[3] = {v[k].F, v[k].A, v[k].L};
        for (int q = 0; q < 3; ++q) {
            last[q] += last_w[k] * f[q];
            before[q] += before_w[k] * f[q];
            const double m = f[q] < 0.0 ? -f[q] : f[q];
            size[q] = m > size[q] ? m : size[q];
        }
    }
    for (int q = 0; q < 3; ++q)
        if (!(fabs(last[q]) + fabs(before[q]) <= tol * size[q])) return 0;
    return 1;
}

typedef struct {
    const mft_contact *c;
    enum branch b;
    const double *xs;
    size_t j0;          /* the chunk's first sample */
    totals *acc;        /* the chunk's direct sums */
    proxy_sum *proxies; /* [PROXY_NODES] */
    double tail_tol;
    double rho;         /* a contact's proxies' ellipse: proxy_rho(tail_tol) (see sum_chunk) */
    int start_singular; /* see proxy_plausible */
    double cos_k[PROXY_DEGREE + 1];
    double bary_w[PROXY_DEGREE + 1]; /* (−1)^k, halved at the ends: Lobatto points' weights */
    double last_w[PROXY_DEGREE + 1], before_w[PROXY_DEGREE + 1]; /* see tail_small */
} chunk_walk;

/* The q Lobatto points of [x0, x1] in the order from x0 to x1, the ends exactly;
 * cos_k[k] = cos(πk/(q − 1)). */
static void lobatto_on(double x0, double x1, int q, const double *cos_k, double *pts) {
    for (int k = 0; k + 1 < q; ++k) pts[k] = x0 + (x1 - x0) * 0.5 * (1.0 - cos_k[k]);
    pts[q - 1] = x1;
}

static void lobatto_points(const chunk_walk *cw, double x0, double x1, double *pts) {
    lobatto_on(x0, x1, PROXY_DEGREE + 1, cw->cos_k, pts);
}

static void lobatto_cosines(int q, double *cos_k) {
    for (int k = 0; k < q; ++k) cos_k[k] = cos(MFT__PI * k / (q - 1));
}


/* Clustered sums on the JKR branches (loading, elastic unloading).
 *
 * A contact's contribution at approach x is f(x; e, t): e its event (the gap on loading, the
 * release on elastic unloading; it is in contact for x >= e), t = ln R. Contacts with events in
 * [e_lo, e_hi], all in contact at x, sum to Σ_i f(x; e_i, t_i) ≈ Σ_jk W_jk f(x; e_j, t_k): the
 * tensor interpolant of f on CLUSTER_QE × CLUSTER_QR Chebyshev–Lobatto points (e_j of
 * [e_lo, e_hi], t_k of the block's range of ln R), W_jk = Σ_i ℓ_j(e_i) ℓ_k(t_i). Its error is
 * that of interpolating f in each variable with the other one real (‖f − I_e I_t f‖ ≤
 * ‖f − I_e f‖ + Λ_e ‖f − I_t f‖, Λ_e < 3 the Lebesgue constant), and
 *   - in e, the singularities lie outside the Bernstein ellipse of parameter CLUSTER_RHO_E
 *     around [e_lo, e_hi] (cluster_separated): on loading, δ̄ = (x − e)/δ0 at the three branch
 *     points; on elastic unloading, e = x (the release itself) and the other two;
 *   - in t, δ0 ∝ R^(1/3) turns δ̄ by −Im t/3: the branch points, at arguments ±π/6 (elastic,
 *     from the release) and ±π/3, π (loading), are no nearer than |Im t| = π/2
 *     (CLUSTER_T_SINGULAR); a block is clustered only when its range of t leaves the ellipse of
 *     parameter CLUSTER_RHO_R inside that strip.
 * The error is then about ρ^−(Q−1): 16^−11 ≈ 6e-14 in e, 40^−8 ≈ 2e-13 in t at worst (the
 * benchmark's radii, 100–110 µm, give 66^−8 ≈ 3e-15), as accurate as the proxies (PROXY_TOL).
 *
 * The clusters are the nodes of a binary tree over the block's contacts sorted by event, halved
 * down to leaves of at most CLUSTER_LEAF. A leaf's weights are its contacts'; a parent's are its
 * children's interpolated onto its points, which is exact for the polynomials of degree
 * < CLUSTER_QE the weights integrate, so the same weights. At a sample a node gives its
 * weighted sum when it is in contact throughout, separated, and has fewer weights than
 * contacts; a node partly in contact is split, and a leaf summed contact by contact
 * (cluster_at). Stretches of samples far from the block take the root's weighted sum at the
 * Lobatto points of the stretch, tested like a proxied contact (cover).
 *
 * A block is clustered when its contacts are dense on the scale of the samples (cluster_worth):
 * beyond about a million contacts under 1000 samples. */
#define CLUSTER_RHO_E 16.0
#define CLUSTER_RHO_R 40.0
#define CLUSTER_T_SINGULAR (0.5 * MFT__PI)
/* cluster_worth's estimate: the samples within CLUSTER_REACH block widths above the block's
 * events need the tree (about CLUSTER_NODES_AT nodes each), and building it costs about
 * CLUSTER_BUILD evaluations a contact (sorting, the leaves' bases); a contact summed alone
 * costs about CONTACT_EVALUATIONS evaluations a curve (measured: 146 on loading, 270 elastic at
 * 10^5), or one a sample above the block's lowest event when there are fewer (the pull-off's
 * grids: building a tree for each of them cost a third of the elastic unloading at 10^6). */
#define CLUSTER_REACH 4.0
#define CLUSTER_NODES_AT 6.0
#define CONTACT_EVALUATIONS 150.0
#define CLUSTER_BUILD 3.0

/* The events of asperities [lo, hi) on branch b, into keys, sorted. */
static void cluster_keys(const mft_contact *c, enum branch b, size_t lo, size_t hi,
                         sort_key *keys, sort_key *tmp) {
    for (size_t i = lo; i < hi; ++i)
        keys[i - lo] = (sort_key){b == BRANCH_LOADING ? c->gap_m[i] : c->release_m[i], i};
    if (b != BRANCH_LOADING) sort_keys_with(keys, tmp, hi - lo);
}

/* Whether the radii of asperities [lo, hi) fit the interpolation in ln R (clusters): their
 * range into r_lo, r_hi. */
static int radii_clusterable(const mft_contact *c, size_t lo, size_t hi, double *r_lo,
                             double *r_hi) {
    *r_lo = INFINITY;
    *r_hi = 0.0;
    for (size_t i = lo; i < hi; ++i) {
        *r_lo = fmin(*r_lo, c->radius_m[i]);
        *r_hi = fmax(*r_hi, c->radius_m[i]);
    }
    /* ρ of the strip |Im t| < CLUSTER_T_SINGULAR for a half-width h: b/h + √((b/h)² + 1) */
    const double half_t = 0.5 * log(*r_hi / *r_lo);
    return half_t * (CLUSTER_RHO_R - 1.0 / CLUSTER_RHO_R) <= 2.0 * CLUSTER_T_SINGULAR;
}

/* Whether block [lo, hi) is worth clustering on branch b at samples xs[0 .. m); its range of
 * radii into r_lo, r_hi. */
static int cluster_worth(const mft_contact *c, enum branch b, size_t lo, size_t hi,
                         const double *xs, size_t m, double *r_lo, double *r_hi) {
    if (b == BRANCH_VISCOELASTIC || c->direct_samples || hi - lo < 2 * CLUSTER_LEAF ||
        !radii_clusterable(c, lo, hi, r_lo, r_hi))
        return 0;
    double e_lo = INFINITY, e_hi = -INFINITY;
    for (size_t i = lo; i < hi; ++i) {
        const double e = b == BRANCH_LOADING ? c->gap_m[i] : c->release_m[i];
        e_lo = fmin(e_lo, e);
        e_hi = fmax(e_hi, e);
    }
    const double reach = e_hi + CLUSTER_REACH * (e_hi - e_lo);
    size_t near = 0, above = 0;
    for (size_t j = 0; j < m; ++j) {
        near += xs[j] >= e_lo && xs[j] <= reach;
        above += xs[j] > e_lo;
    }
    /* alone, a contact costs an evaluation a sample it is in contact at (up to
     * CONTACT_EVALUATIONS): at most one a sample above the block's lowest event */
    const double alone =
        (double)above < CONTACT_EVALUATIONS ? (double)above : CONTACT_EVALUATIONS;
    return (double)near * CLUSTER_NODES_AT * CLUSTER_V + (double)(hi - lo) * CLUSTER_BUILD <
           (double)(hi - lo) * alone;
}

/* One contact's terms ℓ_j(e) ℓ_k(t) added to the weights w (W_jk at [j·CLUSTER_QR + k]) of the
 * tensor interpolant on the Lobatto points e_pts (CLUSTER_QE) and t_pts (CLUSTER_QR). */
static void add_weights(double *w, const double *e_pts, double e, const double *t_pts,
                        double t) {
    double le[CLUSTER_QE], lt[CLUSTER_QR];
    mft__lobatto_basis(e_pts, CLUSTER_QE, e, le);
    mft__lobatto_basis(t_pts, CLUSTER_QR, t, lt);
    for (int j = 0; j < CLUSTER_QE; ++j)
        for (int k = 0; k < CLUSTER_QR; ++k) w[j * CLUSTER_QR + k] += le[j] * lt[k];
}

/* Node `id` over keys[lo .. hi) and, below it, its subtree; its weights. */
static void cluster_build(cluster_tree *ct, int id, size_t lo, size_t hi, const double *cos_e,
                          const double *t_pts, const double *radius_m) {
    cluster_node *nd = &ct->nodes[id];
    nd->lo = lo;
    nd->hi = hi;
    nd->e_lo = ct->keys[lo].value;
    nd->e_hi = ct->keys[hi - 1].value;
    lobatto_on(nd->e_lo, nd->e_hi, CLUSTER_QE, cos_e, nd->e);
    for (int v = 0; v < CLUSTER_V; ++v) nd->w[v] = 0.0;
    double le[CLUSTER_QE];
    if (hi - lo <= CLUSTER_LEAF) {
        nd->left = nd->right = -1;
        for (size_t p = lo; p < hi; ++p) {
            add_weights(nd->w, nd->e, ct->keys[p].value, t_pts,
                        log(radius_m[ct->keys[p].index]));
        }
    } else {
        const size_t mid = lo + (hi - lo) / 2;
        nd->left = ct->count++;
        cluster_build(ct, nd->left, lo, mid, cos_e, t_pts, radius_m);
        nd->right = ct->count++;
        cluster_build(ct, nd->right, mid, hi, cos_e, t_pts, radius_m);
        for (int side = 0; side < 2; ++side) {
            const cluster_node *ch = &ct->nodes[side ? nd->right : nd->left];
            for (int q = 0; q < CLUSTER_QE; ++q) {
                mft__lobatto_basis(nd->e, CLUSTER_QE, ch->e[q], le);
                for (int j = 0; j < CLUSTER_QE; ++j)
                    for (int k = 0; k < CLUSTER_QR; ++k)
                        nd->w[j * CLUSTER_QR + k] += le[j] * ch->w[q * CLUSTER_QR + k];
            }
        }
    }
    nd->weights = 0;
    for (int v = 0; v < CLUSTER_V; ++v) nd->weights += nd->w[v] != 0.0;
}

/* The tree of own block lb on branch b, whose radii span [r_lo, r_hi]. */
static void cluster_prepare(const mft_contact *c, enum branch b, size_t lo, size_t hi,
                            double r_lo, double r_hi, cluster_tree *ct) {
    double cos_e[CLUSTER_QE], cos_r[CLUSTER_QR], t_pts[CLUSTER_QR];
    lobatto_cosines(CLUSTER_QE, cos_e);
    lobatto_cosines(CLUSTER_QR, cos_r);
    lobatto_on(log(r_lo), log(r_hi), CLUSTER_QR, cos_r, t_pts);
    ct->delta0_lo_m = INFINITY;
    ct->delta0_hi_m = 0.0;
    for (int k = 0; k < CLUSTER_QR; ++k) {
        const double R = k == 0 ? r_lo : k + 1 == CLUSTER_QR ? r_hi : exp(t_pts[k]);
        mft_jkr_scales sc;
        /* R within the block's radii, each of which has scales (contact_create) */
        (void)mft_jkr_scales_compute(R, c->material.reduced_modulus_Pa,
                                     c->material.work_of_adhesion_J_m2, &sc);
        ct->delta0_m[k] = sc.delta0_m;
        ct->a0_m[k] = sc.a0_m;
        ct->F0_N[k] = sc.F0_N;
        ct->delta0_lo_m = fmin(ct->delta0_lo_m, sc.delta0_m);
        ct->delta0_hi_m = fmax(ct->delta0_hi_m, sc.delta0_m);
    }
    cluster_keys(c, b, lo, hi, ct->keys, ct->keys_tmp);
    ct->count = 1;
    cluster_build(ct, 0, 0, hi - lo, cos_e, t_pts, c->radius_m);
}

/* Whether node nd, in contact throughout at x, is separated from x in the event coordinate
 * (see above), for the extremes of the block's δ0. */
static int cluster_separated(const cluster_tree *ct, enum branch b, const cluster_node *nd,
                             double x) {
    const double centre = 0.5 * (nd->e_lo + nd->e_hi), half = 0.5 * (nd->e_hi - nd->e_lo);
    if (half == 0.0) return 1; /* one event: the weights are exact */
    if (b == BRANCH_ELASTIC && !outside_ellipse(x, 0.0, centre, half, CLUSTER_RHO_E)) return 0;
    /* the branch points move with δ0 along rays from x: its extremes and middle */
    for (int side = 0; side < 3; ++side) {
        const double d0 = side == 0   ? ct->delta0_lo_m
                          : side == 1 ? ct->delta0_hi_m
                                      : 0.5 * (ct->delta0_lo_m + ct->delta0_hi_m);
        if (b == BRANCH_LOADING) {
            if (!outside_ellipse(x - MFT_JKR_D_FIXED_GRIP * d0, 0.0, centre, half, CLUSTER_RHO_E) ||
                !outside_ellipse(x - JKR_BRANCH_RE * d0, JKR_BRANCH_IM * d0, centre, half,
                                 CLUSTER_RHO_E))
                return 0;
        } else if (!outside_ellipse(x - (JKR_BRANCH_RE - MFT_JKR_D_FIXED_GRIP) * d0,
                                    JKR_BRANCH_IM * d0, centre, half, CLUSTER_RHO_E)) {
            return 0;
        }
    }
    return 1;
}

/* δ̄ of the virtual contact (e, t_k) at approach x. */
static double cluster_delta_bar(const cluster_tree *ct, enum branch b, double e, int k,
                                double x) {
    const double d_bar = (x - e) / ct->delta0_m[k];
    return b == BRANCH_LOADING ? d_bar : fmax(d_bar + MFT_JKR_D_FIXED_GRIP, MFT_JKR_D_FIXED_GRIP);
}

/* Node nd's weighted sum at x: load, area and contact line into v[0 .. 3). */
static void cluster_values(const mft_contact *c, enum branch b, const cluster_tree *ct,
                           const cluster_node *nd, double x, double *v) {
    double F = 0.0, A = 0.0, L = 0.0;
    for (int j = 0; j < CLUSTER_QE; ++j)
        for (int k = 0; k < CLUSTER_QR; ++k) {
            const double w = nd->w[j * CLUSTER_QR + k];
            if (w == 0.0) continue;
            const double d_bar = cluster_delta_bar(ct, b, nd->e[j], k, x);
            const double a_bar = jkr_a_bar(c, d_bar), a_m = ct->a0_m[k] * a_bar;
            F += w * ct->F0_N[k] * mft_jkr_load_bar(a_bar, d_bar);
            A += w * a_m * a_m;
            L += w * a_m;
        }
    v[0] = F;
    v[1] = MFT__PI * A;
    v[2] = 2.0 * MFT__PI * L;
}

/* Whether every weighted point of node nd is analytic well around [x0, x1] (jkr_plausible). */
static int cluster_plausible(const cluster_tree *ct, enum branch b, const cluster_node *nd,
                             double x0, double x1) {
    const double mid = 0.5 * (x0 + x1), half = 0.5 * fabs(x1 - x0);
    for (int j = 0; j < CLUSTER_QE; ++j)
        for (int k = 0; k < CLUSTER_QR; ++k)
            if (nd->w[j * CLUSTER_QR + k] != 0.0 &&
                !jkr_plausible((mid - nd->e[j]) / ct->delta0_m[k] +
                                   (b == BRANCH_LOADING ? 0.0 : MFT_JKR_D_FIXED_GRIP),
                               half / ct->delta0_m[k]))
                return 0;
    return 1;
}

/* Node `id`'s contacts at approach x, added to t. */
static void cluster_at(const mft_contact *c, enum branch b, const cluster_tree *ct, int id,
                       double x, totals *t) {
    const cluster_node *nd = &ct->nodes[id];
    if (nd->e_lo > x) return; /* out of contact */
    if (nd->e_hi <= x && (size_t)nd->weights < nd->hi - nd->lo &&
        cluster_separated(ct, b, nd, x)) {
        double v[3];
        cluster_values(c, b, ct, nd, x, v);
        t->F += v[0];
        t->A += v[1];
        t->L += v[2];
        t->N += nd->hi - nd->lo;
        return;
    }
    if (nd->left >= 0) {
        cluster_at(c, b, ct, nd->left, x, t);
        cluster_at(c, b, ct, nd->right, x, t);
        return;
    }
    walker w = {{0}, {0}};
    for (size_t p = nd->lo; p < nd->hi && ct->keys[p].value <= x; ++p)
        walk_contact(c, b, ct->keys[p].index, &w, &x, 1, t);
}

/* Clustered sums on the viscoelastic branch: a block's contacts as one cluster (no tree), for
 * stretches of samples where every one of them is still attached, far above their releases.
 *
 * A contact's contribution is f(x; g, R): its path depends on its start (g, through
 * δ̄_s = (Δ_max − g)/δ0) and on K (R), and is evaluated at δ̄ = (x − g)/δ0. The block's sum is
 * Σ_jk W_jk f(x; g_j, R_k) as on the JKR branches, the virtual contacts' paths interpolated
 * from the same table as the contacts'. Those paths are smooth in (g, ln R) only piecewise (the
 * table's panels, the septic dense output: ~100 tol), and the detachment that limits them
 * moves with both, so besides the a priori tests (every contact attached, the stretch
 * VISCO_CLUSTER_REACH block widths above every real and virtual release, each virtual path's
 * detachment outside the Bernstein ellipse of its proxy) the cluster's sum is checked at the
 * stretch's end nearest the releases against its contacts' own, to the proxies' tolerance.
 * Below such stretches the contacts go one by one, as without clusters. */
#define VISCO_CLUSTER_REACH 4.0

/* Room in st for n more nodes (grown as needed); 0 when out of memory. */
static int node_store_reserve(node_store *st, size_t n) {
    if (st->count + n > st->capacity) {
        size_t cap = st->capacity ? st->capacity : 4096;
        while (cap < st->count + n) cap *= 2;
        for (int k = 0; k < 2; ++k) {
            double *grown = realloc(st->v[k], cap * sizeof(double));
            if (grown == NULL) return 0;
            st->v[k] = grown;
        }
        st->capacity = cap;
    }
    return 1;
}

/* Appends n nodes (a[k], d[k]) to st (grown as needed): their offset into *at, or 0 when out
 * of memory. */
static int node_store_append(node_store *st, const double *a, const double *d, size_t n,
                             size_t *at) {
    if (!node_store_reserve(st, n)) return 0;
    memcpy(st->v[0] + st->count, a, n * sizeof(double));
    memcpy(st->v[1] + st->count, d, n * sizeof(double));
    *at = st->count;
    st->count += n;
    return 1;
}

static mft__path_view visco_cluster_view(const mft_contact *c, const visco_cluster *vc, int v) {
    const size_t o = vc->offset[v];
    return (mft__path_view){vc->count[v], vc->switch_index[v], vc->nodes.v[0] + o,
                            vc->nodes.v[1] + o, law_of(c, vc->K[v]), 0};
}

/* The radii R_k of the Lobatto points t_pts of [ln r_lo, ln r_hi], their scales into vc. */
static void visco_cluster_scales(const mft_contact *c, double r_lo, double r_hi, double *t_pts,
                                 double *R, visco_cluster *vc) {
    double cos_r[CLUSTER_QR];
    lobatto_cosines(CLUSTER_QR, cos_r);
    lobatto_on(log(r_lo), log(r_hi), CLUSTER_QR, cos_r, t_pts);
    for (int k = 0; k < CLUSTER_QR; ++k) {
        R[k] = k == 0 ? r_lo : k + 1 == CLUSTER_QR ? r_hi : exp(t_pts[k]);
        mft_jkr_scales sc;
        (void)mft_jkr_scales_compute(R[k], c->material.reduced_modulus_Pa,
                                     c->material.work_of_adhesion_J_m2, &sc);
        vc->delta0_m[k] = sc.delta0_m;
        vc->a0_m[k] = sc.a0_m;
        vc->F0_N[k] = sc.F0_N;
    }
}

/* The virtual contacts' paths (those weighted) at the gaps g_m and radii R, with thread t's
 * solver, from the table; their highest release and the contacts' into detach_hi_m. 0 when
 * the weights are as many as the contacts or a virtual path fails. */
static int visco_cluster_paths(const mft_contact *c, int t, const double *R, visco_cluster *vc) {
    vc->weights = 0;
    for (int v = 0; v < CLUSTER_V; ++v) vc->weights += vc->w[v] != 0.0;
    if ((size_t)vc->weights >= vc->member_count) return 0;
    vc->nodes.count = 0;
    vc->detach_hi_m = vc->release_hi_m;
    mft_muller_path *solver = c->solvers[t];
    for (int v = 0; v < CLUSTER_V; ++v) {
        if (vc->w[v] == 0.0) continue;
        const int k = v % CLUSTER_QR;
        const double d_s = (c->loading.delta_max_m - vc->g_m[v]) / vc->delta0_m[k];
        const double a_s = mft_jkr_a_bar_from_delta_bar(d_s);
        vc->K[v] = mft_muller_K(&c->material, R[k], c->beta);
        vc->start_bar[v] = d_s;
        /* a virtual start beyond the contacts' (a block's corner in (g, R)) is off the table:
         * integrated */
        if (mft__path_table_path(c->table, solver, vc->K[v], a_s, d_s, -INFINITY) != MFT_OK &&
            mft__muller_path_solve_until(solver, c->material.gent_schultz_n, vc->K[v], a_s, d_s,
                                         c->tol, -INFINITY) != MFT_OK)
            return 0;
        mft__path_view pv;
        mft__muller_path_view(solver, &pv);
        if (!node_store_append(&vc->nodes, pv.a, pv.d, pv.count, &vc->offset[v])) return 0;
        vc->count[v] = pv.count;
        vc->switch_index[v] = pv.switch_index;
        vc->detach_bar[v] = mft_muller_path_summary(solver)->delta_bar_detach;
        vc->detach_hi_m =
            fmax(vc->detach_hi_m, vc->g_m[v] + vc->detach_bar[v] * vc->delta0_m[k]);
    }
    vc->checked_m = INFINITY;
    return 1;
}

/* The cluster of own block lb's active asperities [lo, hi) on the last viscoelastic unloading
 * (their releases known), with thread t's solver, for samples up to x_top: 0 when they are too
 * few, their radii too spread, no sample is far enough above their releases, or a virtual path
 * fails. */
static int visco_cluster_prepare(const mft_contact *c, size_t lb, size_t lo, size_t hi,
                                 double x_top, int t, visco_cluster *vc) {
    double r_lo, r_hi;
    vc->groups = NULL;
    if (c->table == NULL || c->direct_samples || hi - lo < 2 * CLUSTER_LEAF ||
        !radii_clusterable(c, lo, hi, &r_lo, &r_hi))
        return 0;
    double release_hi = -INFINITY;
    for (size_t i = lo; i < hi; ++i) release_hi = fmax(release_hi, c->release_m[i]);
    vc->width_m = c->gap_m[hi - 1] - c->gap_m[lo];
    if (!(x_top - release_hi >= VISCO_CLUSTER_REACH * vc->width_m))
        return 0; /* (the pull-off's window, among the releases) */
    double cos_e[CLUSTER_QE], g_pts[CLUSTER_QE], t_pts[CLUSTER_QR], R[CLUSTER_QR];
    lobatto_cosines(CLUSTER_QE, cos_e);
    lobatto_on(c->gap_m[lo], c->gap_m[hi - 1], CLUSTER_QE, cos_e, g_pts);
    visco_cluster_scales(c, r_lo, r_hi, t_pts, R, vc);
    for (int v = 0; v < CLUSTER_V; ++v) vc->g_m[v] = g_pts[v / CLUSTER_QR];
    double *cached = c->visco_weights + lb * CLUSTER_V;
    size_t *range = c->visco_weights_range + 2 * lb;
    if (range[0] == lo && range[1] == hi) {
        memcpy(vc->w, cached, sizeof vc->w);
    } else {
        for (int v = 0; v < CLUSTER_V; ++v) vc->w[v] = 0.0;
        for (size_t i = lo; i < hi; ++i)
            add_weights(vc->w, g_pts, c->gap_m[i], t_pts, log(c->radius_m[i]));
        memcpy(cached, vc->w, sizeof vc->w);
        range[0] = lo;
        range[1] = hi;
    }
    vc->release_lo_m = INFINITY;
    vc->release_hi_m = release_hi;
    for (size_t i = lo; i < hi; ++i) vc->release_lo_m = fmin(vc->release_lo_m, c->release_m[i]);
    vc->members = NULL;
    vc->member_count = hi - lo;
    vc->lo = lo;
    vc->hi = hi;
    return visco_cluster_paths(c, t, R, vc);
}

/* Release groups (the stretches of samples just above a block's releases).
 *
 * Below the stretches its cluster stands for, a block's contacts went one by one: at 10^6 caps
 * ~33 direct evaluations a contact, in the ~30 samples above its release, where the singularity
 * there keeps the Chebyshev proxies out. But a contact's release is, to ~1 % of a sample's
 * spacing on the benchmark, g + a + b ln R (b < 0: δ0 and δ̄_d both grow with R), so in the
 * coordinates (u = g + b ln R, ln R) a contact's contribution at x is singular only near
 * u = x − a, and the contacts of a narrow range of u sum like a block's cluster wherever x is
 * VISCO_CLUSTER_REACH of their span of u above every real and virtual release (the Bernstein
 * ellipse of parameter CLUSTER_RHO_E around the span then leaves the singularity out: ρ = 16
 * wants 3.5 spans). A group spans at most GROUP_SPAN of the samples' spacing and stands, at
 * each sample so far above it, for its GROUP_MIN or more contacts by its weighted virtual
 * contacts (CLUSTER_V at most); with the same tests as a block's (its proxies, and the check
 * against its contacts' own sum at the lowest sample it stands for). Below that the contacts
 * go one by one. b is fitted (least squares) to the block's releases. A poor fit would bring
 * the singularity nearer in ln R, which no a priori test here bounds (the reach is measured in
 * u, from the real and virtual releases): the check is then what holds the error (on the
 * benchmark the fit is good to 1 % of a span, and no check failed for n = 0.2–0.5, 2–20 µm/s,
 * radii 92–110 µm, 1000–2000 samples at 10^6 caps). */

/* Release group vc of block vg (its contacts and release range set), prepared: its weights in
 * (u, ln R), its virtual contacts and their paths (thread vg->thread's solver). */
static int visco_group_prepare(const mft_contact *c, const visco_groups *vg, visco_cluster *vc) {
    const size_t n = vc->member_count;
    const double b = vg->slope_m;
    double r_lo = INFINITY, r_hi = 0.0, u_lo = INFINITY, u_hi = -INFINITY;
    const size_t lo = vc->lo;
    for (size_t p = 0; p < n; ++p) {
        const size_t i = vc->members[p];
        const double u = c->gap_m[i] + b * vg->t[i - lo];
        r_lo = fmin(r_lo, c->radius_m[i]);
        r_hi = fmax(r_hi, c->radius_m[i]);
        u_lo = fmin(u_lo, u);
        u_hi = fmax(u_hi, u);
    }
    if (!(u_hi > u_lo)) return 0; /* (equal radii: the points in ln R coincide, as a block's) */
    double cos_e[CLUSTER_QE], u_pts[CLUSTER_QE], t_pts[CLUSTER_QR], R[CLUSTER_QR];
    lobatto_cosines(CLUSTER_QE, cos_e);
    lobatto_on(u_lo, u_hi, CLUSTER_QE, cos_e, u_pts);
    visco_cluster_scales(c, r_lo, r_hi, t_pts, R, vc);
    for (int v = 0; v < CLUSTER_V; ++v)
        vc->g_m[v] = u_pts[v / CLUSTER_QR] - b * t_pts[v % CLUSTER_QR];
    for (int v = 0; v < CLUSTER_V; ++v) vc->w[v] = 0.0;
    for (size_t p = 0; p < n; ++p) {
        const size_t i = vc->members[p];
        const double t = vg->t[i - lo];
        add_weights(vc->w, u_pts, c->gap_m[i] + b * t, t_pts, t);
    }
    vc->width_m = u_hi - u_lo;
    return visco_cluster_paths(c, vg->thread, R, vc);
}

/* Block [lo, hi)'s release groups for the samples xs[0 .. m) (their spacing sets the span),
 * on thread t: 0 when there would be none (too few contacts a span). The contacts left out of
 * every group (in spans of fewer than the minimum) are the last group's, never usable. */
static int visco_groups_make(const mft_contact *c, size_t lo, size_t hi, const double *xs,
                             size_t m, int t, visco_groups *vg) {
    for (int g = 0; g < vg->count; ++g) {
        vg->samples += vg->group[g].group_samples;
        vg->proxies += vg->group[g].proxies;
    }
    vg->count = 0;
    const size_t n = hi - lo;
    const size_t min = c->group_min > CLUSTER_V ? c->group_min : CLUSTER_V + 1;
    if (m < 2 || n < min) return 0;
    const double span = c->group_span * fabs(xs[0] - xs[m - 1]) / (double)(m - 1);
    /* u ≈ the release less a: too few contacts a span by their releases (with a margin of 2,
     * the pull-off's zoom grids nearly always) is none, before the fit */
    double release_lo = INFINITY, release_hi = -INFINITY;
    for (size_t i = lo; i < hi; ++i) {
        release_lo = fmin(release_lo, c->release_m[i]);
        release_hi = fmax(release_hi, c->release_m[i]);
    }
    if (!(2.0 * (double)n * span >= (double)min * (release_hi - release_lo))) return 0;
    /* b: the least-squares slope of release − g on ln R */
    double mean_t = 0.0, mean_y = 0.0;
    for (size_t i = lo; i < hi; ++i) {
        vg->t[i - lo] = log(c->radius_m[i]);
        mean_t += vg->t[i - lo];
        mean_y += c->release_m[i] - c->gap_m[i];
    }
    mean_t /= (double)n;
    mean_y /= (double)n;
    double stt = 0.0, sty = 0.0;
    for (size_t i = lo; i < hi; ++i) {
        const double dt = vg->t[i - lo] - mean_t;
        stt += dt * dt;
        sty += dt * (c->release_m[i] - c->gap_m[i] - mean_y);
    }
    vg->slope_m = stt > 0.0 ? sty / stt : 0.0;
    double u_lo = INFINITY, u_hi = -INFINITY;
    for (size_t i = lo; i < hi; ++i) {
        const double u = c->gap_m[i] + vg->slope_m * vg->t[i - lo];
        vg->keys[i - lo] = (sort_key){u, i};
        u_lo = fmin(u_lo, u);
        u_hi = fmax(u_hi, u);
    }
    /* too few contacts a span on average: none */
    if (!(span > 0.0) || !((double)n * span >= (double)min * (u_hi - u_lo))) return 0;
    sort_keys_with(vg->keys, vg->keys_tmp, n);
    int groups = 0;
    size_t loose = 0;
    for (size_t p0 = 0, p1; p0 < n; p0 = p1) {
        for (p1 = p0 + 1; p1 < n && vg->keys[p1].value - vg->keys[p0].value <= span; ++p1) {}
        const int id = p1 - p0 >= min && groups + 1 < vg->capacity ? groups++ : -1;
        loose += id < 0 ? p1 - p0 : 0;
        if (id >= 0) vg->group[id].width_m = vg->keys[p1 - 1].value - vg->keys[p0].value;
        for (size_t p = p0; p < p1; ++p) vg->id[vg->keys[p].index - lo] = id;
    }
    if (groups == 0) return 0;
    vg->count = groups + (loose > 0);
    for (int g = 0; g < vg->count; ++g) {
        visco_cluster *vc = &vg->group[g];
        vc->member_count = 0;
        vc->release_lo_m = INFINITY;
        vc->release_hi_m = -INFINITY;
        vc->group_samples = vc->proxies = 0;
        vc->state = g < groups ? 0 : -1;
        vc->groups = vg;
        vc->lo = lo;
        vc->hi = hi;
    }
    for (size_t i = lo; i < hi; ++i) {
        const int id = vg->id[i - lo];
        vg->group[id < 0 ? groups : id].member_count += 1;
    }
    size_t at = 0;
    for (int g = 0; g < vg->count; ++g) {
        vg->group[g].members = vg->members + at;
        at += vg->group[g].member_count;
        vg->group[g].member_count = 0;
    }
    for (size_t i = lo; i < hi; ++i) { /* ascending in each group: the paths' order in memory */
        const int id = vg->id[i - lo];
        visco_cluster *vc = &vg->group[id < 0 ? groups : id];
        ((size_t *)vc->members)[vc->member_count++] = i;
        vc->release_lo_m = fmin(vc->release_lo_m, c->release_m[i]);
        vc->release_hi_m = fmax(vc->release_hi_m, c->release_m[i]);
    }
    vg->thread = t;
    return 1;
}

/* Whether cluster vc may stand for its contacts at approach x: a block's always (prepared
 * with it); a release group once prepared, which it is (once) when x is its reach above its
 * contacts' releases (its virtual ones are known only then). */
static int visco_cluster_ready(const mft_contact *c, visco_cluster *vc, double x) {
    if (vc->members == NULL) return 1;
    if (vc->state == 0 && x > vc->release_hi_m &&
        x - vc->release_hi_m >= VISCO_CLUSTER_REACH * vc->width_m)
        vc->state = visco_group_prepare(c, vc->groups, vc) ? 1 : -1;
    return vc->state == 1;
}

/* The cluster's weighted sum at the points x[0 .. count) (monotone), into v (zeroed here). */
static void visco_cluster_values(const mft_contact *c, const visco_cluster *vc, const double *x,
                                 int count, totals *v) {
    for (int q = 0; q < count; ++q) v[q] = (totals){0.0, 0.0, 0.0, 0};
    for (int vi = 0; vi < CLUSTER_V; ++vi) {
        const double w = vc->w[vi];
        if (w == 0.0) continue;
        const int k = vi % CLUSTER_QR;
        const mft__path_view pv = visco_cluster_view(c, vc, vi);
        mft__path_cursor cursor = {0};
        for (int q = 0; q < count; ++q) {
            const double d_bar = (x[q] - vc->g_m[vi]) / vc->delta0_m[k];
            const double a_bar = mft__path_view_a_bar_at(&pv, d_bar, &cursor);
            const double a_m = vc->a0_m[k] * a_bar;
            v[q].F += w * vc->F0_N[k] * mft_jkr_load_bar(a_bar, d_bar);
            v[q].A += w * MFT__PI * a_m * a_m;
            v[q].L += w * 2.0 * MFT__PI * a_m;
        }
    }
}

/* Whether every contact of the cluster is attached at x, VISCO_CLUSTER_REACH of its width (of
 * gaps, or a group's of u) above every real and virtual release. */
static int visco_cluster_far(const visco_cluster *vc, double x) {
    return x > vc->release_hi_m && x - vc->detach_hi_m >= VISCO_CLUSTER_REACH * vc->width_m;
}

/* The cluster's contact p of member_count. */
static size_t visco_cluster_member(const visco_cluster *vc, size_t p) {
    return vc->members != NULL ? vc->members[p] : vc->lo + p;
}

/* Whether the cluster's value at x (*value) is its contacts' own sum there to tol of its size;
 * a point at or above one where it passed is not checked again (see visco_cluster_proxy). */
static int visco_cluster_checked(const mft_contact *c, visco_cluster *vc, double x,
                                 const totals *value, double tol) {
    if (x >= vc->checked_m) return 1;
    totals exact = {0.0, 0.0, 0.0, 0};
    double size[3] = {0.0, 0.0, 0.0};
    size_t hint = 0; /* the contact before's interval: neighbours' paths are alike */
    for (size_t p = 0; p < vc->member_count; ++p) {
        const size_t i = visco_cluster_member(vc, p);
        if (p + PATH_PREFETCH < vc->member_count)
            prefetch_path(c, visco_cluster_member(vc, p + PATH_PREFETCH), hint);
        walker w = {.cursor = {.k = hint}, .v = path_of(c, i)};
        totals one = {0.0, 0.0, 0.0, 0};
        walk_contact(c, BRANCH_VISCOELASTIC, i, &w, &x, 1, &one);
        hint = w.cursor.k;
        exact.F += one.F;
        exact.A += one.A;
        exact.L += one.L;
        size[0] += fabs(one.F);
        size[1] += one.A;
        size[2] += one.L;
    }
    if (!(fabs(exact.F - value->F) <= tol * size[0] && fabs(exact.A - value->A) <= tol * size[1] &&
          fabs(exact.L - value->L) <= tol * size[2]))
        return 0;
    vc->checked_m = x;
    return 1;
}

/* Whether the cluster may stand for its contacts on [x0, x1] (see above); its values at the
 * Lobatto points pts into v. */
static int visco_cluster_proxy(const mft_contact *c, visco_cluster *vc, double x0,
                               double x1, const double *pts, int start_singular,
                               double tail_tol, const double *last_w, const double *before_w,
                               totals *v) {
    const double mid = 0.5 * (x0 + x1), half = 0.5 * fabs(x1 - x0);
    if (!visco_cluster_ready(c, vc, fmin(x0, x1)) || !visco_cluster_far(vc, fmin(x0, x1)))
        return 0;
    for (int vi = 0; vi < CLUSTER_V; ++vi) {
        if (vc->w[vi] == 0.0) continue;
        const int k = vi % CLUSTER_QR;
        const double d0 = vc->delta0_m[k];
        const double centre = (mid - vc->g_m[vi]) / d0;
        if (!outside_ellipse(vc->detach_bar[vi], 0.0, centre, half / d0, PROXY_RHO) ||
            (start_singular &&
             !outside_ellipse(vc->start_bar[vi], 0.0, centre, half / d0, PROXY_RHO)))
            return 0;
    }
    visco_cluster_values(c, vc, pts, PROXY_DEGREE + 1, v);
    if (!tail_small(v, last_w, before_w, tail_tol)) return 0;
    /* the check: at the end nearest the releases, where the interpolation in g is worst, the
     * contacts' own sum (a second point, the middle, cost 1 s more at 10^6 caps: each contact's
     * evaluation there starts a cursor afresh). A stretch wholly above a point where the check
     * passed is farther from every release, the nearest singularity in g (a contact's
     * detachment, x − g = δ̄_d δ0, recedes as x rises): it is not checked again (the cluster
     * walks its samples upwards, cover). */
    const int q = x0 < x1 ? 0 : PROXY_DEGREE;
    if (!visco_cluster_checked(c, vc, pts[q], &v[q], tail_tol)) return 0;
    vc->proxies += 1;
    return 1;
}

/* What cover walks over the samples: contact i (with its walker) or, ct not NULL, a block's
 * cluster tree, or, vc not NULL, a block's viscoelastic cluster or one of its release groups. */
typedef struct {
    size_t i;
    walker *w;
    const cluster_tree *ct;
    visco_cluster *vc; /* its thread's */
} subject;

static int subject_touches(const chunk_walk *cw, const subject *s, double x) {
    if (s->vc != NULL) return x > s->vc->release_lo_m;
    return s->ct != NULL ? s->ct->nodes[0].e_lo <= x : in_contact(cw->c, cw->b, s->i, x);
}

/* Whether the subject's contribution on [x0, x1] may be proxied; then its values at the
 * Lobatto points into v and its contacts into *contacts. */
static int subject_proxy(const chunk_walk *cw, const subject *s, double x0, double x1,
                         totals *v, size_t *contacts) {
    const mft_contact *c = cw->c;
    double pts[PROXY_DEGREE + 1];
    if (s->vc != NULL) {
        lobatto_points(cw, x0, x1, pts);
        *contacts = s->vc->member_count;
        return visco_cluster_proxy(c, s->vc, x0, x1, pts, cw->start_singular, cw->tail_tol,
                                   cw->last_w, cw->before_w, v);
    }
    if (s->ct != NULL) {
        const cluster_node *root = &s->ct->nodes[0];
        const double xn = fmin(x0, x1);
        if (!(root->e_hi <= xn && cluster_separated(s->ct, cw->b, root, xn) &&
              cluster_plausible(s->ct, cw->b, root, x0, x1)))
            return 0;
        lobatto_points(cw, x0, x1, pts);
        for (int k = 0; k <= PROXY_DEGREE; ++k) {
            double f[3];
            cluster_values(c, cw->b, s->ct, root, pts[k], f);
            v[k] = (totals){f[0], f[1], f[2], 0};
        }
        *contacts = root->hi - root->lo;
        return tail_small(v, cw->last_w, cw->before_w, cw->tail_tol);
    }
    if (!(in_contact(c, cw->b, s->i, fmin(x0, x1)) &&
          proxy_plausible(c, cw->b, s->i, x0, x1, cw->start_singular, cw->rho)))
        return 0;
    lobatto_points(cw, x0, x1, pts);
    for (int k = 0; k <= PROXY_DEGREE; ++k) v[k] = (totals){0.0, 0.0, 0.0, 0};
    walk_contact(c, cw->b, s->i, s->w, pts, PROXY_DEGREE + 1, v);
    *contacts = 1;
    return v[0].N == 1 && v[PROXY_DEGREE].N == 1 &&
           tail_small(v, cw->last_w, cw->before_w, cw->tail_tol);
}

static void cover(chunk_walk *cw, const subject *s, size_t ja, size_t jb, int node);

/* Whether a stretch [x0, x1] the subject could not be proxied on is worth splitting for it: for
 * a viscoelastic cluster only when a part of it is far above the releases (the rest goes to its
 * groups or contacts from this node on, as they would go without it). */
static int subject_splits(const chunk_walk *cw, const subject *s, double x0, double x1) {
    return s->vc == NULL ||
           (visco_cluster_ready(cw->c, s->vc, fmax(x0, x1)) && visco_cluster_far(s->vc, fmax(x0, x1)));
}

/* The cluster's contacts one by one on samples [ja, jb), each as cover takes it. */
static void cover_members(chunk_walk *cw, const visco_cluster *vc, size_t ja, size_t jb,
                          int node) {
    size_t hint = 0; /* as in visco_cluster_checked */
    for (size_t p = 0; p < vc->member_count; ++p) {
        const size_t i = visco_cluster_member(vc, p);
        if (p + PATH_PREFETCH < vc->member_count)
            prefetch_path(cw->c, visco_cluster_member(vc, p + PATH_PREFETCH), hint);
        walker w = {.cursor = {.k = hint}, .v = path_of(cw->c, i)};
        const subject one = {i, &w, NULL, NULL};
        cover(cw, &one, ja, jb, node);
        hint = w.cursor.k;
    }
}

/* Release group vc on samples [ja, jb): its weighted virtual contacts at the samples where it is
 * far above its releases (a prefix or a suffix), when there are fewer of them than its contacts'
 * proxies would take and its check passes there; its contacts directly at the others. 0 when it
 * does not (its contacts then take them all). */
static int group_direct(chunk_walk *cw, visco_cluster *vc, size_t ja, size_t jb) {
    const double *xs = cw->xs;
    const int down = xs[jb - 1] < xs[ja];
    size_t fa = ja, fb = jb; /* the far ones */
    if (down)
        for (fb = ja; fb < jb && visco_cluster_far(vc, xs[fb]); ++fb) {}
    else
        for (fa = jb; fa > ja && visco_cluster_far(vc, xs[fa - 1]); --fa) {}
    const size_t count = fb - fa;
    if (count == 0 ||
        count * (size_t)vc->weights > (size_t)(PROXY_DEGREE + 1) * vc->member_count)
        return 0;
    totals v[SAMPLE_CHUNK];
    visco_cluster_values(cw->c, vc, xs + fa, (int)count, v);
    const size_t lowest = down ? count - 1 : 0;
    if (!visco_cluster_checked(cw->c, vc, xs[fa + lowest], &v[lowest], cw->tail_tol)) return 0;
    for (size_t q = 0; q < count; ++q) {
        totals *t = &cw->acc[fa + q - cw->j0];
        t->F += v[q].F;
        t->A += v[q].A;
        t->L += v[q].L;
        t->N += vc->member_count;
    }
    vc->group_samples += count;
    if (fa > ja) cover_members(cw, vc, ja, fa, -1);
    if (fb < jb) cover_members(cw, vc, fb, jb, -1);
    return 1;
}

/* The subject on samples [ja, jb) at tree node `node`, not proxied: a contact directly, a
 * cluster tree by its nodes, a viscoelastic cluster by its contacts (each as cover takes it). */
static void subject_direct(chunk_walk *cw, const subject *s, size_t ja, size_t jb, int node) {
    visco_cluster *vc = s->vc;
    if (vc != NULL) {
        if (vc->members == NULL && vc->groups != NULL) { /* a block's: by its groups */
            for (int g = 0; g < vc->groups->count; ++g) {
                const subject group = {0, NULL, NULL, &vc->groups->group[g]};
                cover(cw, &group, ja, jb, node);
            }
            return;
        }
        if (vc->members != NULL && visco_cluster_ready(cw->c, vc, fmax(cw->xs[ja], cw->xs[jb - 1])) &&
            group_direct(cw, vc, ja, jb))
            return;
        cover_members(cw, vc, ja, jb, node);
        return;
    }
    totals *acc = cw->acc + (ja - cw->j0);
    if (s->ct == NULL) {
        walk_contact(cw->c, cw->b, s->i, s->w, cw->xs + ja, jb - ja, acc);
        return;
    }
    for (size_t j = ja; j < jb; ++j) cluster_at(cw->c, cw->b, s->ct, 0, cw->xs[j], &acc[j - ja]);
}

/* The subject on samples [ja, jb) of the chunk, tree node `node` (−1: below the tree). */
static void cover(chunk_walk *cw, const subject *s, size_t ja, size_t jb, int node) {
    const double x0 = cw->xs[ja], x1 = cw->xs[jb - 1];
    if (!subject_touches(cw, s, fmax(x0, x1))) return; /* out of contact throughout */
    if (node >= 0) {
        totals v[PROXY_DEGREE + 1];
        size_t contacts = 0;
        if (subject_proxy(cw, s, x0, x1, v, &contacts)) {
            proxy_sum *ps = &cw->proxies[node];
            for (int k = 0; k <= PROXY_DEGREE; ++k) {
                ps->at[k].F += v[k].F;
                ps->at[k].A += v[k].A;
                ps->at[k].L += v[k].L;
            }
            ps->contacts += contacts;
            return;
        }
        const size_t mid = ja + (jb - ja) / 2;
        if ((jb - ja >= 2 * PROXY_MIN_SAMPLES || node == 0) && subject_splits(cw, s, x0, x1)) {
            const int left = 2 * node + 1, right = 2 * node + 2;
            const int l_node = mid - ja >= PROXY_MIN_SAMPLES && left < PROXY_NODES ? left : -1;
            const int r_node = jb - mid >= PROXY_MIN_SAMPLES && right < PROXY_NODES ? right : -1;
            /* in sample order (a contact's cursor moves on), a viscoelastic cluster from the
             * lowest approach up (its checks); a sample's sum is the same either way */
            if (s->vc != NULL && x1 < x0) {
                cover(cw, s, mid, jb, r_node);
                cover(cw, s, ja, mid, l_node);
            } else {
                cover(cw, s, ja, mid, l_node);
                cover(cw, s, mid, jb, r_node);
            }
            return;
        }
    }
    subject_direct(cw, s, ja, jb, node);
}

/* The tree node `node` on samples [ja, jb): its proxied contacts' interpolant at each sample
 * (barycentric Lagrange form on the Lobatto points, weights (−1)^k, halved at the ends). */
static void add_proxies(const chunk_walk *cw, size_t ja, size_t jb, int node) {
    if (node >= PROXY_NODES) return;
    const size_t mid = ja + (jb - ja) / 2;
    if (jb - ja >= 2 * PROXY_MIN_SAMPLES || node == 0) {
        if (mid - ja >= PROXY_MIN_SAMPLES) add_proxies(cw, ja, mid, 2 * node + 1);
        if (jb - mid >= PROXY_MIN_SAMPLES) add_proxies(cw, mid, jb, 2 * node + 2);
    }
    const proxy_sum *ps = &cw->proxies[node];
    if (ps->contacts == 0) return;
    double pts[PROXY_DEGREE + 1];
    lobatto_points(cw, cw->xs[ja], cw->xs[jb - 1], pts);
    for (size_t j = ja; j < jb; ++j) {
        totals *t = &cw->acc[j - cw->j0];
        const double x = cw->xs[j];
        double num[3] = {0.0, 0.0, 0.0}, den = 0.0;
        int exact = -1;
        for (int k = 0; k <= PROXY_DEGREE; ++k) {
            if (x == pts[k]) {
                exact = k;
                break;
            }
            const double wk = cw->bary_w[k] / (x - pts[k]);
            num[0] += wk * ps->at[k].F;
            num[1] += wk * ps->at[k].A;
            num[2] += wk * ps->at[k].L;
            den += wk;
        }
        if (exact >= 0) {
            t->F += ps->at[exact].F;
            t->A += ps->at[exact].A;
            t->L += ps->at[exact].L;
        } else {
            t->F += num[0] / den;
            t->A += num[1] / den;
            t->L += num[2] / den;
        }
        t->N += ps->contacts;
    }
}

/* Chunk blk of the samples xs[0 .. m) into own block lb's partials: the block's contacts one by
 * one or, ct not NULL, its cluster tree, or, vc not NULL, its viscoelastic cluster. */
static void sum_chunk(const mft_contact *c, enum branch b, const double *xs, size_t m, size_t lb,
                      size_t blk, const cluster_tree *ct, visco_cluster *vc) {
    const size_t n = b == BRANCH_LOADING ? c->count : c->active;
    const size_t j0 = blk * SAMPLE_CHUNK;
    const size_t j1 = j0 + SAMPLE_CHUNK < m ? j0 + SAMPLE_CHUNK : m;
    double *part = c->partials + lb * 4 * m;
    totals acc[SAMPLE_CHUNK];
    proxy_sum proxies[PROXY_NODES];
    memset(proxies, 0, sizeof proxies);
    for (size_t j = j0; j < j1; ++j) acc[j - j0] = (totals){0.0, 0.0, 0.0, 0};
    const double tail_tol =
        b == BRANCH_VISCOELASTIC
            ? fmax(PROXY_TOL, PROXY_PATH_FACTOR * (c->tol > 0.0 ? c->tol : MFT_MULLER_DEFAULT_TOLERANCE))
            : PROXY_TOL;
    const int start_singular =
        mft__muller_law_make(c->material.gent_schultz_n, 1.0, c->tol).int_exponent == 0;
    /* a contact's proxies ask their tolerance's ellipse; the viscoelastic clusters' keep
     * PROXY_RHO (reaching nearer the releases, they missed the direct sums, the seventh
     * session's trials) */
    chunk_walk cw = {c, b, xs, j0, acc, proxies, tail_tol, proxy_rho(tail_tol), start_singular,
                     {0}, {0}, {0}, {0}};
    lobatto_cosines(PROXY_DEGREE + 1, cw.cos_k);
    for (int k = 0; k <= PROXY_DEGREE; ++k) {
        const double w = (k & 1 ? -1.0 : 1.0) * (k == 0 || k == PROXY_DEGREE ? 0.5 : 1.0);
        cw.bary_w[k] = w;
        cw.last_w[k] = w / PROXY_DEGREE;
        cw.before_w[k] = 2.0 * w * cw.cos_k[k] / PROXY_DEGREE;
    }
    const int tree = j1 - j0 >= PROXY_MIN_SAMPLES && !c->direct_samples ? 0 : -1;
    if (ct != NULL || vc != NULL) {
        const subject s = {0, NULL, ct, vc};
        cover(&cw, &s, j0, j1, tree);
    } else {
        size_t lo, hi;
        block_range(c, lb, n, &lo, &hi);
        size_t hint = 0; /* as in visco_cluster_proxy's check */
        for (size_t i = lo; i < hi; ++i) {
            walker w = {.cursor = {.k = hint}};
            if (b == BRANCH_VISCOELASTIC) {
                if (i + PATH_PREFETCH < hi) prefetch_path(c, i + PATH_PREFETCH, hint);
                w.v = path_of(c, i);
            }
            const subject s = {i, &w, NULL, NULL};
            cover(&cw, &s, j0, j1, tree);
            hint = w.cursor.k;
        }
    }
    if (tree == 0) add_proxies(&cw, j0, j1, 0);
    for (size_t j = j0; j < j1; ++j) totals_to_vector(acc[j - j0], part + 4 * j);
}

/* Own block lb's viscoelastic samples on thread t: by its cluster where it makes one (0 then),
 * else, with all_chunks, chunk by chunk; returns whether the block is clustered. */
static int sample_visco_block(const mft_contact *c, const double *xs, size_t m, size_t lb,
                              int t, int all_chunks) {
    if (m == 0) return 0;
    const size_t chunks = (m + SAMPLE_CHUNK - 1) / SAMPLE_CHUNK;
    size_t lo, hi;
    block_range(c, lb, c->active, &lo, &hi);
    /* fewer samples than a proxy's stretch: a cluster could stand for none */
    visco_cluster *vc = &c->visco_clusters[t];
    const double x_top = fmax(xs[0], xs[m - 1]);
    const int clustered =
        m >= PROXY_MIN_SAMPLES && visco_cluster_prepare(c, lb, lo, hi, x_top, t, vc);
    if (clustered && visco_groups_make(c, lo, hi, xs, m, t, &c->visco_groups[t]))
        vc->groups = &c->visco_groups[t];
    /* the chunks from the lowest approach up (the cluster's checks, cover) */
    const int down = xs[m - 1] < xs[0];
    for (size_t q = 0; (clustered || all_chunks) && q < chunks; ++q)
        sum_chunk(c, BRANCH_VISCOELASTIC, xs, m, lb, down ? chunks - 1 - q : q, NULL,
                  clustered ? vc : NULL);
    return clustered;
}

static void sample_partials(const mft_contact *c, enum branch b, const double *xs, size_t m,
                            size_t lb0, size_t lb1) {
    if (m == 0) return;
    const size_t chunks = (m + SAMPLE_CHUNK - 1) / SAMPLE_CHUNK;
    const size_t n = b == BRANCH_LOADING ? c->count : c->active;
    const long blocks = (long)(lb1 - lb0);
    /* clustered blocks: one task each, its tree built once (in the thread's work tree) */
#pragma omp parallel for schedule(dynamic, 1) if (blocks > 1)
    for (long k = 0; k < blocks; ++k) {
        const size_t lb = lb0 + (size_t)k;
        size_t lo, hi;
        double r_lo = 0.0, r_hi = 0.0;
        block_range(c, lb, n, &lo, &hi);
        const int t = mft__thread_index();
        if (b == BRANCH_VISCOELASTIC) {
            c->clustered[lb] = (unsigned char)sample_visco_block(c, xs, m, lb, t, 0);
            continue;
        }
        c->clustered[lb] = (unsigned char)cluster_worth(c, b, lo, hi, xs, m, &r_lo, &r_hi);
        if (!c->clustered[lb]) continue;
        cluster_tree *ct = &c->clusters[t];
        cluster_prepare(c, b, lo, hi, r_lo, r_hi, ct);
        for (size_t blk = 0; blk < chunks; ++blk) sum_chunk(c, b, xs, m, lb, blk, ct, NULL);
    }
    /* the others: one task per (block, chunk) */
    const long tasks = blocks * (long)chunks;
#pragma omp parallel for schedule(dynamic, 1)
    for (long task = 0; task < tasks; ++task) {
        const size_t lb = lb0 + (size_t)task / chunks, blk = (size_t)task % chunks;
        if (!c->clustered[lb]) sum_chunk(c, b, xs, m, lb, blk, NULL, NULL);
    }
}

/* Own blocks the last sampling summed by clusters. */
static size_t clustered_blocks(const mft_contact *c) {
    size_t k = 0;
    for (size_t lb = 0; lb < own_blocks(c); ++lb) k += c->clustered[lb];
    return k;
}

static void sample_sums(const mft_contact *c, size_t m, totals *out) {
    sum_blocks(c, c->partials, 4 * m, c->reduced);
    for (size_t j = 0; j < m; ++j) out[j] = totals_from_vector(c->reduced + 4 * j);
}

static void totals_at_samples(const mft_contact *c, enum branch b, const double *xs, size_t m,
                              totals *out) {
    sample_partials(c, b, xs, m, 0, own_blocks(c));
    sample_sums(c, m, out);
}

/* ---- loading --------------------------------------------------------------------------- */

typedef struct {
    const mft_contact *c;
    size_t limit;
    double target_N;
} load_target;

static double load_excess(double delta_m, void *vp) {
    const load_target *lt = vp;
    return totals_at(lt->c, BRANCH_LOADING, delta_m, lt->limit).F - lt->target_N;
}

/* A root of load_excess on [lo, hi] (sign change bracketed), by Brent's method. */
static int brent_root(gsl_root_fsolver *solver, load_target *lt, double lo, double hi, double *x) {
    gsl_function fn = {load_excess, lt};
    if (gsl_root_fsolver_set(solver, &fn, lo, hi) != GSL_SUCCESS) return 0;
    *x = 0.5 * (lo + hi);
    for (int it = 0; it < ROOT_MAX_ITER; ++it) {
        if (gsl_root_fsolver_iterate(solver) != GSL_SUCCESS) return 0;
        *x = gsl_root_fsolver_root(solver);
        if (gsl_root_test_interval(gsl_root_fsolver_x_lower(solver),
                                   gsl_root_fsolver_x_upper(solver), 0.0, 1e-15) == GSL_SUCCESS)
            break;
    }
    return 1;
}

/* Index of the last asperity with g <= x (gaps sorted). */
static size_t last_touching(const mft_contact *c, double x) {
    size_t lo = 0, hi = c->count; /* answer in [lo, hi) */
    while (hi - lo > 1) {
        const size_t mid = lo + (hi - lo) / 2;
        if (c->gap_m[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* Contact i's equilibrium load at approach x (>= g_i). */
static double load_at(const mft_contact *c, size_t i, double x) {
    const double d_bar = (x - c->gap_m[i]) / c->delta0_m[i];
    return c->F0_N[i] * mft_jkr_load_bar(jkr_a_bar(c, d_bar), d_bar);
}

/* Upper bound of the equilibrium load over the contact intervals ja .. jb (Δ from g_ja to
 * right): each contact's load grows with Δ, so the contacts touching at g_ja contribute at
 * most their load at right, and those jumping in later at most max(0, their load at right). */
static double load_bound(const mft_contact *c, size_t ja, size_t jb, double right) {
    const long blocks = (long)own_blocks(c);
#pragma omp parallel for schedule(dynamic, 1) if (blocks > 1)
    for (long lb = 0; lb < blocks; ++lb) {
        size_t lo, hi;
        block_range(c, (size_t)lb, jb + 1, &lo, &hi);
        double U = 0.0;
        for (size_t i = lo; i < hi; ++i) {
            const double F = load_at(c, i, right);
            U += i <= ja ? F : fmax(F, 0.0);
        }
        c->partials[lb] = U;
    }
    double U;
    sum_blocks(c, c->partials, 1, &U);
    return U;
}

/* The first contact interval in ja .. jb whose load reaches the target (interval j: Δ in
 * [g_j, g_{j+1}), contacts 0 .. j; interval K ends at x, a known crossing), or SIZE_MAX.
 * Ranges whose bound stays below the target are discarded whole; the rest are halved. */
static size_t first_interval(const mft_contact *c, size_t ja, size_t jb, size_t K, double x,
                             double target) {
    const double right = jb == K ? x : c->gap_m[jb + 1];
    if (load_bound(c, ja, jb, right) < target) return SIZE_MAX;
    if (ja == jb) {
        load_target lt = {c, ja + 1, target};
        return load_excess(right, &lt) >= 0.0 ? ja : SIZE_MAX;
    }
    const size_t m = ja + (jb - ja) / 2;
    const size_t left = first_interval(c, ja, m, K, x, target);
    return left != SIZE_MAX ? left : first_interval(c, m + 1, jb, K, x, target);
}

/* The first contact interval in 0 .. K − 1 whose load reaches the target, or SIZE_MAX (interval
 * K ends at x, a known crossing). The first crossing is usually within a few intervals of x, and
 * a range's bound costs an evaluation of every contact up to its end: bisecting [0, K] from the
 * top bounded about 2 log2 K ranges ending near K. Here windows of 1, 2, 4, ... intervals going
 * left from K − 1 tile the range, each bounded once (about log2 K bounds), and those whose bound
 * reaches the target are searched, leftmost first: the same interval, in half the bounds. */
#define MAX_WINDOWS 64 /* > log2 of any count of asperities */

/* The slope of contact i's chord from its jump-in (g_i, F̄ = −8/9) to x (0 at x = g_i). */
static double chord_slope(const mft_contact *c, size_t i, double x, double F) {
    const double run = x - c->gap_m[i];
    return run > 0.0 ? (F - c->F0_N[i] * MFT_JKR_F_JUMP_IN) / run : 0.0;
}

/* Upper bounds of load_bound over every window [lo_w, hi_w] (tiling [0, K − 1] leftwards from
 * K − 1) from one evaluation of each contact at x, the known crossing: 0 if the block vectors
 * are too narrow for them. The equilibrium load of a contact is convex in Δ from its jump-in
 * on (dF̄/dδ̄ = 6s²(2s³ − 1)/(6s³ − 1) with s = ā^(1/2) rises with s: its derivative has the
 * sign of 12s⁶ − 2s³ + 1 > 0), so below x it lies under its chord from (g_i, −8/9 F0_i):
 * F_i(r) <= F_i(x) + (r − x) B_i for r in [g_i, x], and F_i(r) <= F_i(x) (it rises). A window's
 * bound is then sums up to its ends, from per-window sums: those windows far below x are
 * excluded without the exact bound's pass over their contacts (at 10^6 caps all 20 of them),
 * and the search (first_interval) is the same. A margin of 1e-12 of the sums' magnitudes covers
 * their rounding. */
#define CHORD_FIELDS 4 /* Σ F_i(x), Σ B_i, Σ max(F_i(x), 0), Σ |F_i(x)| */
static int chord_bounds(const mft_contact *c, size_t K, double x, const size_t *lo_w,
                        const size_t *hi_w, int windows, double *bound) {
    const size_t width = CHORD_FIELDS * (size_t)windows;
    if (windows == 0 || width > c->vector_width) return 0;
    const long blocks = (long)own_blocks(c);
#pragma omp parallel for schedule(dynamic, 1) if (blocks > 1)
    for (long lb = 0; lb < blocks; ++lb) {
        size_t lo, hi;
        block_range(c, (size_t)lb, K, &lo, &hi);
        double *v = c->partials + (size_t)lb * width;
        for (size_t q = 0; q < width; ++q) v[q] = 0.0;
        for (int w = 0; w < windows; ++w) {
            const size_t a = lo_w[w] > lo ? lo_w[w] : lo, b = hi_w[w] + 1 < hi ? hi_w[w] + 1 : hi;
            double *vw = v + CHORD_FIELDS * (size_t)w;
            for (size_t i = a; i < b; ++i) {
                const double F = load_at(c, i, x);
                vw[0] += F;
                vw[1] += chord_slope(c, i, x, F);
                vw[2] += fmax(F, 0.0);
                vw[3] += fabs(F);
            }
        }
    }
    double sums[CHORD_FIELDS * MAX_WINDOWS];
    sum_blocks(c, c->partials, width, sums);
    double magnitude = 0.0;
    for (int w = 0; w < windows; ++w) magnitude += sums[CHORD_FIELDS * w + 3];
    /* the contacts up to and including window w's first: those of the windows left of it
     * (PF, PB) and that contact itself; the window's others count max(F_i(x), 0) */
    double PF = 0.0, PB = 0.0;
    for (int w = windows - 1; w >= 0; --w) {
        const double *sw = sums + CHORD_FIELDS * w;
        const double F = load_at(c, lo_w[w], x), B = chord_slope(c, lo_w[w], x, F);
        const double r = c->gap_m[hi_w[w] + 1]; /* the window's right end (<= x) */
        const double U = PF + F + (r - x) * (PB + B) + (sw[2] - fmax(F, 0.0));
        bound[w] = U + 1e-12 * (magnitude + fabs(r - x) * fabs(PB + B));
        PF += sw[0];
        PB += sw[1];
    }
    return 1;
}

static size_t first_interval_before(const mft_contact *c, size_t K, double x, double target) {
    size_t lo_w[MAX_WINDOWS], hi_w[MAX_WINDOWS];
    int windows = 0;
    for (size_t hi = K, size = 1; hi > 0 && windows < MAX_WINDOWS; size *= 2) {
        const size_t lo = hi > size ? hi - size : 0; /* the window [lo, hi − 1] */
        lo_w[windows] = lo;
        hi_w[windows++] = hi - 1;
        hi = lo;
    }
    double chord[MAX_WINDOWS];
    const int chords = chord_bounds(c, K, x, lo_w, hi_w, windows, chord);
    for (int w = windows - 1; w >= 0; --w) {
        if (chords && chord[w] < target) continue; /* below the target throughout */
        const size_t k = first_interval(c, lo_w[w], hi_w[w], K, x, target);
        if (k != SIZE_MAX) return k;
    }
    return SIZE_MAX;
}

/* The equilibrium load at Δ and its slope dF/dΔ over every asperity that touches there (the
 * search's passes: the load alone, with the slope, dF̄/dδ̄ = 6s²(2s³ − 1)/(6s³ − 1) for
 * s = ā^(1/2), finite from the jump-in on, where s³ >= 2/3). */
static void load_and_slope(const mft_contact *c, double delta_m, double *F, double *S) {
    const long blocks = (long)own_blocks(c);
#pragma omp parallel for schedule(dynamic, 1) if (blocks > 1)
    for (long lb = 0; lb < blocks; ++lb) {
        size_t lo, hi;
        block_range(c, (size_t)lb, c->count, &lo, &hi);
        double f = 0.0, k = 0.0;
        for (size_t i = lo; i < hi && c->gap_m[i] <= delta_m; ++i) {
            const double d_bar = (delta_m - c->gap_m[i]) / c->delta0_m[i];
            const double s = mft__jkr_s_from_table(c->jkr_table, d_bar), a_bar = s * s;
            const double s3 = a_bar * s;
            f += c->F0_N[i] * mft_jkr_load_bar(a_bar, d_bar);
            k += c->F0_N[i] * 6.0 * a_bar * (2.0 * s3 - 1.0) / (c->delta0_m[i] * (6.0 * s3 - 1.0));
        }
        c->partials[2 * lb] = f;
        c->partials[2 * lb + 1] = k;
    }
    double sums[2];
    sum_blocks(c, c->partials, 2, sums);
    *F = sums[0];
    *S = sums[1];
}

/* A crossing of target_N in (lo, hi], where F(lo) = F_lo < target <= F(hi) = F_hi (slopes S_lo,
 * S_hi): Newton's method from the right end. Between jump-ins the load is a sum of convex
 * functions (chord_bounds), so from the right Newton's iterates stay at or right of that
 * interval's crossing and converge to it quadratically. One that lands below the target
 * becomes the left end, and the next step bisects: it crossed a jump-in. Or it landed at the
 * crossing itself, where the sum's rounding (~1e-15 of it) puts it either side: below by at
 * most 1e-12 of the target, the next step is Newton's from the left, doubled (it lands a few
 * ulps right of the crossing), twice at most. Ends when a step from the right, or the
 * bracket, is below 1e-15 of Δ: the right end, where F >= target, to that precision (4
 * evaluations at 10^6 caps from the tangent's bracket, where the bisections after a landing
 * below by rounding made 11); 0 if it has not after ROOT_MAX_ITER evaluations (after the steps
 * from the left, every other one at least a bisection: unreachable for finite ends). */
static int newton_crossing(const mft_contact *c, double target, double lo, double F_lo,
                           double S_lo, double hi, double F_hi, double S_hi, double *x,
                           size_t *passes) {
    enum { FROM_RIGHT, FROM_LEFT, HALVE } step = FROM_RIGHT;
    int converged = 0, lefts = 0;
    for (int it = 0; it < ROOT_MAX_ITER; ++it) {
        double next = 0.5 * (lo + hi);
        int newton = 0; /* a step inside the bracket; else next halves it */
        if (step == FROM_RIGHT && S_hi > 0.0) {
            const double n = hi - (F_hi - target) / S_hi;
            /* (tested before the bracket: a step below an ulp rounds to hi itself) */
            if (isfinite(n) && !(hi - n > 1e-15 * fabs(hi))) {
                converged = 1;
                break;
            }
            newton = n > lo && n < hi;
            if (newton) next = n;
        } else if (step == FROM_LEFT && S_lo > 0.0) {
            const double n = lo + 2.0 * (target - F_lo) / S_lo;
            newton = n > lo && n < hi;
            if (newton) next = n;
        }
        if (!newton && !(hi - next > 1e-15 * fabs(hi))) { /* the bracket below 1e-15 of Δ */
            converged = 1;
            break;
        }
        double F, S;
        load_and_slope(c, next, &F, &S);
        *passes += 1;
        if (F >= target) {
            hi = next;
            F_hi = F;
            S_hi = S;
            step = FROM_RIGHT;
        } else {
            lo = next;
            F_lo = F;
            S_lo = S;
            /* at the crossing, by the sum's rounding: from the left, twice at most and not twice
             * in a row; else bisected */
            const int rounding = target - F <= 1e-12 * fabs(target);
            if (rounding && step != FROM_LEFT && lefts < 2) {
                ++lefts;
                step = FROM_LEFT;
            } else {
                step = HALVE;
            }
        }
    }
    *x = hi;
    return converged && isfinite(hi);
}

/* A point where the load has reached the target, from x below it with load F and slope S:
 * the contacts touching at x are convex from their jump-ins on (chord_bounds), so their load
 * lies above its tangent, and each contact jumping in before t loads at least −8/9 F0_i. So the
 * load at t = x + (target − F + D)/S, D the jump-ins' drop Σ 8/9 F0_i over (x, t], is at least
 * the target (to rounding): t found by iterating on D until it no longer grows; NAN after 8
 * tries, or from limit on (the next doubling). At 10^6 caps t is 2e-4 of Δ right of the
 * crossing, where the next doubling was 1 Δ_max away: Newton's search from it is shorter. */
static double tangent_bracket(const mft_contact *c, double x, double F, double S,
                              double target, double limit) {
    const double deficit = target - F;
    if (!(S > 0.0 && deficit > 0.0)) return NAN;
    double drop = 0.0;
    size_t i = last_touching(c, x) + 1; /* the first contact jumping in after x */
    for (int k = 0; k < 8; ++k) {
        const double t = x + (deficit + drop) / S;
        if (!(t < limit)) return NAN;
        const double before = drop;
        for (; i < c->count && c->gap_m[i] <= t; ++i) drop -= c->F0_N[i] * MFT_JKR_F_JUMP_IN;
        if (drop == before) return t;
    }
    return NAN;
}

/* First Δ where the equilibrium load reaches target_N.
 *
 * F(Δ) increases between contact events and steps down by 8/9 F0_i when asperity i jumps in
 * at g_i, so a crossing of the whole function (newton_crossing) may not be the first one. The
 * first crossing lies in the first contact interval whose load reaches the target; ranges of
 * intervals are excluded with an upper bound of the load over them (chord_bounds, load_bound),
 * so only a few O(N) evaluations are made instead of one per interval (O(N²)). */
static mft_status first_approach_at_load(mft_contact *c, double target_N, double *out_m,
                                         mft_error *err) {
    gsl_root_fsolver *solver = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    if (solver == NULL) return mft__error_set(err, MFT_ERR_NOMEM, "contact: out of memory");
    mft_status status = MFT_OK;
    /* a bracket of some crossing: from the first touch, doubling, or once the tangent's
     * (tangent_bracket) when nearer than the next doubling */
    const double lo = c->gap_m[0];
    double step = c->delta0_m[0], hi = lo + step, F_hi, S_hi, below = lo;
    double F_below = NAN, S_below = NAN; /* at below, once it is not lo */
    int tangent_tried = 0;
    c->search_passes = 0;
    for (int it = 0;; ++it) {
        load_and_slope(c, hi, &F_hi, &S_hi);
        c->search_passes += 1;
        if (F_hi >= target_N) break;
        if (it > 400 || !isfinite(hi)) {
            status = mft__error_set(err, MFT_ERR_NUMERIC, "contact: load %g N not reached",
                                    target_N);
            goto done;
        }
        below = hi;
        F_below = F_hi;
        S_below = S_hi;
        const double t =
            tangent_tried ? NAN : tangent_bracket(c, hi, F_hi, S_hi, target_N, lo + 2.0 * step);
        if (t < lo + 2.0 * step) {
            tangent_tried = 1;
            hi = t;
        } else {
            step *= 2.0;
            hi = lo + step;
        }
    }
    double x, F_lo, S_lo;
    load_and_slope(c, lo, &F_lo, &S_lo);
    if (isnan(F_below)) { /* the first step reached the target */
        F_below = F_lo;
        S_below = S_lo;
    }
    if (F_lo >= target_N) {
        x = lo;
    } else if (!newton_crossing(c, target_N, below, F_below, S_below, hi, F_hi, S_hi, &x,
                                &c->search_passes)) {
        status = mft__error_set(err, MFT_ERR_NUMERIC,
                                "contact: the search for load %g N did not converge", target_N);
        goto done;
    }
    const size_t K = last_touching(c, x);
    size_t k = first_interval_before(c, K, x, target_N);
    if (k == SIZE_MAX) k = K; /* in x's own interval (reached at its end, x, at the latest) */
    /* the crossing inside interval k, with its contacts 0..k: in x's own interval, x itself
     * (newton_crossing's, at 1e-15 of Δ) unless the interval's start reaches the target */
    load_target lt = {c, k + 1, target_N};
    const double a = c->gap_m[k];
    const double b = k == K ? x : c->gap_m[k + 1];
    if (load_excess(a, &lt) >= 0.0)
        x = a;
    else if (k != K && b > a && load_excess(b, &lt) >= 0.0 && !brent_root(solver, &lt, a, b, &x))
        status = mft__error_set(err, MFT_ERR_NUMERIC, "contact: no bracket for load %g N",
                                target_N);
    *out_m = x;
done:
    gsl_root_fsolver_free(solver);
    return status;
}

static void curve_push(curve_buffer *cb, double delta_m, totals t) {
    if (cb->count >= cb->capacity) return; /* capacity is sized at create; never hit */
    const size_t k = cb->count++;
    cb->delta_m[k] = delta_m;
    cb->force_N[k] = t.F;
    cb->area_m2[k] = t.A;
    cb->contact_line_m[k] = t.L;
    cb->contacts[k] = t.N;
}

mft_status mft_contact_load(mft_contact *c, double max_load_N, mft_loading_result *out,
                            mft_error *err) {
    MFT__RETURN_IF(c == NULL || out == NULL, err, MFT_ERR_INVALID, "contact: NULL argument");
    MFT__RETURN_IF(!mft__is_positive(max_load_N), err, MFT_ERR_RANGE,
                   "contact: max_load = %g N must be finite and > 0", max_load_N);
    c->loaded = 0;
    c->unloaded = 0;
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    double delta_max = 0.0;
    const mft_status st = first_approach_at_load(c, max_load_N, &delta_max, err);
    gsl_set_error_handler(old);
    if (st != MFT_OK) return st;

    mft_loading_result r = {0};
    r.max_load_N = max_load_N;
    r.delta_max_m = delta_max;
    const totals t = totals_at(c, BRANCH_LOADING, delta_max, c->count);
    r.load_at_max_N = t.F;
    r.contacts_at_max = t.N;
    r.area_at_max_m2 = t.A;
    r.contact_line_at_max_m = t.L;
    c->active = t.N; /* sorted by gap: the first t.N asperities touch */
    const double P_in = mft_jkr_work_potential_bar(MFT_JKR_A_JUMP_IN);
    /* each contact's ā at Δ_max (an inversion to convergence: ~0.1 s at 10^6 caps on one
     * thread), in parallel; each block's sum in index order, so the same bits */
    const long blocks = (long)own_blocks(c);
#pragma omp parallel for schedule(static) if (blocks > 1)
    for (long lb = 0; lb < blocks; ++lb) {
        size_t lo, hi;
        block_range(c, (size_t)lb, c->active, &lo, &hi);
        double W = 0.0;
        for (size_t i = lo; i < hi; ++i) {
            const double d_bar = (delta_max - c->gap_m[i]) / c->delta0_m[i];
            c->a_max_bar[i] = mft_jkr_a_bar_from_delta_bar(d_bar);
            W += c->F0_N[i] * c->delta0_m[i] *
                 (mft_jkr_work_potential_bar(c->a_max_bar[i]) - P_in);
        }
        c->partials[lb] = W;
    }
    sum_blocks(c, c->partials, 1, &r.work_J);

    curve_buffer *cb = &c->load_curve;
    cb->count = 0;
    const size_t P = c->curve_points;
    for (size_t j = 0; j < P; ++j)
        c->sample_m[j] = j + 1 == P ? delta_max : delta_max * (double)j / (double)(P - 1);
    totals_at_samples(c, BRANCH_LOADING, c->sample_m, P, c->sample_totals);
    c->curve_clustered = clustered_blocks(c);
    for (size_t j = 0; j < P; ++j) curve_push(cb, c->sample_m[j], c->sample_totals[j]);
    c->loading = r;
    c->loaded = 1;
    *out = r;
    return MFT_OK;
}

mft_status mft_contact_probe(mft_contact *c, double load_N, mft_probe_result *out,
                             mft_error *err) {
    MFT__RETURN_IF(c == NULL || out == NULL, err, MFT_ERR_INVALID, "contact: NULL argument");
    MFT__RETURN_IF(!c->loaded, err, MFT_ERR_INVALID, "contact: probe before loading");
    MFT__RETURN_IF(!(isfinite(load_N) && load_N > 0.0 && load_N <= c->loading.max_load_N), err,
                   MFT_ERR_RANGE, "contact: probe load %g N must be in (0, max_load = %g N]",
                   load_N, c->loading.max_load_N);
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    double delta = 0.0;
    const mft_status st = first_approach_at_load(c, load_N, &delta, err);
    gsl_set_error_handler(old);
    if (st != MFT_OK) return st;
    const totals t = totals_at(c, BRANCH_LOADING, delta, c->count);
    mft_jkr_scales lens;
    MFT__TRY(mft_jkr_scales_compute(c->lens_radius_m, c->material.reduced_modulus_Pa,
                                    c->material.work_of_adhesion_J_m2, &lens));
    const double a_smooth = lens.a0_m * mft_jkr_a_bar_from_load_bar(load_N / lens.F0_N);
    *out = (mft_probe_result){load_N, delta, t.A, t.L, t.N, MFT__PI * a_smooth * a_smooth,
                              2.0 * MFT__PI * a_smooth};
    return MFT_OK;
}

/* ---- unloading ------------------------------------------------------------------------- */

/* ---- viscoelastic paths ----------------------------------------------------------------- */

/* Contact i's path, with its first node of phase A, as thread t's store holds it from offset
 * on: n of its nodes from node k0. */
static void stored_at(mft_contact *c, int t, size_t i, size_t offset, size_t n,
                      size_t switch_index, size_t k0) {
    c->path_offset[i] = offset;
    c->path_store[i] = t;
    c->path_count[i] = n;
    c->path_switch[i] = switch_index;
    c->path_base[i] = k0;
}

/* Appends nodes [k0, count) of a solved path to a thread's compact store (amortised growth: the
 * buffers are kept across unloadings) as contact i's path. */
static int store_path(mft_contact *c, int t, size_t i, const mft_muller_path *path, size_t k0) {
    mft__path_view v;
    mft__muller_path_view(path, &v);
    const size_t n = v.count - k0;
    size_t offset;
    if (!node_store_append(&c->stores[t], v.a + k0, v.d + k0, n, &offset)) return 0;
    stored_at(c, t, i, offset, n, v.switch_index, k0);
    return 1;
}

/* The state of one round of path integrations over this part's contacts: progress (integrations
 * done, reported about every 1 %), a stop asked by the progress callback, the first failure. */
typedef struct {
    size_t total, report_every, done, next_report;
    size_t batch; /* paths a thread counts at a time (path_round_batch) */
    int stop;
    size_t failed_at;
    mft_status failed_status;
} path_round;

#define PROGRESS_BATCH 256
static path_round path_round_start(size_t total) {
    const size_t every = total / 100 + 1;
    const size_t quarter = every / 4 > 0 ? every / 4 : 1;
    const size_t batch = quarter < PROGRESS_BATCH ? quarter : PROGRESS_BATCH;
    return (path_round){total, every, 0, every, batch, 0, SIZE_MAX, MFT_OK};
}

/* Counts `count` more integrations; whichever thread crosses the next mark reports, one at a
 * time, and a non-zero answer stops the round. */
static void path_round_count(mft_contact *c, path_round *pr, size_t count) {
    if (c->progress == NULL) return;
    size_t done_now, due;
#pragma omp atomic capture
    done_now = pr->done += count;
#pragma omp atomic read
    due = pr->next_report;
    if (done_now < due || done_now >= pr->total) return;
#pragma omp critical(mft_contact_progress)
    {
#pragma omp atomic read
        due = pr->next_report;
        if (done_now >= due) {
#pragma omp atomic write
            pr->next_report = done_now + pr->report_every;
            if (c->progress(done_now, pr->total, c->progress_user) != 0) {
#pragma omp atomic write
                pr->stop = 1;
            }
        }
    }
}

/* One more path done by this thread, of `done` not yet counted: counts them pr->batch at a
 * time (a counter both threads increment for every path cost 2 % of a 10^6-cap run; a
 * quarter of the reporting step at most, PROGRESS_BATCH); returns those still to count. */
static size_t path_round_batch(mft_contact *c, path_round *pr, size_t done) {
    if (++done < pr->batch) return done;
    path_round_count(c, pr, done);
    return 0;
}

static int path_round_stopping(const path_round *pr) {
    int stopping;
#pragma omp atomic read
    stopping = pr->stop;
    return stopping;
}

/* Keeps the failure of the lowest contact index, whatever the order of the threads. */
static void path_round_fail(const mft_contact *c, path_round *pr, size_t i, mft_status st, int t,
                            mft_error *err) {
#pragma omp critical(mft_contact_failure)
    if (i < pr->failed_at) {
#pragma omp atomic write
        pr->failed_at = i; /* (read atomically by stream_blocks) */
        pr->failed_status = st;
        mft__error_set(err, st, "contact: asperity at gap %g m: %s", c->gap_m[i],
                       st == MFT_ERR_NOMEM ? "out of memory for its path"
                                           : mft_muller_path_error(c->solvers[t]));
    }
}

/* Contact i's path integrated on thread t's solver to the first node below stop_bar. */
static mft_status integrate_until(const mft_contact *c, int t, size_t i, double stop_bar) {
    return mft__muller_path_solve_until(c->solvers[t], c->material.gent_schultz_n,
                                        c->muller_K[i], c->a_max_bar[i], start_bar(c, i), c->tol,
                                        stop_bar);
}

/* Contact i's Muller path on thread t's solver, from its equilibrium at Δ_max to detachment
 * or to the first node below δ̄ = stop_bar: from the table when there is one (integrated if
 * its interpolated nodes were not a path, which no check has met), else integrated. */
static mft_status solve_path(const mft_contact *c, int t, size_t i, double stop_bar) {
    if (c->table != NULL && mft__path_table_path(c->table, c->solvers[t], c->muller_K[i],
                                                 c->a_max_bar[i], start_bar(c, i),
                                                 stop_bar) == MFT_OK)
        return MFT_OK;
    return integrate_until(c, t, i, stop_bar);
}

/* The table of this unloading's paths, when its mode asks for one (see mft_paths_mode): for
 * the radii and starts of every contact at Δ_max (every part of a split cycle builds the same). */
static mft_status prepare_table(mft_contact *c, mft_error *err) {
    mft__path_table_free(c->table);
    c->table = NULL;
    memset(&c->table_info, 0, sizeof c->table_info);
    if (c->paths_mode == MFT_PATHS_DIRECT || c->active == 0) return MFT_OK;
    if (c->paths_mode == MFT_PATHS_AUTO && c->active < MFT_CONTACT_TABLE_CONTACTS) return MFT_OK;
    double r_lo = INFINITY, r_hi = 0.0, d_lo = INFINITY, d_hi = -INFINITY;
    for (size_t i = 0; i < c->active; ++i) {
        const double d_bar = start_bar(c, i);
        r_lo = fmin(r_lo, c->radius_m[i]);
        r_hi = fmax(r_hi, c->radius_m[i]);
        d_lo = fmin(d_lo, d_bar);
        d_hi = fmax(d_hi, d_bar);
    }
    /* K ∝ R^(−1/3); ā_s increases with δ̄_s (the same function as a_max_bar) */
    const double K_lo = mft_muller_K(&c->material, r_hi, c->beta);
    const double K_hi = mft_muller_K(&c->material, r_lo, c->beta);
    const double a_lo = mft_jkr_a_bar_from_delta_bar(d_lo), a_hi = mft_jkr_a_bar_from_delta_bar(d_hi);
    /* auto: only where the table's integrations (at 1/100 of the tolerance, ~1.8 times the
     * steps) are a small part of the ones it replaces */
    if (c->paths_mode == MFT_PATHS_AUTO &&
        (double)mft__path_table_paths(K_lo, K_hi, a_lo, a_hi) * TABLE_COST_SHARE > (double)c->active)
        return MFT_OK;
    const char *why = "";
    c->table = mft__path_table_build(c->material.gent_schultz_n, K_lo, K_hi,
                                     a_lo, a_hi, c->tol, c->solvers,
                                     c->threads, &c->table_info, &why);
    MFT__RETURN_IF(c->table == NULL && c->paths_mode == MFT_PATHS_TABULATED, err, MFT_ERR_RANGE,
                   "contact: the Muller paths cannot be tabulated: %s", why);
    return MFT_OK;
}

/* Release, work and steps of contact i from its path's summary. */
static void take_summary(mft_contact *c, size_t i, const mft_muller_summary *s) {
    c->release_m[i] = c->gap_m[i] + s->delta_bar_detach * c->delta0_m[i];
    c->path_work_bar[i] = s->work_bar;
    c->path_steps[i] = s->steps;
}

/* The first node of an integrated path's nodes d[0 .. count) that a window from keep_bar
 * down needs: the last one at or above keep_bar (a sample at or below it then falls between
 * two kept nodes). A table's window starts there already (mft__path_table_fill). */
static size_t window_start(const double *d, size_t count, double keep_bar) {
    size_t k0 = 0;
    while (k0 + 1 < count && d[k0 + 1] >= keep_bar) ++k0;
    return k0;
}

/* Contact i's path from the table, its nodes made in thread t's store itself rather than
 * copied there from the solver (the copy was ~3 % of a 10^6-cap viscoelastic unloading): from
 * its last node at or above keep_bar to its first below stop_bar (the whole path for +∞ and
 * −∞, a window around the pull-off else: keep_bracket), and its summary. MFT_OK,
 * MFT_ERR_NOMEM, or MFT_ERR_RANGE or MFT_ERR_NUMERIC where the table cannot give it (the
 * caller integrates it then, as solve_path does). */
static mft_status table_path_to_store(mft_contact *c, int t, size_t i, double keep_bar,
                                      double stop_bar, mft_muller_summary *s) {
    const double d_bar = start_bar(c, i);
    mft__path_spot spot;
    const size_t n =
        mft__path_table_locate(c->table, c->muller_K[i], c->a_max_bar[i], d_bar, &spot);
    if (n == 0) return MFT_ERR_RANGE;
    node_store *st = &c->stores[t];
    if (!node_store_reserve(st, n)) return MFT_ERR_NOMEM;
    double *a = st->v[0] + st->count, *d = st->v[1] + st->count;
    size_t k0, kept, sw;
    const mft_status r = mft__path_table_fill(c->table, &spot, c->a_max_bar[i], d_bar, keep_bar,
                                              stop_bar, a, d, &k0, &kept, &sw, s);
    if (r != MFT_OK) return r;
    if (k0 > 0) { /* the window to the front of the room it was made in */
        memmove(a, a + k0, (kept - k0) * sizeof *a);
        memmove(d, d + k0, (kept - k0) * sizeof *d);
    }
    stored_at(c, t, i, st->count, kept - k0, sw, k0);
    st->count += kept - k0;
    return MFT_OK;
}

/* Contact i's path on thread t into its store, from its last node at or above keep_bar to its
 * first below stop_bar (the whole path for +∞ and −∞, a window around the pull-off else): from
 * the table, made in the store itself, else integrated (as solve_path does) and copied there;
 * with `summary`, its release, work and steps taken. MFT_OK or the failure (MFT_ERR_NOMEM: no
 * room in the store). */
static mft_status path_to_store(mft_contact *c, int t, size_t i, double keep_bar,
                                double stop_bar, int summary) {
    mft_muller_summary s;
    mft_status st = c->table != NULL ? table_path_to_store(c, t, i, keep_bar, stop_bar, &s)
                                     : MFT_ERR_RANGE;
    if (st == MFT_ERR_NOMEM) return st;
    if (st != MFT_OK) {
        if ((st = integrate_until(c, t, i, stop_bar)) != MFT_OK) return st;
        mft__path_view v;
        mft__muller_path_view(c->solvers[t], &v);
        if (!store_path(c, t, i, c->solvers[t], window_start(v.d, v.count, keep_bar)))
            return MFT_ERR_NOMEM;
        s = *mft_muller_path_summary(c->solvers[t]);
    }
    if (summary) take_summary(c, i, &s);
    return MFT_OK;
}

/* Contact i's whole path on thread t, into its store, and its summary; *done as
 * path_round_batch keeps it. 0 if it failed (recorded in pr) or the round is stopping. */
static int integrate_path(mft_contact *c, int t, size_t i, path_round *pr, mft_error *err,
                          size_t *done) {
    if (path_round_stopping(pr)) return 0;
    const mft_status st = path_to_store(c, t, i, INFINITY, -INFINITY, 1);
    if (st != MFT_OK) {
        path_round_fail(c, pr, i, st, t, err);
        return 0;
    }
    *done = path_round_batch(c, pr, *done);
    return 1;
}

/* The whole paths of contacts [lo, hi), in parallel, each kept in its thread's store. */
static void integrate_paths(mft_contact *c, size_t lo, size_t hi, path_round *pr,
                            mft_error *err) {
#pragma omp parallel
    {
        size_t done = 0; /* counted pr->batch at a time (path_round_batch) */
#pragma omp for schedule(dynamic, 4) nowait
        for (long li = (long)lo; li < (long)hi; ++li)
            (void)integrate_path(c, mft__thread_index(), (size_t)li, pr, err, &done);
        path_round_count(c, pr, done);
    }
}

/* Own contacts [*lo, *hi) among the active ones. */
static void own_active(const mft_contact *c, size_t *lo, size_t *hi) {
    size_t unused;
    *lo = *hi = 0;
    if (own_blocks(c) == 0) return;
    block_range(c, 0, c->active, lo, &unused);
    block_range(c, own_blocks(c) - 1, c->active, &unused, hi);
}

/* Every part learns of the first failure of a round, by block: (index + 1)·16 − status; the
 * status, with err naming the contact (the same message on every part). */
static mft_status gather_failure(mft_contact *c, const path_round *pr, mft_error *err) {
    const size_t mine = own_blocks(c);
    for (size_t lb = 0; lb < mine; ++lb) {
        size_t b_lo, b_hi;
        block_range(c, lb, c->active, &b_lo, &b_hi);
        c->scalars[lb] = pr->failed_at >= b_lo && pr->failed_at < b_hi
                             ? (double)(pr->failed_at + 1) * 16.0 - (double)pr->failed_status
                             : 0.0;
    }
    const double *failures = gather_block_values(c, c->scalars);
    for (size_t blk = 0; blk < c->blocks; ++blk) {
        if (failures[blk] == 0.0) continue;
        if (blk >= c->block_first && blk < c->block_end) return pr->failed_status; /* in err */
        const size_t code = (size_t)failures[blk];
        const size_t i = code / 16 - 1;
        const mft_status st = (mft_status)(-(int)(code % 16));
        return mft__error_set(err, st, "contact: asperity at gap %g m failed in another "
                                       "part of the split cycle (%s)",
                              c->gap_m[i], mft_strerror(st));
    }
    return MFT_OK;
}

/* The paths' total work and steps, and the last release over every part. */
static void path_totals(mft_contact *c, mft_unloading_result *r, double *delta_end) {
    const size_t mine = own_blocks(c);
    for (size_t lb = 0; lb < mine; ++lb) {
        size_t b_lo, b_hi;
        block_range(c, lb, c->active, &b_lo, &b_hi);
        double W = 0.0, steps = 0.0, end = INFINITY;
        for (size_t i = b_lo; i < b_hi; ++i) {
            W += c->F0_N[i] * c->delta0_m[i] * c->path_work_bar[i];
            steps += (double)c->path_steps[i];
            end = fmin(end, c->release_m[i]);
        }
        c->scalars[2 * lb] = W;
        c->scalars[2 * lb + 1] = steps;
        c->reduced[lb] = end;
    }
    double sums[2];
    sum_blocks(c, c->scalars, 2, sums);
    r->work_J = sums[0];
    r->integration_steps = (size_t)sums[1];
    const double *ends = gather_block_values(c, c->reduced);
    for (size_t blk = 0; blk < c->blocks; ++blk) *delta_end = fmin(*delta_end, ends[blk]);
}

/* The last release over every part, integrating only the contacts that can be last.
 *
 * Trajectories of Muller's planar ODE do not cross, and a smaller K recedes more slowly, so the
 * path from the highest start (the deepest contact's ā_max, δ̄_max) at the smallest K of the
 * part lies above every contact's path and detaches last, at δ̄_lb: contact i releases at
 * Δ >= g_i + δ̄_lb δ0_i. The contact with the lowest such bound gives a release U; only the
 * contacts whose bound (less a margin for integration error) is below U can release before it.
 * If the bound's path fails, every contact is a candidate. The result is checked against all
 * releases later (unload_streamed), so a wrong bound could cost time, never a wrong grid. */
#define LAST_RELEASE_MARGIN 1e-7 /* in δ̄ */
static double last_release(mft_contact *c) {
    size_t lo, hi;
    own_active(c, &lo, &hi);
    const size_t mine = own_blocks(c);
    for (size_t lb = 0; lb < mine; ++lb) c->scalars[lb] = INFINITY;
    if (hi > lo) {
        size_t deepest = lo, slowest = lo;
        for (size_t i = lo; i < hi; ++i) {
            if (c->a_max_bar[i] > c->a_max_bar[deepest]) deepest = i;
            if (c->radius_m[i] > c->radius_m[slowest]) slowest = i; /* K ∝ R^(−1/3) */
        }
        const double K = mft_muller_K(&c->material, c->radius_m[slowest], c->beta);
        const double d_bar = start_bar(c, deepest);
        double bound = -INFINITY;
        if (mft__muller_path_solve_until(c->solvers[0], c->material.gent_schultz_n, K,
                                         c->a_max_bar[deepest], d_bar, c->tol,
                                         -INFINITY) == MFT_OK)
            bound = mft_muller_path_summary(c->solvers[0])->delta_bar_detach;
        size_t first = lo;
        for (size_t i = lo; i < hi; ++i)
            if (c->gap_m[i] + bound * c->delta0_m[i] < c->gap_m[first] + bound * c->delta0_m[first])
                first = i;
        double U = INFINITY;
        if (isfinite(bound) && solve_path(c, 0, first, -INFINITY) == MFT_OK) {
            take_summary(c, first, mft_muller_path_summary(c->solvers[0]));
            U = c->release_m[first];
        }
#pragma omp parallel for schedule(dynamic, 4)
        for (long li = (long)lo; li < (long)hi; ++li) {
            const size_t i = (size_t)li;
            if (isfinite(U) &&
                c->gap_m[i] + (bound - LAST_RELEASE_MARGIN) * c->delta0_m[i] > U)
                continue;
            const int t = mft__thread_index();
            /* `first` is solved already (its release is U); the others once here */
            if (!(isfinite(U) && i == first)) {
                if (solve_path(c, t, i, -INFINITY) != MFT_OK) continue; /* reported later */
                take_summary(c, i, mft_muller_path_summary(c->solvers[t]));
            }
            double *slot = &c->scalars[i / c->block_size - c->block_first];
#pragma omp critical(mft_contact_last_release)
            *slot = fmin(*slot, c->release_m[i]);
        }
    }
    const double *ends = gather_block_values(c, c->scalars);
    double end = c->loading.delta_max_m;
    for (size_t blk = 0; blk < c->blocks; ++blk) end = fmin(end, ends[blk]);
    return end + c->last_release_shift_m;
}

void mft__contact_sample_directly(mft_contact *c, int direct) { c->direct_samples = direct; }

size_t mft__contact_clustered_blocks(const mft_contact *c) { return c->curve_clustered; }

size_t mft__contact_far_evaluations(const mft_contact *c) { return c->far_evaluations; }

size_t mft__contact_search_passes(const mft_contact *c) { return c->search_passes; }

void mft__contact_verify_far(mft_contact *c, int verify) { c->far_verify = verify; }

double mft__contact_far_deviation(const mft_contact *c) { return c->far_deviation; }

/* A switch index sw as the intervals of nodes [base, last] see it: the one before node k + 1
 * is of phase D where k + 1 <= sw. */
static size_t phase_limit(size_t sw, size_t base, size_t last) {
    return sw < base ? base : sw > last ? last : sw;
}

size_t mft__contact_stored_paths_differ(mft_contact *c, size_t *windows) {
    size_t lo, hi, differ = 0;
    *windows = 0;
    own_active(c, &lo, &hi);
    for (size_t i = lo; i < hi; ++i) {
        if (c->path_count[i] == 0) continue;
        const mft__path_view kept = path_of(c, i);
        *windows += kept.base > 0;
        mft__path_view whole;
        if (solve_path(c, 0, i, -INFINITY) != MFT_OK) {
            ++differ;
            continue;
        }
        mft__muller_path_view(c->solvers[0], &whole);
        /* the same phase for each of the stretch's intervals (a stretch stopped in phase D has
         * its own switch index beyond its nodes) */
        const size_t last = kept.base + kept.count - 1;
        differ += phase_limit(kept.switch_index, kept.base, last) !=
                      phase_limit(whole.switch_index, kept.base, last) ||
                  kept.base + kept.count > whole.count ||
                  memcmp(kept.a, whole.a + kept.base, kept.count * sizeof(double)) != 0 ||
                  memcmp(kept.d, whole.d + kept.base, kept.count * sizeof(double)) != 0;
    }
    return differ;
}

size_t mft__contact_visco_cluster_proxies(const mft_contact *c) {
    size_t k = 0;
    for (int t = 0; t < c->threads; ++t) k += c->visco_clusters[t].proxies;
    return k;
}

/* The release groups' samples (proxies = 0) or proxied stretches (1) on the last unloading. */
static size_t group_counts(const mft_contact *c, int proxies) {
    size_t k = 0;
    for (int t = 0; t < c->threads; ++t) {
        const visco_groups *vg = &c->visco_groups[t];
        k += proxies ? vg->proxies : vg->samples;
        for (int g = 0; g < vg->count; ++g)
            k += proxies ? vg->group[g].proxies : vg->group[g].group_samples;
    }
    return k;
}

size_t mft__contact_visco_group_samples(const mft_contact *c) { return group_counts(c, 0); }

size_t mft__contact_visco_group_proxies(const mft_contact *c) { return group_counts(c, 1); }

void mft__contact_visco_groups(mft_contact *c, double span, size_t min) {
    c->group_span = span;
    c->group_min = min;
}

void mft__contact_shift_last_release(mft_contact *c, double shift_m) {
    c->last_release_shift_m = shift_m;
}

/* The unloading's samples: uniform in Δ from Δ_max to the last release, plus every elastic
 * release while there are no more releases than samples (beyond that each jump is a small
 * fraction of the total, and sampling every release would cost O(N²)); their number. */
static int compare_desc(const void *pa, const void *pb);
static size_t unloading_samples(mft_contact *c, double delta_end, int release_samples) {
    const double delta_max = c->loading.delta_max_m;
    const size_t P = c->curve_points;
    size_t m = 0;
    for (size_t j = 0; j < P; ++j)
        c->sample_m[m++] = j + 1 == P ? delta_end
                                      : delta_max - (delta_max - delta_end) * (double)j /
                                                        (double)(P - 1);
    if (release_samples)
        for (size_t i = 0; i < c->active; ++i) c->sample_m[m++] = c->release_m[i];
    qsort(c->sample_m, m, sizeof(double), compare_desc);
    return m;
}

/* The lowest sample (the first of equals): the pull-off's bracket is its two neighbours. */
static size_t lowest_sample(const totals *ts, size_t m) {
    size_t j = 0;
    for (size_t k = 1; k < m; ++k)
        if (ts[k].F < ts[j].F) j = k;
    return j;
}

/* The window searched for the viscoelastic pull-off: the lowest sample's two neighbours on
 * either side (xs descending). Streamed paths keep their nodes over it. */
static void pull_off_window(const double *xs, size_t m, size_t j, double *lo, double *hi) {
    *lo = xs[j + 2 < m ? j + 2 : m - 1];
    *hi = xs[j >= 2 ? j - 2 : 0];
}

/* Streamed paths, this part's blocks one task each: a task integrates its block's paths into
 * its thread's (emptied) store and sums the block's samples, on the grid of the last release
 * found by last_release, while its nodes are still in the caches (integrating two blocks a
 * thread and then summing them read the nodes back from memory). The releases, works and steps
 * of every contact are kept. When the path budget holds less than a block a thread
 * (--path-memory 0), one block at a time, integrated by every thread. */
static void stream_blocks(mft_contact *c, size_t m, path_round *pr, mft_error *err) {
    const double block_bytes = (double)c->block_size * PATH_NODES_NOMINAL * 2.0 * sizeof(double);
    const long blocks = (long)own_blocks(c);
    if ((double)c->threads * block_bytes > (double)c->path_budget) {
        /* a block a thread is more than the budget: one block at a time, its paths integrated
         * by every thread, then its samples summed */
        for (long lb = 0; lb < blocks; ++lb) {
            size_t lo, hi;
            block_range(c, (size_t)lb, c->active, &lo, &hi);
            for (int t = 0; t < c->threads; ++t) c->stores[t].count = 0;
            integrate_paths(c, lo, hi, pr, err);
            if (pr->stop || pr->failed_at != SIZE_MAX) return;
            sample_partials(c, BRANCH_VISCOELASTIC, c->sample_m, m, (size_t)lb, (size_t)lb + 1);
        }
        return;
    }
#pragma omp parallel
    {
        size_t done = 0; /* counted pr->batch at a time (path_round_batch) */
#pragma omp for schedule(dynamic, 1) nowait
        for (long lb = 0; lb < blocks; ++lb) {
            const int t = mft__thread_index();
            size_t lo, hi, failed_at;
            block_range(c, (size_t)lb, c->active, &lo, &hi);
#pragma omp atomic read
            failed_at = pr->failed_at;
            c->stores[t].count = 0;
            /* (a failure below the block is reported whatever the order of the blocks) */
            int ok = !(failed_at < lo);
            for (size_t i = lo; i < hi && ok; ++i) ok = integrate_path(c, t, i, pr, err, &done);
            if (!ok) continue; /* failed or stopping: the cycle ends without its samples */
            c->clustered[lb] =
                (unsigned char)sample_visco_block(c, c->sample_m, m, (size_t)lb, t, 1);
        }
        path_round_count(c, pr, done);
    }
}

/* Streamed paths near the pull-off: every contact still attached at hi_m is integrated again
 * down to lo_m, and only its nodes around [lo_m, hi_m] are kept (a few per contact). */
static void keep_bracket(mft_contact *c, double lo_m, double hi_m, path_round *pr,
                         mft_error *err) {
    size_t lo, hi;
    own_active(c, &lo, &hi);
    for (int t = 0; t < c->threads; ++t) c->stores[t].count = 0;
#pragma omp parallel
    {
        size_t done = 0;
#pragma omp for schedule(dynamic, 4) nowait
        for (long li = (long)lo; li < (long)hi; ++li) {
            const size_t i = (size_t)li;
            const int t = mft__thread_index();
            c->path_count[i] = 0;
            if (path_round_stopping(pr)) continue;
            if (!(c->release_m[i] < hi_m)) { /* never evaluated: only Δ > release counts */
                done = path_round_batch(c, pr, done);
                continue;
            }
            const double top = (hi_m - c->gap_m[i]) / c->delta0_m[i];
            const double bottom = (lo_m - c->gap_m[i]) / c->delta0_m[i];
            const mft_status st = path_to_store(c, t, i, top, bottom, 0);
            if (st != MFT_OK) {
                path_round_fail(c, pr, i, st, t, err);
                continue;
            }
            done = path_round_batch(c, pr, done);
        }
        path_round_count(c, pr, done);
    }
    c->bracket_lo_m = lo_m;
    c->bracket_hi_m = hi_m;
}

static mft_status interrupted(const path_round *pr, mft_error *err) {
    return mft__error_set(err, MFT_ERR_INTERRUPTED,
                          "contact: unloading interrupted after %zu of %zu paths", pr->done,
                          pr->total);
}

/* The viscoelastic unloading with streamed paths, up to the samples' totals and the pull-off's
 * nodes (the kept paths' steps are in mft_contact_unload). */
static mft_status unload_streamed(mft_contact *c, mft_unloading_result *r, double *delta_end,
                                  size_t *m_out, mft_error *err) {
    size_t lo, hi;
    own_active(c, &lo, &hi);
    path_round pr = path_round_start(2 * (hi - lo));
    const double guess = last_release(c);
    size_t m = unloading_samples(c, guess, 0);
    stream_blocks(c, m, &pr, err);
    if (pr.stop) return interrupted(&pr, err);
    mft_status st = gather_failure(c, &pr, err);
    if (st != MFT_OK) return st;
    path_totals(c, r, delta_end);
    if (*delta_end != guess) { /* the bound missed the last release: the grid again */
        pr.total += hi - lo;
        m = unloading_samples(c, *delta_end, 0);
        stream_blocks(c, m, &pr, err);
        if (pr.stop) return interrupted(&pr, err);
        if ((st = gather_failure(c, &pr, err)) != MFT_OK) return st;
    }
    sample_sums(c, m, c->sample_totals);
    /* the nodes around the lowest sample, for the pull-off's minimiser */
    double bottom, top;
    pull_off_window(c->sample_m, m, lowest_sample(c->sample_totals, m), &bottom, &top);
    pr.failed_at = SIZE_MAX;
    keep_bracket(c, bottom, top, &pr, err);
    if (pr.stop) return interrupted(&pr, err);
    if ((st = gather_failure(c, &pr, err)) != MFT_OK) return st;
    if (c->progress != NULL) (void)c->progress(pr.total, pr.total, c->progress_user);
    *m_out = m;
    return MFT_OK;
}

/* The viscoelastic pull-off's zoom grids (at most VISCO_GRID_MAX points), and its sums with the
 * far contacts interpolated (see locate_viscoelastic). */
#define VISCO_GRID_MAX 257
#define FAR_STENCIL 12
#define FAR_MARGIN 3.0
#define FAR_CHECK 1e-12

struct far_sum {
    enum branch b;                       /* an unloading branch */
    double r_lo, r_hi;                   /* the near contacts: released in [r_lo, r_hi] */
    double x[FAR_STENCIL];               /* the stencil, increasing */
    double dd[3][FAR_STENCIL];           /* divided differences of the far load, area, line */
    double dd_inner[3][FAR_STENCIL - 2]; /* ... through the inner points */
    double scale[3];                     /* the far totals' largest magnitudes there */
    size_t contacts;                     /* far contacts (attached throughout) */
    size_t probes;                       /* Brent's probes it answered */
};

static int far_totals_at(const mft_contact *c, const struct far_sum *fs, const double *xs,
                         size_t m, totals *out);

typedef struct {
    const mft_contact *c;
    enum branch b;
    struct far_sum *far; /* not NULL: the far contacts interpolated (near_totals) */
} unload_probe;

static double unload_force(double delta_m, void *vp) {
    const unload_probe *up = vp;
    totals t;
    if (up->far != NULL && far_totals_at(up->c, up->far, &delta_m, 1, &t)) {
        up->far->probes += 1;
        return t.F;
    }
    return totals_at(up->c, up->b, delta_m, up->c->count).F;
}

static int compare_desc(const void *pa, const void *pb) {
    const double a = *(const double *)pa, b = *(const double *)pb;
    return (a < b) - (a > b);
}

/* Brent's minimiser of the total on [lo, hi] from x inside, where the load is below both
 * ends; *F_min and *x_min are lowered when it finds a lower point. */
static void refine_by_brent(const mft_contact *c, enum branch b, struct far_sum *far,
                            double x, double F, double lo, double F_lo, double hi, double F_hi,
                            double *F_min, double *x_min) {
    if (!(F < F_lo && F < F_hi)) return;
    unload_probe up = {c, b, far};
    gsl_min_fminimizer *fm = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
    if (fm == NULL) return;
    gsl_function fn = {unload_force, &up};
    if (gsl_min_fminimizer_set_with_values(fm, &fn, x, F, lo, F_lo, hi, F_hi) == GSL_SUCCESS) {
        /* to 1e-6 of the bracket (two sample spacings) or 1e-7 of Δ: GSL's Brent cannot
         * resolve steps below √ε·|Δ| (the old test, 1e-10 of Δ, was never met and ran 200
         * iterations); near the minimum the load is flat, so the pull-off's error is of order
         * F''·tol², below the integration tolerance */
        const double x_tol = PULL_OFF_X_TOLERANCE * (hi - lo);
        for (int it = 0; it < ROOT_MAX_ITER; ++it) {
            if (gsl_min_fminimizer_iterate(fm) != GSL_SUCCESS) break;
            if (gsl_min_test_interval(gsl_min_fminimizer_x_lower(fm),
                                      gsl_min_fminimizer_x_upper(fm), x_tol,
                                      PULL_OFF_X_RELATIVE) == GSL_SUCCESS)
                break;
        }
        const double xm = gsl_min_fminimizer_x_minimum(fm);
        const double Fm = totals_at(c, b, xm, c->count).F; /* the exact total */
        if (Fm < *F_min) {
            *F_min = Fm;
            *x_min = xm;
        }
    }
    gsl_min_fminimizer_free(fm);
}

/* Releases of the viscoelastic branch in (lo, hi), over every part. */
static size_t releases_between(const mft_contact *c, double lo, double hi) {
    for (size_t lb = 0; lb < own_blocks(c); ++lb) {
        size_t b_lo, b_hi, n = 0;
        block_range(c, lb, c->active, &b_lo, &b_hi);
        for (size_t i = b_lo; i < b_hi; ++i) n += c->release_m[i] > lo && c->release_m[i] < hi;
        c->scalars[lb] = (double)n;
    }
    double n;
    sum_blocks(c, c->scalars, 1, &n);
    return (size_t)n;
}

/* ---- the pull-off's searches: near contacts summed, far ones interpolated -------------- */

/* A pull-off's zoom levels after the first and Brent's probes see only a few contacts change:
 * the teeth of the sawtooth are the releases inside the cell zoomed onto. So the first level
 * (or the curve's samples) sums every contact; after it, the contacts are split. The near
 * ones, released at the FAR_STENCIL grid points around the lowest or between them, or less than
 * FAR_MARGIN of their span below, are summed directly. The far ones are attached throughout
 * with no release near (or released above: zero), so their total is smooth there: it is the
 * level's totals less the near contacts' at those points, interpolated by the polynomial
 * through them (degree FAR_STENCIL − 1; its error, with the nearest release FAR_MARGIN spans
 * away, is below 1e-14 of a contact's load; a far contact's complex JKR branch points
 * δ̄_c e^(±2πi/3) may be nearer on the elastic branch, ~1e-13, measured 5e-15). A probe
 * outside the stencil, or where the polynomial through the inner points differs by more than
 * FAR_CHECK of the far totals, sums every contact instead. The pull-off itself is the exact
 * total at the approach found. (At 10⁶ caps the viscoelastic zoom's two later levels and
 * Brent's probes summed 10⁶ contacts each, a tenth of the viscoelastic unloading's time; the
 * elastic zoom's levels and probes, a third of the elastic unloading's.) */

/* Totals at xs[0 .. m) (monotone, m <= VISCO_GRID_MAX) of the contacts of unloading branch b
 * released in [r_lo, r_hi], each evaluated directly: per own block, then the block sums (the
 * same for any number of threads and any split of the cycle). */
static void near_totals(const mft_contact *c, enum branch b, double r_lo, double r_hi,
                        const double *xs, size_t m, totals *out) {
    const long blocks = (long)own_blocks(c);
#pragma omp parallel for schedule(dynamic, 1) if (blocks > 1)
    for (long lb = 0; lb < blocks; ++lb) {
        totals acc[VISCO_GRID_MAX];
        for (size_t j = 0; j < m; ++j) acc[j] = (totals){0.0, 0.0, 0.0, 0};
        size_t lo, hi, hint = 0; /* as in visco_cluster_proxy's check */
        block_range(c, (size_t)lb, c->active, &lo, &hi);
        for (size_t i = lo; i < hi; ++i) {
            if (!(c->release_m[i] >= r_lo && c->release_m[i] <= r_hi)) continue;
            walker w = {.cursor = {.k = hint}};
            if (b == BRANCH_VISCOELASTIC) w.v = path_of(c, i);
            walk_contact(c, b, i, &w, xs, m, acc);
            hint = w.cursor.k;
        }
        for (size_t j = 0; j < m; ++j)
            totals_to_vector(acc[j], c->partials + (size_t)lb * 4 * m + 4 * j);
    }
    sample_sums(c, m, out);
}

/* The far sum of unloading branch b around point k of a grid gx[0 .. M) (monotone) with totals
 * gt; 0 if there is none to make (fewer points, Δ_max near: a Muller path's start is a
 * singularity for a non-integer 1/n, or far contacts not in contact throughout). */
static int far_prepare(const mft_contact *c, enum branch b, const double *gx, const totals *gt,
                       size_t M, size_t k, struct far_sum *fs) {
    if (c->direct_samples || M < FAR_STENCIL) return 0;
    size_t s0 = k >= FAR_STENCIL / 2 - 1 ? k - (FAR_STENCIL / 2 - 1) : 0;
    if (s0 + FAR_STENCIL > M) s0 = M - FAR_STENCIL;
    const int up = gx[s0] < gx[s0 + FAR_STENCIL - 1];
    const size_t top = up ? s0 + FAR_STENCIL - 1 : s0, bottom = up ? s0 : s0 + FAR_STENCIL - 1;
    const double x_hi = gx[top], x_lo = gx[bottom];
    const double span = x_hi - x_lo;
    if (!(span > 0.0 && x_hi + FAR_MARGIN * span < c->loading.delta_max_m)) return 0;
    fs->b = b;
    fs->r_lo = x_lo - FAR_MARGIN * span;
    fs->r_hi = x_hi;
    totals nt[FAR_STENCIL];
    near_totals(c, b, fs->r_lo, fs->r_hi, gx + s0, FAR_STENCIL, nt);
    double y[3][FAR_STENCIL];
    fs->scale[0] = fs->scale[1] = fs->scale[2] = 0.0;
    for (size_t r = 0; r < FAR_STENCIL; ++r) {
        const size_t q = up ? r : FAR_STENCIL - 1 - r; /* increasing */
        const totals t = gt[s0 + r];
        if (t.N < nt[r].N || (r > 0 && t.N - nt[r].N != fs->contacts)) return 0;
        fs->contacts = t.N - nt[r].N;
        fs->x[q] = gx[s0 + r];
        y[0][q] = t.F - nt[r].F;
        y[1][q] = t.A - nt[r].A;
        y[2][q] = t.L - nt[r].L;
        for (int v = 0; v < 3; ++v) fs->scale[v] = fmax(fs->scale[v], fabs(y[v][q]));
    }
    for (int v = 0; v < 3; ++v)
        if (gsl_poly_dd_init(fs->dd[v], fs->x, y[v], FAR_STENCIL) != GSL_SUCCESS ||
            gsl_poly_dd_init(fs->dd_inner[v], fs->x + 1, y[v] + 1, FAR_STENCIL - 2) !=
                GSL_SUCCESS)
            return 0;
    return 1;
}

/* Totals at xs[0 .. m) (monotone, m <= VISCO_GRID_MAX): the near contacts' sums and the far
 * ones' interpolant; 0 if a point is outside the stencil or the check fails there. */
static int far_totals_at(const mft_contact *c, const struct far_sum *fs, const double *xs,
                         size_t m, totals *out) {
    for (size_t j = 0; j < m; ++j)
        if (!(xs[j] >= fs->x[0] && xs[j] <= fs->x[FAR_STENCIL - 1])) return 0;
    near_totals(c, fs->b, fs->r_lo, fs->r_hi, xs, m, out);
    for (size_t j = 0; j < m; ++j) {
        double v[3];
        for (int q = 0; q < 3; ++q) {
            v[q] = gsl_poly_dd_eval(fs->dd[q], fs->x, FAR_STENCIL, xs[j]);
            const double inner =
                gsl_poly_dd_eval(fs->dd_inner[q], fs->x + 1, FAR_STENCIL - 2, xs[j]);
            if (!(fabs(v[q] - inner) <= FAR_CHECK * fs->scale[q])) return 0;
        }
        out[j].F += v[0];
        out[j].A += v[1];
        out[j].L += v[2];
        out[j].N += fs->contacts;
    }
    return 1;
}

/* Tests: the largest deviation of interpolated totals gt at gx[0 .. M) from the exact sums, in
 * units of the exact ones' size (a differing number of contacts counts as 1). */
static void far_verify(mft_contact *c, enum branch b, const double *gx, const totals *gt,
                       size_t M) {
    if (!c->far_verify) return;
    for (size_t q = 0; q < M; ++q) {
        const totals e = totals_at(c, b, gx[q], c->count);
        const double dev[3] = {fabs(gt[q].F - e.F) / fabs(e.F), fabs(gt[q].A - e.A) / e.A,
                               fabs(gt[q].L - e.L) / e.L};
        for (int v = 0; v < 3; ++v)
            c->far_deviation = fmax(c->far_deviation, dev[v]);
        if (gt[q].N != e.N) c->far_deviation = fmax(c->far_deviation, 1.0);
    }
}

/* Totals of branch b at xs[0 .. m) (monotone, m <= VISCO_GRID_MAX): with the far contacts
 * interpolated when far and far_totals_at can (counted, and verified in tests), else every
 * contact summed; whether they were interpolated. */
static int zoom_totals(mft_contact *c, enum branch b, const struct far_sum *fs, int far,
                       const double *xs, size_t m, totals *out) {
    if (far && far_totals_at(c, fs, xs, m, out)) {
        c->far_evaluations += m;
        far_verify(c, b, xs, out, m);
        return 1;
    }
    totals_at_samples(c, b, xs, m, out);
    return 0;
}

/* Viscoelastic pull-off. Each contact's load goes to zero at its release with an infinite slope
 * (ā ∝ u^(n/(n+1)) at distance u), so between samples the total is a sawtooth, a tooth per
 * release: at 10⁴ contacts teeth of ~5e-5 of the total, a few per nm, where the samples are
 * 18 nm apart. Brent's minimiser alone settles in one tooth, not the deepest (it missed the
 * pull-off by 8e-5 on the 10⁴-cap benchmark). So over the window around the lowest sample the
 * total is evaluated on a grid with ~4 points per release inside (VISCO_GRID_MAX at most,
 * zooming onto the lowest point while the releases are too many for one grid), and Brent
 * refines the lowest grid cell; its later levels and probes sum the near contacts only (below). */
static void locate_viscoelastic(mft_contact *c, const double *xs, size_t m, size_t j,
                                double *F_min, double *x_min) {
    size_t cap = c->sample_capacity > PULL_OFF_ZOOM + 1 ? c->sample_capacity : PULL_OFF_ZOOM + 1;
    if (cap > VISCO_GRID_MAX) cap = VISCO_GRID_MAX;
    double gx[VISCO_GRID_MAX], lo, hi;
    totals gt[VISCO_GRID_MAX];
    struct far_sum fs;
    int far = 0;
    double x_interpolated = NAN; /* where *F_min is an interpolated total */
    pull_off_window(xs, m, j, &lo, &hi);
    size_t M = 0, k = 0;
    for (int level = 0; level < 64 && hi > lo; ++level) {
        const size_t want = 4 * releases_between(c, lo, hi) + 9;
        M = want < PULL_OFF_ZOOM + 1 ? PULL_OFF_ZOOM + 1 : want;
        if (M > cap) M = cap;
        for (size_t q = 0; q < M; ++q)
            gx[q] = q + 1 == M ? lo : hi - (hi - lo) * (double)q / (double)(M - 1);
        const int interpolated = zoom_totals(c, BRANCH_VISCOELASTIC, &fs, far, gx, M, gt);
        k = 0;
        for (size_t q = 1; q < M; ++q)
            if (gt[q].F < gt[k].F) k = q;
        if (gt[k].F < *F_min) {
            *F_min = gt[k].F;
            *x_min = gx[k];
            x_interpolated = interpolated ? gx[k] : NAN;
        }
        if (want <= M) break;
        far = far_prepare(c, BRANCH_VISCOELASTIC, gx, gt, M, k, &fs);
        lo = gx[k + 1 < M ? k + 1 : M - 1];
        hi = gx[k > 0 ? k - 1 : 0];
    }
    if (M >= 3 && k > 0 && k + 1 < M) {
        far = far_prepare(c, BRANCH_VISCOELASTIC, gx, gt, M, k, &fs);
        fs.probes = 0;
        refine_by_brent(c, BRANCH_VISCOELASTIC, far ? &fs : NULL, gx[k], gt[k].F, gx[k + 1],
                        gt[k + 1].F, gx[k - 1], gt[k - 1].F, F_min, x_min);
        if (far) c->far_evaluations += fs.probes;
    }
    if (*x_min == x_interpolated) *F_min = totals_at(c, BRANCH_VISCOELASTIC, *x_min, c->count).F;
}

/* The teeth above the releases rel[0 .. nz) (descending) of an elastic zoom's last bracket, top
 * its top. Just above its release (δ̄_c, where its branch has a vertical tangent) a contact's
 * load still falls, as −√(δ̄ − δ̄_c), faster than any slope of the others', so the total's
 * minimum in the tooth above a release lies a hair above the release, not at it: on 5118 caps
 * (test_contact) 1 pm above, 8e-7 of the pull-off more tensile; Brent's refinement found it or
 * not as the rounding of the blocks' sums led it. So the total is also evaluated at u = w 2^−k,
 * k = 1 .. TOOTH_POINTS, above each release (w to the next release above, or to top): against
 * −A√u + S u, whose minimum is at u*, the nearest u is within √2 of u*, which has 96 % of the
 * minimum's depth below the release; a finer geometric grid around the lowest then takes
 * 99.95 %, and Brent's minimiser in u (not in Δ: at 6 µm it resolves no step below ~0.1 pm)
 * the rest. Far contacts interpolated (fs) when far; *x_interpolated as in locate_pull_off. */
#define TOOTH_POINTS 16
typedef struct {
    unload_probe up;
    double release_m;
} tooth_probe;

/* The total at u above the tooth's release. */
static double tooth_force(double u, void *vp) {
    tooth_probe *tp = vp;
    return unload_force(tp->release_m + u, &tp->up);
}

static void elastic_teeth(mft_contact *c, enum branch b, struct far_sum *fs, int far,
                          const double *rel, size_t nz, double top, double *F_min,
                          double *x_min, double *x_interpolated) {
    enum { MAX_POINTS = (PULL_OFF_ZOOM + 1) * TOOTH_POINTS };
    double px[MAX_POINTS];
    totals pt[MAX_POINTS];
    double base[MAX_POINTS], off[MAX_POINTS]; /* the point's release and u */
    size_t np = 0;
    /* descending: the teeth in order, each tooth's points towards its release */
    for (size_t z = 0; z < nz && z <= PULL_OFF_ZOOM; ++z) {
        const double r = rel[z], w = (z > 0 ? rel[z - 1] : top) - r;
        for (int k = 1; k <= TOOTH_POINTS && w > 0.0; ++k) {
            base[np] = r;
            off[np] = ldexp(w, -k);
            px[np] = r + off[np];
            ++np;
        }
    }
    int interpolated[(MAX_POINTS + VISCO_GRID_MAX - 1) / VISCO_GRID_MAX];
    for (size_t q0 = 0; q0 < np; q0 += VISCO_GRID_MAX) {
        const size_t n = np - q0 < VISCO_GRID_MAX ? np - q0 : VISCO_GRID_MAX;
        interpolated[q0 / VISCO_GRID_MAX] = zoom_totals(c, b, fs, far, px + q0, n, pt + q0);
    }
    size_t best = np;
    for (size_t q = 0; q < np; ++q)
        if (pt[q].F < *F_min && (best == np || pt[q].F < pt[best].F)) best = q;
    if (best == np) return;
    *F_min = pt[best].F;
    *x_min = px[best];
    *x_interpolated = interpolated[best / VISCO_GRID_MAX] ? px[best] : NAN;
    /* then u = u_best 2^(j/8), j = −8 .. 8 (descending): within 2^(1/16) of u*, 99.95 % of
     * the depth (Brent's minimiser cannot resolve u below √ε Δ, a tenth of a pm at 6 µm) */
    enum { FINE = 17 };
    double fx[FINE];
    totals ft[FINE];
    for (int j = 0; j < FINE; ++j)
        fx[j] = base[best] + off[best] * exp2((double)(FINE / 2 - j) / 8.0);
    const int fine_interpolated = zoom_totals(c, b, fs, far, fx, FINE, ft);
    int jb = -1;
    for (int j = 0; j < FINE; ++j)
        if (fx[j] > base[best] && (jb < 0 || ft[j].F < ft[jb].F)) jb = j;
    if (jb >= 0 && ft[jb].F < *F_min) {
        *F_min = ft[jb].F;
        *x_min = fx[jb];
        *x_interpolated = fine_interpolated ? fx[jb] : NAN;
    }
    /* and Brent's minimiser in u itself, between the lowest's neighbours (to 1e-9 of u) */
    if (jb < 1 || jb + 1 >= FINE || !(fx[jb + 1] > base[best])) return;
    tooth_probe tp = {{c, b, far ? fs : NULL}, base[best]};
    gsl_min_fminimizer *fm = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
    if (fm == NULL) return;
    gsl_function fn = {tooth_force, &tp};
    if (far) fs->probes = 0;
    if (gsl_min_fminimizer_set_with_values(fm, &fn, fx[jb] - tp.release_m, ft[jb].F,
                                           fx[jb + 1] - tp.release_m, ft[jb + 1].F,
                                           fx[jb - 1] - tp.release_m, ft[jb - 1].F) ==
        GSL_SUCCESS) {
        for (int it = 0; it < ROOT_MAX_ITER; ++it) {
            if (gsl_min_fminimizer_iterate(fm) != GSL_SUCCESS) break;
            if (gsl_min_test_interval(gsl_min_fminimizer_x_lower(fm),
                                      gsl_min_fminimizer_x_upper(fm), 0.0, 1e-9) == GSL_SUCCESS)
                break;
        }
        const double x = tp.release_m + gsl_min_fminimizer_x_minimum(fm);
        const double F = totals_at(c, b, x, c->count).F; /* the exact total */
        if (F < *F_min) {
            *F_min = F;
            *x_min = x;
            *x_interpolated = NAN;
        }
    }
    if (far) c->far_evaluations += fs->probes;
    gsl_min_fminimizer_free(fm);
}

/* Pull-off: the lowest sample brackets the minimum with its neighbours; Brent's minimiser
 * refines it on the continuous total (for elastic unloading a bracket never contains a release,
 * since releases are samples themselves). */
static void locate_pull_off(mft_contact *c, enum branch b, const double *xs,
                            const totals *ts, size_t m, int release_samples, double *F_min,
                            double *x_min) {
    const size_t j = lowest_sample(ts, m);
    const double best = ts[j].F;
    *F_min = best;
    *x_min = xs[j];
    if (b == BRANCH_ELASTIC && !release_samples) {
        /* releases are not samples, and the most tensile points are just before a release:
         * around each of the lowest local minima of the samples, zoom in (32 sub-samples a
         * level) until the bracket holds few releases, then evaluate every one of them */
        enum { ZOOM = PULL_OFF_ZOOM, STARTS = 4 };
        double zx[ZOOM + 1];
        totals zt[ZOOM + 1];
        size_t starts[STARTS], n_starts = 0;
        for (size_t pass = 0; pass < STARTS; ++pass) {
            size_t best_k = m;
            for (size_t k = 0; k < m; ++k) {
                const int local = (k == 0 || ts[k].F <= ts[k - 1].F) &&
                                  (k + 1 == m || ts[k].F <= ts[k + 1].F);
                int taken = 0;
                for (size_t q = 0; q < n_starts; ++q) taken |= starts[q] == k;
                if (local && !taken && (best_k == m || ts[k].F < ts[best_k].F)) best_k = k;
            }
            if (best_k < m) starts[n_starts++] = best_k;
        }
        double x_interpolated = NAN; /* where *F_min is an interpolated total */
        for (size_t q = 0; q < n_starts; ++q) {
            double lo = xs[starts[q] + 1 < m ? starts[q] + 1 : m - 1];
            double hi = xs[starts[q] > 0 ? starts[q] - 1 : 0];
            struct far_sum fs; /* the levels after the first: the far contacts interpolated */
            int far = 0;
            for (int level = 0; level < 64; ++level) {
                size_t inside = 0;
                for (size_t i = 0; i < c->active; ++i)
                    inside += c->release_m[i] >= lo && c->release_m[i] <= hi;
                const int last = inside <= ZOOM;
                size_t nz = 0;
                if (last) {
                    /* the load at every release in the bracket, in one sweep (sorted) */
                    for (size_t i = 0; i < c->active; ++i)
                        if (c->release_m[i] >= lo && c->release_m[i] <= hi)
                            zx[nz++] = c->release_m[i];
                    qsort(zx, nz, sizeof(double), compare_desc);
                } else {
                    nz = ZOOM + 1;
                    for (int z = 0; z <= ZOOM; ++z) zx[z] = lo + (hi - lo) * z / ZOOM;
                }
                const int interpolated = zoom_totals(c, b, &fs, far, zx, nz, zt);
                if (last) {
                    for (size_t z = 0; z < nz; ++z)
                        if (zt[z].F < *F_min) {
                            *F_min = zt[z].F;
                            *x_min = zx[z];
                            x_interpolated = interpolated ? zx[z] : NAN;
                        }
                    elastic_teeth(c, b, &fs, far, zx, nz, hi, F_min, x_min, &x_interpolated);
                    break;
                }
                size_t z_best = 0;
                for (size_t z = 1; z < nz; ++z)
                    if (zt[z].F < zt[z_best].F) z_best = z;
                far = far_prepare(c, b, zx, zt, nz, z_best, &fs);
                const double w = (hi - lo) / ZOOM;
                lo = fmax(lo, zx[z_best] - w);
                hi = fmin(hi, zx[z_best] + w);
            }
        }
        if (*x_min == x_interpolated) *F_min = totals_at(c, b, *x_min, c->count).F;
    }
    if (b == BRANCH_VISCOELASTIC) {
        locate_viscoelastic(c, xs, m, j, F_min, x_min);
        return;
    }
    if (j == 0 || j + 1 >= m) return;
    /* xs descending: bracket [xs[j+1], xs[j-1]] around xs[j] */
    const double lo = xs[j + 1], hi = xs[j - 1];
    const double F_lo = ts[j + 1].F, F_hi = ts[j - 1].F;
    if (b == BRANCH_ELASTIC && release_samples) {
        /* a release at xs[j] or xs[j+1] makes the total jump there: minimise only above it */
        for (size_t i = 0; i < c->active; ++i)
            if (c->release_m[i] > lo && c->release_m[i] <= xs[j]) return;
    }
    /* the probes: the far contacts interpolated from the samples around the lowest */
    struct far_sum fs;
    const int far = far_prepare(c, b, xs, ts, m, j, &fs);
    fs.probes = 0;
    refine_by_brent(c, b, far ? &fs : NULL, xs[j], best, lo, F_lo, hi, F_hi, F_min, x_min);
    if (far) c->far_evaluations += fs.probes;
}

mft_status mft_contact_unload(mft_contact *c, unsigned mode, double beta, double tol,
                              mft_unloading_result *out, mft_error *err) {
    MFT__RETURN_IF(c == NULL || out == NULL, err, MFT_ERR_INVALID, "contact: NULL argument");
    MFT__RETURN_IF(!c->loaded, err, MFT_ERR_INVALID, "contact: unload before loading");
    MFT__RETURN_IF(mode != MFT_UNLOADING_ELASTIC && mode != MFT_UNLOADING_VISCOELASTIC, err,
                   MFT_ERR_INVALID, "contact: unknown unloading mode %u", mode);
    const int visco = mode == MFT_UNLOADING_VISCOELASTIC;
    MFT__RETURN_IF(visco && !mft__is_positive(beta), err, MFT_ERR_RANGE,
                   "contact: beta = %g must be finite and > 0", beta);
    c->unloaded = 0;
    for (int t = 0; t < c->threads; ++t) {
        visco_groups *vg = &c->visco_groups[t];
        c->visco_clusters[t].proxies = 0;
        vg->samples = vg->proxies = 0;
        for (int g = 0; g < vg->count; ++g) vg->group[g].group_samples = vg->group[g].proxies = 0;
    }
    c->far_evaluations = 0;
    c->far_deviation = 0.0;
    const enum branch b = visco ? BRANCH_VISCOELASTIC : BRANCH_ELASTIC;
    const double delta_max = c->loading.delta_max_m;
    mft_unloading_result r = {0};
    r.mode = mode;
    r.beta = visco ? beta : NAN;
    r.work_J = 0.0;

    const size_t mine = own_blocks(c);
    double delta_end = delta_max;
    /* samples: see unloading_samples */
    const int release_samples = !visco && c->active <= c->curve_points;
    size_t m = 0;
    int sampled = 0;
    c->streamed = 0;
    if (visco) {
        /* contacts are independent: solved in parallel (this part's own), each into its own
         * slot, and summed in index order afterwards so the result does not depend on the
         * thread count; the decision to stream depends only on numbers every part shares */
        for (int t = 0; t < c->threads; ++t) c->stores[t].count = 0;
        c->beta = beta; /* the paths' law, for their dense output (path_of) */
        c->tol = tol;
        c->law = mft__muller_law_make(c->material.gent_schultz_n, 1.0, tol);
#pragma omp parallel for schedule(static)
        for (long li = 0; li < (long)c->active; ++li)
            c->muller_K[li] = mft_muller_K(&c->material, c->radius_m[li], beta);
        MFT__TRY(prepare_table(c, err));
        r.paths_tabulated = c->table != NULL;
        r.reference_paths = c->table_info.reference_paths + c->table_info.checked_paths;
        /* tabulated paths cost less to interpolate again than to keep (and the memory a
         * kept path needs is read from main memory when sampled): streamed */
        c->streamed = c->table != NULL || (double)c->active * PATH_NODES_NOMINAL * 2.0 *
                                                      sizeof(double) >
                                              (double)c->path_budget;
        if (c->streamed) {
            const mft_status st = unload_streamed(c, &r, &delta_end, &m, err);
            if (st != MFT_OK) return st;
            sampled = 1;
        } else {
            size_t lo, hi;
            own_active(c, &lo, &hi);
            path_round pr = path_round_start(hi - lo);
            integrate_paths(c, lo, hi, &pr, err);
            if (pr.stop) return interrupted(&pr, err);
            if (c->progress != NULL && pr.failed_at == SIZE_MAX) /* the end: no stop then */
                (void)c->progress(pr.total, pr.total, c->progress_user);
            const mft_status st = gather_failure(c, &pr, err);
            if (st != MFT_OK) return st;
            path_totals(c, &r, &delta_end);
        }
    } else {
        /* releases are closed form: every part knows all of them */
        for (size_t i = 0; i < c->active; ++i) {
            c->release_m[i] = c->gap_m[i] + MFT_JKR_D_FIXED_GRIP * c->delta0_m[i];
            delta_end = fmin(delta_end, c->release_m[i]);
        }
        const double P_c = mft_jkr_work_potential_bar(MFT_JKR_A_FIXED_GRIP);
        for (size_t lb = 0; lb < mine; ++lb) {
            size_t b_lo, b_hi;
            block_range(c, lb, c->active, &b_lo, &b_hi);
            double W = 0.0;
            for (size_t i = b_lo; i < b_hi; ++i)
                W += c->F0_N[i] * c->delta0_m[i] *
                     (mft_jkr_work_potential_bar(c->a_max_bar[i]) - P_c);
            c->partials[lb] = W;
        }
        sum_blocks(c, c->partials, 1, &r.work_J);
    }
    r.delta_at_release_m = delta_end;
    r.hysteresis_J = c->loading.work_J - r.work_J;
    c->mode = mode;

    if (!sampled) {
        m = unloading_samples(c, delta_end, release_samples);
        totals_at_samples(c, b, c->sample_m, m, c->sample_totals);
        if (!visco) c->curve_clustered = clustered_blocks(c);
    }
    c->unloaded = 1;
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    double F_min, x_min;
    locate_pull_off(c, b, c->sample_m, c->sample_totals, m, release_samples, &F_min, &x_min);
    gsl_set_error_handler(old);
    r.pull_off_N = -F_min;
    r.delta_at_pull_off_m = x_min;

    /* the curve: samples in order, the pull-off in its place, both sides of each release */
    curve_buffer *cb = &c->unload_curve;
    cb->count = 0;
    int pull_off_written = 0;
    for (size_t k = 0; k < m; ++k) {
        const double x = c->sample_m[k];
        if (!pull_off_written && x_min >= x) {
            if (x_min > x) curve_push(cb, x_min, totals_at(c, b, x_min, c->count));
            pull_off_written = 1;
        }
        curve_push(cb, x, c->sample_totals[k]);
        if (release_samples) {
            /* just below a release: same Δ without the released contacts */
            int releases = 0;
            for (size_t i = 0; i < c->active; ++i) releases |= c->release_m[i] == x;
            if (releases) {
                totals t = totals_at(c, b, nextafter(x, -INFINITY), c->count);
                curve_push(cb, x, t);
            }
        }
    }
    /* the duplicate event abscissae produce duplicate rows: drop exact repeats */
    size_t w = 0;
    for (size_t k = 0; k < cb->count; ++k) {
        if (w > 0 && cb->delta_m[k] == cb->delta_m[w - 1] && cb->force_N[k] == cb->force_N[w - 1] &&
            cb->contacts[k] == cb->contacts[w - 1])
            continue;
        cb->delta_m[w] = cb->delta_m[k];
        cb->force_N[w] = cb->force_N[k];
        cb->area_m2[w] = cb->area_m2[k];
        cb->contact_line_m[w] = cb->contact_line_m[k];
        cb->contacts[w] = cb->contacts[k];
        ++w;
    }
    cb->count = w;
    *out = r;
    return MFT_OK;
}

void mft_contact_set_progress(mft_contact *c, mft_contact_progress_fn fn, void *user) {
    if (c == NULL) return;
    c->progress = fn;
    c->progress_user = user;
}

static mft_curve curve_view(const curve_buffer *cb) {
    return (mft_curve){cb->count, cb->delta_m, cb->force_N, cb->area_m2, cb->contact_line_m,
                       cb->contacts};
}

mft_curve mft_contact_loading_curve(const mft_contact *c) {
    return c->loaded ? curve_view(&c->load_curve) : (mft_curve){0};
}

mft_curve mft_contact_unloading_curve(const mft_contact *c) {
    return c->unloaded ? curve_view(&c->unload_curve) : (mft_curve){0};
}

/* Streamed paths, an approach outside the kept nodes: every contact still attached at delta_m
 * has its path integrated again down to it (the same nodes, so the same bits as kept paths). */
static double streamed_load_N(const mft_contact *c, double delta_m) {
    const long blocks = (long)own_blocks(c);
#pragma omp parallel for schedule(dynamic, 1)
    for (long lb = 0; lb < blocks; ++lb) {
        size_t lo, hi;
        block_range(c, (size_t)lb, c->active, &lo, &hi);
        const int t = mft__thread_index();
        totals tot = {0.0, 0.0, 0.0, 0};
        for (size_t i = lo; i < hi; ++i) {
            if (!(delta_m > c->release_m[i])) continue;
            const double d_bar = (delta_m - c->gap_m[i]) / c->delta0_m[i];
            if (solve_path(c, t, i, d_bar) != MFT_OK) {
                tot.F = NAN;
                continue;
            }
            mft__path_view v;
            mft__muller_path_view(c->solvers[t], &v);
            const double a_bar = mft__path_view_a_bar(&v, d_bar);
            if (a_bar > 0.0) add_contact(c, i, a_bar, d_bar, &tot);
        }
        totals_to_vector(tot, c->partials + 4 * lb);
    }
    double sum[4];
    sum_blocks(c, c->partials, 4, sum);
    return sum[0];
}

double mft_contact_unloading_load_N(const mft_contact *c, double delta_m) {
    if (!c->unloaded) return NAN;
    const int visco = c->mode == MFT_UNLOADING_VISCOELASTIC;
    if (visco && c->streamed && !(delta_m >= c->bracket_lo_m && delta_m <= c->bracket_hi_m))
        return streamed_load_N(c, delta_m);
    return totals_at(c, visco ? BRANCH_VISCOELASTIC : BRANCH_ELASTIC, delta_m, c->count).F;
}

void mft_contact_set_paths(mft_contact *c, mft_paths_mode mode) {
    if (c != NULL) c->paths_mode = mode;
}

void mft_contact_set_path_budget(mft_contact *c, size_t bytes) {
    if (c != NULL) c->path_budget = bytes;
}
