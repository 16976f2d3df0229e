/*
 * integrate.c -- right-hand side of the equations of motion and the explicit midpoint step
 * (physics.md section 5), fast mode's Coulomb splitting of that step; energies and momenta
 * of a state (section 5, "What the integrator conserves").  All particles are equal spheres
 * of mass 1 and moment of inertia 1/10.
 */
#include <math.h>
#include <stdlib.h>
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
    if (w->split.every == 0)
        hyb_coulomb_forces(n, x, y, z, q, F, F + n, F + 2 * n);
    else /* fast mode's Coulomb splitting: only the near pairs here (below) */
        hyb_split_near_forces(w, u, 1.0, F);
    /* contacts: the laws of every candidate pair, then their sums in contact order */
    hyb_contacts_eval(p, w->nc, w->ci, w->cj, n, u, sp, dsp, w->vmid, w->fnmid, F, T,
                      &w->max_overlap);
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

/*
 * Fast mode's velocity Verlet (fast_verlet; README "Collision modes"; beyond physics.md
 * section 5, whose explicit midpoint method paper mode keeps): the same equations with one
 * evaluation of the forces per step instead of two,
 *   v_h = v_n + (dt/2) a_n;  x_{n+1} = x_n + dt v_h;
 *   a_{n+1}, g_{n+1} at (x_{n+1}, v* = v_h + (dt/2) a_n, xi* = xi_n + dt g_n);
 *   v_{n+1} = v_h + (dt/2) a_{n+1};  xi_{n+1} = xi_n + (dt/2) (g_n + g_{n+1}),
 * for the velocities and angular velocities (a: forces and torques over mass and moment of
 * inertia) and the springs xi with their rates g (section 3).  a_{n+1} and g_{n+1} serve the
 * next step too: they are evaluated at the predicted v*, xi*, within O(dt^2) of v_{n+1},
 * xi_{n+1}, so that the velocity-dependent dashpots and sliders get Heun's predictor and
 * the springs the trapezoidal rule, and the step stays second order (stable for rate x dt
 * < 2 like the midpoint method, hyb_dt_limit).
 * Each kick applies the forces and torques of one configuration, whose torques cancel the
 * orbital ones pair by pair (contact.c: lever d/2 - xi/2 on both sides), and a drift keeps
 * every x_k x v_k: the angular momentum is conserved to round-off at any step, where the
 * midpoint method conserves it to O(dt^2).  The cached a and g are dropped where the
 * velocities change outside the step (the Coulomb impulses of the splitting, a rigid
 * phase) and where a pair that was no candidate touches (contacts.c).
 */
void hyb_verlet_step(hyb_ws *w, const hyb_params *p, double dt) {
    const size_t n3 = 3 * (size_t)w->n, n6 = 6 * (size_t)w->n;
    const size_t ns = HYB_SPRING_LEN * (size_t)w->nc;
    double *u = w->u, *v = u + n3, *sp = w->sp, *dsp = w->dsp;
    const double *a = w->du + n3;
    double *vh = w->u0 + n3, *xh = w->sp0; /* v_h; xi_n + (dt/2) g_n */
    const double h = 0.5 * dt;
    if (!w->verlet.valid) hyb_eval(w, p, u, sp, w->du, dsp);
    for (size_t k = 0; k < n6; k++) {
        vh[k] = v[k] + h * a[k];
        v[k] = vh[k] + h * a[k];
    }
    for (size_t k = 0; k < n3; k++) u[k] += dt * vh[k];
    for (size_t k = 0; k < ns; k++) {
        xh[k] = sp[k] + h * dsp[k];
        sp[k] += dt * dsp[k];
    }
    hyb_eval(w, p, u, sp, w->du, dsp);
    for (size_t k = 0; k < n6; k++) v[k] = vh[k] + h * a[k];
    for (size_t k = 0; k < ns; k++) sp[k] = xh[k] + h * dsp[k];
    w->verlet.valid = 1;
}

/*
 * Fast mode's Coulomb splitting (README "Collision modes"; beyond physics.md section 5).  The
 * Coulomb forces between particles that are not about to touch change on the time scale of
 * the agglomerates' motion (0.1-1 tau), the contact forces on that of their oscillations
 * (0.04-0.08 tau).  So the far Coulomb forces are evaluated once per outer step of K = every
 * midpoint steps, all of the same dt, and act as impulses at its two ends (Strang splitting,
 * the r-RESPA scheme of molecular dynamics), second order like the midpoint step itself:
 *   v += (H/2) F_far(x_0);  K midpoint steps of contacts + F_near;  v += (H/2) F_far(x_K),
 * H = K dt.  The near pairs are those of the Verlet list at the outer step's start (closer
 * than 1 + skin = 1.2 d at its last rebuild, contacts.c): the Coulomb attraction that a
 * touching pair's contact force balances, and the strongest, fastest-changing Coulomb forces
 * (pairs about to touch), stay inside the midpoint steps with the contacts.  F_far = all
 * pairs - near pairs, so that one all-pairs sum per outer step serves its closing kick and
 * the next opening one.
 * Pairwise central impulses at fixed positions conserve linear and angular momentum exactly.
 * Fast mode has no rigid bodies inside the resolved phase, so every particle is soft here.
 */
enum { NEAR_CHUNK = 32 };

/* hyb_coulomb_pair's arithmetic (F_i = q_i q_j r_ij / |r_ij|^3, physics.md section 4) on a
 * chunk of gathered pairs (d: r_ij, qq: q_i q_j), in place: d becomes the force on i.
 * Separate and branch-free so that it vectorises; the same operations in the same order as
 * the scalar pair, so the same bits. */
__attribute__((target_clones("avx512f", "avx2", "default")))
static void near_kernel(int m, double *restrict dx, double *restrict dy, double *restrict dz,
                        const double *restrict qq) {
#pragma omp simd
    for (int k = 0; k < m; k++) {
        const double r2 = dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k];
        const double ir = 1.0 / __builtin_sqrt(r2);
        const double s = qq[k] * ir * ir * ir;
        dx[k] = s * dx[k];
        dy[k] = s * dy[k];
        dz[k] = s * dz[k];
    }
}

void hyb_split_near_forces(const hyb_ws *w, const double *u, double sign, double *F) {
    const int n = w->n;
    const double *x = u, *y = u + n, *z = u + 2 * n;
    double b[4][NEAR_CHUNK] __attribute__((aligned(64)));
    for (int c0 = 0; c0 < w->split.nn; c0 += NEAR_CHUNK) {
        const int m = w->split.nn - c0 < NEAR_CHUNK ? w->split.nn - c0 : NEAR_CHUNK;
        const int *ic = w->split.ni + c0, *jc = w->split.nj + c0;
        for (int k = 0; k < m; k++) { /* gather */
            const int i = ic[k], j = jc[k];
            b[0][k] = x[i] - x[j];
            b[1][k] = y[i] - y[j];
            b[2][k] = z[i] - z[j];
            b[3][k] = w->q[i] * w->q[j];
        }
        near_kernel(m, b[0], b[1], b[2], b[3]);
        for (int k = 0; k < m; k++) { /* the sums, in pair order */
            const int i = ic[k], j = jc[k];
            for (int a = 0; a < 3; a++) {
                F[a * n + i] += sign * b[a][k];
                F[a * n + j] -= sign * b[a][k];
            }
        }
    }
}

/* v += h F_far(x) = h (F_all(x) - F_near(x)) with F_all(x) in fc (valid) */
static void split_kick(hyb_ws *w, double h) {
    const size_t n3 = 3 * (size_t)w->n;
    double *v = w->u + n3, *fk = w->split.fk;
    memcpy(fk, w->split.fc, n3 * sizeof(double));
    hyb_split_near_forces(w, w->u, -1.0, fk);
    for (size_t k = 0; k < n3; k++) v[k] += h * fk[k];
    w->verlet.valid = 0; /* the dashpots' forces were those of the velocities before */
}

static void split_all_pairs(hyb_ws *w) {
    const int n = w->n;
    double *fc = w->split.fc;
    memset(fc, 0, 3 * (size_t)n * sizeof(double));
    hyb_coulomb_forces(n, w->u, w->u + n, w->u + 2 * n, w->q, fc, fc + n, fc + 2 * n);
    w->split.valid = 1;
}

int hyb_split_step(hyb_ws *w, const hyb_params *p, double dt) {
    /* dt is split.dt after the first step (collide.c) */
    if (w->split.k == 0) { /* open: the near pairs are the Verlet list's */
        if (!w->split.valid) split_all_pairs(w);
        const int nv = w->nv > 0 ? w->nv : 0;
        if (nv > w->split.cap) {
            int cap = 2 * nv;
            int *a = realloc(w->split.ni, (size_t)cap * sizeof(int));
            if (!a) return -1;
            w->split.ni = a;
            int *b = realloc(w->split.nj, (size_t)cap * sizeof(int));
            if (!b) return -1;
            w->split.nj = b;
            w->split.cap = cap;
        }
        w->split.nn = nv;
        memcpy(w->split.ni, w->vi, (size_t)nv * sizeof(int));
        memcpy(w->split.nj, w->vj, (size_t)nv * sizeof(int));
        w->split.dt = dt;
        split_kick(w, 0.5 * w->split.every * dt);
    }
    if (w->verlet.on)
        hyb_verlet_step(w, p, dt);
    else
        hyb_midpoint_step(w, p, dt);
    w->split.valid = 0;
    if (++w->split.k < w->split.every) return 0;
    hyb_split_close(w);
    return 1;
}

void hyb_split_close(hyb_ws *w) {
    if (w->split.k == 0) return;
    split_all_pairs(w);
    split_kick(w, 0.5 * w->split.k * w->split.dt);
    w->split.k = 0;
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
