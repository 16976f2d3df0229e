"""The all-pairs Coulomb loop with the divider against the Newton-step 1/|r| (a benchmark, not
a test; README "Cost of a whole population").

``csrc/coulomb.c`` sums q_i q_j r_ij / |r_ij|^3 over all pairs in vector lanes (physics.md
section 4).  Its lanes take 1/|r| from ``hyb_rsqrt`` (``csrc/internal.h``: a bit-level guess
and four Newton steps, multiplies only) instead of a square root and a division, which share
one slow divider unit.  This compiles, with the core's own compile flags, ``coulomb.c``
twice, as it is and with ``hyb_coulomb_pair`` (sqrt and division, as before) in its lanes
(``-DHYB_LANE_PAIR``), times both on the same random charges at each size (best of five
repeats, one core) and prints ns per pair, the ratio of the two measured in this run, and
the largest relative difference of the forces (round-off: a few 1e-16).  A third loop, not
the core's and defined only here, does the same sum in single precision (double differences
rounded to float, 16 float lanes, a float 1/|r| from three Newton steps): its time, the ratio
to the core's loop, and its force error against the divider loop show what that precision
would buy.

    python bench/coulomb_kernel.py                 # N = 60, 150, 300, 600
    python bench/coulomb_kernel.py --sizes 1000 --quick

Needs a C compiler (``cc``) and the core's sources; nothing is asserted about timings.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CSRC = ROOT / "csrc"
FLAGS = ["-O3", "-std=c11", "-fopenmp-simd", "-ffp-contract=off", "-fno-math-errno", "-fwrapv"]

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "internal.h"
/* coulomb.c built once more with the divider in its lanes (the core before the Newton
 * steps): -DHYB_LANE_PAIR=hyb_coulomb_pair -Dhyb_coulomb_forces=divider_forces */
void divider_forces(int, const double *, const double *, const double *, const double *,
                    double *, double *, double *);
static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
/* ns per pair of the best of five repeats of CALL, each repeated to about work pair sums */
#define NS_PER_PAIR(out, n, work, CALL)                                        \
    do {                                                                       \
        int reps_ = (int)((work) / ((double)(n) * (n))) + 1;                   \
        double best_ = 1e300;                                                  \
        for (int r5_ = 0; r5_ < 5; r5_++) {                                    \
            double t0_ = now();                                                \
            for (int r_ = 0; r_ < reps_; r_++) CALL;                           \
            double t_ = (now() - t0_) / reps_;                                 \
            if (t_ < best_) best_ = t_;                                        \
        }                                                                      \
        (out) = 1e9 * best_ / (0.5 * (n) * ((n) - 1));                         \
    } while (0)
/* Not the core's: the same sum (physics.md section 4, q_i q_j r_ij / |r_ij|^3) in single
 * precision (double differences rounded to float, float lanes, sums and a float 1/|r| from
 * a bit-level guess and three Newton steps), only to measure what that precision would buy
 * (README "Whole 98-yr populations"). */
#define FL 16
static inline float rsqrt_f(float r2) {
    unsigned int bits;
    __builtin_memcpy(&bits, &r2, sizeof bits);
    bits = 0x5f375a86u - (bits >> 1);
    float y;
    __builtin_memcpy(&y, &bits, sizeof y);
    const float h = 0.5f * r2;
    for (int k = 0; k < 3; k++) y = y * (1.5f - h * y * y);
    return y;
}
__attribute__((target_clones("avx512f", "avx2", "default")))
static void mixed_forces(int n, const double *restrict x, const double *restrict y,
                         const double *restrict z, const float *restrict q, float *restrict fx,
                         float *restrict fy, float *restrict fz) {
    for (int i = 0; i < n - 1; i++) {
        const double xi = x[i], yi = y[i], zi = z[i];
        const float qi = q[i];
        float ax[FL] = {0}, ay[FL] = {0}, az[FL] = {0};
        int j = i + 1;
        for (; j + FL <= n; j += FL) {
            const double *restrict xj = x + j, *restrict yj = y + j, *restrict zj = z + j;
            const float *restrict qj = q + j;
            float *restrict gx = fx + j, *restrict gy = fy + j, *restrict gz = fz + j;
#pragma omp simd
            for (int l = 0; l < FL; l++) {
                float dx = (float)(xi - xj[l]), dy = (float)(yi - yj[l]), dz = (float)(zi - zj[l]);
                float ir = rsqrt_f(dx * dx + dy * dy + dz * dz);
                float s = qi * qj[l] * ir * ir * ir;
                ax[l] += s * dx; ay[l] += s * dy; az[l] += s * dz;
                gx[l] -= s * dx; gy[l] -= s * dy; gz[l] -= s * dz;
            }
        }
        for (int l = 0; j < n; j++, l++) {
            float dx = (float)(xi - x[j]), dy = (float)(yi - y[j]), dz = (float)(zi - z[j]);
            float ir = 1.0f / sqrtf(dx * dx + dy * dy + dz * dz);
            float s = qi * q[j] * ir * ir * ir;
            ax[l] += s * dx; ay[l] += s * dy; az[l] += s * dz;
            fx[j] -= s * dx; fy[j] -= s * dy; fz[j] -= s * dz;
        }
        float sx = 0.0f, sy = 0.0f, sz = 0.0f;
        for (int l = 0; l < FL; l++) { sx += ax[l]; sy += ay[l]; sz += az[l]; }
        fx[i] += sx; fy[i] += sy; fz[i] += sz;
    }
}
int main(int argc, char **argv) {
    double work = atof(argv[1]);
    for (int a = 2; a < argc; a++) {
        int n = atoi(argv[a]);
        double *x = malloc(3 * n * sizeof(double)), *q = malloc(n * sizeof(double));
        double *f1 = calloc(3 * n, sizeof(double)), *f2 = calloc(3 * n, sizeof(double));
        srand(1);
        /* a fractal-sized cloud: about 2 n^(1/2) d across, unit charges of both signs */
        double side = 2.0 * sqrt((double)n);
        for (int i = 0; i < 3 * n; i++) x[i] = side * rand() / RAND_MAX;
        for (int i = 0; i < n; i++) q[i] = (rand() & 1) ? 1.0 : -1.0;
        float *qf = malloc(n * sizeof(float)), *f3 = calloc(3 * n, sizeof(float));
        for (int i = 0; i < n; i++) qf[i] = (float)q[i];
        double d, k, s;
        NS_PER_PAIR(d, n, work, divider_forces(n, x, x + n, x + 2 * n, q, f1, f1 + n, f1 + 2 * n));
        NS_PER_PAIR(k, n, work,
                    hyb_coulomb_forces(n, x, x + n, x + 2 * n, q, f2, f2 + n, f2 + 2 * n));
        NS_PER_PAIR(s, n, work, mixed_forces(n, x, x + n, x + 2 * n, qf, f3, f3 + n, f3 + 2 * n));
        for (int i = 0; i < 3 * n; i++) f3[i] = 0.0f;
        mixed_forces(n, x, x + n, x + 2 * n, qf, f3, f3 + n, f3 + 2 * n);
        for (int i = 0; i < 3 * n; i++) f1[i] = f2[i] = 0.0;
        divider_forces(n, x, x + n, x + 2 * n, q, f1, f1 + n, f1 + 2 * n);
        hyb_coulomb_forces(n, x, x + n, x + 2 * n, q, f2, f2 + n, f2 + 2 * n);
        double dev = 0.0, dev_s = 0.0, scale = 0.0;
        for (int i = 0; i < 3 * n; i++) {
            if (fabs(f1[i] - f2[i]) > dev) dev = fabs(f1[i] - f2[i]);
            if (fabs(f1[i] - f3[i]) > dev_s) dev_s = fabs(f1[i] - f3[i]);
            if (fabs(f1[i]) > scale) scale = fabs(f1[i]);
        }
        printf("%d | %.3f | %.3f | %.2f | %.1e | %.3f | %.2f | %.1e\n", n, d, k, d / k,
               dev / scale, s, k / s, dev_s / scale);
        free(x); free(q); free(f1); free(f2); free(qf); free(f3);
    }
    return 0;
}
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--sizes", type=int, nargs="+", default=[60, 150, 300, 600],
                    help="particles N of the all-pairs sum")  # fmt: skip
    ap.add_argument("--quick", action="store_true", help="a tenth of the repeats")
    ap.add_argument("--cc", default="cc", help="C compiler (default: cc)")
    args = ap.parse_args(argv)
    if any(n < 2 for n in args.sizes):
        ap.error(f"--sizes must be >= 2, got {args.sizes}")
    with tempfile.TemporaryDirectory() as tmp:
        src, exe = Path(tmp) / "driver.c", Path(tmp) / "driver"
        src.write_text(DRIVER)
        old = Path(tmp) / "divider.o"
        subprocess.run([args.cc, *FLAGS, f"-I{CSRC}", "-DHYB_LANE_PAIR=hyb_coulomb_pair",
                        "-Dhyb_coulomb_forces=divider_forces",
                        "-Dhyb_coulomb_energy=divider_energy", "-c", str(CSRC / "coulomb.c"),
                        "-o", str(old)], check=True)  # fmt: skip
        subprocess.run([args.cc, *FLAGS, f"-I{CSRC}", str(src), str(CSRC / "coulomb.c"),
                        str(old), "-lm", "-o", str(exe)], check=True)  # fmt: skip
        work = 3e6 if args.quick else 3e7
        out = subprocess.run([str(exe), str(work), *map(str, args.sizes)], check=True,
                             capture_output=True, text=True).stdout  # fmt: skip
    print("N | divider [ns/pair] | Newton steps [ns/pair] | ratio | max |dF| / max |F| | "
          "single precision [ns/pair] | Newton / single | single: max |dF| / max |F|")
    print(out, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
