/*
 * contacts.c -- the per-pair contact history (physics.md section 3, "Contact lifecycle").
 *
 * At the start of a step the candidate pairs are those with |r_ij| - d < |v_ij| dt_max (found
 * through a Verlet list with a skin, rebuilt only when needed); each
 * keeps its spring from the previous step (a merge of two lists sorted by (i, j)) or starts
 * at zero.  After the step, pairs with xi <= 0 are dropped and the springs of the others are
 * projected onto the new tangent plane.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "vec.h"

static int grow(void **ptr, size_t elem, int cap) {
    void *q = realloc(*ptr, elem * (size_t)cap);
    if (!q) return 0;
    *ptr = q;
    return 1;
}

int hyb_ws_reserve(hyb_ws *w, int cap) {
    if (cap <= w->cap) return 1;
    size_t s = HYB_SPRING_LEN * sizeof(double);
    if (!grow((void **)&w->ci, sizeof(int), cap) || !grow((void **)&w->cj, sizeof(int), cap) ||
        !grow((void **)&w->ci_new, sizeof(int), cap) ||
        !grow((void **)&w->cj_new, sizeof(int), cap) || !grow((void **)&w->sp, s, cap) ||
        !grow((void **)&w->sp0, s, cap) || !grow((void **)&w->dsp, s, cap) ||
        !grow((void **)&w->sp_new, s, cap) || !grow((void **)&w->dsp_new, s, cap) ||
        !grow((void **)&w->vmid, s, cap) ||
        !grow((void **)&w->fnmid, sizeof(double), cap))
        return 0;
    w->cap = cap;
    return 1;
}

/* Rebuild the Verlet list: every pair closer than 1 + skin, in (i, j) order. */
static int verlet_rebuild(hyb_ws *w) {
    const int n = w->n;
    const double *x = w->u, *y = w->u + n, *z = w->u + 2 * n;
    const double cut = 1.0 + w->skin, cut2 = cut * cut;
    const int *frozen = w->fz.nb > 0 ? w->fz.body : NULL;
    int m = 0;
    for (int i = 0; i < n - 1; i++) {
        const double xi = x[i], yi = y[i], zi = z[i];
        for (int j = i + 1; j < n; j++) {
            double dx = xi - x[j], dy = yi - y[j], dz = zi - z[j];
            if (dx * dx + dy * dy + dz * dz >= cut2) continue;
            if (frozen && (frozen[i] >= 0 || frozen[j] >= 0)) continue; /* rigid: no contacts */
            if (m == w->vcap) {
                int cap = w->vcap ? 2 * w->vcap : 8 * n + 16;
                int *a = realloc(w->vi, (size_t)cap * sizeof(int));
                if (!a) return 0;
                w->vi = a;
                int *b = realloc(w->vj, (size_t)cap * sizeof(int));
                if (!b) return 0;
                w->vj = b;
                w->vcap = cap;
            }
            w->vi[m] = i;
            w->vj[m] = j;
            m++;
        }
    }
    w->nv = m;
    memcpy(w->xref, w->u, 3 * (size_t)n * sizeof(double));
    return 1;
}

/* Blocks of a chunk of the Verlet list in hyb_candidates_build: r_ij, v_ij, their norms. */
enum { CDX, CDY, CDZ, CVX, CVY, CVZ, CR, CV, CAND_N };
enum { CAND_CHUNK = 64 };

/* |r_ij| and |v_ij| of a chunk for the candidate rule |r_ij| - d < |v_ij| dt_max (physics.md
 * section 3, "Contact lifecycle"), vectorised: the same sqrt of the same sums as one pair at
 * a time, so the same bits. */
__attribute__((target_clones("avx512f", "avx2", "default")))
static void pair_distances(int m, double *restrict b, int stride) {
    const double *restrict dx = b + CDX * stride, *restrict dy = b + CDY * stride,
                           *restrict dz = b + CDZ * stride, *restrict vx = b + CVX * stride,
                           *restrict vy = b + CVY * stride, *restrict vz = b + CVZ * stride;
    double *restrict r = b + CR * stride, *restrict v = b + CV * stride;
#pragma omp simd
    for (int k = 0; k < m; k++) {
        r[k] = sqrt(dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k]);
        v[k] = sqrt(vx[k] * vx[k] + vy[k] * vy[k] + vz[k] * vz[k]);
    }
}

int hyb_candidates_build(hyb_ws *w, const hyb_params *p, double *g_max) {
    const int n = w->n;
    /* the horizon: one step, or one outer step of fast mode's Coulomb splitting, whose
     * steps all take the dt chosen at its start from the pairs that may touch within it */
    const double dt_max = p->dt_max * (w->split.every > 1 ? w->split.every : 1);
    const double *x = w->u, *y = w->u + n, *z = w->u + 2 * n;
    const double *vx = w->u + 3 * n, *vy = w->u + 4 * n, *vz = w->u + 5 * n;
    /* A pair outside the Verlet list was >= 1 + skin apart at the rebuild and is now
     * >= 1 + skin - 2 disp_max apart; it cannot be a candidate (|r| - 1 < |v_ij| dt_max,
     * |v_ij| <= 2 vmax) while 2 disp_max + 2 vmax dt_max <= skin.  So the list gives exactly
     * the candidates of the all-pairs search, and is rebuilt only when that could fail. */
    double vmax2 = 0.0, disp2 = 0.0;
    for (int k = 0; k < n; k++) {
        double v2 = vx[k] * vx[k] + vy[k] * vy[k] + vz[k] * vz[k];
        double dx = x[k] - w->xref[k], dy = y[k] - w->xref[n + k], dz = z[k] - w->xref[2 * n + k];
        double d2 = dx * dx + dy * dy + dz * dz;
        if (v2 > vmax2) vmax2 = v2;
        if (d2 > disp2) disp2 = d2;
    }
    if (w->nv < 0 || 2.0 * sqrt(disp2) + 2.0 * sqrt(vmax2) * dt_max > w->skin)
        if (!verlet_rebuild(w)) return 0;
    int m = 0, old = 0;
    double g = 0.0;
    double b[CAND_N][CAND_CHUNK] __attribute__((aligned(64)));
    for (int c0 = 0; c0 < w->nv; c0 += CAND_CHUNK) {
        const int mc = w->nv - c0 < CAND_CHUNK ? w->nv - c0 : CAND_CHUNK;
        for (int k = 0; k < mc; k++) { /* gather the pairs of the Verlet list */
            const int i = w->vi[c0 + k], j = w->vj[c0 + k];
            b[CDX][k] = x[i] - x[j];
            b[CDY][k] = y[i] - y[j];
            b[CDZ][k] = z[i] - z[j];
            b[CVX][k] = vx[i] - vx[j];
            b[CVY][k] = vy[i] - vy[j];
            b[CVZ][k] = vz[i] - vz[j];
        }
        pair_distances(mc, &b[0][0], CAND_CHUNK);
        for (int k = 0; k < mc; k++) {
            const int c = c0 + k, i = w->vi[c], j = w->vj[c];
            const double dx = b[CDX][k], dy = b[CDY][k], dz = b[CDZ][k];
            const double dvx = b[CVX][k], dvy = b[CVY][k], dvz = b[CVZ][k];
            const double r = b[CR][k], vrel = b[CV][k];
            if (r - 1.0 >= vrel * dt_max) continue;
            if (m == w->cap && !hyb_ws_reserve(w, 2 * w->cap)) return 0;
            w->ci_new[m] = i;
            w->cj_new[m] = j;
            double *s = w->sp_new + (size_t)m * HYB_SPRING_LEN;
            /* carry the spring of this pair over from the previous list (both sorted) */
            while (old < w->nc && (w->ci[old] < i || (w->ci[old] == i && w->cj[old] < j)))
                old++;
            const int carried = old < w->nc && w->ci[old] == i && w->cj[old] == j;
            if (carried)
                memcpy(s, w->sp + (size_t)old * HYB_SPRING_LEN,
                       HYB_SPRING_LEN * sizeof(double));
            else
                memset(s, 0, HYB_SPRING_LEN * sizeof(double));
            if (w->verlet.on) { /* the spring rates of the cached evaluation go with it */
                double *d = w->dsp_new + (size_t)m * HYB_SPRING_LEN;
                if (carried)
                    memcpy(d, w->dsp + (size_t)old * HYB_SPRING_LEN,
                           HYB_SPRING_LEN * sizeof(double));
                else
                    memset(d, 0, HYB_SPRING_LEN * sizeof(double));
                if (!carried && r < 1.0) w->verlet.valid = 0; /* its force is not cached */
            }
            /* section 5: g_max from |v_ij|, or from the normal speed (rigid rotation of
             * touching pairs then does not shorten dt) */
            double speed =
                p->dt_normal_speed ? fabs(dvx * dx + dvy * dy + dvz * dz) / r : vrel;
            if (speed > g) g = speed;
            m++;
        }
    }
    /* swap the new list in */
    int *ti = w->ci; w->ci = w->ci_new; w->ci_new = ti;
    int *tj = w->cj; w->cj = w->cj_new; w->cj_new = tj;
    double *ts = w->sp; w->sp = w->sp_new; w->sp_new = ts;
    if (w->verlet.on) {
        double *td = w->dsp; w->dsp = w->dsp_new; w->dsp_new = td;
    }
    w->nc = m;
    *g_max = g;
    return 1;
}

/* Project a vector onto the plane normal to the unit vector n. */
static inline void project(double *xi, const double n[3]) {
    double c = v3_dot(xi, n);
    for (int a = 0; a < 3; a++) xi[a] -= c * n[a];
}

void hyb_candidates_finish_step(hyb_ws *w, const hyb_params *p, double dt) {
    const int n = w->n;
    const double *u = w->u;
    int m = 0;
    for (int c = 0; c < w->nc; c++) {
        int i = w->ci[c], j = w->cj[c];
        double r_ij[3] = {u[i] - u[j], u[n + i] - u[n + j], u[2 * n + i] - u[2 * n + j]};
        double r = v3_norm(r_ij);
        if (!(r < 1.0)) continue; /* separated: the spring is deleted */
        double nrm[3] = {r_ij[0] / r, r_ij[1] / r, r_ij[2] / r};
        double *s = w->sp + (size_t)c * HYB_SPRING_LEN;
        project(s, nrm);
        project(s + 3, nrm);
        if (p->classic_sds) {
            /* springs are not ODE state: xi <- proj(xi) + v_X(t + dt/2) dt, then reset */
            const double *v = w->vmid + (size_t)c * HYB_SPRING_LEN;
            double f_n = w->fnmid[c];
            for (int a = 0; a < HYB_SPRING_LEN; a++) s[a] += v[a] * dt;
            hyb_slider_reset(p->k_t, p->gamma_t, p->mu_t * f_n, 3, s, v);
            hyb_slider_reset(p->k_r, p->gamma_r, p->mu_r * f_n, 3, s + 3, v + 3);
            hyb_slider_reset(p->k_s, p->gamma_s, p->mu_s * f_n * p->torsion_length, 1, s + 6,
                             v + 6);
        }
        if (m != c) {
            w->ci[m] = i;
            w->cj[m] = j;
            memcpy(w->sp + (size_t)m * HYB_SPRING_LEN, s, HYB_SPRING_LEN * sizeof(double));
            if (w->verlet.on)
                memcpy(w->dsp + (size_t)m * HYB_SPRING_LEN, w->dsp + (size_t)c * HYB_SPRING_LEN,
                       HYB_SPRING_LEN * sizeof(double));
        }
        m++;
    }
    w->nc = m;
}

typedef struct {
    int i, j;
    double s[HYB_SPRING_LEN];
} contact_rec;

static int cmp_contact(const void *x, const void *y) {
    const contact_rec *a = x, *b = y;
    if (a->i != b->i) return a->i < b->i ? -1 : 1;
    return (a->j > b->j) - (a->j < b->j);
}

int hyb_contacts_sort(hyb_ws *w) {
    /* restore the (i, j) order of the candidate list after contacts were added (freeze.c) */
    if (w->nc < 2) return 1;
    contact_rec *rec = malloc((size_t)w->nc * sizeof *rec);
    if (!rec) return 0;
    for (int c = 0; c < w->nc; c++) {
        rec[c].i = w->ci[c];
        rec[c].j = w->cj[c];
        memcpy(rec[c].s, w->sp + (size_t)c * HYB_SPRING_LEN, sizeof rec[c].s);
    }
    qsort(rec, (size_t)w->nc, sizeof *rec, cmp_contact);
    for (int c = 0; c < w->nc; c++) {
        w->ci[c] = rec[c].i;
        w->cj[c] = rec[c].j;
        memcpy(w->sp + (size_t)c * HYB_SPRING_LEN, rec[c].s, sizeof rec[c].s);
    }
    free(rec);
    return 1;
}
