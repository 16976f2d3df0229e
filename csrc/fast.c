/*
 * fast.c -- the rigid-body phases of the fast collision mode (architecture.md "Collision
 * phases"; physics.md sections 4-6).
 *
 * While every agglomerate is quiescent and no particle pair of different agglomerates is
 * within the switch gap, the agglomerates move as rigid bodies (CoM X, momentum P, unit
 * quaternion q, angular momentum L; physics.md section 5) under their mutual Coulomb
 * interaction: the exact pairwise sum between the bodies inside multipole_distance_factor x
 * rho_max, multipoles beyond (section 4).  The rigid phase is integrated with GSL's
 * adaptive rk8pd under error control, with steps short enough that no gap can close below
 * the switch gap within a step.  Contact springs inside a body are kept in its frame
 * (section 6: freezing neither releases nor destroys spring energy).
 */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "vec.h"

#define NY 13 /* X (3), P (3), q (4), L (3) per body */

void hyb_bodies_free(hyb_bodies *rb) {
    free(rb->start);
    free(rb->members);
    free(rb->s);
    free(rb->qk);
    free(rb->mass);
    free(rb->Iinv);
    free(rb->smax);
    free(rb->world);
    free(rb->y);
    memset(rb, 0, sizeof *rb);
}

int hyb_bodies_freeze(hyb_ws *w, hyb_bodies *rb) {
    const int n = w->n, nb = w->nfrag;
    const double *u = w->u;
    memset(rb, 0, sizeof *rb);
    rb->nb = nb;
    rb->start = calloc((size_t)nb + 1, sizeof(int));
    rb->members = calloc((size_t)n, sizeof(int));
    rb->s = calloc(3 * (size_t)n, sizeof(double));
    rb->qk = calloc((size_t)n, sizeof(double));
    rb->mass = calloc((size_t)nb, sizeof(double));
    rb->Iinv = calloc(9 * (size_t)nb, sizeof(double));
    rb->smax = calloc((size_t)nb, sizeof(double));
    rb->world = calloc(3 * (size_t)n, sizeof(double));
    rb->y = calloc(NY * (size_t)nb, sizeof(double));
    if (!rb->start || !rb->members || !rb->s || !rb->qk || !rb->mass || !rb->Iinv ||
        !rb->smax || !rb->world || !rb->y) {
        hyb_bodies_free(rb);
        return 0;
    }
    /* members grouped by fragment (counting sort on the labels) */
    for (int k = 0; k < n; k++) rb->start[w->label[k] + 1]++;
    for (int f = 0; f < nb; f++) rb->start[f + 1] += rb->start[f];
    int *fill = w->parent; /* scratch: the union-find array is rebuilt before its next use */
    for (int f = 0; f < nb; f++) fill[f] = rb->start[f];
    for (int k = 0; k < n; k++) rb->members[fill[w->label[k]]++] = k;
    /* section 6: M, V = mass-weighted mean, L = sum [s_k x (v_k - V) + (2/5) m R^2 w_k] */
    for (int f = 0; f < nb; f++) {
        const double *fr = w->frag + 7 * f;
        double *y = rb->y + NY * f, I[9] = {0};
        rb->mass[f] = fr[0];
        for (int a = 0; a < 3; a++) {
            y[a] = fr[1 + a];
            y[3 + a] = fr[0] * fr[4 + a];
        }
        y[6] = 1.0;
        y[7] = y[8] = y[9] = 0.0;
        double L[3] = {0, 0, 0}, smax = 0.0;
        for (int m = rb->start[f]; m < rb->start[f + 1]; m++) {
            int k = rb->members[m];
            double s[3], dv[3], sxv[3];
            for (int a = 0; a < 3; a++) {
                s[a] = u[a * n + k] - fr[1 + a];
                dv[a] = u[(3 + a) * n + k] - fr[4 + a];
                rb->s[3 * m + a] = s[a];
            }
            rb->qk[m] = w->q[k];
            v3_cross(s, dv, sxv);
            double s2 = v3_dot(s, s);
            if (s2 > smax) smax = s2;
            for (int a = 0; a < 3; a++) {
                L[a] += sxv[a] + HYB_I_P * u[(6 + a) * n + k];
                for (int b = 0; b < 3; b++) I[3 * a + b] += (a == b ? s2 + HYB_I_P : 0.0) - s[a] * s[b];
            }
        }
        rb->smax[f] = sqrt(smax);
        for (int a = 0; a < 3; a++) y[10 + a] = L[a];
        if (!m3_inverse(I, rb->Iinv + 9 * f)) {
            hyb_bodies_free(rb);
            return 0;
        }
    }
    return 1;
}

static void body_omega(const hyb_bodies *rb, int f, const double *y, double R[9], double om[3]) {
    const double *yb = y + NY * f;
    double Lb[3];
    quat_to_matrix(yb + 6, R);
    m3_apply_t(R, yb + 10, Lb); /* omega = R I_b^-1 R^T L */
    m3_apply(rb->Iinv + 9 * f, Lb, om);
    m3_apply(R, om, om);
}

void hyb_bodies_unfreeze(hyb_ws *w, const hyb_bodies *rb) {
    const int n = w->n;
    double *u = w->u;
    int *body = w->parent; /* scratch: body of each particle */
    for (int f = 0; f < rb->nb; f++) {
        double R[9], om[3];
        body_omega(rb, f, rb->y, R, om);
        const double *y = rb->y + NY * f;
        for (int m = rb->start[f]; m < rb->start[f + 1]; m++) {
            int k = rb->members[m];
            double rs[3], oxs[3];
            m3_apply(R, rb->s + 3 * m, rs);
            v3_cross(om, rs, oxs);
            for (int a = 0; a < 3; a++) {
                u[a * n + k] = y[a] + rs[a];
                u[(3 + a) * n + k] = y[3 + a] / rb->mass[f] + oxs[a];
                u[(6 + a) * n + k] = om[a];
            }
            body[k] = f;
        }
    }
    /* springs were frozen in the lab frame at freezing (= body frame): rotate them along */
    for (int c = 0; c < w->nc; c++) {
        double R[9], om[3], *s = w->sp + (size_t)c * HYB_SPRING_LEN;
        body_omega(rb, body[w->ci[c]], rb->y, R, om);
        m3_apply(R, s, s);
        m3_apply(R, s + 3, s + 3);
    }
    w->nv = -1; /* positions jumped: rebuild the Verlet list */
}

/* World positions X + R s_k of every member. */
static void update_world(hyb_bodies *rb, const double *y) {
    for (int f = 0; f < rb->nb; f++) {
        double R[9];
        quat_to_matrix(y + NY * f + 6, R);
        for (int m = rb->start[f]; m < rb->start[f + 1]; m++) {
            double rs[3];
            m3_apply(R, rb->s + 3 * m, rs);
            for (int a = 0; a < 3; a++) rb->world[3 * m + a] = y[NY * f + a] + rs[a];
        }
    }
}

/* Right-hand side of the rigid bodies' equations of motion (physics.md section 5). */
static int rhs(double t, const double y[], double dy[], void *par) {
    (void)t;
    hyb_bodies *rb = par;
    const int nb = rb->nb;
    for (int f = 0; f < nb; f++) {
        double R[9], om[3];
        const double *yb = y + NY * f;
        double *d = dy + NY * f;
        body_omega(rb, f, y, R, om);
        for (int a = 0; a < 3; a++) {
            d[a] = yb[3 + a] / rb->mass[f];
            d[3 + a] = 0.0;
            d[10 + a] = 0.0;
        }
        quat_rate(yb + 6, om, d + 6);
    }
    update_world(rb, y);
    /* exact pairwise Coulomb between the bodies (section 4: inside 3 rho_max) */
    for (int A = 0; A < nb; A++)
        for (int B = A + 1; B < nb; B++) {
            double FA[3] = {0, 0, 0}, JA[3] = {0, 0, 0}, JB[3] = {0, 0, 0};
            const double *XA = y + NY * A, *XB = y + NY * B;
            for (int i = rb->start[A]; i < rb->start[A + 1]; i++) {
                const double *ri = rb->world + 3 * i;
                double Fi[3] = {0, 0, 0};
                for (int j = rb->start[B]; j < rb->start[B + 1]; j++) {
                    const double *rj = rb->world + 3 * j;
                    double d[3] = {ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2]};
                    double r2 = v3_dot(d, d), ir = 1.0 / sqrt(r2);
                    double s = rb->qk[i] * rb->qk[j] * ir * ir * ir;
                    double f[3] = {s * d[0], s * d[1], s * d[2]}, lj[3], tj[3];
                    for (int a = 0; a < 3; a++) {
                        Fi[a] += f[a];
                        lj[a] = rj[a] - XB[a];
                    }
                    v3_cross(lj, f, tj); /* torque of -f on j about X_B is -(lj x f) */
                    for (int a = 0; a < 3; a++) JB[a] -= tj[a];
                }
                double li[3] = {ri[0] - XA[0], ri[1] - XA[1], ri[2] - XA[2]}, ti[3];
                v3_cross(li, Fi, ti);
                for (int a = 0; a < 3; a++) {
                    FA[a] += Fi[a];
                    JA[a] += ti[a];
                }
            }
            for (int a = 0; a < 3; a++) {
                dy[NY * A + 3 + a] += FA[a];
                dy[NY * B + 3 + a] -= FA[a];
                dy[NY * A + 10 + a] += JA[a];
                dy[NY * B + 10 + a] += JB[a];
            }
        }
    return GSL_SUCCESS;
}

/* Smallest centre-distance gap |r_ij| - d between particles of different bodies, and the
 * largest speed at which any such gap can close.  Far pairs use the CoM bound. */
static void gaps(hyb_bodies *rb, const double *y, double switch_gap, double *gap, double *vclose) {
    update_world(rb, y);
    double g = INFINITY, vc = 0.0;
    for (int A = 0; A < rb->nb; A++) {
        double RA[9], omA[3];
        body_omega(rb, A, y, RA, omA);
        for (int B = A + 1; B < rb->nb; B++) {
            double RB[9], omB[3], dX[3], dV[3];
            body_omega(rb, B, y, RB, omB);
            for (int a = 0; a < 3; a++) {
                dX[a] = y[NY * A + a] - y[NY * B + a];
                dV[a] = y[NY * A + 3 + a] / rb->mass[A] - y[NY * B + 3 + a] / rb->mass[B];
            }
            double v = v3_norm(dV) + v3_norm(omA) * rb->smax[A] + v3_norm(omB) * rb->smax[B];
            if (v > vc) vc = v;
            double bound = v3_norm(dX) - rb->smax[A] - rb->smax[B] - 1.0;
            if (bound > 3.0 * switch_gap) {
                if (bound < g) g = bound;
                continue;
            }
            for (int i = rb->start[A]; i < rb->start[A + 1]; i++)
                for (int j = rb->start[B]; j < rb->start[B + 1]; j++) {
                    const double *ri = rb->world + 3 * i, *rj = rb->world + 3 * j;
                    double d[3] = {ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2]};
                    double gij = v3_norm(d) - 1.0;
                    if (gij < g) g = gij;
                }
        }
    }
    *gap = g;
    *vclose = vc;
}

/* Every pair of bodies receding (section 7); the largest approach rate otherwise. */
static double approach(const hyb_bodies *rb, const double *y) {
    double worst = -INFINITY;
    for (int A = 0; A < rb->nb; A++)
        for (int B = A + 1; B < rb->nb; B++) {
            double s = 0.0;
            for (int a = 0; a < 3; a++)
                s += (y[NY * A + a] - y[NY * B + a]) *
                     (y[NY * A + 3 + a] / rb->mass[A] - y[NY * B + 3 + a] / rb->mass[B]);
            if (-s > worst) worst = -s;
        }
    return worst; /* < 0: all receding */
}

int hyb_bodies_run(hyb_bodies *rb, const hyb_params *p, hyb_bodies_ctl *ctl, double *t) {
    const size_t dim = NY * (size_t)rb->nb;
    gsl_odeiv2_step *step = gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, dim);
    gsl_odeiv2_control *control = gsl_odeiv2_control_standard_new(p->ode_eps_abs,
                                                                    p->ode_eps_rel, 1.0, 0.0);
    gsl_odeiv2_evolve *evolve = gsl_odeiv2_evolve_alloc(dim);
    int reason = HYB_PHASE_NOMEM;
    if (!step || !control || !evolve) goto done;
    gsl_odeiv2_system sys = {rhs, NULL, dim, rb};
    double h = 1e-2;
    for (;;) {
        double gap, vclose;
        gaps(rb, rb->y, p->switch_gap, &gap, &vclose);
        /* hand over a little before the switch gap: the step limit below approaches it
         * geometrically and would never reach it */
        if (gap < 1.05 * p->switch_gap) {
            reason = HYB_PHASE_GAP;
            break;
        }
        double t_lim = ctl->t_cap;
        if (!isnan(*ctl->recede_time)) t_lim = fmin(t_lim, p->end_factor * *ctl->recede_time);
        if (*t >= t_lim) {
            reason = (t_lim == ctl->t_cap && *t >= ctl->t_cap) ? HYB_PHASE_CAP : HYB_PHASE_END;
            break;
        }
        double t1 = t_lim;
        /* no gap can close by more than vclose * dt within a step (to first order) */
        if (vclose > 0.0) t1 = fmin(t1, *t + (gap - p->switch_gap) / vclose);
        if (h > t1 - *t) h = t1 - *t;
        double s0 = approach(rb, rb->y), t0 = *t;
        int st = gsl_odeiv2_evolve_apply(evolve, control, step, &sys, t, t1, &h, rb->y);
        ctl->steps++;
        if (st != GSL_SUCCESS || !isfinite(rb->y[0])) {
            reason = HYB_PHASE_NUMERIC;
            break;
        }
        if (isnan(*ctl->recede_time) && rb->nb > 1) {
            double s1 = approach(rb, rb->y);
            if (s1 < 0.0) /* linear interpolation of the crossing within the step */
                *ctl->recede_time = (s0 > 0.0) ? t0 + (*t - t0) * s0 / (s0 - s1) : *t;
        }
    }
done:
    if (evolve) gsl_odeiv2_evolve_free(evolve);
    if (control) gsl_odeiv2_control_free(control);
    if (step) gsl_odeiv2_step_free(step);
    return reason;
}

double hyb_fragments_min_gap(const hyb_ws *w) {
    const int n = w->n;
    const double *u = w->u;
    double g = INFINITY;
    for (int i = 0; i < n - 1; i++)
        for (int j = i + 1; j < n; j++) {
            if (w->label[i] == w->label[j]) continue;
            double d[3] = {u[i] - u[j], u[n + i] - u[n + j], u[2 * n + i] - u[2 * n + j]};
            double gij = v3_norm(d) - 1.0;
            if (gij < g) g = gij;
        }
    return g;
}
