/*
 * rigid.c -- rigid (frozen) agglomerates: state, equations of motion and the explicit midpoint
 * step of physics.md section 5 (CoM X, velocity V, unit quaternion q, angular momentum L),
 * freezing and unfreezing (section 6), the inter-body multipole forces (section 4) and the
 * torque-free top of section 10.
 *
 * Quaternions are (w, x, y, z), scalar first; q maps body-frame vectors to the lab frame,
 * v_lab = R(q) v_body.  omega = R I_b^-1 R^T L (lab frame), dq/dt = (1/2) (0, omega) (x) q.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "vec.h"

#define SET_MSG(...)                                      \
    do {                                                  \
        if (msg) snprintf(msg, HYB_MSG_LEN, __VA_ARGS__); \
    } while (0)

void hyb_quat_to_matrix(const double q[4], double R[9]) {
    /* rotation matrix of the unit quaternion q (normalised here, so any q != 0 is accepted) */
    const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    const double s = 2.0 / n2;
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0] = 1.0 - s * (y * y + z * z);
    R[1] = s * (x * y - w * z);
    R[2] = s * (x * z + w * y);
    R[3] = s * (x * y + w * z);
    R[4] = 1.0 - s * (x * x + z * z);
    R[5] = s * (y * z - w * x);
    R[6] = s * (x * z - w * y);
    R[7] = s * (y * z + w * x);
    R[8] = 1.0 - s * (x * x + y * y);
}

void hyb_quat_derivative(const double q[4], const double omega[3], double dq[4]) {
    /* dq/dt = (1/2) (0, omega) (x) q, omega in the lab frame (section 5) */
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double a = omega[0], b = omega[1], c = omega[2];
    dq[0] = -0.5 * (a * x + b * y + c * z);
    dq[1] = 0.5 * (a * w + b * z - c * y);
    dq[2] = 0.5 * (b * w + c * x - a * z);
    dq[3] = 0.5 * (c * w + a * y - b * x);
}

/* omega = R I_b^-1 R^T L for the rotation matrix R of the body */
static void omega_of(const hyb_rigid_body *b, const double R[9], double omega[3]) {
    double Lb[3], wb[3];
    Lb[0] = R[0] * b->L[0] + R[3] * b->L[1] + R[6] * b->L[2]; /* R^T L */
    Lb[1] = R[1] * b->L[0] + R[4] * b->L[1] + R[7] * b->L[2];
    Lb[2] = R[2] * b->L[0] + R[5] * b->L[1] + R[8] * b->L[2];
    m3_apply(b->I_b_inv, Lb, wb);
    m3_apply(R, wb, omega);
}

void hyb_rigid_body_omega(const hyb_rigid_body *b, double omega[3]) {
    double R[9];
    hyb_quat_to_matrix(b->q, R);
    omega_of(b, R, omega);
}

double hyb_rigid_body_energy(const hyb_rigid_body *b) {
    double w[3];
    hyb_rigid_body_omega(b, w);
    return 0.5 * b->M * v3_dot(b->V, b->V) + 0.5 * v3_dot(b->L, w);
}

void hyb_rigid_body_moments(const hyb_rigid_body *b, hyb_multipole *lab) {
    double R[9];
    hyb_quat_to_matrix(b->q, R);
    hyb_multipole_rotate(R, &b->moments_b, lab);
}

void hyb_rigid_body_derivative(const hyb_rigid_body *b, const double F[3], const double J[3],
                               double d[13]) {
    /* dX/dt = V, dV/dt = F/M, dq/dt = (1/2) (0, omega) (x) q, dL/dt = J (section 5) */
    double w[3];
    hyb_rigid_body_omega(b, w);
    const double iM = 1.0 / b->M;
    for (int a = 0; a < 3; a++) {
        d[a] = b->V[a];
        d[3 + a] = F ? F[a] * iM : 0.0;
        d[10 + a] = J ? J[a] : 0.0;
    }
    hyb_quat_derivative(b->q, w, d + 6);
}

void hyb_rigid_body_advance(const hyb_rigid_body *b0, const double d[13], double h,
                            hyb_rigid_body *out) {
    /* out = b0 + h d with the quaternion renormalised (section 5); out may alias b0 */
    if (out != b0) *out = *b0;
    for (int a = 0; a < 3; a++) {
        out->X[a] = b0->X[a] + h * d[a];
        out->V[a] = b0->V[a] + h * d[3 + a];
        out->L[a] = b0->L[a] + h * d[10 + a];
    }
    double q[4], n2 = 0.0;
    for (int a = 0; a < 4; a++) {
        q[a] = b0->q[a] + h * d[6 + a];
        n2 += q[a] * q[a];
    }
    const double in = 1.0 / sqrt(n2);
    for (int a = 0; a < 4; a++) out->q[a] = q[a] * in;
}

static int rigid_finite(const hyb_rigid_body *b) {
    double s = b->q[0] + b->q[1] + b->q[2] + b->q[3];
    for (int a = 0; a < 3; a++) s += b->X[a] + b->V[a] + b->L[a];
    return isfinite(s);
}

static hyb_status eval_forces(int nb, const hyb_rigid_body *b, double t,
                              hyb_rigid_body_force_fn fn, void *user, double *F, double *J,
                              char *msg) {
    if (!fn) {
        memset(F, 0, 3 * (size_t)nb * sizeof(double));
        memset(J, 0, 3 * (size_t)nb * sizeof(double));
        return HYB_OK;
    }
    hyb_status st = fn(user, t, nb, b, F, J);
    if (st != HYB_OK) SET_MSG("force callback failed with status %d", (int)st);
    return st;
}

hyb_status hyb_rigid_body_step(int nb, hyb_rigid_body *bodies, double t, double dt,
                               hyb_rigid_body_force_fn fn, void *user, hyb_rigid_body *scratch,
                               double *work, char *msg) {
    /* Explicit midpoint step (section 5): u(t + dt/2) = u + dt/2 u'(t),
     * u(t + dt) = u + dt u'(t + dt/2).  scratch: nb bodies (the midpoint state);
     * work: HYB_RIGID_BODY_WORK * nb doubles (forces, torques, derivatives). */
    if (nb < 0 || (nb > 0 && (!bodies || !scratch || !work)) || !isfinite(dt)) {
        SET_MSG("rigid step: bad arguments");
        return HYB_ERR_INPUT;
    }
    double *F = work, *J = work + 3 * (size_t)nb, *d = work + 6 * (size_t)nb;
    hyb_status st = eval_forces(nb, bodies, t, fn, user, F, J, msg);
    if (st != HYB_OK) return st;
    for (int i = 0; i < nb; i++) {
        hyb_rigid_body_derivative(bodies + i, F + 3 * i, J + 3 * i, d);
        hyb_rigid_body_advance(bodies + i, d, 0.5 * dt, scratch + i);
    }
    st = eval_forces(nb, scratch, t + 0.5 * dt, fn, user, F, J, msg);
    if (st != HYB_OK) return st;
    for (int i = 0; i < nb; i++) {
        hyb_rigid_body_derivative(scratch + i, F + 3 * i, J + 3 * i, d);
        hyb_rigid_body_advance(bodies + i, d, dt, bodies + i);
        if (!rigid_finite(bodies + i)) {
            SET_MSG("rigid body %d: non-finite state at t = %g", i, t + dt);
            return HYB_ERR_NUMERIC;
        }
    }
    return HYB_OK;
}

hyb_status hyb_rigid_body_multipole_forces(void *user, double t, int nb,
                                           const hyb_rigid_body *b, double *F, double *J) {
    /* Multipole forces and torques between all pairs of rigid bodies (section 4), each pair
     * evaluated once: on the target from the formulas, on the source the exact reaction
     * F_src = -F, J_src = -J - (X_t - X_s) x F.  Lab-frame moments are rotated here (the
     * caller may instead precompute them; nb is small). */
    (void)user;
    (void)t;
    memset(F, 0, 3 * (size_t)nb * sizeof(double));
    memset(J, 0, 3 * (size_t)nb * sizeof(double));
    for (int s = 0; s < nb; s++) {
        hyb_multipole ms;
        hyb_rigid_body_moments(b + s, &ms);
        for (int tg = s + 1; tg < nb; tg++) {
            hyb_multipole mt;
            hyb_rigid_body_moments(b + tg, &mt);
            double x[3], f[3], j[3], xf[3];
            for (int a = 0; a < 3; a++) x[a] = b[tg].X[a] - b[s].X[a];
            hyb_multipole_interaction(&ms, &mt, x, f, j);
            v3_cross(x, f, xf);
            for (int a = 0; a < 3; a++) {
                F[3 * tg + a] += f[a];
                J[3 * tg + a] += j[a];
                F[3 * s + a] -= f[a];
                J[3 * s + a] -= j[a] + xf[a];
            }
        }
    }
    return HYB_OK;
}

hyb_status hyb_rigid_body_evolve(int nb, hyb_rigid_body *bodies, double dt, long steps,
                                 int interact, char *msg) {
    /* steps midpoint steps of nb bodies, free (interact = 0) or under their mutual multipole
     * interaction (interact = 1). */
    if (nb < 1 || !bodies || !(dt > 0.0) || !isfinite(dt) || steps < 0 ||
        (interact != 0 && interact != 1)) {
        SET_MSG("rigid evolve: need nb >= 1, dt > 0, steps >= 0, interact 0 or 1");
        return HYB_ERR_INPUT;
    }
    for (int i = 0; i < nb; i++)
        if (!(bodies[i].M > 0.0) || !rigid_finite(bodies + i)) {
            SET_MSG("rigid body %d: mass must be > 0 and the state finite", i);
            return HYB_ERR_INPUT;
        }
    hyb_rigid_body *scratch = malloc((size_t)nb * sizeof(hyb_rigid_body));
    double *work = malloc(HYB_RIGID_BODY_WORK * (size_t)nb * sizeof(double));
    if (!scratch || !work) {
        free(scratch);
        free(work);
        SET_MSG("out of memory");
        return HYB_ERR_NOMEM;
    }
    hyb_rigid_body_force_fn fn = interact ? hyb_rigid_body_multipole_forces : NULL;
    hyb_status st = HYB_OK;
    for (long k = 0; k < steps && st == HYB_OK; k++)
        st = hyb_rigid_body_step(nb, bodies, (double)k * dt, dt, fn, NULL, scratch, work, msg);
    free(scratch);
    free(work);
    return st;
}

hyb_status hyb_rigid_free_top(const double I_b[9], const double L0[3], double dt, long steps,
                              double *energy_out, double *L_out, double *q_out, char *msg) {
    /* Torque-free rigid top (section 10): q = identity, L = L0 at t = 0; energy_out
     * (steps + 1) and L_out ((steps + 1) * 3, lab frame) receive the histories (either may
     * be NULL), q_out (4) the final quaternion. */
    if (!I_b || !L0 || !(dt > 0.0) || !isfinite(dt) || steps < 0) {
        SET_MSG("free top: need I_b, L0, dt > 0 and steps >= 0");
        return HYB_ERR_INPUT;
    }
    hyb_rigid_body b;
    memset(&b, 0, sizeof b);
    b.M = 1.0;
    b.q[0] = 1.0;
    memcpy(b.I_b, I_b, sizeof b.I_b);
    memcpy(b.L, L0, sizeof b.L);
    if (!m3_inverse(b.I_b, b.I_b_inv) || !isfinite(v3_dot(L0, L0))) {
        SET_MSG("free top: singular inertia tensor or non-finite L0");
        return HYB_ERR_INPUT;
    }
    hyb_rigid_body scratch;
    double work[HYB_RIGID_BODY_WORK];
    for (long k = 0; k <= steps; k++) {
        if (k > 0) {
            hyb_status st = hyb_rigid_body_step(1, &b, (double)(k - 1) * dt, dt, NULL, NULL,
                                                &scratch, work, msg);
            if (st != HYB_OK) return st;
        }
        if (energy_out) energy_out[k] = hyb_rigid_body_energy(&b);
        if (L_out) memcpy(L_out + 3 * k, b.L, sizeof b.L);
    }
    if (q_out) memcpy(q_out, b.q, sizeof b.q);
    return HYB_OK;
}

hyb_status hyb_rigid_body_freeze(int n, const double *pos, const double *vel,
                                 const double *omega, const double *charge, hyb_rigid_body *body,
                                 double *offsets, char *msg) {
    /* Freezing (section 6) of n unit-mass spheres of inertia (2/5) m R^2 = 1/10:
     * M = n, X, V = mass-weighted means, s_k = x_k - X (body frame = lab frame, q = 1),
     * L = sum [s_k x (v_k - V) + (2/5) m R^2 w_k], I_b = sum [(|s_k|^2 + (2/5) R^2) 1 - s_k s_k^T]
     * (section 1), body-frame moments about the CoM (charge may be NULL: no charges). */
    if (n < 1 || !pos || !vel || !omega || !body || !offsets) {
        SET_MSG("freeze: need n >= 1 and the position, velocity, omega and output arrays");
        return HYB_ERR_INPUT;
    }
    double X[3] = {0.0, 0.0, 0.0}, V[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < n; k++)
        for (int a = 0; a < 3; a++) {
            X[a] += pos[3 * k + a];
            V[a] += vel[3 * k + a];
        }
    const double iM = 1.0 / n;
    for (int a = 0; a < 3; a++) {
        X[a] *= iM;
        V[a] *= iM;
    }
    double L[3] = {0.0, 0.0, 0.0}, I[9] = {0.0};
    for (int k = 0; k < n; k++) {
        double s[3], u[3], su[3];
        for (int a = 0; a < 3; a++) {
            s[a] = pos[3 * k + a] - X[a];
            u[a] = vel[3 * k + a] - V[a];
            offsets[3 * k + a] = s[a];
        }
        v3_cross(s, u, su);
        const double s2 = v3_dot(s, s);
        for (int a = 0; a < 3; a++) {
            L[a] += su[a] + HYB_I_P * omega[3 * k + a];
            for (int c = 0; c < 3; c++) I[3 * a + c] -= s[a] * s[c];
            I[4 * a] += s2 + HYB_I_P;
        }
    }
    memset(body, 0, sizeof *body);
    body->M = (double)n;
    memcpy(body->X, X, sizeof X);
    memcpy(body->V, V, sizeof V);
    memcpy(body->L, L, sizeof L);
    body->q[0] = 1.0;
    memcpy(body->I_b, I, sizeof I);
    if (!m3_inverse(I, body->I_b_inv) || !rigid_finite(body)) {
        SET_MSG("freeze: non-finite particle state");
        return HYB_ERR_INPUT;
    }
    if (charge) {
        hyb_multipole *m = &body->moments_b;
        if (hyb_moments(n, offsets, charge, &m->Q, m->p, m->theta) != HYB_OK) {
            SET_MSG("freeze: non-finite charges");
            return HYB_ERR_INPUT;
        }
    }
    return HYB_OK;
}

hyb_status hyb_rigid_body_unfreeze(const hyb_rigid_body *body, int n, const double *offsets,
                                   double *pos, double *vel, double *omega) {
    /* Unfreezing (section 6): x_k = X + R s_k, v_k = V + omega x (R s_k), w_k = omega. */
    if (!body || n < 0 || (n > 0 && (!offsets || !pos || !vel || !omega)))
        return HYB_ERR_INPUT;
    double R[9], w[3];
    hyb_quat_to_matrix(body->q, R);
    omega_of(body, R, w);
    for (int k = 0; k < n; k++) {
        double r[3], wr[3];
        m3_apply(R, offsets + 3 * (size_t)k, r);
        v3_cross(w, r, wr);
        for (int a = 0; a < 3; a++) {
            pos[3 * k + a] = body->X[a] + r[a];
            vel[3 * k + a] = body->V[a] + wr[a];
            omega[3 * k + a] = w[a];
        }
    }
    return rigid_finite(body) ? HYB_OK : HYB_ERR_INPUT;
}
