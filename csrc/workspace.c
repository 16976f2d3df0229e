/* workspace.c -- allocation of the collision workspace (once per call, never per step). */
#include <stdlib.h>
#include <string.h>

#include "internal.h"

void hyb_ws_free(hyb_ws *w) {
    void *ptrs[] = {w->u,  w->u0,     w->du,     w->q,      w->origin, w->ci,   w->cj,
                    w->sp, w->sp0,    w->dsp,    w->vmid,   w->fnmid,  w->ci_new,
                    w->cj_new, w->sp_new, w->dsp_new, w->parent, w->label, w->frag,
                    w->vi,     w->vj,     w->xref, w->fscratch, w->members, w->fstart, w->split.fc,
                    w->split.fk, w->split.ni, w->split.nj};
    for (size_t k = 0; k < sizeof ptrs / sizeof ptrs[0]; k++) free(ptrs[k]);
    hyb_frozen_free(&w->fz);
    memset(w, 0, sizeof *w);
}

int hyb_ws_alloc(hyb_ws *w, int n, int cap) {
    memset(w, 0, sizeof *w);
    w->n = n;
    size_t nu = 9 * (size_t)n;
    w->u = calloc(nu, sizeof(double));
    w->u0 = calloc(nu, sizeof(double));
    w->du = calloc(nu, sizeof(double));
    w->q = calloc((size_t)n, sizeof(double));
    w->origin = calloc((size_t)n, sizeof(int));
    w->parent = calloc((size_t)n, sizeof(int));
    w->label = calloc((size_t)n, sizeof(int));
    w->frag = calloc(7 * (size_t)n, sizeof(double));
    w->xref = calloc(3 * (size_t)n, sizeof(double));
    w->fscratch = calloc(16 * (size_t)n, sizeof(double)); /* 15 per fragment + 1 */
    w->members = calloc((size_t)n, sizeof(int));
    w->fstart = calloc((size_t)n + 1, sizeof(int));
    w->split.fc = calloc(3 * (size_t)n, sizeof(double));
    w->split.fk = calloc(3 * (size_t)n, sizeof(double));
    w->skin = 0.2;
    w->nv = -1; /* no Verlet list yet */
    if (!w->u || !w->u0 || !w->du || !w->q || !w->origin || !w->parent || !w->label ||
        !w->frag || !w->xref || !w->fscratch || !w->members || !w->fstart || !w->split.fc || !w->split.fk ||
        !hyb_ws_reserve(w, cap < 16 ? 16 : cap)) {
        hyb_ws_free(w);
        return 0;
    }
    return 1;
}
