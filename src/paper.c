/* src/paper.c: the source paper's figure set — runs, cross-run figures and report.md
 * (mft/paper.h; MODEL.md section 8). Everything here reads the runs' summary.json and curve
 * files; nothing is computed again. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "internal.h"
#include "mft/paper.h"

static const mft_paper_run RUNS[] = {
    {"smooth", "5A, 6B, 6D", "smooth lens: JKR (elastic) and Muller unloading at 0.2, 2, 20 µm/s",
     1},
    {"sigma5", "2A-C, 5B, 6A, 6C",
     "σ = 5 µm, F_max = 25 mN: elastic and viscoelastic unloading at 0.2, 2, 20 µm/s", 1},
    {"sigma5_max_load", "3A-D", "σ = 5 µm, V = 2 µm/s: F_max = 12, 25, 35 mN", 0},
    {"sigma0", "4A, 4D", "σ = 0 (lattice), V = 0.2 µm/s, F_max = 25 mN", 1},
    {"sigma10", "4C, 4D", "σ = 10 µm, V = 0.2 µm/s, F_max = 25 mN", 1},
};
#define RUN_COUNT (sizeof RUNS / sizeof RUNS[0])

const mft_paper_run *mft_paper_runs(size_t *count) {
    *count = RUN_COUNT;
    return RUNS;
}

/* ---- reading the runs ------------------------------------------------------------------ */

static cJSON *load_summary(const char *out_dir, const char *run, mft_error *err) {
    char path[4200];
    snprintf(path, sizeof path, "%s/%s/summary.json", out_dir, run);
    char *text = mft__read_text_file(path, err);
    if (text == NULL) return NULL;
    cJSON *root = cJSON_Parse(text);
    free(text);
    if (root == NULL) mft__error_set(err, MFT_ERR_PARSE, "paper: %s is not valid JSON", path);
    return root;
}

static double num(const cJSON *o, const char *key) {
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static double stat(const cJSON *s, const char *key, const char *which) {
    return num(cJSON_GetObjectItemCaseSensitive(s, key), which);
}

static int is_mode(const cJSON *o, const char *mode) {
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(o, "unloading");
    return cJSON_IsString(m) && strcmp(m->valuestring, mode) == 0;
}

/* Same value to 1e-9 relative (velocities and loads come back through %.17g: exact, but the
 * caller's constants are written in other units). */
static int close_to(double a, double b) { return fabs(a - b) <= 1e-9 * fabs(b); }

/* The statistics entry of a cycle (velocity NaN: elastic). */
static const cJSON *find_stats(const cJSON *root, double velocity_m_s, double max_load_N) {
    const cJSON *s;
    cJSON_ArrayForEach(s, cJSON_GetObjectItemCaseSensitive(root, "statistics")) {
        if (isnan(velocity_m_s) ? !is_mode(s, "elastic")
                                : !close_to(num(s, "velocity_m_s"), velocity_m_s))
            continue;
        if (close_to(num(s, "max_load_N"), max_load_N)) return s;
    }
    return NULL;
}

/* Realization 0's curve file of a cycle. */
static const char *find_curve(const cJSON *root, double velocity_m_s, double max_load_N) {
    const cJSON *r;
    cJSON_ArrayForEach(r, cJSON_GetObjectItemCaseSensitive(root, "runs")) {
        if (num(r, "realization") != 0.0) continue;
        if (isnan(velocity_m_s) ? !is_mode(r, "elastic")
                                : !close_to(num(r, "velocity_m_s"), velocity_m_s))
            continue;
        if (!close_to(num(r, "max_load_N"), max_load_N)) continue;
        const cJSON *c = cJSON_GetObjectItemCaseSensitive(r, "curve_csv");
        return cJSON_IsString(c) ? c->valuestring : NULL;
    }
    return NULL;
}

static const char *mean_curve(const cJSON *stats) {
    const cJSON *c = cJSON_GetObjectItemCaseSensitive(stats, "mean_curve_csv");
    return cJSON_IsString(c) ? c->valuestring : NULL;
}

/* ---- figures --------------------------------------------------------------------------- */

#define V_SLOW 0.2e-6
#define V_MID 2e-6
#define F_MAX 0.025

static const char *const SIGMA_RUNS[] = {"sigma0", "sigma5", "sigma10"};
static const double SIGMA_UM[] = {0.0, 5.0, 10.0};
static const char *const SIGMA_COLOURS[] = {"#0072B2", "#009E73", "#D55E00"};

static mft_status emit(const char *figures, const char *name, mft__text *t,
                       mft_plot_scripts *scripts, mft_error *err) {
    const mft_status st = t->failed ? mft__error_set(err, MFT_ERR_NOMEM, "paper: out of memory")
                                    : mft_plot_script(figures, name, t->data, scripts, err);
    mft__text_free(t);
    return st;
}

static mft_status write_text(const char *path, mft__text *t, mft_error *err) {
    const mft_status st = t->failed ? mft__error_set(err, MFT_ERR_NOMEM, "paper: out of memory")
                                    : mft__write_file_atomic(path, t->data, t->length, err);
    mft__text_free(t);
    return st;
}

/* A loop as a closed polygon (Δ µm, F mN): the loading branch, the unloading branch, then
 * along F = 0 back to Δ = 0 where the contact jumped in. */
static mft_status loop_polygon(const char *out_dir, const char *run, const char *curve,
                               const char *dat_path, mft_error *err) {
    char path[4400];
    snprintf(path, sizeof path, "%s/%s/%s", out_dir, run, curve);
    char *csv = mft__read_text_file(path, err);
    if (csv == NULL) return err ? err->status : MFT_ERR_IO;
    mft__text t = {0};
    mft__text_appendf(&t, "# delta_um force_mN: closed loop of %s/%s\n", run, curve);
    double last_d = 0.0;
    char *save = NULL;
    int first = 1;
    for (char *line = strtok_r(csv, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        if (first) { /* header */
            first = 0;
            continue;
        }
        const char *comma = strchr(line, ',');
        if (comma == NULL) continue;
        char *end;
        const double d = strtod(comma + 1, &end);
        const double F = *end == ',' ? strtod(end + 1, NULL) : NAN;
        mft__text_appendf(&t, "%.10g %.10g\n", d * 1e6, F * 1e3);
        last_d = d;
    }
    mft__text_appendf(&t, "%.10g 0\n0 0\n", last_d * 1e6);
    free(csv);
    return write_text(dat_path, &t, err);
}

mft_status mft_paper_figures(const char *out_dir, mft_plot_scripts *scripts, mft_error *err) {
    char figures[4200], path[4400];
    snprintf(figures, sizeof figures, "%s/figures", out_dir);
    MFT__TRY(mft__make_dirs(figures, err));
    cJSON *sig[3] = {NULL, NULL, NULL}, *smooth = NULL, *rough = NULL;
    mft_status st = MFT_OK;
    for (int k = 0; k < 3 && st == MFT_OK; ++k)
        if ((sig[k] = load_summary(out_dir, SIGMA_RUNS[k], err)) == NULL) st = err->status;
    if (st == MFT_OK && (smooth = load_summary(out_dir, "smooth", err)) == NULL) st = err->status;
    if (st == MFT_OK && (rough = load_summary(out_dir, "sigma5", err)) == NULL) st = err->status;
    if (st != MFT_OK) goto done;

    /* Fig. 4: σ = 0, 5, 10 µm at 0.2 µm/s */
    {
        mft__text fd = {0}, af = {0}, po = {0};
        mft__text_appendf(&fd, "set xlabel \"Approach Δ (µm)\"\nset ylabel \"Force F (mN)\"\n"
                               "set key top left\nplot ");
        mft__text_appendf(&af, "set xlabel \"Force F (mN)\"\nset ylabel \"Real contact area A "
                               "(mm^2)\"\nset key bottom right\nplot ");
        mft__text dat = {0};
        mft__text_appendf(&dat, "# sigma_um po_over_jkr_mean po_over_jkr_std H_over_eah_mean "
                                "H_over_eah_std\n");
        for (int k = 0; k < 3; ++k) {
            const cJSON *s = find_stats(sig[k], V_SLOW, F_MAX);
            const char *c0 = find_curve(sig[k], V_SLOW, F_MAX);
            const char *cm = s ? mean_curve(s) : NULL;
            if (s == NULL || c0 == NULL || cm == NULL) {
                st = mft__error_set(err, MFT_ERR_PARSE,
                                    "paper: %s has no cycle at 0.2 um/s and 25 mN", SIGMA_RUNS[k]);
                mft__text_free(&fd);
                mft__text_free(&af);
                mft__text_free(&dat);
                goto done;
            }
            char every0[2][32], every_m[2][32];
            snprintf(path, sizeof path, "%s/%s/%s", out_dir, SIGMA_RUNS[k], c0);
            st = mft__curve_phase_every(path, every0[0], every0[1], sizeof every0[0], err);
            snprintf(path, sizeof path, "%s/%s/%s", out_dir, SIGMA_RUNS[k], cm);
            if (st == MFT_OK)
                st = mft__curve_phase_every(path, every_m[0], every_m[1], sizeof every_m[0], err);
            if (st != MFT_OK) {
                mft__text_free(&fd);
                mft__text_free(&af);
                mft__text_free(&dat);
                goto done;
            }
            mft__text_appendf(&fd,
                              "%s'../%s/%s' %s using ($2*1e6):($3*1e3) with lines dt 2 lw 2 lc "
                              "rgb \"%s\" notitle, \\\n     '../%s/%s' %s using ($2*1e6):"
                              "($3*1e3) with lines lw 2.5 lc rgb \"%s\" title \"σ = %g µm\"",
                              k ? ", \\\n     " : "", SIGMA_RUNS[k], c0, every0[0],
                              SIGMA_COLOURS[k], SIGMA_RUNS[k], c0, every0[1], SIGMA_COLOURS[k],
                              SIGMA_UM[k]);
            mft__text_appendf(&af,
                              "%s'../%s/%s' %s using ($3*1e3):($5*1e6) with lines dt 2 lw 2 lc "
                              "rgb \"%s\" notitle, \\\n     '../%s/%s' %s using ($3*1e3):"
                              "($5*1e6) with lines lw 2.5 lc rgb \"%s\" title \"σ = %g µm\"",
                              k ? ", \\\n     " : "", SIGMA_RUNS[k], cm, every_m[0],
                              SIGMA_COLOURS[k], SIGMA_RUNS[k], cm, every_m[1], SIGMA_COLOURS[k],
                              SIGMA_UM[k]);
            mft__text_appendf(&dat, "%g %.10g %.10g %.10g %.10g\n", SIGMA_UM[k],
                              stat(s, "pull_off_over_jkr", "mean"),
                              stat(s, "pull_off_over_jkr", "std"),
                              stat(s, "hysteresis_over_eah", "mean"),
                              stat(s, "hysteresis_over_eah", "std"));
        }
        mft__text_appendf(&fd, "\n");
        mft__text_appendf(&af, "\n");
        snprintf(path, sizeof path, "%s/fig4_vs_sigma.dat", figures);
        if ((st = write_text(path, &dat, err)) != MFT_OK) {
            mft__text_free(&fd);
            mft__text_free(&af);
            goto done;
        }
        mft__text_appendf(&po,
                          "set datafile separator whitespace\nset xlabel \"Height deviation σ "
                          "(µm)\"\nset ylabel \"F_{po} / F_{po,JKR}\"\nset xrange [-1:11]\n"
                          "set key top right\nplot 'fig4_vs_sigma.dat' using 1:2:3 with yerrorlines"
                          " pt 7 ps 1.3 lw 2 lc rgb \"#0072B2\" title \"V = 0.2 µm/s\"\n");
        if ((st = emit(figures, "fig4_f_delta_sigma", &fd, scripts, err)) != MFT_OK ||
            (st = emit(figures, "fig4_af_sigma", &af, scripts, err)) != MFT_OK ||
            (st = emit(figures, "fig4_pull_off_vs_sigma", &po, scripts, err)) != MFT_OK) {
            mft__text_free(&fd);
            mft__text_free(&af);
            goto done;
        }
    }

    /* Fig. 5A: the smooth lens, JKR against Muller at 2 µm/s, areas filled */
    {
        const char *ce = find_curve(smooth, NAN, F_MAX), *cv = find_curve(smooth, V_MID, F_MAX);
        if (ce == NULL || cv == NULL) {
            st = mft__error_set(err, MFT_ERR_PARSE,
                                "paper: smooth has no elastic or 2 um/s cycle at 25 mN");
            goto done;
        }
        char dat[4400];
        snprintf(dat, sizeof dat, "%s/fig5a_elastic_loop.dat", figures);
        if ((st = loop_polygon(out_dir, "smooth", ce, dat, err)) != MFT_OK) goto done;
        snprintf(dat, sizeof dat, "%s/fig5a_viscous_loop.dat", figures);
        if ((st = loop_polygon(out_dir, "smooth", cv, dat, err)) != MFT_OK) goto done;
        mft__text t = {0};
        mft__text_appendf(
            &t,
            "set datafile separator whitespace\nset xlabel \"Approach δ (µm)\"\n"
            "set ylabel \"Force F (mN)\"\nset key top left\nset style fill transparent solid 0.55"
            " noborder\nplot 'fig5a_viscous_loop.dat' using 1:2 with filledcurves closed "
            "fc rgb \"#56B4E9\" title \"viscous loss (VAH)\", \\\n     "
            "'fig5a_elastic_loop.dat' using 1:2 with filledcurves closed fc rgb \"#F0E442\" "
            "title \"elastic instabilities (EAH)\", \\\n     "
            "'fig5a_elastic_loop.dat' using 1:2 with lines lw 2 lc rgb \"black\" title \"JKR\","
            " \\\n     'fig5a_viscous_loop.dat' using 1:2 with lines lw 2 lc rgb \"#D55E00\" "
            "title \"Muller, V = 2 µm/s\"\n");
        if ((st = emit(figures, "fig5a_smooth_loops", &t, scripts, err)) != MFT_OK) goto done;
    }

    /* Fig. 6: F_po/F_po,JKR and H/EAH against V, rough and smooth */
    {
        mft__text dat = {0};
        mft__text_appendf(&dat, "# velocity_um_s po_over_jkr_mean po_over_jkr_std "
                                "H_over_eah_mean H_over_eah_std\n# rough (sigma = 5 um)\n");
        const cJSON *roots[2] = {rough, smooth};
        for (int r = 0; r < 2; ++r) {
            if (r) mft__text_appendf(&dat, "\n\n# smooth\n");
            const cJSON *s;
            cJSON_ArrayForEach(s, cJSON_GetObjectItemCaseSensitive(roots[r], "statistics")) {
                if (!is_mode(s, "viscoelastic") || !close_to(num(s, "max_load_N"), F_MAX))
                    continue;
                mft__text_appendf(&dat, "%.10g %.10g %.10g %.10g %.10g\n",
                                  num(s, "velocity_m_s") * 1e6, stat(s, "pull_off_over_jkr", "mean"),
                                  stat(s, "pull_off_over_jkr", "std"),
                                  stat(s, "hysteresis_over_eah", "mean"),
                                  stat(s, "hysteresis_over_eah", "std"));
            }
        }
        snprintf(path, sizeof path, "%s/fig6_vs_velocity.dat", figures);
        if ((st = write_text(path, &dat, err)) != MFT_OK) goto done;
        for (int q = 0; q < 2 && st == MFT_OK; ++q) {
            mft__text t = {0};
            mft__text_appendf(
                &t,
                "set datafile separator whitespace\nset logscale xy\nset format y \"10^{%%L}\"\n"
                "set xlabel \"Imposed velocity V (µm/s)\"\nset ylabel \"%s\"\nset key %s\n"
                "set offsets graph 0.05, graph 0.05, 0, 0\n"
                "plot 'fig6_vs_velocity.dat' index 0 using 1:%d:%d with yerrorlines pt 7 ps 1.3 "
                "lw 2 lc rgb \"#D55E00\" title \"rough, σ = 5 µm\", \\\n     "
                "'fig6_vs_velocity.dat' index 1 using 1:%d:%d with yerrorlines pt 5 ps 1.3 lw 2 "
                "lc rgb \"#0072B2\" title \"smooth\"\n",
                q == 0 ? "F_{po} / F_{po,JKR}" : "H / EAH", "center right", q == 0 ? 2 : 4,
                q == 0 ? 3 : 5, q == 0 ? 2 : 4, q == 0 ? 3 : 5);
            st = emit(figures, q == 0 ? "fig6_pull_off_vs_velocity" : "fig6_hysteresis_vs_velocity",
                      &t, scripts, err);
        }
    }
done:
    for (int k = 0; k < 3; ++k) cJSON_Delete(sig[k]);
    cJSON_Delete(smooth);
    cJSON_Delete(rough);
    return st;
}

/* ---- report ---------------------------------------------------------------------------- */

/* "mean ± std" of a statistic; digits significant (fixed = 0) or after the point (fixed = 1). */
static void pm(mft__text *t, const cJSON *s, const char *key, double scale, int digits,
               int fixed) {
    const double m = stat(s, key, "mean"), d = stat(s, key, "std");
    if (isnan(m)) {
        mft__text_appendf(t, " — |");
        return;
    }
    char a[64], b[64];
    if (fixed) {
        snprintf(a, sizeof a, "%.*f", digits, m * scale);
        snprintf(b, sizeof b, "%.*f", digits, d * scale);
    } else {
        snprintf(a, sizeof a, "%.*g", digits, m * scale);
        snprintf(b, sizeof b, "%.*g", digits, d * scale);
    }
    mft__text_appendf(t, " %s ± %s |", a, b);
}

mft_status mft_paper_report(const char *out_dir, mft_error *err) {
    mft__text t = {0};
    mft__text_appendf(
        &t, "# The paper's numerical results, reproduced by mft %s\n\n"
            "Violano, Chateauminois & Afferrante (2020), *Rate-dependent adhesion of viscoelastic "
            "contacts, Part II*. Reference set of MODEL.md section 8: E* = 0.83 MPa, Δγ0 = 0.037 "
            "J/m², c = 31 (m/s)^-0.25, n = 0.25, V_act = 0.8 V, R_L = 70 mm, caps of radius "
            "100-110 µm and mean height 40 µm at 2×10⁷ m⁻² on 10 mm × 10 mm. Mean ± standard "
            "deviation over the realizations of each run (5; the smooth lens has one). "
            "F_po,JKR = 1.5πR_LΔγ0 and EAH are those of the smooth lens.\n\n"
            "Produced by `mft paper`; every number is in the run's `summary.json`.\n",
        mft_version());
    mft_status st = MFT_OK;
    for (size_t r = 0; r < RUN_COUNT && st == MFT_OK; ++r) {
        cJSON *root = load_summary(out_dir, RUNS[r].name, err);
        if (root == NULL) {
            st = err->status;
            break;
        }
        mft__text_appendf(&t,
                          "\n## %s — Fig. %s\n\n%s. Scenario `examples/paper/%s.ini`, results in "
                          "`%s/`, figures in `%s/figures/`.\n\n"
                          "| unloading | V (µm/s) | F_max (mN) | contacts at F_max | A at F_max (mm²) "
                          "| F_po (mN) | F_po/F_po,JKR | H (nJ) | H/EAH | H viscous (nJ) |\n"
                          "|---|---|---|---|---|---|---|---|---|---|\n",
                          RUNS[r].name, RUNS[r].figures, RUNS[r].what, RUNS[r].name,
                          RUNS[r].name, RUNS[r].name);
        const cJSON *s;
        cJSON_ArrayForEach(s, cJSON_GetObjectItemCaseSensitive(root, "statistics")) {
            const double v = num(s, "velocity_m_s");
            char vs[32];
            if (isnan(v))
                snprintf(vs, sizeof vs, "—");
            else
                snprintf(vs, sizeof vs, "%g", v * 1e6);
            mft__text_appendf(&t, "| %s | %s | %g |", is_mode(s, "elastic") ? "elastic" : "viscoelastic",
                              vs, num(s, "max_load_N") * 1e3);
            pm(&t, s, "contacts_at_max", 1.0, 1, 1);
            pm(&t, s, "area_at_max_m2", 1e6, 4, 1);
            pm(&t, s, "pull_off_N", 1e3, 4, 0);
            pm(&t, s, "pull_off_over_jkr", 1.0, 4, 0);
            pm(&t, s, "hysteresis_J", 1e9, 4, 0);
            pm(&t, s, "hysteresis_over_eah", 1.0, 4, 0);
            pm(&t, s, "hysteresis_viscous_J", 1e9, 4, 0);
            mft__text_appendf(&t, "\n");
        }
        /* the probe: real area and contact line against the smooth lens at the same load */
        const cJSON *run0 = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(root, "runs"), 0);
        const cJSON *probe = cJSON_GetObjectItemCaseSensitive(run0, "probe");
        const cJSON *st0 = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(root, "statistics"), 0);
        if (cJSON_IsObject(probe)) {
            const double A = stat(st0, "probe_area_m2", "mean");
            const double L = stat(st0, "probe_contact_line_m", "mean");
            mft__text_appendf(&t,
                              "\nAt the probe load %g mN on the loading branch: real area %.4g ± "
                              "%.2g mm² against %.4g mm² for the smooth JKR lens (1/%.1f); contact "
                              "line %.4g ± %.2g mm against the smooth perimeter %.4g mm (%.2f×); "
                              "%.1f ± %.1f contacts.\n",
                              num(probe, "load_N") * 1e3, A * 1e6,
                              stat(st0, "probe_area_m2", "std") * 1e6,
                              num(probe, "smooth_area_m2") * 1e6, num(probe, "smooth_area_m2") / A,
                              L * 1e3, stat(st0, "probe_contact_line_m", "std") * 1e3,
                              num(probe, "smooth_contact_line_m") * 1e3,
                              L / num(probe, "smooth_contact_line_m"),
                              stat(st0, "probe_contacts", "mean"), stat(st0, "probe_contacts", "std"));
        }
        cJSON_Delete(root);
    }
    if (st == MFT_OK) {
        mft__text_appendf(
            &t,
            "\n## Figures\n\n"
            "| paper | file |\n|---|---|\n"
            "| 2A-C: A–F loops, three rates (σ = 5 µm) | `sigma5/figures/af_loops.png` |\n"
            "| 3A-C: A–F loops, three maximum loads | `sigma5_max_load/figures/af_loops.png` |\n"
            "| 3D: F–Δ, three maximum loads; inset F_po vs F_max | "
            "`sigma5_max_load/figures/f_delta.png`, `sigma5_max_load/figures/pull_off_vs_max_load.png` |\n"
            "| 4A-C: A–F loops, σ = 0, 5, 10 µm | `figures/fig4_af_sigma.png` |\n"
            "| 4D: F–Δ, σ = 0, 5, 10 µm; inset F_po vs σ | `figures/fig4_f_delta_sigma.png`, "
            "`figures/fig4_pull_off_vs_sigma.png` |\n"
            "| 5A: smooth lens, JKR and Muller loops with EAH and VAH | "
            "`figures/fig5a_smooth_loops.png` |\n"
            "| 5B: F–Δ loops, three rates, with the elastic unloading (σ = 5 µm) | "
            "`sigma5/figures/f_delta.png` |\n"
            "| 6A-B: F_po/F_po,JKR vs V, rough and smooth | `figures/fig6_pull_off_vs_velocity.png` |\n"
            "| 6C-D: H/EAH vs V, rough and smooth | `figures/fig6_hysteresis_vs_velocity.png` |\n");
        char path[4200];
        snprintf(path, sizeof path, "%s/report.md", out_dir);
        st = write_text(path, &t, err);
    } else {
        mft__text_free(&t);
    }
    return st;
}
