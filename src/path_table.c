/* src/path_table.c: Muller paths interpolated from a table of reference paths.
 *
 * A contact's viscoelastic path depends only on the law (n, tolerance), on K (through its
 * radius and the rate) and on its start, the JKR equilibrium (ā_s, δ̄_s) at Δ_max. In the
 * variables s = ā_s^(1/2) (the start (s², 3s⁴ − 2s) is a polynomial of s: no branch point of
 * the JKR equilibrium near the table) and ln K, every feature of a path is a smooth function:
 *   - the switch of variables, where q = dā/dδ̄ crosses 1, at (ā_sw, δ̄_sw);
 *   - the detachment δ̄_d and the work ∫F̄ dδ̄;
 *   - phase D, ā at δ̄ = δ̄_sw + u (δ̄_s − δ̄_sw) for u in (0, 1);
 *   - phase A, δ̄ at ā = v ā_sw for v in (0, 1).
 * The table holds these at fixed grids of u and v for reference paths on Chebyshev–Lobatto
 * points, per panel of (s, ln K), and a contact's path is their barycentric interpolation at
 * its own (s, ln K): its nodes, in the form a solved path has, with the same dense output
 * (the derivatives at each node come from the law at the node's state).
 *
 * The grids of u and v are the nodes of a path solved at the table's tolerance from the
 * panel's centre, so their spacing is what the dense output needs there. The reference paths
 * are integrated 100 times more tightly. Two check paths per panel, between the interpolation
 * points where the error of a Lagrange interpolant peaks, are integrated directly and compared
 * with their interpolated paths: the values at the grid, the dense output between the nodes and
 * the work. If one misses, the panels are halved and everything is built again (twice at
 * most); then the table is refused and the caller integrates every path. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "mft/contact.h"
#include "mft/jkr.h"

/* Panel widths and Chebyshev degrees: with n = 0.25 and K from 0.1 to 10, panels 0.075–0.1 wide
 * in s at degree 8 and ±1.6 % in K at degree 3 interpolated the grid values to 1e-11 (measured
 * before this code, against paths at tolerance 1e-13); the checks guard the wider ln K panels
 * (±2 %) and every other law. */
#define S_PANEL_WIDTH 0.08
#define S_DEGREE 8
#define LNK_PANEL_WIDTH 0.04
#define K_DEGREE 3
_Static_assert((S_DEGREE + 1) * (K_DEGREE + 1) == MFT__PATH_TABLE_REFS,
               "a spot's weights are the reference paths'");
/* A range narrower than this is a point: one interpolation node, its value used across the
 * range (the paths' features vary by O(1) per unit of s and ln K). */
#define POINT_RANGE 1e-12
#define REFERENCE_TOLERANCE_FACTOR 1e-2
/* What the check paths may miss by, in units of the tolerance: the grid values and δ̄_d (the
 * integration's own accuracy is about 1 tol), the dense output between nodes (the bound the
 * solver's own step control uses, DENSE_FACTOR in muller.c), the work (relative). */
#define NODE_CHECK_FACTOR 1e2
#define DENSE_CHECK_FACTOR 1e3
#define WORK_CHECK_FACTOR 1e2
#define MAX_REFINEMENTS 2
#define TOLERANCE_TEXT(x) TOLERANCE_TEXT_OF(x) /* a tolerance's macro as written, in a message */
#define TOLERANCE_TEXT_OF(x) #x
#define FIELDS_BEFORE_GRID 4 /* δ̄_sw, ā_sw, δ̄_d, work */
#define GRID_GAP 1e-6           /* no grid point nearer than this to the switch, in u or v */
#define START_SLACK 1e-9        /* |δ̄_s − δ̄_eq(ā_s)| of an equilibrium start, relative */

typedef struct mft__path_table_panel {
    size_t nu, nv;
    double *u, *v;  /* the grids, both decreasing, inside (0, 1) */
    double *values; /* field f of reference r at values[r * fields + f]: a path is synthesised
                     * a reference at a time over contiguous fields, which vectorises */
} panel;

struct mft__path_table {
    double n, tol;
    double s_lo, lk_lo, hs, hk; /* first panel's corner, panel widths */
    size_t ns, nk;              /* panels in s and in ln K */
    int qs, qk;                 /* degrees (0: the range is a point) */
    double cos_s[S_DEGREE + 1], cos_k[K_DEGREE + 1]; /* cos(πj/q): the Lobatto points */
    size_t refs;                /* reference paths per panel, (qs + 1)(qk + 1) */
    panel *panels;              /* [ik · ns + is] */
};

/* The j-th of the q + 1 Chebyshev–Lobatto points of [lo, lo + h], increasing, from
 * cos_q[j] = cos(πj/q) (computed once per table: every synthesised path weighs 13 of them). */
static double lobatto(double lo, double h, int q, const double *cos_q, int j) {
    if (q == 0) return lo + 0.5 * h;
    return lo + 0.5 * h * (1.0 - cos_q[j]);
}

void mft__lobatto_basis(const double *points, int count, double x, double *w) {
    /* w_j = c_j/(x − p_j) / Σ_k c_k/(x − p_k), multiplied through by Π_k (x − p_k): the
     * products of the other differences (prefix times suffix) and one division, instead of
     * 2·count divisions (the bases of a million contacts were 4 % of a cycle). The differences
     * are in units of the points' span, so that the products stay near 1: for interpolation,
     * x within or near the points (far outside, the products overflow). */
    const double unit = count > 1 ? 1.0 / fabs(points[count - 1] - points[0]) : 1.0;
    double prefix = 1.0;
    for (int j = 0; j < count; ++j) {
        if (x == points[j]) {
            for (int k = 0; k < count; ++k) w[k] = k == j ? 1.0 : 0.0;
            return;
        }
        w[j] = (j & 1 ? -prefix : prefix) * (j == 0 || j == count - 1 ? 0.5 : 1.0);
        prefix *= (x - points[j]) * unit;
    }
    double suffix = 1.0, sum = 0.0;
    for (int j = count - 1; j >= 0; --j) {
        w[j] *= suffix;
        suffix *= (x - points[j]) * unit;
        sum += w[j];
    }
    const double inv = 1.0 / sum;
    for (int j = 0; j < count; ++j) w[j] *= inv;
}

/* Barycentric Lagrange weights of x on those points. */
static void lagrange_weights(double lo, double h, int q, const double *cos_q, double x,
                             double *w) {
    if (q == 0) {
        w[0] = 1.0;
        return;
    }
    double points[S_DEGREE > K_DEGREE ? S_DEGREE + 1 : K_DEGREE + 1];
    for (int j = 0; j <= q; ++j) points[j] = lobatto(lo, h, q, cos_q, j);
    mft__lobatto_basis(points, q + 1, x, w);
}

static size_t fields_of(const panel *p) { return FIELDS_BEFORE_GRID + p->nu + p->nv; }

/* The equilibrium start of s = ā_s^(1/2). */
static void start_of(double s, double *a, double *d) {
    *a = s * s;
    *d = mft_jkr_equilibrium_delta_bar(*a);
}

/* Integrates the path from s at K and writes its fields on panel p's grid into out. The
 * panel's grid must be set. */
static int tabulate(const mft__path_table *t, const panel *p, mft_muller_path *path, double K,
                    double s, double tol, double *out) {
    double a, d, a_sw, d_sw;
    start_of(s, &a, &d);
    if (mft__muller_path_solve_until(path, t->n, K, a, d, tol, -INFINITY) != MFT_OK) return 0;
    if (!mft__muller_path_exact_switch(path, &a_sw, &d_sw)) return 0;
    const mft_muller_summary *sum = mft_muller_path_summary(path);
    out[0] = d_sw;
    out[1] = a_sw;
    out[2] = sum->delta_bar_detach;
    out[3] = sum->work_bar;
    mft__path_view view;
    mft__muller_path_view(path, &view);
    mft__path_cursor cursor = {0};
    for (size_t m = 0; m < p->nu; ++m)
        out[FIELDS_BEFORE_GRID + m] =
            mft__path_view_a_bar_at(&view, d_sw + p->u[m] * (d - d_sw), &cursor);
    mft__path_cursor cursor_a = {0};
    for (size_t m = 0; m < p->nv; ++m)
        out[FIELDS_BEFORE_GRID + p->nu + m] =
            mft__path_view_delta_bar_at_a(&view, p->v[m] * a_sw, &cursor_a);
    for (size_t f = 0; f < FIELDS_BEFORE_GRID + p->nu + p->nv; ++f)
        if (!isfinite(out[f])) return 0;
    return 1;
}

/* Panel p's grid from the nodes of the path from its centre at the table's tolerance. */
static int make_grid(const mft__path_table *t, panel *p, mft_muller_path *path, double K,
                     double s) {
    double a, d, a_sw, d_sw;
    start_of(s, &a, &d);
    if (mft__muller_path_solve_until(path, t->n, K, a, d, t->tol, -INFINITY) != MFT_OK) return 0;
    if (!mft__muller_path_exact_switch(path, &a_sw, &d_sw)) return 0;
    const double *na, *nd;
    const size_t count = mft_muller_path_nodes(path, &na, &nd);
    p->u = malloc(count * sizeof(double));
    p->v = malloc(count * sizeof(double));
    if (p->u == NULL || p->v == NULL) return 0;
    p->nu = p->nv = 0;
    /* not a sticking node at the start, nor nodes so close to the switch (the solver's switch
     * node lands anywhere in its step) that an interpolation error could cross it */
    for (size_t k = 1; k + 1 < count; ++k) {
        if (nd[k] > d_sw) {
            const double u = (nd[k] - d_sw) / (d - d_sw);
            if (u < 1.0 - 1e-12 && u > GRID_GAP) p->u[p->nu++] = u;
        } else if (na[k] < a_sw) {
            const double v = na[k] / a_sw;
            if (v < 1.0 - GRID_GAP) p->v[p->nv++] = v;
        }
    }
    return p->nu > 0 && p->nv > 0;
}

static panel *panel_at(const mft__path_table *t, size_t is, size_t ik) {
    return &t->panels[ik * t->ns + is];
}

static double panel_s(const mft__path_table *t, size_t is) { return t->s_lo + (double)is * t->hs; }
static double panel_lk(const mft__path_table *t, size_t ik) {
    return t->lk_lo + (double)ik * t->hk;
}

void mft__path_table_free(mft__path_table *table) {
    if (table == NULL) return;
    if (table->panels != NULL)
        for (size_t p = 0; p < table->ns * table->nk; ++p) {
            free(table->panels[p].u);
            free(table->panels[p].v);
            free(table->panels[p].values);
        }
    free(table->panels);
    free(table);
}

/* The panel of (s, ln K), and the weights of its reference paths there; 0 outside the table. */
static const panel *weights_at(const mft__path_table *t, double s, double lk, double *w) {
    /* a range that is a point has one node, and no panel width */
    if ((t->qs == 0 && !(fabs(s - t->s_lo) <= POINT_RANGE)) ||
        (t->qk == 0 && !(fabs(lk - t->lk_lo) <= POINT_RANGE)))
        return NULL;
    const double fs = t->qs == 0 ? 0.0 : (s - t->s_lo) / t->hs;
    const double fk = t->qk == 0 ? 0.0 : (lk - t->lk_lo) / t->hk;
    const double slack = 1e-9; /* rounding at the ends of the ranges */
    if (!(fs >= -slack && fs <= (double)t->ns + slack && fk >= -slack &&
          fk <= (double)t->nk + slack))
        return NULL;
    size_t is = fs <= 0.0 ? 0 : (size_t)fs, ik = fk <= 0.0 ? 0 : (size_t)fk;
    if (is >= t->ns) is = t->ns - 1;
    if (ik >= t->nk) ik = t->nk - 1;
    double ws[S_DEGREE + 1], wk[K_DEGREE + 1];
    lagrange_weights(panel_s(t, is), t->hs, t->qs, t->cos_s, s, ws);
    lagrange_weights(panel_lk(t, ik), t->hk, t->qk, t->cos_k, lk, wk);
    for (int k = 0; k <= t->qk; ++k)
        for (int l = 0; l <= t->qs; ++l) w[k * (t->qs + 1) + l] = wk[k] * ws[l];
    return panel_at(t, is, ik);
}

static double field_at(const mft__path_table *t, const panel *p, size_t f, const double *w) {
    const size_t nf = fields_of(p);
    double sum = 0.0;
    for (size_t r = 0; r < t->refs; ++r) sum += w[r] * p->values[r * nf + f];
    return sum;
}

/* out[i] = field_at(f0 + i) for i < count, the same sums in the same order (the same bits),
 * accumulated a reference at a time over contiguous memory (with AVX2 where the processor has
 * it). Sixteen fields at a time (four vectors of four), then four, then one, stay in
 * registers over all the references: summed in out[] itself, every reference cost a load and
 * a store of each field, and the stores bound the loop (the synthesis's largest part). Each
 * sum is a product then an addition a reference, in the references' order, as field_at's. */
#if defined(__GNUC__)
typedef double fields_vector __attribute__((vector_size(4 * sizeof(double))));
/* the same, as it lies in the table: aligned as a double, and read through a double's type */
typedef double fields_vector_u
    __attribute__((vector_size(4 * sizeof(double)), aligned(sizeof(double)), may_alias));
#define FIELDS_BLOCK 16
#else
#define FIELDS_BLOCK 0
#endif
MFT__AVX2_CLONES static void fields_at(const mft__path_table *t, const panel *p, size_t f0,
                                       size_t count, const double *w, double *restrict out) {
    const size_t nf = fields_of(p);
    const double *values = p->values + f0;
    size_t i0 = 0;
#if FIELDS_BLOCK > 0
    for (; i0 + FIELDS_BLOCK <= count; i0 += FIELDS_BLOCK) {
        fields_vector a0 = {0.0, 0.0, 0.0, 0.0}, a1 = a0, a2 = a0, a3 = a0;
        for (size_t r = 0; r < t->refs; ++r) {
            const double wr = w[r];
            const fields_vector_u *row = (const fields_vector_u *)(values + r * nf + i0);
            a0 += wr * row[0];
            a1 += wr * row[1];
            a2 += wr * row[2];
            a3 += wr * row[3];
        }
        memcpy(out + i0, &a0, sizeof a0);
        memcpy(out + i0 + 4, &a1, sizeof a1);
        memcpy(out + i0 + 8, &a2, sizeof a2);
        memcpy(out + i0 + 12, &a3, sizeof a3);
    }
    for (; i0 + 4 <= count; i0 += 4) { /* then four at a time */
        fields_vector a = {0.0, 0.0, 0.0, 0.0};
        for (size_t r = 0; r < t->refs; ++r)
            a += w[r] * *(const fields_vector_u *)(values + r * nf + i0);
        memcpy(out + i0, &a, sizeof a);
    }
#endif
    for (; i0 < count; ++i0) { /* and one at a time */
        double a = 0.0;
        for (size_t r = 0; r < t->refs; ++r) a += w[r] * values[r * nf + i0];
        out[i0] = a;
    }
}

size_t mft__path_table_locate(const mft__path_table *t, double K, double a_bar_start,
                              double delta_bar_start, mft__path_spot *spot) {
    /* tabulated from equilibrium starts: a start that would first stick is not one of them */
    if (!(fabs(delta_bar_start - mft_jkr_equilibrium_delta_bar(a_bar_start)) <=
          START_SLACK * (1.0 + fabs(delta_bar_start))))
        return 0;
    const panel *p = weights_at(t, sqrt(a_bar_start), log(K), spot->w);
    spot->panel = p;
    return p == NULL ? 0 : p->nu + p->nv + 3;
}

mft_status mft__path_table_fill(const mft__path_table *t, const mft__path_spot *spot,
                                double a_bar_start, double delta_bar_start, double keep_bar,
                                double stop_bar, double *a, double *d, size_t *first,
                                size_t *kept_out, size_t *switch_index,
                                mft_muller_summary *summary) {
    const panel *p = spot->panel;
    const double *w = spot->w;
    const size_t count = p->nu + p->nv + 3, sw = p->nu + 1;
    *switch_index = sw;
    double head[FIELDS_BEFORE_GRID];
    fields_at(t, p, 0, FIELDS_BEFORE_GRID, w, head);
    const double d_sw = head[0], a_sw = head[1], d_detach = head[2];
    /* phase A's nodes: ā on the grid, δ̄ interpolated; the last, detachment */
    for (size_t m = 0; m < p->nv; ++m) a[sw + 1 + m] = p->v[m] * a_sw;
    a[count - 1] = 0.0;
    d[count - 1] = d_detach;
    size_t k0 = 0, kept = count; /* nodes [k0, kept) are made */
    if (keep_bar <= d_sw) {
        /* the first node wanted is in phase A: the last one at or above keep_bar, found by
         * bisection on the interpolated δ̄ (decreasing); the nodes before it are not made */
        size_t lo = sw, hi = count; /* d[lo] >= keep_bar; every node from hi is below */
        while (hi - lo > 1) {
            const size_t mid = lo + (hi - lo) / 2;
            const double dm = mid + 1 == count
                                  ? d_detach
                                  : field_at(t, p, FIELDS_BEFORE_GRID + p->nu + (mid - sw - 1), w);
            if (dm >= keep_bar)
                lo = mid;
            else
                hi = mid;
        }
        k0 = lo;
        for (size_t k = 0; k < k0; ++k) a[k] = d[k] = NAN;
    } else {
        /* phase D's nodes: δ̄ on the grid, ā interpolated from the last node at or above
         * keep_bar on (a window's first; the nodes before it are not made) */
        a[0] = a_bar_start;
        d[0] = delta_bar_start;
        for (size_t m = 0; m < p->nu; ++m) d[1 + m] = d_sw + p->u[m] * (delta_bar_start - d_sw);
        while (k0 + 1 < sw && d[k0 + 1] >= keep_bar) ++k0;
        /* ... down to the first node below stop_bar: when phase D's grid has one (its δ̄ are
         * known before any field is made; a pull-off window's, nearly always), neither the
         * nodes after it nor phase A's are made */
        if (stop_bar > d[sw - 1]) /* (the grid's δ̄ do not increase: else none is below) */
            for (size_t k = k0; k < sw; ++k)
                if (d[k] < stop_bar) {
                    kept = k + 1;
                    break;
                }
        const size_t from = k0 > 0 ? k0 : 1, upto = kept < sw ? kept : sw;
        if (upto > from) fields_at(t, p, FIELDS_BEFORE_GRID + from - 1, upto - from, w, a + from);
        /* near the start ā is flat to rounding (q ∝ g^(1/n), g from 0): interpolated, the
         * first grid node's could exceed the start's by an ulp (fmin's value, not a libm
         * call); further on, a node above the one before it is an interpolation gone wrong,
         * refused by the order check below (at 10^6 caps the first node was the only one
         * ever raised: the same bits as a running minimum over all) */
        if (from == 1 && upto > 1 && !(a[1] < a[0])) a[1] = a[0];
        for (size_t k = 0; k < k0; ++k) a[k] = d[k] = NAN;
    }
    if (kept > sw) { /* phase A's nodes too */
        if (k0 <= sw) {
            a[sw] = a_sw;
            d[sw] = d_sw;
        }
        const size_t m0 = k0 > sw + 1 ? k0 - sw - 1 : 0;
        fields_at(t, p, FIELDS_BEFORE_GRID + p->nu + m0, p->nv - m0, w, d + sw + 1 + m0);
        /* near detachment δ̄ is flat in ā (δ̄ − δ̄_d ∝ ā^(1+1/n)), so the last grid node's δ̄
         * can be interpolated to or below the detachment's by the interpolation's own error
         * (met at tolerances 1e-10 to 1e-7, a node ~1e-3 above ā = 0, 1e-14 to 2e-10 below
         * δ̄_d). A true path's δ̄ rises with ā (p > 0): such a node goes an ulp above δ̄_d. A
         * disorder larger than the checks allow the grid values is refused below. */
        double *d_last = &d[count - 2];
        if (count - 2 > sw && count - 2 >= k0 && !(*d_last > d_detach) &&
            d_detach - *d_last <= NODE_CHECK_FACTOR * t->tol * (1.0 + fabs(d_detach)))
            *d_last = nextafter(d_detach, INFINITY);
        if (stop_bar > -INFINITY)
            for (size_t k = sw > k0 ? sw : k0; k < count; ++k)
                if (d[k] < stop_bar) {
                    kept = k + 1;
                    break;
                }
    }
    /* a path's nodes (those kept): δ̄ decreasing, ā not increasing (strictly in phase A) */
    for (size_t k = k0; k + 1 < kept; ++k)
        if (!(d[k + 1] < d[k]) || !(a[k + 1] <= a[k]) || (k >= sw && !(a[k + 1] < a[k])))
            return MFT_ERR_NUMERIC;
    *summary = (mft_muller_summary){a_bar_start, delta_bar_start, NAN, NAN, NAN, NAN, NAN, 0};
    if (kept == count) {
        summary->delta_bar_detach = d_detach;
        summary->work_bar = head[3];
    }
    *first = k0;
    *kept_out = kept;
    return MFT_OK;
}

mft_status mft__path_table_path(const mft__path_table *t, mft_muller_path *path, double K,
                                double a_bar_start, double delta_bar_start, double stop_bar) {
    mft__path_spot spot;
    const size_t count = mft__path_table_locate(t, K, a_bar_start, delta_bar_start, &spot);
    if (count == 0) return MFT_ERR_RANGE;
    double *a, *d;
    if (!mft__muller_path_prepare(path, t->n, K, t->tol, count, &a, &d)) return MFT_ERR_NOMEM;
    size_t first, kept, sw;
    mft_muller_summary s;
    const mft_status st = mft__path_table_fill(t, &spot, a_bar_start, delta_bar_start, INFINITY,
                                               stop_bar, a, d, &first, &kept, &sw, &s);
    if (st != MFT_OK) return st;
    mft__muller_path_finish(path, kept, sw, kept < count, &s);
    return MFT_OK;
}

/* Checks the table at (s, ln K) against a direct integration: the largest errors so far in
 * err[0] (grid values, switch, detachment), err[1] (dense output), err[2] (work, relative);
 * 0 when the direct path cannot be integrated or memory runs out. */
static int check_at(const mft__path_table *t, const panel *p, mft_muller_path *direct,
                    mft_muller_path *synthesised, double s, double lk, double *err) {
    const size_t nf = fields_of(p);
    double *exact = malloc(nf * sizeof(double));
    if (exact == NULL) return 0;
    const double K = exp(lk);
    int ok = tabulate(t, p, direct, K, s, t->tol * REFERENCE_TOLERANCE_FACTOR, exact);
    double w[(S_DEGREE + 1) * (K_DEGREE + 1)];
    double a, d;
    start_of(s, &a, &d);
    ok = ok && weights_at(t, s, lk, w) == p;
    const mft_status st = ok ? mft__path_table_path(t, synthesised, K, a, d, -INFINITY) : MFT_OK;
    /* interpolated nodes out of order are a miss (narrower panels may mend it), not a failure */
    if (st == MFT_ERR_NUMERIC) err[0] = INFINITY;
    ok = ok && (st == MFT_OK || st == MFT_ERR_NUMERIC);
    if (ok && st == MFT_OK) {
        for (size_t f = 0; f < nf; ++f) {
            double e = fabs(field_at(t, p, f, w) - exact[f]);
            if (f == 3) e /= fabs(exact[f]);
            if (!isfinite(e)) e = INFINITY; /* fmax would drop a NaN */
            err[f == 3 ? 2 : 0] = fmax(err[f == 3 ? 2 : 0], e);
        }
        mft__path_view vd, vs;
        mft__muller_path_view(direct, &vd);
        mft__muller_path_view(synthesised, &vs);
        mft__path_cursor cd = {0}, cs = {0}, cda = {0}, csa = {0};
        for (size_t k = 0; k + 1 < vs.count; ++k) {
            if (k + 1 <= vs.switch_index) {
                const double x = 0.5 * (vs.d[k] + vs.d[k + 1]);
                err[1] = fmax(err[1], fabs(mft__path_view_a_bar_at(&vs, x, &cs) -
                                           mft__path_view_a_bar_at(&vd, x, &cd)));
            } else {
                const double x = 0.5 * (vs.a[k] + vs.a[k + 1]);
                err[1] = fmax(err[1], fabs(mft__path_view_delta_bar_at_a(&vs, x, &csa) -
                                           mft__path_view_delta_bar_at_a(&vd, x, &cda)));
            }
            if (!isfinite(err[1])) err[1] = INFINITY;
        }
    }
    free(exact);
    return ok;
}

/* One attempt at panel widths hs, hk: NULL if a path fails or runs out of memory (*missed 0)
 * or a check misses (*missed 1). */
static mft__path_table *build_once(double n, double lk_lo, double lk_hi, double s_lo,
                                   double s_hi, double tol, double hs, double hk,
                                   mft_muller_path **solvers, int threads,
                                   mft__path_table_info *info, int *missed) {
    memset(info, 0, sizeof *info);
    *missed = 0;
    mft__path_table *t = calloc(1, sizeof *t);
    if (t == NULL) return NULL;
    t->n = n;
    t->tol = tol;
    t->qs = s_hi - s_lo < POINT_RANGE ? 0 : S_DEGREE;
    t->qk = lk_hi - lk_lo < POINT_RANGE ? 0 : K_DEGREE;
    for (int j = 0; t->qs > 0 && j <= t->qs; ++j) t->cos_s[j] = cos(MFT__PI * j / t->qs);
    for (int j = 0; t->qk > 0 && j <= t->qk; ++j) t->cos_k[j] = cos(MFT__PI * j / t->qk);
    t->ns = t->qs == 0 ? 1 : (size_t)ceil((s_hi - s_lo) / hs);
    t->nk = t->qk == 0 ? 1 : (size_t)ceil((lk_hi - lk_lo) / hk);
    /* panels of equal width covering the range exactly */
    t->hs = t->qs == 0 ? 0.0 : (s_hi - s_lo) / (double)t->ns;
    t->hk = t->qk == 0 ? 0.0 : (lk_hi - lk_lo) / (double)t->nk;
    t->s_lo = s_lo;
    t->lk_lo = lk_lo;
    t->refs = (size_t)(t->qs + 1) * (size_t)(t->qk + 1);
    const size_t np = t->ns * t->nk;
    t->panels = calloc(np, sizeof(panel));
    if (t->panels == NULL) {
        free(t);
        return NULL;
    }
    int failed = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long lp = 0; lp < (long)np; ++lp) {
        panel *p = &t->panels[lp];
        const size_t is = (size_t)lp % t->ns, ik = (size_t)lp / t->ns;
        const double s = panel_s(t, is) + 0.5 * t->hs, lk = panel_lk(t, ik) + 0.5 * t->hk;
        int ok = make_grid(t, p, solvers[mft__thread_index()], exp(lk), s);
        if (ok) {
            p->values = malloc(fields_of(p) * t->refs * sizeof(double));
            ok = p->values != NULL;
        }
        if (!ok) {
#pragma omp atomic write
            failed = 1;
        }
    }
    const size_t jobs = np * t->refs;
    if (!failed) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
        for (long lj = 0; lj < (long)jobs; ++lj) {
            const size_t p = (size_t)lj / t->refs, r = (size_t)lj % t->refs;
            const size_t is = p % t->ns, ik = p / t->ns;
            const int k = (int)(r / (size_t)(t->qs + 1)), l = (int)(r % (size_t)(t->qs + 1));
            const double s = lobatto(panel_s(t, is), t->hs, t->qs, t->cos_s, l);
            const double K = exp(lobatto(panel_lk(t, ik), t->hk, t->qk, t->cos_k, k));
            panel *pn = &t->panels[p];
            if (!tabulate(t, pn, solvers[mft__thread_index()], K, s, tol * REFERENCE_TOLERANCE_FACTOR,
                          pn->values + r * fields_of(pn))) {
#pragma omp atomic write
                failed = 1;
            }
        }
    }
    /* two checks a panel: between the first two points in s (where a Lagrange interpolant's
     * error peaks) and between the middle two, both between the first two in ln K */
    double errors[3] = {0.0, 0.0, 0.0};
    if (!failed) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
        for (long lc = 0; lc < (long)(2 * np); ++lc) {
            const size_t p = (size_t)lc / 2, is = p % t->ns, ik = p / t->ns;
            const int j = lc % 2 == 0 ? 0 : t->qs / 2 - (t->qs > 1);
            const double s0 = panel_s(t, is), lk0 = panel_lk(t, ik);
            const double s = t->qs == 0 ? s0
                                        : 0.5 * (lobatto(s0, t->hs, t->qs, t->cos_s, j) +
                                                 lobatto(s0, t->hs, t->qs, t->cos_s, j + 1));
            const double lk = t->qk == 0 ? lk0
                                         : 0.5 * (lobatto(lk0, t->hk, t->qk, t->cos_k, 0) +
                                                  lobatto(lk0, t->hk, t->qk, t->cos_k, 1));
            double e[3] = {0.0, 0.0, 0.0};
            mft_muller_path *synthesised = mft_muller_path_create();
            const int ok = synthesised != NULL &&
                           check_at(t, &t->panels[p], solvers[mft__thread_index()], synthesised,
                                    t->qs == 0 ? s_lo : s, t->qk == 0 ? lk_lo : lk, e);
            mft_muller_path_free(synthesised);
#pragma omp critical(mft_path_table_check)
            {
                if (!ok) failed = 1;
                for (int q = 0; q < 3; ++q) errors[q] = fmax(errors[q], e[q]);
            }
        }
    }
    *info = (mft__path_table_info){np * (t->refs + 1), 2 * np, np, errors[0], errors[1],
                                   errors[2]};
    if (failed || errors[0] > NODE_CHECK_FACTOR * tol || errors[1] > DENSE_CHECK_FACTOR * tol ||
        errors[2] > WORK_CHECK_FACTOR * tol) {
        *missed = !failed;
        mft__path_table_free(t);
        return NULL;
    }
    return t;
}

size_t mft__path_table_paths(double K_lo, double K_hi, double a_lo, double a_hi) {
    const double ds = sqrt(a_hi) - sqrt(a_lo), dk = log(K_hi / K_lo);
    const double ns = ds < POINT_RANGE ? 1.0 : ceil(ds / S_PANEL_WIDTH);
    const double nk = dk < POINT_RANGE ? 1.0 : ceil(dk / LNK_PANEL_WIDTH);
    const double refs = (ds < POINT_RANGE ? 1.0 : S_DEGREE + 1.0) * (dk < POINT_RANGE ? 1.0 : K_DEGREE + 1.0);
    const double paths = ns * nk * (refs + 3.0); /* the grid's path and two checks a panel */
    return isfinite(paths) && paths < 1e15 ? (size_t)paths : (size_t)1e15;
}

mft__path_table *mft__path_table_build(double n, double K_lo, double K_hi, double a_lo,
                                       double a_hi, double tol, mft_muller_path **solvers,
                                       int threads, mft__path_table_info *info,
                                       const char **why) {
    memset(info, 0, sizeof *info);
    if (tol == 0.0) tol = MFT_MULLER_DEFAULT_TOLERANCE;
    *why = "the tolerance is below " TOLERANCE_TEXT(MFT_CONTACT_TABLE_MIN_TOLERANCE)
           " (its reference paths would need less than 1e-14)";
    if (!(tol >= MFT_CONTACT_TABLE_MIN_TOLERANCE)) return NULL;
    *why = "the tolerance is above 1e-3 or n is outside (0, 1]";
    if (!(tol <= 1e-3) || !(n > 0.0 && n <= 1.0)) return NULL;
    *why = "the law is stiff (the quasi-elastic limit has its own integrator)";
    if (mft__muller_is_stiff(n, K_hi)) return NULL;
    *why = "the ranges of K or of the starts are not finite and positive";
    if (!(mft__is_positive(K_lo) && K_hi >= K_lo && isfinite(K_hi) && mft__is_positive(a_lo) &&
          a_hi >= a_lo && isfinite(a_hi)))
        return NULL;
    const double s_lo = sqrt(a_lo), s_hi = sqrt(a_hi), lk_lo = log(K_lo), lk_hi = log(K_hi);
    size_t paths = 0, checks = 0;
    for (int refine = 0; refine <= MAX_REFINEMENTS; ++refine) {
        const double scale = ldexp(1.0, -refine);
        int missed = 0;
        mft__path_table *t =
            build_once(n, lk_lo, lk_hi, s_lo, s_hi, tol, S_PANEL_WIDTH * scale,
                       LNK_PANEL_WIDTH * scale, solvers, threads, info, &missed);
        paths += info->reference_paths;
        checks += info->checked_paths;
        info->reference_paths = paths;
        info->checked_paths = checks;
        if (t != NULL) return t;
        if (!missed) {
            *why = "a reference or check path could not be integrated, or memory ran out";
            return NULL;
        }
    }
    *why = "its check paths missed their direct integrations even with panels 4 times narrower";
    return NULL;
}
