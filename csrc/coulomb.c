/*
 * coulomb.c -- direct pairwise Coulomb interaction of point charges (physics.md section 4,
 * first bullet; Gaussian units of section 0: F_i = q_i q_j r_ij / |r_ij|^3).
 * Symmetric pair loop (Newton's third law, half the pairs) over struct-of-arrays positions;
 * the inner loop is written to vectorise.
 */
#include <math.h>

#include "internal.h"

/* Each row i sums its forces in HYB_LANES explicit partial sums (lane l takes j = i + 1 + l,
 * i + 1 + l + HYB_LANES, ...), combined in lane order: the arithmetic is fixed by the source,
 * not by the vector width, so every instruction-set clone below gives bitwise the same
 * forces while the lane loop vectorises. */
#define HYB_LANES 8

/* the pair of the lanes; bench/coulomb_kernel.py builds this file once more with the
 * divider's hyb_coulomb_pair here, to time the two in one run */
#ifndef HYB_LANE_PAIR
#define HYB_LANE_PAIR hyb_coulomb_pair_lane
#endif

__attribute__((target_clones("avx512f", "avx2", "default")))
void hyb_coulomb_forces(int n, const double *restrict x, const double *restrict y,
                        const double *restrict z, const double *restrict q,
                        double *restrict fx, double *restrict fy, double *restrict fz) {
    for (int i = 0; i < n - 1; i++) {
        const double xi = x[i], yi = y[i], zi = z[i], qi = q[i];
        double ax[HYB_LANES] = {0}, ay[HYB_LANES] = {0}, az[HYB_LANES] = {0};
        int j = i + 1;
        for (; j + HYB_LANES <= n; j += HYB_LANES) {
            /* block pointers: no int index arithmetic in the lane loop, so that it
             * vectorises under -fwrapv too (Python's default compile flags) */
            const double *restrict xj = x + j, *restrict yj = y + j, *restrict zj = z + j;
            const double *restrict qj = q + j;
            double *restrict gx = fx + j, *restrict gy = fy + j, *restrict gz = fz + j;
#pragma omp simd
            for (int l = 0; l < HYB_LANES; l++) {
                double sx, sy, sz;
                HYB_LANE_PAIR(xi, yi, zi, qi, xj[l], yj[l], zj[l], qj[l], &sx, &sy, &sz);
                ax[l] += sx;
                ay[l] += sy;
                az[l] += sz;
                gx[l] -= sx;
                gy[l] -= sy;
                gz[l] -= sz;
            }
        }
        for (int l = 0; j < n; j++, l++) { /* the remainder, lane by lane */
            double sx, sy, sz;
            hyb_coulomb_pair(xi, yi, zi, qi, x[j], y[j], z[j], q[j], &sx, &sy, &sz);
            ax[l] += sx;
            ay[l] += sy;
            az[l] += sz;
            fx[j] -= sx;
            fy[j] -= sy;
            fz[j] -= sz;
        }
        double sx = 0.0, sy = 0.0, sz = 0.0;
        for (int l = 0; l < HYB_LANES; l++) {
            sx += ax[l];
            sy += ay[l];
            sz += az[l];
        }
        fx[i] += sx;
        fy[i] += sy;
        fz[i] += sz;
    }
}

double hyb_coulomb_energy(int n, const double *x, const double *y, const double *z,
                          const double *q) {
    double e = 0.0;
    for (int i = 0; i < n - 1; i++) {
        double ei = 0.0;
        for (int j = i + 1; j < n; j++) {
            double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
            ei += q[j] / sqrt(dx * dx + dy * dy + dz * dz);
        }
        e += q[i] * ei;
    }
    return e;
}
