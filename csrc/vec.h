/* vec.h -- static inline 3-vector and 3x3 helpers (internal). */
#ifndef HYB_VEC_H
#define HYB_VEC_H

#include <math.h>

static inline double v3_dot(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void v3_cross(const double a[3], const double b[3], double out[3]) {
    double c0 = a[1] * b[2] - a[2] * b[1];
    double c1 = a[2] * b[0] - a[0] * b[2];
    double c2 = a[0] * b[1] - a[1] * b[0];
    out[0] = c0; out[1] = c1; out[2] = c2;
}

static inline double v3_norm(const double a[3]) { return sqrt(v3_dot(a, a)); }

/* out = m a for a row-major 3x3 matrix m. */
static inline void m3_apply(const double m[9], const double a[3], double out[3]) {
    double o0 = m[0] * a[0] + m[1] * a[1] + m[2] * a[2];
    double o1 = m[3] * a[0] + m[4] * a[1] + m[5] * a[2];
    double o2 = m[6] * a[0] + m[7] * a[1] + m[8] * a[2];
    out[0] = o0; out[1] = o1; out[2] = o2;
}

/* Inverse of a 3x3 matrix by cofactors; returns 0 if singular. */
static inline int m3_inverse(const double m[9], double inv[9]) {
    double c00 = m[4] * m[8] - m[5] * m[7];
    double c01 = m[5] * m[6] - m[3] * m[8];
    double c02 = m[3] * m[7] - m[4] * m[6];
    double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
    if (!(fabs(det) > 0.0)) return 0;
    double id = 1.0 / det;
    inv[0] = c00 * id;
    inv[1] = (m[2] * m[7] - m[1] * m[8]) * id;
    inv[2] = (m[1] * m[5] - m[2] * m[4]) * id;
    inv[3] = c01 * id;
    inv[4] = (m[0] * m[8] - m[2] * m[6]) * id;
    inv[5] = (m[2] * m[3] - m[0] * m[5]) * id;
    inv[6] = c02 * id;
    inv[7] = (m[1] * m[6] - m[0] * m[7]) * id;
    inv[8] = (m[0] * m[4] - m[1] * m[3]) * id;
    return 1;
}

#endif
