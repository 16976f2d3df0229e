/*
 * freeze.c -- the paper's rigid-body (freezing) approximation inside the resolved DEM
 * (physics.md section 6; interactions of section 4; integration of section 5).
 *
 * A soft agglomerate (connected component of the contact graph) freezes when it is
 * farther than freeze_distance_factor x the larger extent from every other agglomerate,
 * its largest particle kinetic energy in its co-moving, co-rotating frame stayed below the
 * freezing temperature over the monitoring window, and it has at least min_freeze_size
 * particles.  A rigid agglomerate unfreezes when another one comes within that distance.
 * Rigid bodies move by the midpoint method together with the soft particles; they act on
 * soft particles through their multipole field and on each other through multipoles
 * (all nine orders).  Springs of contacts inside a frozen body are kept in its frame.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "vec.h"

void hyb_frozen_free(hyb_frozen *fz) {
    void *ptrs[] = {fz->b,    fz->b0,  fz->F,   fz->J,     fz->d,   fz->body,  fz->offs,
                    fz->q_soft, fz->quiet_since, fz->ftemp, fz->frho, fz->latest,
                    fz->gather, fz->frag_first, fz->rep, fz->sti, fz->stj, fz->stb, fz->sts};
    for (size_t k = 0; k < sizeof ptrs / sizeof ptrs[0]; k++) free(ptrs[k]);
    memset(fz, 0, sizeof *fz);
}

int hyb_frozen_alloc(hyb_ws *w) {
    hyb_frozen *fz = &w->fz;
    const size_t n = (size_t)w->n, cap = n / 1 + 1;
    fz->cap = (int)cap;
    fz->b = calloc(cap, sizeof(hyb_rigid_body));
    fz->b0 = calloc(cap, sizeof(hyb_rigid_body));
    fz->F = calloc(3 * cap, sizeof(double));
    fz->J = calloc(3 * cap, sizeof(double));
    fz->d = calloc(HYB_RIGID_BODY_DOF * cap, sizeof(double));
    fz->body = malloc(n * sizeof(int));
    fz->offs = calloc(3 * n, sizeof(double));
    fz->q_soft = calloc(n, sizeof(double));
    fz->quiet_since = malloc(n * sizeof(double));
    fz->ftemp = calloc(n, sizeof(double));
    fz->frho = calloc(n, sizeof(double));
    fz->latest = calloc(n, sizeof(double));
    fz->gather = calloc(10 * n, sizeof(double));
    fz->frag_first = calloc(cap, sizeof(int));
    fz->rep = calloc(n + 1, sizeof(int));
    fz->stcap = (int)(6 * n + 16);
    fz->sti = malloc((size_t)fz->stcap * sizeof(int));
    fz->stj = malloc((size_t)fz->stcap * sizeof(int));
    fz->stb = malloc((size_t)fz->stcap * sizeof(int));
    fz->sts = malloc((size_t)fz->stcap * HYB_SPRING_LEN * sizeof(double));
    if (!fz->b || !fz->b0 || !fz->F || !fz->J || !fz->d || !fz->body || !fz->offs ||
        !fz->q_soft || !fz->quiet_since || !fz->ftemp || !fz->frho || !fz->latest ||
        !fz->gather || !fz->frag_first || !fz->rep || !fz->sti || !fz->stj || !fz->stb || !fz->sts)
        return 0;
    for (size_t k = 0; k < n; k++) {
        fz->body[k] = -1;
        fz->quiet_since[k] = -1.0;
        fz->q_soft[k] = w->q[k];
    }
    fz->enabled = 1;
    return 1;
}

void hyb_frozen_forces(hyb_ws *w, const double *u, const hyb_rigid_body *b, double *du) {
    hyb_frozen *fz = &w->fz;
    const int n = w->n, nb = fz->nb;
    double *F = du + 3 * n;
    /* rigid bodies on each other: multipoles (they are > freeze distance apart) */
    hyb_rigid_body_multipole_forces(NULL, 0.0, nb, b, fz->F, fz->J);
    /* rigid bodies on soft particles: each particle a point charge in the body's field;
     * frozen particles carry zero charge in q_soft, so only soft ones feel and act */
    for (int f = 0; f < nb; f++) {
        hyb_multipole m;
        hyb_rigid_body_moments(b + f, &m);
        hyb_multipole_add_charges(&m, b[f].X, n, u, u + n, u + 2 * n, fz->q_soft, F, F + n,
                                  F + 2 * n, fz->F + 3 * f, fz->J + 3 * f);
        hyb_rigid_body_derivative(b + f, fz->F + 3 * f, fz->J + 3 * f,
                                  fz->d + HYB_RIGID_BODY_DOF * f);
    }
    /* frozen particles do not move on their own: hyb_frozen_sync places them */
    for (int k = 0; k < n; k++)
        if (fz->body[k] >= 0)
            for (int a = 0; a < 9; a++) du[a * n + k] = 0.0;
}

void hyb_frozen_sync(hyb_ws *w) {
    hyb_frozen *fz = &w->fz;
    const int n = w->n;
    double *u = w->u;
    for (int k = 0; k < n; k++) {
        int f = fz->body[k];
        if (f < 0) continue;
        double R[9], om[3], rs[3], oxs[3];
        hyb_quat_to_matrix(fz->b[f].q, R);
        hyb_rigid_body_omega(fz->b + f, om);
        m3_apply(R, fz->offs + 3 * k, rs);
        v3_cross(om, rs, oxs);
        for (int a = 0; a < 3; a++) {
            u[a * n + k] = fz->b[f].X[a] + rs[a];
            u[(3 + a) * n + k] = fz->b[f].V[a] + oxs[a];
            u[(6 + a) * n + k] = om[a];
        }
    }
}

void hyb_frozen_energies(const hyb_ws *w, const hyb_params *p, double *hertz, double *spring) {
    const hyb_frozen *fz = &w->fz;
    const int n = w->n;
    const double *u = w->u;
    for (int c = 0; c < fz->nst; c++) {
        int i = fz->sti[c], j = fz->stj[c];
        double r[3] = {u[i] - u[j], u[n + i] - u[n + j], u[2 * n + i] - u[2 * n + j]};
        double xi = 1.0 - v3_norm(r);
        if (xi > 0.0) *hertz += 0.4 * p->k_n * sqrt(HYB_R_EFF) * xi * xi * sqrt(xi);
        const double *s = fz->sts + (size_t)c * HYB_SPRING_LEN;
        *spring += 0.5 * p->k_t * v3_dot(s, s) + 0.5 * p->k_r * v3_dot(s + 3, s + 3) +
                   0.5 * p->k_s * s[6] * s[6];
    }
}

/* Freeze fragment g into a new rigid body: state (rigid.c), offsets, springs stashed. */
static int freeze_fragment(hyb_ws *w, int g) {
    hyb_frozen *fz = &w->fz;
    const int n = w->n, f = fz->nb;
    const double *u = w->u;
    double *pos = fz->gather, *vel = pos + 3 * n, *om = vel + 3 * n, *q = om + 3 * n;
    int m = 0;
    for (int k = 0; k < n; k++) {
        if (w->label[k] != g) continue;
        for (int a = 0; a < 3; a++) {
            pos[3 * m + a] = u[a * n + k];
            vel[3 * m + a] = u[(3 + a) * n + k];
            om[3 * m + a] = u[(6 + a) * n + k];
        }
        q[m++] = w->q[k];
    }
    double *offs = w->du; /* scratch: du is rewritten by the next force evaluation */
    if (hyb_rigid_body_freeze(m, pos, vel, om, q, fz->b + f, offs, NULL) != HYB_OK) return 0;
    m = 0;
    for (int k = 0; k < n; k++) {
        if (w->label[k] != g) continue;
        memcpy(fz->offs + 3 * k, offs + 3 * m++, 3 * sizeof(double));
        fz->body[k] = f;
        fz->q_soft[k] = 0.0;
    }
    /* the body's contacts leave the candidate list with their springs (lab = body frame) */
    int keep = 0;
    for (int c = 0; c < w->nc; c++) {
        int i = w->ci[c], j = w->cj[c];
        double *s = w->sp + (size_t)c * HYB_SPRING_LEN;
        if (w->label[i] == g && w->label[j] == g) {
            if (fz->nst == fz->stcap) return 0;
            fz->sti[fz->nst] = i;
            fz->stj[fz->nst] = j;
            fz->stb[fz->nst] = f;
            memcpy(fz->sts + (size_t)fz->nst * HYB_SPRING_LEN, s,
                   HYB_SPRING_LEN * sizeof(double));
            fz->nst++;
        } else {
            w->ci[keep] = i;
            w->cj[keep] = j;
            memmove(w->sp + (size_t)keep * HYB_SPRING_LEN, s, HYB_SPRING_LEN * sizeof(double));
            keep++;
        }
    }
    w->nc = keep;
    fz->nb++;
    return 1;
}

/* Unfreeze body f: its particles are already in place (hyb_frozen_sync); springs rotated
 * back into the lab frame and returned to the candidate list; the last body moves to f. */
static int unfreeze_body(hyb_ws *w, int f) {
    hyb_frozen *fz = &w->fz;
    const int n = w->n, last = fz->nb - 1;
    double R[9];
    hyb_quat_to_matrix(fz->b[f].q, R);
    int keep = 0;
    for (int c = 0; c < fz->nst; c++) {
        double *s = fz->sts + (size_t)c * HYB_SPRING_LEN;
        if (fz->stb[c] == f) {
            if (w->nc == w->cap && !hyb_ws_reserve(w, 2 * w->cap)) return 0;
            double *dst = w->sp + (size_t)w->nc * HYB_SPRING_LEN;
            m3_apply(R, s, dst);
            m3_apply(R, s + 3, dst + 3);
            dst[6] = s[6];
            w->ci[w->nc] = fz->sti[c];
            w->cj[w->nc] = fz->stj[c];
            w->nc++;
        } else {
            fz->sti[keep] = fz->sti[c];
            fz->stj[keep] = fz->stj[c];
            fz->stb[keep] = fz->stb[c] == last ? f : fz->stb[c];
            memmove(fz->sts + (size_t)keep * HYB_SPRING_LEN, s, HYB_SPRING_LEN * sizeof(double));
            keep++;
        }
    }
    fz->nst = keep;
    for (int k = 0; k < n; k++) {
        if (fz->body[k] == f) {
            fz->body[k] = -1;
            fz->q_soft[k] = w->q[k];
            fz->quiet_since[k] = -1.0;
        } else if (fz->body[k] == last) {
            fz->body[k] = f;
        }
    }
    fz->b[f] = fz->b[last];
    fz->nb--;
    return hyb_contacts_sort(w);
}

int hyb_frozen_update(hyb_ws *w, const hyb_params *p, double t) {
    hyb_frozen *fz = &w->fz;
    const int n = w->n, nf = w->nfrag;
    const double *u = w->u;
    if (nf < 1) return 1;
    /* per fragment: extent, largest temperature (frozen: 0), latest quiet start */
    hyb_fragments_temperatures(w, fz->ftemp);
    for (int g = 0; g < nf; g++) {
        fz->frho[g] = 0.0;
        fz->latest[g] = -INFINITY;
    }
    for (int k = 0; k < n; k++) {
        int g = w->label[k];
        const double *fr = w->frag + 7 * g;
        double s[3] = {u[k] - fr[1], u[n + k] - fr[2], u[2 * n + k] - fr[3]};
        double r = v3_norm(s) + HYB_R;
        if (r > fz->frho[g]) fz->frho[g] = r;
        if (fz->body[k] >= 0) continue;
        if (fz->ftemp[g] < p->temperature) {
            if (fz->quiet_since[k] < 0) fz->quiet_since[k] = t;
        } else {
            fz->quiet_since[k] = -1.0;
        }
        double qs = fz->quiet_since[k] < 0 ? INFINITY : fz->quiet_since[k];
        if (qs > fz->latest[g]) fz->latest[g] = qs;
    }
    int changed = 0;
    /* labels are numbered in order of first occurrence: the first member of each fragment */
    int *rep = fz->rep;
    for (int k = 0, g = 0; k < n && g < nf; k++)
        if (w->label[k] == g) rep[g++] = k;
    for (int g = 0; g < nf; g++) {
        const double *a = w->frag + 7 * g;
        int frozen = fz->body[rep[g]] >= 0;
        int may_freeze = !frozen && a[0] >= p->min_freeze_size && isfinite(fz->latest[g]) &&
                         t - fz->latest[g] >= p->temperature_window;
        if (!frozen && !may_freeze) continue;
        /* fragment g is isolated if every other one is beyond the freezing distance */
        int isolated = 1;
        for (int h = 0; h < nf && isolated; h++) {
            if (h == g) continue;
            const double *b = w->frag + 7 * h;
            double d[3] = {a[1] - b[1], a[2] - b[2], a[3] - b[3]};
            double lim = p->freeze_distance_factor * fmax(fz->frho[g], fz->frho[h]);
            if (v3_norm(d) <= lim) isolated = 0;
        }
        if (frozen && !isolated) {
            if (!unfreeze_body(w, fz->body[rep[g]])) return 0;
            fz->n_unfreeze++;
            changed = 1;
        } else if (may_freeze && isolated) {
            if (!freeze_fragment(w, g)) return 0;
            fz->n_freeze++;
            changed = 1;
        }
    }
    if (changed) w->nv = -1; /* the soft set changed: rebuild the Verlet list */
    return 1;
}

int hyb_frozen_release_all(hyb_ws *w) {
    while (w->fz.nb > 0)
        if (!unfreeze_body(w, w->fz.nb - 1)) return 0;
    w->nv = -1;
    return 1;
}
