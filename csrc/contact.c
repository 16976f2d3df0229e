/*
 * contact.c -- force laws of one touching pair of equal spheres.
 *
 * Normal: Hertz + Kuwabara-Kono with the no-attraction clamp (physics.md section 2).
 * Tangential: continuous spring-dashpot-sliders for sliding, rolling and torsion, or Luding's
 * classic reset (physics.md section 3).  Geometry for the force on i from j (section 0):
 * r_ij = r_i - r_j, n = r_ij / |r_ij|, overlap xi = d - |r_ij|, dxi/dt = -v_ij.n.
 */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "vec.h"

/* The continuous slider of hyb_slider, inlined into the contact law (hyb_slider is public,
 * so calls to it go through the symbol table). */
static inline void slider_continuous(double k, double gamma, double f_c, int dim,
                                     const double *xi, const double *v, double *reaction,
                                     double *dxi) {
    /* Trial reaction F_tr = k xi + gamma v; stick if |F_tr| <= F_c (section 3). */
    double ftr[3], m2 = 0.0;
    for (int a = 0; a < dim; a++) {
        ftr[a] = k * xi[a] + gamma * v[a];
        m2 += ftr[a] * ftr[a];
    }
    double m = sqrt(m2);
    if (m <= f_c) {
        for (int a = 0; a < dim; a++) {
            reaction[a] = -ftr[a];
            dxi[a] = v[a];
        }
    } else {
        /* slip: the spring relaxes towards the Coulomb limit, never gaining energy */
        double s = f_c / m;
        for (int a = 0; a < dim; a++) {
            double fce = s * ftr[a];
            reaction[a] = -fce;
            dxi[a] = (fce - k * xi[a]) / gamma;
        }
    }
}

void hyb_slider(double k, double gamma, double f_c, int dim, const double *xi, const double *v,
                double *reaction, double *dxi) {
    slider_continuous(k, gamma, f_c, dim, xi, v, reaction, dxi);
}

void hyb_slider_reset(double k, double gamma, double f_c, int dim, double *xi, const double *v) {
    double ftr[3], m2 = 0.0;
    for (int a = 0; a < dim; a++) {
        ftr[a] = k * xi[a] + gamma * v[a];
        m2 += ftr[a] * ftr[a];
    }
    double m = sqrt(m2);
    if (m > f_c) {
        double s = f_c / m;
        for (int a = 0; a < dim; a++) xi[a] = (s * ftr[a] - gamma * v[a]) / k;
    }
}

/* Classic SDS: the reaction at the current (fixed) spring, Coulomb-limited; no spring rate. */
static void slider_classic(double k, double gamma, double f_c, int dim, const double *xi,
                           const double *v, double *reaction) {
    double ftr[3], m2 = 0.0;
    for (int a = 0; a < dim; a++) {
        ftr[a] = k * xi[a] + gamma * v[a];
        m2 += ftr[a] * ftr[a];
    }
    double m = sqrt(m2);
    double s = (m <= f_c) ? 1.0 : f_c / m;
    for (int a = 0; a < dim; a++) reaction[a] = -s * ftr[a];
}

double hyb_contact_pair(const hyb_params *p, const double r_ij[3], const double v_ij[3],
                        const double w_i[3], const double w_j[3], const double *spring,
                        double F_i[3], double T_i[3], double T_j[3], double *dspring,
                        double *vrel, double *fn) {
    double r = v3_norm(r_ij);
    double xi = 1.0 - r;
    if (!(xi > 0.0)) {
        memset(F_i, 0, 3 * sizeof(double));
        memset(T_i, 0, 3 * sizeof(double));
        memset(T_j, 0, 3 * sizeof(double));
        if (dspring) memset(dspring, 0, HYB_SPRING_LEN * sizeof(double));
        if (vrel) memset(vrel, 0, HYB_SPRING_LEN * sizeof(double));
        *fn = 0.0;
        return xi;
    }
    double inv_r = 1.0 / r;
    double n[3] = {r_ij[0] * inv_r, r_ij[1] * inv_r, r_ij[2] * inv_r};
    double vn = v3_dot(v_ij, n);

    /* section 2: F_n = sqrt(R_eff xi) (k_n xi + gamma_n m_eff dxi/dt), clamped at 0 */
    double f_n = sqrt(HYB_R_EFF * xi) * (p->k_n * xi - p->gamma_n * HYB_M_EFF * vn);
    if (f_n < 0.0) f_n = 0.0;
    *fn = f_n;

    /* section 3: relative velocities (Luding 2008), lever a = R - xi/2 for both spheres */
    double a = HYB_R - 0.5 * xi;
    double wsum[3] = {a * (w_i[0] + w_j[0]), a * (w_i[1] + w_j[1]), a * (w_i[2] + w_j[2])};
    double nxw[3];
    v3_cross(n, wsum, nxw);
    double v_t[3] = {v_ij[0] - n[0] * vn + nxw[0], v_ij[1] - n[1] * vn + nxw[1],
                     v_ij[2] - n[2] * vn + nxw[2]};
    double wd[3] = {w_i[0] - w_j[0], w_i[1] - w_j[1], w_i[2] - w_j[2]};
    double v_r[3];
    v3_cross(wd, n, v_r);
    for (int c = 0; c < 3; c++) v_r[c] *= p->rolling_radius;
    double w_s = v3_dot(n, wd);

    const double *xi_t = spring, *xi_r = spring + 3, *xi_s = spring + 6;
    double F_t[3], F_r[3], tau_s;
    double fc_t = p->mu_t * f_n, fc_r = p->mu_r * f_n, fc_s = p->mu_s * f_n * p->torsion_length;
    if (p->classic_sds) {
        slider_classic(p->k_t, p->gamma_t, fc_t, 3, xi_t, v_t, F_t);
        slider_classic(p->k_r, p->gamma_r, fc_r, 3, xi_r, v_r, F_r);
        slider_classic(p->k_s, p->gamma_s, fc_s, 1, xi_s, &w_s, &tau_s);
        if (dspring) memset(dspring, 0, HYB_SPRING_LEN * sizeof(double));
    } else {
        double dummy[HYB_SPRING_LEN];
        double *ds = dspring ? dspring : dummy;
        slider_continuous(p->k_t, p->gamma_t, fc_t, 3, xi_t, v_t, F_t, ds);
        slider_continuous(p->k_r, p->gamma_r, fc_r, 3, xi_r, v_r, F_r, ds + 3);
        slider_continuous(p->k_s, p->gamma_s, fc_s, 1, xi_s, &w_s, &tau_s, ds + 6);
        /* keep the springs in the rotating tangent plane: d(xi.n)/dt = 0 */
        double ct = v3_dot(xi_t, v_ij) * inv_r, cr = v3_dot(xi_r, v_ij) * inv_r;
        for (int c = 0; c < 3; c++) {
            ds[c] -= ct * n[c];
            ds[3 + c] -= cr * n[c];
        }
    }
    if (vrel) {
        memcpy(vrel, v_t, 3 * sizeof(double));
        memcpy(vrel + 3, v_r, 3 * sizeof(double));
        vrel[6] = w_s;
    }

    /* forces and torques (section 3, "Application") */
    double nxft[3], nxfr[3];
    v3_cross(n, F_t, nxft);
    v3_cross(n, F_r, nxfr);
    for (int c = 0; c < 3; c++) {
        F_i[c] = f_n * n[c] + F_t[c];
        double common = -a * nxft[c];
        double roll = p->rolling_radius * nxfr[c];
        double twist = tau_s * n[c];
        T_i[c] = common + roll + twist;
        T_j[c] = common - roll - twist;
    }
    return xi;
}
