"""The all-pairs Coulomb loop with the divider against the Newton-step 1/|r| (a benchmark, not
a test; README "Cost of a whole population").

``csrc/coulomb.c`` sums q_i q_j r_ij / |r_ij|^3 over all pairs in vector lanes (physics.md
section 4).  Its lanes take 1/|r| from ``hyb_rsqrt`` (``csrc/internal.h``: a bit-level guess
and four Newton steps, multiplies only) instead of a square root and a division, which share
one slow divider unit.  This compiles, with the core's own compile flags, the core's
``hyb_coulomb_forces`` and a copy of its loop whose lanes call ``hyb_coulomb_pair`` (sqrt
and division, as before), times both on the same random charges at each size (best of five
repeats, one core) and prints ns per pair, the ratio of the two measured in this run, and
the largest relative difference of the forces (round-off: a few 1e-16).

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
#define L 8
/* coulomb.c's loop with the divider in the lanes (the core before the Newton steps) */
__attribute__((target_clones("avx512f", "avx2", "default")))
static void divider_forces(int n, const double *restrict x, const double *restrict y,
                           const double *restrict z, const double *restrict q,
                           double *restrict fx, double *restrict fy, double *restrict fz) {
    for (int i = 0; i < n - 1; i++) {
        const double xi = x[i], yi = y[i], zi = z[i], qi = q[i];
        double ax[L] = {0}, ay[L] = {0}, az[L] = {0};
        int j = i + 1;
        for (; j + L <= n; j += L) {
            const double *restrict xj = x + j, *restrict yj = y + j, *restrict zj = z + j;
            const double *restrict qj = q + j;
            double *restrict gx = fx + j, *restrict gy = fy + j, *restrict gz = fz + j;
#pragma omp simd
            for (int l = 0; l < L; l++) {
                double sx, sy, sz;
                hyb_coulomb_pair(xi, yi, zi, qi, xj[l], yj[l], zj[l], qj[l], &sx, &sy, &sz);
                ax[l] += sx; ay[l] += sy; az[l] += sz;
                gx[l] -= sx; gy[l] -= sy; gz[l] -= sz;
            }
        }
        for (int l = 0; j < n; j++, l++) {
            double sx, sy, sz;
            hyb_coulomb_pair(xi, yi, zi, qi, x[j], y[j], z[j], q[j], &sx, &sy, &sz);
            ax[l] += sx; ay[l] += sy; az[l] += sz;
            fx[j] -= sx; fy[j] -= sy; fz[j] -= sz;
        }
        double sx = 0.0, sy = 0.0, sz = 0.0;
        for (int l = 0; l < L; l++) { sx += ax[l]; sy += ay[l]; sz += az[l]; }
        fx[i] += sx; fy[i] += sy; fz[i] += sz;
    }
}
typedef void kernel(int, const double *, const double *, const double *, const double *,
                    double *, double *, double *);
static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
static double best_ns_per_pair(kernel *k, int n, const double *x, const double *q, double *f,
                               double pairs_per_size) {
    int reps = (int)(pairs_per_size / ((double)n * n)) + 1;
    double best = 1e300;
    for (int r5 = 0; r5 < 5; r5++) {
        double t0 = now();
        for (int r = 0; r < reps; r++) k(n, x, x + n, x + 2 * n, q, f, f + n, f + 2 * n);
        double t = (now() - t0) / reps;
        if (t < best) best = t;
    }
    return 1e9 * best / (0.5 * n * (n - 1));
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
        double d = best_ns_per_pair(divider_forces, n, x, q, f1, work);
        double k = best_ns_per_pair(hyb_coulomb_forces, n, x, q, f2, work);
        for (int i = 0; i < 3 * n; i++) f1[i] = f2[i] = 0.0;
        divider_forces(n, x, x + n, x + 2 * n, q, f1, f1 + n, f1 + 2 * n);
        hyb_coulomb_forces(n, x, x + n, x + 2 * n, q, f2, f2 + n, f2 + 2 * n);
        double dev = 0.0, scale = 0.0;
        for (int i = 0; i < 3 * n; i++) {
            if (fabs(f1[i] - f2[i]) > dev) dev = fabs(f1[i] - f2[i]);
            if (fabs(f1[i]) > scale) scale = fabs(f1[i]);
        }
        printf("%d | %.3f | %.3f | %.2f | %.1e\n", n, d, k, d / k, dev / scale);
        free(x); free(q); free(f1); free(f2);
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
        cmd = [args.cc, *FLAGS, f"-I{CSRC}", str(src), str(CSRC / "coulomb.c"), "-lm", "-o",
               str(exe)]  # fmt: skip
        subprocess.run(cmd, check=True)
        work = 3e6 if args.quick else 3e7
        out = subprocess.run([str(exe), str(work), *map(str, args.sizes)], check=True,
                             capture_output=True, text=True).stdout  # fmt: skip
    print("N | divider [ns/pair] | Newton steps [ns/pair] | ratio | max |dF| / max |F|")
    print(out, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
