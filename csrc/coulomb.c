/*
 * coulomb.c -- direct pairwise Coulomb interaction of point charges (physics.md section 4,
 * first bullet; Gaussian units of section 0: F_i = q_i q_j r_ij / |r_ij|^3).
 * Symmetric pair loop (Newton's third law, half the pairs) over struct-of-arrays positions;
 * the inner loop is written to vectorise.
 */
#include <math.h>

#include "internal.h"

/* The inner loop stores each pair's force in a scratch row instead of reducing in SIMD
 * lanes, and the row is summed in index order: the result does not depend on the vector
 * width, so every instruction-set clone below gives bitwise the same forces. */
__attribute__((target_clones("avx512f", "avx2", "default")))
void hyb_coulomb_forces(int n, const double *restrict x, const double *restrict y,
                        const double *restrict z, const double *restrict q,
                        double *restrict fx, double *restrict fy, double *restrict fz,
                        double *restrict scratch) {
    double *restrict sx = scratch, *restrict sy = scratch + n, *restrict sz = scratch + 2 * n;
    for (int i = 0; i < n - 1; i++) {
        const double xi = x[i], yi = y[i], zi = z[i], qi = q[i];
#pragma omp simd
        for (int j = i + 1; j < n; j++) {
            double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
            double r2 = dx * dx + dy * dy + dz * dz;
            double ir = 1.0 / sqrt(r2);
            double s = qi * q[j] * ir * ir * ir;
            sx[j] = s * dx;
            sy[j] = s * dy;
            sz[j] = s * dz;
            fx[j] -= sx[j];
            fy[j] -= sy[j];
            fz[j] -= sz[j];
        }
        double fxi = 0.0, fyi = 0.0, fzi = 0.0;
        for (int j = i + 1; j < n; j++) {
            fxi += sx[j];
            fyi += sy[j];
            fzi += sz[j];
        }
        fx[i] += fxi;
        fy[i] += fyi;
        fz[i] += fzi;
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
