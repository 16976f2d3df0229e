/* forces.c -- forces, torques and energies of a given state, outside a collision
 * (diagnostics and tests of the laws of physics.md sections 2-5). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"

static hyb_status load_state(hyb_ws *w, const hyb_params *p, int n, const double *pos,
                             const double *vel, const double *omega, const double *charge,
                             int n_contacts, const int *pairs, const double *springs,
                             char *msg) {
    hyb_status st = hyb_params_check(p, msg);
    if (st != HYB_OK) return st;
    if (n < 1 || !pos || !vel || !omega || !charge || n_contacts < 0 ||
        (n_contacts > 0 && (!pairs || !springs))) {
        if (msg) snprintf(msg, HYB_MSG_LEN, "invalid state arrays");
        return HYB_ERR_INPUT;
    }
    for (int c = 0; c < n_contacts; c++) {
        int i = pairs[2 * c], j = pairs[2 * c + 1];
        if (i < 0 || j < 0 || i >= n || j >= n || i == j) {
            if (msg) snprintf(msg, HYB_MSG_LEN, "pair %d names invalid particles", c);
            return HYB_ERR_INPUT;
        }
    }
    if (!hyb_ws_alloc(w, n, n_contacts)) {
        if (msg) snprintf(msg, HYB_MSG_LEN, "out of memory");
        return HYB_ERR_NOMEM;
    }
    for (int k = 0; k < n; k++) {
        for (int a = 0; a < 3; a++) {
            w->u[a * n + k] = pos[3 * k + a];
            w->u[(3 + a) * n + k] = vel[3 * k + a];
            w->u[(6 + a) * n + k] = omega[3 * k + a];
        }
        w->q[k] = charge[k];
    }
    for (int c = 0; c < n_contacts; c++) {
        w->ci[c] = pairs[2 * c];
        w->cj[c] = pairs[2 * c + 1];
    }
    if (n_contacts > 0)
        memcpy(w->sp, springs, (size_t)n_contacts * HYB_SPRING_LEN * sizeof(double));
    w->nc = n_contacts;
    return HYB_OK;
}

hyb_status hyb_forces(const hyb_params *p, int n, const double *pos, const double *vel,
                      const double *omega, const double *charge, int n_contacts,
                      const int *pairs, const double *springs, double *force, double *torque,
                      double *dsprings, char *msg) {
    hyb_ws w;
    if (!force || !torque) {
        if (msg) snprintf(msg, HYB_MSG_LEN, "output arrays missing");
        return HYB_ERR_INPUT;
    }
    hyb_status st =
        load_state(&w, p, n, pos, vel, omega, charge, n_contacts, pairs, springs, msg);
    if (st != HYB_OK) return st;
    hyb_eval(&w, p, w.u, w.sp, w.du, w.dsp);
    for (int k = 0; k < n; k++)
        for (int a = 0; a < 3; a++) {
            force[3 * k + a] = w.du[(3 + a) * n + k];
            torque[3 * k + a] = w.du[(6 + a) * n + k] * HYB_I_P;
        }
    if (dsprings && n_contacts > 0)
        memcpy(dsprings, w.dsp, (size_t)n_contacts * HYB_SPRING_LEN * sizeof(double));
    hyb_ws_free(&w);
    return HYB_OK;
}

hyb_status hyb_energies(const hyb_params *p, int n, const double *pos, const double *vel,
                        const double *omega, const double *charge, int n_contacts,
                        const int *pairs, const double *springs, double *energy, char *msg) {
    hyb_ws w;
    if (!energy) {
        if (msg) snprintf(msg, HYB_MSG_LEN, "output array missing");
        return HYB_ERR_INPUT;
    }
    hyb_status st =
        load_state(&w, p, n, pos, vel, omega, charge, n_contacts, pairs, springs, msg);
    if (st != HYB_OK) return st;
    hyb_ws_energies(&w, p, energy);
    hyb_ws_free(&w);
    return HYB_OK;
}
