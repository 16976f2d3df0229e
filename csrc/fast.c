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

#define NY HYB_RIGID_BODY_DOF /* X (3), V (3), q (4), L (3) per body */

void hyb_bodies_free(hyb_bodies *rb) {
    free(rb->start);
    free(rb->members);
    free(rb->s);
    free(rb->qk);
    free(rb->smax);
    free(rb->world);
    free(rb->gather);
    free(rb->b);
    free(rb->y);
    free(rb->fj);
    memset(rb, 0, sizeof *rb);
}

/* ODE state <-> body structs */
static void unpack(hyb_bodies *rb, const double *y) {
    for (int f = 0; f < rb->nb; f++) {
        const double *yb = y + NY * f;
        hyb_rigid_body *b = rb->b + f;
        memcpy(b->X, yb, 3 * sizeof(double));
        memcpy(b->V, yb + 3, 3 * sizeof(double));
        memcpy(b->q, yb + 6, 4 * sizeof(double));
        memcpy(b->L, yb + 10, 3 * sizeof(double));
    }
}

static void pack(const hyb_bodies *rb, double *y) {
    for (int f = 0; f < rb->nb; f++) {
        double *yb = y + NY * f;
        const hyb_rigid_body *b = rb->b + f;
        memcpy(yb, b->X, 3 * sizeof(double));
        memcpy(yb + 3, b->V, 3 * sizeof(double));
        memcpy(yb + 6, b->q, 4 * sizeof(double));
        memcpy(yb + 10, b->L, 3 * sizeof(double));
    }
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
    rb->smax = calloc((size_t)nb, sizeof(double));
    rb->world = calloc(3 * (size_t)n, sizeof(double));
    rb->gather = calloc(9 * (size_t)n, sizeof(double));
    rb->b = calloc((size_t)nb, sizeof(hyb_rigid_body));
    rb->y = calloc(NY * (size_t)nb, sizeof(double));
    if (!rb->start || !rb->members || !rb->s || !rb->qk || !rb->smax || !rb->world ||
        !rb->gather || !rb->b || !rb->y) {
        hyb_bodies_free(rb);
        return 0;
    }
    /* members grouped by fragment (counting sort on the labels) */
    for (int k = 0; k < n; k++) rb->start[w->label[k] + 1]++;
    for (int f = 0; f < nb; f++) rb->start[f + 1] += rb->start[f];
    int *fill = w->parent; /* scratch: the union-find array is rebuilt before its next use */
    for (int f = 0; f < nb; f++) fill[f] = rb->start[f];
    for (int k = 0; k < n; k++) rb->members[fill[w->label[k]]++] = k;
    /* section 6 (rigid.c): M, X, V, L, body-frame inertia, offsets, moments */
    double *pos = rb->gather, *vel = pos + 3 * n, *om = vel + 3 * n;
    for (int f = 0; f < nb; f++) {
        const int m0 = rb->start[f], cnt = rb->start[f + 1] - m0;
        for (int m = 0; m < cnt; m++) {
            int k = rb->members[m0 + m];
            for (int a = 0; a < 3; a++) {
                pos[3 * m + a] = u[a * n + k];
                vel[3 * m + a] = u[(3 + a) * n + k];
                om[3 * m + a] = u[(6 + a) * n + k];
            }
            rb->qk[m0 + m] = w->q[k];
        }
        if (hyb_rigid_body_freeze(cnt, pos, vel, om, rb->qk + m0, rb->b + f, rb->s + 3 * m0,
                                  NULL) != HYB_OK) {
            hyb_bodies_free(rb);
            return 0;
        }
        double smax = 0.0;
        for (int m = m0; m < m0 + cnt; m++) smax = fmax(smax, v3_norm(rb->s + 3 * m));
        rb->smax[f] = smax;
    }
    pack(rb, rb->y);
    return 1;
}

void hyb_bodies_unfreeze(hyb_ws *w, hyb_bodies *rb) {
    const int n = w->n;
    double *u = w->u;
    int *body = w->parent; /* scratch: body of each particle */
    double *pos = rb->gather, *vel = pos + 3 * n, *om = vel + 3 * n;
    unpack(rb, rb->y);
    for (int f = 0; f < rb->nb; f++) {
        const int m0 = rb->start[f], cnt = rb->start[f + 1] - m0;
        hyb_rigid_body_unfreeze(rb->b + f, cnt, rb->s + 3 * m0, pos, vel, om);
        for (int m = 0; m < cnt; m++) {
            int k = rb->members[m0 + m];
            for (int a = 0; a < 3; a++) {
                u[a * n + k] = pos[3 * m + a];
                u[(3 + a) * n + k] = vel[3 * m + a];
                u[(6 + a) * n + k] = om[3 * m + a];
            }
            body[k] = f;
        }
    }
    /* springs were frozen in the lab frame at freezing (= body frame): rotate them along */
    for (int c = 0; c < w->nc; c++) {
        double R[9], *s = w->sp + (size_t)c * HYB_SPRING_LEN;
        hyb_quat_to_matrix(rb->b[body[w->ci[c]]].q, R);
        m3_apply(R, s, s);
        m3_apply(R, s + 3, s + 3);
    }
    w->nv = -1; /* positions jumped: rebuild the Verlet list */
}

/* Member offsets rotated into the lab frame (relative to each CoM). */
static void update_world(hyb_bodies *rb) {
    for (int f = 0; f < rb->nb; f++) {
        double R[9];
        hyb_quat_to_matrix(rb->b[f].q, R);
        for (int m = rb->start[f]; m < rb->start[f + 1]; m++)
            m3_apply(R, rb->s + 3 * m, rb->world + 3 * m);
    }
}

static double extent(const hyb_bodies *rb, int f) { return rb->smax[f] + HYB_R; }

/* Right-hand side of the rigid bodies' equations of motion (physics.md section 5) under
 * their Coulomb interaction (section 4): exact pairwise sum inside
 * multipole_distance_factor x the larger extent, multipoles (all nine orders) beyond. */
static int rhs(double t, const double y[], double dy[], void *par) {
    (void)t;
    hyb_bodies *rb = par;
    const int nb = rb->nb;
    unpack(rb, y);
    update_world(rb);
    double *F = rb->fj, *J = rb->fj + 3 * nb;
    memset(F, 0, 6 * (size_t)nb * sizeof(double));
    for (int A = 0; A < nb; A++)
        for (int B = A + 1; B < nb; B++) {
            const hyb_rigid_body *a = rb->b + A, *b = rb->b + B;
            double x[3] = {b->X[0] - a->X[0], b->X[1] - a->X[1], b->X[2] - a->X[2]};
            double FB[3], JB[3], xF[3];
            if (v3_norm(x) > rb->p->multipole_distance_factor * fmax(extent(rb, A), extent(rb, B))) {
                hyb_multipole ma, mb;
                hyb_rigid_body_moments(a, &ma);
                hyb_rigid_body_moments(b, &mb);
                hyb_multipole_interaction(&ma, &mb, x, FB, JB);
            } else {
                int ia = rb->start[A], ib = rb->start[B];
                hyb_pairwise_interaction(rb->start[A + 1] - ia, rb->world + 3 * ia, rb->qk + ia,
                                         rb->start[B + 1] - ib, rb->world + 3 * ib, rb->qk + ib,
                                         x, FB, JB);
            }
            /* reaction on the source (section 4): F_A = -F_B, J_A = -J_B - x x F_B */
            v3_cross(x, FB, xF);
            for (int c = 0; c < 3; c++) {
                F[3 * B + c] += FB[c];
                J[3 * B + c] += JB[c];
                F[3 * A + c] -= FB[c];
                J[3 * A + c] -= JB[c] + xF[c];
            }
        }
    for (int f = 0; f < nb; f++) hyb_rigid_body_derivative(rb->b + f, F + 3 * f, J + 3 * f, dy + NY * f);
    return GSL_SUCCESS;
}

/* Smallest centre-distance gap |r_ij| - d between particles of different bodies, and the
 * largest speed at which any such gap can close.  Far pairs use the CoM bound. */
static void gaps(hyb_bodies *rb, double switch_gap, double *gap, double *vclose) {
    unpack(rb, rb->y);
    update_world(rb);
    double g = INFINITY, vc = 0.0;
    for (int A = 0; A < rb->nb; A++) {
        double omA[3];
        hyb_rigid_body_omega(rb->b + A, omA);
        for (int B = A + 1; B < rb->nb; B++) {
            const hyb_rigid_body *a = rb->b + A, *b = rb->b + B;
            double omB[3], dX[3], dV[3];
            hyb_rigid_body_omega(b, omB);
            for (int c = 0; c < 3; c++) {
                dX[c] = a->X[c] - b->X[c];
                dV[c] = a->V[c] - b->V[c];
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
                    const double *si = rb->world + 3 * i, *sj = rb->world + 3 * j;
                    double d[3] = {dX[0] + si[0] - sj[0], dX[1] + si[1] - sj[1],
                                   dX[2] + si[2] - sj[2]};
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
                s += (y[NY * A + a] - y[NY * B + a]) * (y[NY * A + 3 + a] - y[NY * B + 3 + a]);
            if (-s > worst) worst = -s;
        }
    return worst; /* < 0: all receding */
}

/* Every pair of bodies unbound: (1/2) m_red |V_A - V_B|^2 plus the exact pairwise Coulomb
 * energy between them > 0 (section 7, end rules HYB_END_UNBOUND and HYB_END_SETTLED: rigid
 * bodies are quiescent).  Reads rb->b and rb->world (current after unpack + update_world). */
static int all_unbound(const hyb_bodies *rb) {
    for (int A = 0; A < rb->nb; A++)
        for (int B = A + 1; B < rb->nb; B++) {
            const hyb_rigid_body *a = rb->b + A, *b = rb->b + B;
            double dv2 = 0.0, U = 0.0;
            for (int c = 0; c < 3; c++) dv2 += (a->V[c] - b->V[c]) * (a->V[c] - b->V[c]);
            for (int i = rb->start[A]; i < rb->start[A + 1]; i++)
                for (int j = rb->start[B]; j < rb->start[B + 1]; j++) {
                    const double *si = rb->world + 3 * i, *sj = rb->world + 3 * j;
                    double d[3];
                    for (int c = 0; c < 3; c++) d[c] = a->X[c] + si[c] - b->X[c] - sj[c];
                    U += rb->qk[i] * rb->qk[j] / v3_norm(d);
                }
            if (!(0.5 * a->M * b->M / (a->M + b->M) * dv2 + U > 0.0)) return 0;
        }
    return 1;
}

int hyb_bodies_run(hyb_bodies *rb, const hyb_params *p, hyb_bodies_ctl *ctl, double *t) {
    const size_t dim = NY * (size_t)rb->nb;
    gsl_odeiv2_step *step = gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, dim);
    gsl_odeiv2_control *control = gsl_odeiv2_control_standard_new(p->ode_eps_abs,
                                                                    p->ode_eps_rel, 1.0, 0.0);
    gsl_odeiv2_evolve *evolve = gsl_odeiv2_evolve_alloc(dim);
    int reason = HYB_PHASE_NOMEM;
    rb->p = p;
    rb->fj = malloc(6 * (size_t)rb->nb * sizeof(double));
    if (!step || !control || !evolve || !rb->fj) goto done;
    gsl_odeiv2_system sys = {rhs, NULL, dim, rb};
    double h = 1e-2;
    int unbound_before = 1; /* no receding pair was found bound at the start of the step */
    for (;;) {
        double gap, vclose;
        gaps(rb, p->switch_gap, &gap, &vclose);
        /* hand over a little before the thaw gap (the switch gap, or less after t_r): the
         * step limit below approaches it geometrically and would never reach it */
        if (gap < 1.05 * ctl->thaw_gap) {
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
        if (vclose > 0.0) t1 = fmin(t1, *t + (gap - ctl->thaw_gap) / vclose);
        if (p->fast_paper_thaw) { /* the paper's window: soft within the freezing distance */
            double margin = INFINITY, vrel = 0.0;
            for (int A = 0; A < rb->nb; A++)
                for (int B = A + 1; B < rb->nb; B++) {
                    double dX[3], dV[3];
                    for (int c = 0; c < 3; c++) {
                        dX[c] = rb->y[NY * A + c] - rb->y[NY * B + c];
                        dV[c] = rb->y[NY * A + 3 + c] - rb->y[NY * B + 3 + c];
                    }
                    double lim = p->freeze_distance_factor * fmax(extent(rb, A), extent(rb, B));
                    margin = fmin(margin, v3_norm(dX) / lim - 1.0);
                    if (v3_norm(dX) - lim < 0.02 * lim) margin = -1.0;
                    vrel = fmax(vrel, v3_norm(dV) / lim);
                }
            if (margin < 0.0) {
                reason = HYB_PHASE_GAP;
                break;
            }
            if (vrel > 0.0) t1 = fmin(t1, *t + margin / vrel);
        }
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
            int unbound = 1;
            if (s1 < 0.0 && p->end_rule != HYB_END_RECEDING) {
                unpack(rb, rb->y);
                update_world(rb);
                unbound = all_unbound(rb);
            }
            /* linear interpolation of the receding crossing within the step; the energy
             * changes only by exchange with rotation, so a pair that became unbound within
             * the step is taken at its end */
            if (s1 < 0.0 && unbound)
                *ctl->recede_time =
                    (s0 > 0.0 && unbound_before) ? t0 + (*t - t0) * s0 / (s0 - s1) : *t;
            unbound_before = unbound;
        }
    }
done:
    if (evolve) gsl_odeiv2_evolve_free(evolve);
    if (control) gsl_odeiv2_control_free(control);
    if (step) gsl_odeiv2_step_free(step);
    free(rb->fj);
    rb->fj = NULL;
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
