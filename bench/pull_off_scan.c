/* bench/pull_off_scan.c: the located viscoelastic pull-off against a brute-force scan of the
 * whole unloading branch (docs/validation.md, "The pull-off search").
 *
 * Usage: bench_pull_off_scan [SIGMA_M [CURVE_POINTS [SEEDS [SCAN_POINTS]]]]
 * (defaults 5e-6, 1000, 5, 400000). The paper's patterns (MODEL.md section 8: 10 mm × 10 mm,
 * density 2e7 m^-2, caps 40 µm high, radii 100-110 µm; random, or the square lattice for
 * SIGMA_M = 0) under the 70 mm lens, loaded to 25 mN and unloaded at 0.2, 2 and 20 µm/s, for
 * realizations (seeds) 1..SEEDS. The total load is evaluated at SCAN_POINTS + 1 evenly spaced
 * approaches from the start of the unloading to the last release, then 4001 points around the
 * lowest within one scan spacing. Prints per cycle how far the located pull-off is short of the
 * scan's most tensile load (negative: the located one is more tensile), and exits 1 when one
 * is short by more than 1e-9 relative.
 *   cmake --build build --target bench_pull_off_scan && build/bench_pull_off_scan 5e-6 30 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "mft/mft.h"

int main(int argc, char **argv) {
    const mft_material paper = {0.83e6, 0.037, 31.0, 0.25};
    const double lens = 0.07, max_load = 0.025, velocity_factor = 0.8;
    const double sigma = argc > 1 ? atof(argv[1]) : 5e-6;
    const int points = argc > 2 ? atoi(argv[2]) : 1000;
    const int seeds = argc > 3 ? atoi(argv[3]) : 5;
    const int scan = argc > 4 ? atoi(argv[4]) : 400000;
    if (!(sigma >= 0.0) || points < 2 || seeds < 1 || scan < 10) {
        fprintf(stderr, "usage: bench_pull_off_scan [SIGMA_M [CURVE_POINTS [SEEDS [SCAN_POINTS]]]]\n");
        return 2;
    }
    const mft_surface_spec spec = {sigma > 0.0 ? MFT_SURFACE_RANDOM : MFT_SURFACE_LATTICE,
                                   10e-3, 2e7, 40e-6, sigma, 100e-6, 110e-6, NULL};
    const double velocities[3] = {0.2e-6, 2e-6, 20e-6};
    double worst = -INFINITY;
    printf("| seed | V (um/s) | contacts | located pull-off (N) | scan's (N) | short by |\n");
    printf("|---|---|---|---|---|---|\n");
    for (int seed = 1; seed <= seeds; ++seed) {
        mft_error err = {0};
        mft_surface *s = mft_surface_generate(&spec, lens, (unsigned long)seed, &err);
        mft_contact *c = s ? mft_contact_create(s, &paper, lens, (size_t)points, &err) : NULL;
        mft_loading_result L;
        if (c == NULL || mft_contact_load(c, max_load, &L, &err) != MFT_OK) {
            fprintf(stderr, "bench_pull_off_scan: %s\n", err.message);
            return 1;
        }
        for (int v = 0; v < 3; ++v) {
            const double beta = mft_beta_from_velocity(&paper, velocities[v], velocity_factor);
            mft_unloading_result U;
            if (mft_contact_unload(c, MFT_UNLOADING_VISCOELASTIC, beta, 0.0, &U, &err) != MFT_OK) {
                fprintf(stderr, "bench_pull_off_scan: %s\n", err.message);
                return 1;
            }
            const mft_curve uc = mft_contact_unloading_curve(c);
            const double hi = uc.delta_m[0], lo = uc.delta_m[uc.count - 1];
            double F_min = INFINITY, x_min = hi;
            for (int j = 0; j <= scan; ++j) {
                const double x = hi + (lo - hi) * j / (double)scan;
                const double F = mft_contact_unloading_load_N(c, x);
                if (F < F_min) {
                    F_min = F;
                    x_min = x;
                }
            }
            const double w = (hi - lo) / scan, around = x_min;
            for (int j = -2000; j <= 2000; ++j) {
                const double F = mft_contact_unloading_load_N(c, around + w * j / 2000.0);
                if (F < F_min) F_min = F;
            }
            const double short_by = (-F_min - U.pull_off_N) / U.pull_off_N;
            worst = fmax(worst, short_by);
            printf("| %d | %g | %zu | %.12g | %.12g | %.1e |\n", seed, velocities[v] * 1e6,
                   L.contacts_at_max, U.pull_off_N, -F_min, short_by);
        }
        mft_contact_free(c);
        mft_surface_free(s);
    }
    printf("worst: %.1e\n", worst);
    return worst > 1e-9;
}
