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

/* Rotation matrix (row-major) of the quaternion (w, x, y, z), normalised on the fly. */
static inline void quat_to_matrix(const double q[4], double m[9]) {
    double n = 1.0 / sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double w = q[0] * n, x = q[1] * n, y = q[2] * n, z = q[3] * n;
    m[0] = 1 - 2 * (y * y + z * z); m[1] = 2 * (x * y - w * z);     m[2] = 2 * (x * z + w * y);
    m[3] = 2 * (x * y + w * z);     m[4] = 1 - 2 * (x * x + z * z); m[5] = 2 * (y * z - w * x);
    m[6] = 2 * (x * z - w * y);     m[7] = 2 * (y * z + w * x);     m[8] = 1 - 2 * (x * x + y * y);
}

/* dq/dt = (1/2) (0, omega) (x) q (physics.md section 5). */
static inline void quat_rate(const double q[4], const double om[3], double dq[4]) {
    dq[0] = 0.5 * (-om[0] * q[1] - om[1] * q[2] - om[2] * q[3]);
    dq[1] = 0.5 * (om[0] * q[0] + om[1] * q[3] - om[2] * q[2]);
    dq[2] = 0.5 * (om[1] * q[0] + om[2] * q[1] - om[0] * q[3]);
    dq[3] = 0.5 * (om[2] * q[0] + om[0] * q[2] - om[1] * q[1]);
}

/* out = m^T a */
static inline void m3_apply_t(const double m[9], const double a[3], double out[3]) {
    double o0 = m[0] * a[0] + m[3] * a[1] + m[6] * a[2];
    double o1 = m[1] * a[0] + m[4] * a[1] + m[7] * a[2];
    double o2 = m[2] * a[0] + m[5] * a[1] + m[8] * a[2];
    out[0] = o0; out[1] = o1; out[2] = o2;
}

#endif
