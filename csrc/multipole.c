/*
 * multipole.c -- multipole moments of a rigid agglomerate (physics.md section 1) and the
 * multipole interaction of rigid bodies up to quadrupole on both sides (section 4).
 *
 * With T_{i1..in} = d^n (1/r) / dx_i1 .. dx_in the derivative tensors of 1/r, the potential of
 * a source (Q, p, Theta) about its CoM at displacement x is
 *     phi = Q/r + p.x/r^3 + (1/2) x.Theta x / r^5 = Q T - p_a T_a + (1/6) Theta_ab T_ab,
 * so that
 *     E_g              = -Q T_g   + p_a T_ag   - (1/6) Theta_ab T_abg,
 *     G_gd = dE_g/dx_d = -Q T_gd  + p_a T_agd  - (1/6) Theta_ab T_abgd,
 *     H_gde = d2E_g/dx_d dx_e = -Q T_gde + p_a T_agde - (1/6) Theta_ab T_abgde,
 * using T up to rank 5.  The contractions are written out in closed form in terms of
 * r^2, p.x, u = Theta x and s = x.Theta x (Theta is traceless, so every delta_ab term drops):
 *     E = Q x/r^3 + (3 (p.x) x - r^2 p)/r^5 + (5 s x - 2 r^2 u)/(2 r^7),
 *     G_gd = c x_g x_d + c0 delta_gd + x_g w_d + w_g x_d - Theta_gd / r^5,
 *         c = -3 Q/r^5 - 15 p.x/r^7 - 35 s/(2 r^9), c0 = Q/r^3 + 3 p.x/r^5 + 5 s/(2 r^7),
 *         w = 3 p/r^5 + 5 u/r^7,
 *     H_gde = h x_g x_d x_e + c (x_g delta_de + x_d delta_ge + x_e delta_gd)
 *             + (y_g x_d x_e + y_d x_g x_e + y_e x_g x_d)
 *             + (w_g delta_de + w_d delta_ge + w_e delta_gd)
 *             + (5/r^7) (Theta_de x_g + Theta_ge x_d + Theta_gd x_e),
 *         h = 15 Q/r^7 + 105 p.x/r^9 + 315 s/(2 r^11), y = -15 p/r^7 - 35 u/r^9.
 * The interaction of a target (Q', p', Theta') contracts these directly (no rank-3 array is
 * formed), a few hundred flops per pair.
 */
#include <math.h>
#include <stddef.h>

#include "internal.h"
#include "vec.h"

hyb_status hyb_moments(int n, const double *pos, const double *charge, double *Q, double p[3],
                       double theta[9]) {
    if (n < 0 || (n > 0 && (!pos || !charge)) || !Q || !p || !theta) return HYB_ERR_INPUT;
    double q0 = 0.0, p0 = 0.0, p1 = 0.0, p2 = 0.0;
    double sxx = 0.0, syy = 0.0, szz = 0.0, sxy = 0.0, sxz = 0.0, syz = 0.0;
    for (int k = 0; k < n; k++) {
        const double qk = charge[k], x = pos[3 * k], y = pos[3 * k + 1], z = pos[3 * k + 2];
        q0 += qk;
        p0 += qk * x;
        p1 += qk * y;
        p2 += qk * z;
        sxx += qk * x * x;
        syy += qk * y * y;
        szz += qk * z * z;
        sxy += qk * x * y;
        sxz += qk * x * z;
        syz += qk * y * z;
    }
    /* Theta_ab = sum q_k (3 x_a x_b - |x|^2 delta_ab), section 1 */
    const double tr = sxx + syy + szz;
    *Q = q0;
    p[0] = p0;
    p[1] = p1;
    p[2] = p2;
    theta[0] = 3.0 * sxx - tr;
    theta[4] = 3.0 * syy - tr;
    theta[8] = 3.0 * szz - tr;
    theta[1] = theta[3] = 3.0 * sxy;
    theta[2] = theta[6] = 3.0 * sxz;
    theta[5] = theta[7] = 3.0 * syz;
    int ok = isfinite(q0) && isfinite(p0) && isfinite(p1) && isfinite(p2) && isfinite(tr) &&
             isfinite(sxy) && isfinite(sxz) && isfinite(syz);
    return ok ? HYB_OK : HYB_ERR_INPUT;
}

void hyb_multipole_rotate(const double R[9], const hyb_multipole *body, hyb_multipole *lab) {
    /* p = R p_b, Theta = R Theta_b R^T (section 4); body and lab may alias */
    double p[3], RT[9], t[9];
    m3_apply(R, body->p, p);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double s = 0.0;
            for (int c = 0; c < 3; c++) s += R[3 * a + c] * body->theta[3 * c + b];
            RT[3 * a + b] = s;
        }
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double s = 0.0;
            for (int c = 0; c < 3; c++) s += RT[3 * a + c] * R[3 * b + c];
            t[3 * a + b] = s;
        }
    lab->Q = body->Q;
    for (int a = 0; a < 3; a++) lab->p[a] = p[a];
    /* symmetrise: keeps Theta exactly symmetric after many rotations */
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) lab->theta[3 * a + b] = 0.5 * (t[3 * a + b] + t[3 * b + a]);
}

/* Scalars and vectors shared by E, G and H of one source at x (see the file comment). */
typedef struct {
    double ir3, ir5, ir7;
    double E[3];
    double c, c0, w[3]; /* G */
    double h, y[3];     /* H (only if wanted) */
} mp_coef;

static inline void mp_coefficients(const hyb_multipole *s, const double x[3], int second,
                                   mp_coef *k) {
    const double *T = s->theta;
    const double r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    const double ir2 = 1.0 / r2, ir = sqrt(ir2);
    const double ir3 = ir * ir2, ir5 = ir3 * ir2, ir7 = ir5 * ir2, ir9 = ir7 * ir2;
    double u[3];
    u[0] = T[0] * x[0] + T[1] * x[1] + T[2] * x[2];
    u[1] = T[3] * x[0] + T[4] * x[1] + T[5] * x[2];
    u[2] = T[6] * x[0] + T[7] * x[1] + T[8] * x[2];
    const double px = s->p[0] * x[0] + s->p[1] * x[1] + s->p[2] * x[2];
    const double sq = u[0] * x[0] + u[1] * x[1] + u[2] * x[2];
    const double Q = s->Q;
    k->ir3 = ir3;
    k->ir5 = ir5;
    k->ir7 = ir7;
    /* E = Q x/r^3 + (3 (p.x) x - r^2 p)/r^5 + (5 s x - 2 r^2 u)/(2 r^7) */
    const double ex = Q * ir3 + 3.0 * px * ir5 + 2.5 * sq * ir7;
    k->c0 = ex;
    k->c = -3.0 * Q * ir5 - 15.0 * px * ir7 - 17.5 * sq * ir9;
    for (int a = 0; a < 3; a++) {
        k->E[a] = ex * x[a] - s->p[a] * ir3 - u[a] * ir5;
        k->w[a] = 3.0 * s->p[a] * ir5 + 5.0 * u[a] * ir7;
    }
    if (second) {
        const double ir11 = ir9 * ir2;
        k->h = 15.0 * Q * ir7 + 105.0 * px * ir9 + 157.5 * sq * ir11;
        for (int a = 0; a < 3; a++) k->y[a] = -15.0 * s->p[a] * ir7 - 35.0 * u[a] * ir9;
    }
}

void hyb_multipole_field(const hyb_multipole *src, const double x[3], double E[3], double G[9],
                         double H[27]) {
    mp_coef k;
    mp_coefficients(src, x, H != NULL, &k);
    if (E)
        for (int a = 0; a < 3; a++) E[a] = k.E[a];
    if (G)
        for (int g = 0; g < 3; g++)
            for (int d = 0; d < 3; d++)
                G[3 * g + d] = k.c * x[g] * x[d] + (g == d ? k.c0 : 0.0) + x[g] * k.w[d] +
                               k.w[g] * x[d] - src->theta[3 * g + d] * k.ir5;
    if (H) {
        const double *T = src->theta;
        const double f = 5.0 * k.ir7;
        for (int g = 0; g < 3; g++)
            for (int d = 0; d < 3; d++)
                for (int e = 0; e < 3; e++) {
                    double v = k.h * x[g] * x[d] * x[e];
                    v += k.y[g] * x[d] * x[e] + k.y[d] * x[g] * x[e] + k.y[e] * x[g] * x[d];
                    v += f * (T[3 * d + e] * x[g] + T[3 * g + e] * x[d] + T[3 * g + d] * x[e]);
                    if (d == e) v += k.c * x[g] + k.w[g];
                    if (g == e) v += k.c * x[d] + k.w[d];
                    if (g == d) v += k.c * x[e] + k.w[e];
                    H[9 * g + 3 * d + e] = v;
                }
    }
}

void hyb_multipole_interaction(const hyb_multipole *src, const hyb_multipole *tgt,
                               const double x[3], double F[3], double J[3]) {
    /* F_g = Q' E_g + p'_d G_gd + (1/6) Theta'_de H_gde,
     * J_a = (p' x E)_a + (1/3) eps_abg Theta'_bd G_dg   (section 4) */
    mp_coef k;
    mp_coefficients(src, x, 1, &k);
    const double *S = src->theta, *T = tgt->theta, *pt = tgt->p;
    const double Qt = tgt->Q;
    double ut[3], St[3], Tw[3];  /* u' = Theta' x, Theta Theta' x, Theta' w */
    m3_apply(T, x, ut);
    m3_apply(S, ut, St);
    m3_apply(T, k.w, Tw);
    const double st = v3_dot(ut, x);          /* x.Theta' x */
    const double xp = v3_dot(x, pt), wp = v3_dot(k.w, pt), yu = v3_dot(k.y, ut);
    double TT = 0.0;                           /* Theta : Theta' */
    for (int a = 0; a < 9; a++) TT += S[a] * T[a];
    double Sp[3];
    m3_apply(S, pt, Sp);
    const double f = 5.0 * k.ir7;
    for (int g = 0; g < 3; g++) {
        /* p'_d G_gd */
        double fd = k.c * x[g] * xp + k.c0 * pt[g] + x[g] * wp + k.w[g] * xp - k.ir5 * Sp[g];
        /* Theta'_de H_gde */
        double fq = k.h * st * x[g] + 2.0 * k.c * ut[g] + k.y[g] * st + 2.0 * x[g] * yu +
                    2.0 * Tw[g] + f * (TT * x[g] + 2.0 * St[g]);
        F[g] = Qt * k.E[g] + fd + fq * (1.0 / 6.0);
    }
    /* eps_abg M_bg for M = Theta' G: only the antisymmetric part of M counts:
     * Theta' G = c u' x^T + c0 Theta' + u' w^T + (Theta' w) x^T - Theta' Theta / r^5 */
    double a1[3], a2[3], a3[3], pE[3];
    v3_cross(ut, x, a1);
    v3_cross(ut, k.w, a2);
    v3_cross(Tw, x, a3);
    double M[9]; /* Theta' Theta */
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            M[3 * a + b] = T[3 * a] * S[b] + T[3 * a + 1] * S[3 + b] + T[3 * a + 2] * S[6 + b];
    const double vx = M[5] - M[7], vy = M[6] - M[2], vz = M[1] - M[3];
    v3_cross(pt, k.E, pE);
    const double third = 1.0 / 3.0;
    J[0] = pE[0] + third * (k.c * a1[0] + a2[0] + a3[0] - k.ir5 * vx);
    J[1] = pE[1] + third * (k.c * a1[1] + a2[1] + a3[1] - k.ir5 * vy);
    J[2] = pE[2] + third * (k.c * a1[2] + a2[2] + a3[2] - k.ir5 * vz);
}

double hyb_multipole_energy(const hyb_multipole *src, const hyb_multipole *tgt,
                            const double x[3]) {
    /* U = Q' phi + p'.grad phi + (1/6) Theta' : grad grad phi
     *   = Q' phi - p'.E - (1/6) Theta'_de G_de */
    const double r2 = v3_dot(x, x), ir = 1.0 / sqrt(r2), ir3 = ir / r2, ir5 = ir3 / r2;
    double u[3], G[9], E[3];
    m3_apply(src->theta, x, u);
    const double phi = src->Q * ir + v3_dot(src->p, x) * ir3 + 0.5 * v3_dot(u, x) * ir5;
    hyb_multipole_field(src, x, E, G, NULL);
    double tg = 0.0;
    for (int a = 0; a < 9; a++) tg += tgt->theta[a] * G[a];
    return tgt->Q * phi - v3_dot(tgt->p, E) - tg / 6.0;
}

/* F_k = q_k E(x_k - X) on n point charges with coordinates x[k * stride] (likewise y, z) and
 * forces f*[k * stride], added (add = 1) or written; the reaction -sum F_k and torque
 * -sum (x_k - X) x F_k on the source are added or written likewise (section 4). */
static void charges_kernel(const hyb_multipole *src, const double X[3], int n, const double *x,
                           const double *y, const double *z, size_t stride, const double *q,
                           double *fx, double *fy, double *fz, int add, double F_src[3],
                           double J_src[3]) {
    double Fs[3] = {0.0, 0.0, 0.0}, Js[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < n; k++) {
        const size_t o = (size_t)k * stride;
        double r[3] = {x[o] - X[0], y[o] - X[1], z[o] - X[2]}, E[3], rf[3];
        hyb_multipole_field(src, r, E, NULL, NULL);
        double f[3] = {q[k] * E[0], q[k] * E[1], q[k] * E[2]};
        if (add) {
            fx[o] += f[0];
            fy[o] += f[1];
            fz[o] += f[2];
        } else {
            fx[o] = f[0];
            fy[o] = f[1];
            fz[o] = f[2];
        }
        v3_cross(r, f, rf);
        for (int a = 0; a < 3; a++) {
            Fs[a] -= f[a];
            Js[a] -= rf[a];
        }
    }
    for (int a = 0; a < 3; a++) {
        if (F_src) F_src[a] = add ? F_src[a] + Fs[a] : Fs[a];
        if (J_src) J_src[a] = add ? J_src[a] + Js[a] : Js[a];
    }
}

void hyb_multipole_add_charges(const hyb_multipole *src, const double X[3], int n,
                               const double *x, const double *y, const double *z,
                               const double *q, double *fx, double *fy, double *fz,
                               double F_src[3], double J_src[3]) {
    charges_kernel(src, X, n, x, y, z, 1, q, fx, fy, fz, 1, F_src, J_src);
}

void hyb_multipole_charges(const hyb_multipole *src, const double X[3], int n,
                           const double *pos, const double *charge, double *force,
                           double F_src[3], double J_src[3]) {
    if (n <= 0) {
        charges_kernel(src, X, 0, NULL, NULL, NULL, 3, NULL, NULL, NULL, NULL, 0, F_src, J_src);
        return;
    }
    charges_kernel(src, X, n, pos, pos + 1, pos + 2, 3, charge, force, force + 1, force + 2, 0,
                   F_src, J_src);
}

/* The field of the source's charges at rj (physics.md section 4: q_i (rj - x_i) /
 * |rj - x_i|^3 summed; 1/|r| from hyb_rsqrt in the lanes, the divider in the remainder) in
 * PW_LANES explicit partial sums combined in lane order, as in coulomb.c: the arithmetic is
 * fixed by the source, so every instruction-set clone gives the same bits. */
#define PW_LANES 8

__attribute__((target_clones("avx512f", "avx2", "default")))
static void field_at(int n_src, const double *restrict pos_src, const double *restrict q_src,
                     const double rj[3], double f[3]) {
    const double rx = rj[0], ry = rj[1], rz = rj[2];
    double ax[PW_LANES] = {0}, ay[PW_LANES] = {0}, az[PW_LANES] = {0};
    int i = 0;
    for (; i + PW_LANES <= n_src; i += PW_LANES) {
        const double *restrict ps = pos_src + 3 * (size_t)i, *restrict qs = q_src + i;
#pragma omp simd
        for (int l = 0; l < PW_LANES; l++) {
            double dx = rx - ps[3 * l], dy = ry - ps[3 * l + 1], dz = rz - ps[3 * l + 2];
            double ir = hyb_rsqrt(dx * dx + dy * dy + dz * dz), s = qs[l] * ir * ir * ir;
            ax[l] += s * dx;
            ay[l] += s * dy;
            az[l] += s * dz;
        }
    }
    for (int l = 0; i < n_src; i++, l++) { /* the remainder, lane by lane */
        const double *xi = pos_src + 3 * (size_t)i;
        double dx = rx - xi[0], dy = ry - xi[1], dz = rz - xi[2];
        double ir = 1.0 / sqrt(dx * dx + dy * dy + dz * dz), s = q_src[i] * ir * ir * ir;
        ax[l] += s * dx;
        ay[l] += s * dy;
        az[l] += s * dz;
    }
    f[0] = f[1] = f[2] = 0.0;
    for (int l = 0; l < PW_LANES; l++) {
        f[0] += ax[l];
        f[1] += ay[l];
        f[2] += az[l];
    }
}

void hyb_pairwise_interaction(int n_src, const double *pos_src, const double *q_src, int n_tgt,
                              const double *pos_tgt, const double *q_tgt, const double x[3],
                              double F[3], double J[3]) {
    /* exact Coulomb sum between two rigid bodies (section 4 Choice): force on the target and
     * torque about its CoM; positions relative to each body's CoM in the lab frame */
    double Ft[3] = {0.0, 0.0, 0.0}, Jt[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < n_tgt; j++) {
        const double *yj = pos_tgt + 3 * (size_t)j;
        const double rj[3] = {x[0] + yj[0], x[1] + yj[1], x[2] + yj[2]};
        double f[3], yf[3];
        field_at(n_src, pos_src, q_src, rj, f);
        for (int a = 0; a < 3; a++) f[a] *= q_tgt[j];
        v3_cross(yj, f, yf);
        for (int a = 0; a < 3; a++) {
            Ft[a] += f[a];
            Jt[a] += yf[a];
        }
    }
    for (int a = 0; a < 3; a++) {
        F[a] = Ft[a];
        J[a] = Jt[a];
    }
}
