/*
 * integrate.c -- right-hand side of the equations of motion and the explicit midpoint step
 * (physics.md section 5); energies and momenta of a state (section 5, "What the integrator
 * conserves").  All particles are equal spheres of mass 1 and moment of inertia 1/10.
 */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "vec.h"

void hyb_eval(hyb_ws *w, const hyb_params *p, const double *u, const double *sp, double *du,
              double *dsp) {
    const int n = w->n;
    const double *x = u, *y = u + n, *z = u + 2 * n;
    const double *v = u + 3 * n;
    double *F = du + 3 * n, *T = du + 6 * n;
    memcpy(du, v, 3 * (size_t)n * sizeof(double)); /* dx/dt = v */
    memset(F, 0, 6 * (size_t)n * sizeof(double));
    /* with rigid bodies present only soft particles interact pairwise (freeze.c) */
    const double *q = w->fz.nb > 0 ? w->fz.q_soft : w->q;
    hyb_coulomb_forces(n, x, y, z, q, F, F + n, F + 2 * n);
    /* contacts: the laws of every candidate pair, then their sums in contact order */
    const int nc = w->nc, cap = w->cap;
    const double *co; /* F_i, T_i, T_j, xi: blocks of cap doubles */
    hyb_contacts_eval(p, nc, w->ci, w->cj, n, u, sp, dsp, w->vmid, w->fnmid, w->cscr, cap, &co);
    for (int c = 0; c < nc; c++) {
        double xi = co[9 * cap + c];
        if (!(xi > 0.0)) continue;
        if (xi > w->max_overlap) w->max_overlap = xi;
        int i = w->ci[c], j = w->cj[c];
        for (int a = 0; a < 3; a++) {
            double Fi = co[a * cap + c];
            F[a * n + i] += Fi;
            F[a * n + j] -= Fi;
            T[a * n + i] += co[(3 + a) * cap + c];
            T[a * n + j] += co[(6 + a) * cap + c];
        }
    }
    for (int k = 0; k < 3 * n; k++) T[k] *= 1.0 / HYB_I_P;
}

void hyb_midpoint_step(hyb_ws *w, const hyb_params *p, double dt) {
    const size_t nu = 9 * (size_t)w->n, ns = HYB_SPRING_LEN * (size_t)w->nc;
    double *u = w->u, *u0 = w->u0, *du = w->du, *sp = w->sp, *sp0 = w->sp0, *dsp = w->dsp;
    hyb_frozen *fz = &w->fz;
    const int nb = fz->nb;
    const double h = 0.5 * dt;
    memcpy(u0, u, nu * sizeof(double));
    memcpy(sp0, sp, ns * sizeof(double));
    if (nb) memcpy(fz->b0, fz->b, (size_t)nb * sizeof(hyb_rigid_body));
    hyb_eval(w, p, u0, sp0, du, dsp);
    if (nb) {
        hyb_frozen_forces(w, u0, fz->b0, du);
        for (int f = 0; f < nb; f++)
            hyb_rigid_body_advance(fz->b0 + f, fz->d + HYB_RIGID_BODY_DOF * f, h, fz->b + f);
    }
    for (size_t k = 0; k < nu; k++) u[k] = u0[k] + h * du[k];
    for (size_t k = 0; k < ns; k++) sp[k] = sp0[k] + h * dsp[k];
    hyb_eval(w, p, u, sp, du, dsp);
    if (nb) {
        hyb_frozen_forces(w, u, fz->b, du);
        for (int f = 0; f < nb; f++)
            hyb_rigid_body_advance(fz->b0 + f, fz->d + HYB_RIGID_BODY_DOF * f, dt, fz->b + f);
    }
    for (size_t k = 0; k < nu; k++) u[k] = u0[k] + dt * du[k];
    if (nb) hyb_frozen_sync(w);
    if (!p->classic_sds)
        for (size_t k = 0; k < ns; k++) sp[k] = sp0[k] + dt * dsp[k];
    else
        memcpy(sp, sp0, ns * sizeof(double));
}

void hyb_ws_energies(const hyb_ws *w, const hyb_params *p, double e[HYB_N_ENERGY]) {
    const int n = w->n;
    const double *u = w->u;
    double et = 0.0, er = 0.0, eh = 0.0, es = 0.0;
    for (int k = 0; k < 3 * n; k++) {
        et += 0.5 * u[3 * n + k] * u[3 * n + k];
        er += 0.5 * HYB_I_P * u[6 * n + k] * u[6 * n + k];
    }
    for (int c = 0; c < w->nc; c++) {
        int i = w->ci[c], j = w->cj[c];
        double r_ij[3] = {u[i] - u[j], u[n + i] - u[n + j], u[2 * n + i] - u[2 * n + j]};
        double xi = 1.0 - v3_norm(r_ij);
        /* Hertz elastic energy (2/5) k_n sqrt(R_eff) xi^(5/2), section 2 */
        if (xi > 0.0) eh += 0.4 * p->k_n * sqrt(HYB_R_EFF) * xi * xi * sqrt(xi);
        const double *s = w->sp + (size_t)c * HYB_SPRING_LEN;
        es += 0.5 * p->k_t * v3_dot(s, s) + 0.5 * p->k_r * v3_dot(s + 3, s + 3) +
              0.5 * p->k_s * s[6] * s[6];
    }
    hyb_frozen_energies(w, p, &eh, &es); /* contacts inside frozen bodies */
    e[0] = et;
    e[1] = er;
    e[2] = eh;
    e[3] = es;
    e[4] = hyb_coulomb_energy(n, u, u + n, u + 2 * n, w->q);
}

void hyb_ws_momenta(const hyb_ws *w, double P[3], double L[3]) {
    const int n = w->n;
    const double *u = w->u;
    P[0] = P[1] = P[2] = 0.0;
    L[0] = L[1] = L[2] = 0.0;
    for (int k = 0; k < n; k++) {
        double r[3] = {u[k], u[n + k], u[2 * n + k]};
        double v[3] = {u[3 * n + k], u[4 * n + k], u[5 * n + k]};
        double rxv[3];
        v3_cross(r, v, rxv);
        for (int a = 0; a < 3; a++) {
            P[a] += v[a];
            L[a] += rxv[a] + HYB_I_P * u[(6 + a) * n + k];
        }
    }
}
