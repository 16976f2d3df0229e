/*
 * fragments.c -- the agglomerates during and after a collision: connected components of the
 * contact graph (xi > 0), their centres of mass, the end test (receding, and unbound by
 * the two-body energy) and the temperature of one fragment in its co-moving, co-rotating
 * frame (physics.md sections 6-7).
 */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "vec.h"

static int find(int *parent, int k) {
    while (parent[k] != k) {
        parent[k] = parent[parent[k]];
        k = parent[k];
    }
    return k;
}

int hyb_fragments(hyb_ws *w) {
    const int n = w->n;
    const double *u = w->u;
    for (int k = 0; k < n; k++) w->parent[k] = k;
    for (int c = 0; c < w->nc; c++) {
        int i = w->ci[c], j = w->cj[c];
        double r_ij[3] = {u[i] - u[j], u[n + i] - u[n + j], u[2 * n + i] - u[2 * n + j]};
        if (!(v3_norm(r_ij) < 1.0)) continue;
        int a = find(w->parent, i), b = find(w->parent, j);
        if (a != b) w->parent[a > b ? a : b] = a < b ? a : b;
    }
    /* a frozen body is one agglomerate (its contacts are kept aside, freeze.c) */
    if (w->fz.nb > 0) {
        int *first = w->fz.frag_first;
        for (int f = 0; f < w->fz.nb; f++) first[f] = -1;
        for (int k = 0; k < n; k++) {
            int f = w->fz.body[k];
            if (f < 0) continue;
            if (first[f] < 0) {
                first[f] = k;
                continue;
            }
            int a = find(w->parent, first[f]), b = find(w->parent, k);
            if (a != b) w->parent[a > b ? a : b] = a < b ? a : b;
        }
    }
    /* labels in order of each fragment's smallest particle index */
    int nf = 0;
    for (int k = 0; k < n; k++) {
        int r = find(w->parent, k);
        w->label[k] = (r == k) ? nf++ : w->label[r];
    }
    w->nfrag = nf;
    memset(w->frag, 0, 7 * (size_t)nf * sizeof(double));
    for (int k = 0; k < n; k++) {
        double *f = w->frag + 7 * (size_t)w->label[k];
        f[0] += 1.0;
        for (int a = 0; a < 3; a++) {
            f[1 + a] += u[a * n + k];
            f[4 + a] += u[(3 + a) * n + k];
        }
    }
    for (int f = 0; f < nf; f++)
        for (int a = 1; a < 7; a++) w->frag[7 * f + a] /= w->frag[7 * f];
    return nf;
}

static int receding(const hyb_ws *w) {
    for (int f = 0; f < w->nfrag; f++) {
        const double *a = w->frag + 7 * f;
        for (int g = f + 1; g < w->nfrag; g++) {
            const double *b = w->frag + 7 * g;
            double s = 0.0;
            for (int c = 1; c < 4; c++) s += (a[c] - b[c]) * (a[c + 3] - b[c + 3]);
            if (!(s > 0.0)) return 0;
        }
    }
    return 1;
}

/* Two-body energy of fragments f and g: (1/2) m_red |V_f - V_g|^2 plus the exact pairwise
 * Coulomb energy between their particles (members grouped by fragment). */
static double pair_energy(const hyb_ws *w, int f, int g, const int *start, const int *members) {
    const int n = w->n;
    const double *u = w->u, *a = w->frag + 7 * f, *b = w->frag + 7 * g;
    double dv2 = 0.0, U = 0.0;
    for (int c = 4; c < 7; c++) dv2 += (a[c] - b[c]) * (a[c] - b[c]);
    for (int m = start[f]; m < start[f + 1]; m++) {
        int i = members[m];
        for (int l = start[g]; l < start[g + 1]; l++) {
            int j = members[l];
            double d[3] = {u[i] - u[j], u[n + i] - u[n + j], u[2 * n + i] - u[2 * n + j]};
            U += w->q[i] * w->q[j] / v3_norm(d);
        }
    }
    return 0.5 * a[0] * b[0] / (a[0] + b[0]) * dv2 + U;
}

int hyb_fragments_separated(hyb_ws *w, int rule) {
    if (!receding(w)) return 0;
    if (rule == HYB_END_RECEDING) return 1;
    /* a receding pair still bound by its two-body energy turns back (section 7) */
    const int n = w->n, nf = w->nfrag;
    int *start = w->fstart, *members = w->members;
    memset(start, 0, ((size_t)nf + 1) * sizeof(int));
    for (int k = 0; k < n; k++) start[w->label[k] + 1]++;
    for (int f = 0; f < nf; f++) start[f + 1] += start[f];
    int *fill = w->parent; /* scratch: rebuilt by the next hyb_fragments */
    for (int f = 0; f < nf; f++) fill[f] = start[f];
    for (int k = 0; k < n; k++) members[fill[w->label[k]]++] = k;
    for (int f = 0; f < nf; f++)
        for (int g = f + 1; g < nf; g++)
            if (!(pair_energy(w, f, g, start, members) > 0.0)) return 0;
    return 1;
}

/* Per fragment f, its rigid angular velocity Omega_f = I_f^-1 L_f about its CoM (spins
 * included: I_P in I and in L) into acc + 15 f + 12, NaN where I_f is singular.  acc
 * holds L (3), I (9), Omega (3) per fragment. */
static void fragment_frames(hyb_ws *w, double *acc) {
    const int n = w->n, nf = w->nfrag;
    const double *u = w->u;
    memset(acc, 0, 15 * (size_t)nf * sizeof(double));
    for (int k = 0; k < n; k++) {
        const double *fr = w->frag + 7 * w->label[k];
        double *L = acc + 15 * w->label[k], *I = L + 3;
        double s[3], dv[3], sxv[3];
        for (int a = 0; a < 3; a++) {
            s[a] = u[a * n + k] - fr[1 + a];
            dv[a] = u[(3 + a) * n + k] - fr[4 + a];
        }
        v3_cross(s, dv, sxv);
        double s2 = v3_dot(s, s);
        for (int a = 0; a < 3; a++) {
            L[a] += sxv[a] + HYB_I_P * u[(6 + a) * n + k];
            for (int b = 0; b < 3; b++) I[3 * a + b] += (a == b ? s2 + HYB_I_P : 0.0) - s[a] * s[b];
        }
    }
    for (int f = 0; f < nf; f++) {
        double *L = acc + 15 * f, Iinv[9];
        if (m3_inverse(L + 3, Iinv))
            m3_apply(Iinv, L, L + 12);
        else
            L[12] = L[13] = L[14] = NAN;
    }
}

void hyb_fragments_temperatures(hyb_ws *w, double *tmax) {
    /* one pass for all fragments: angular momentum and inertia about each CoM, then each
     * particle's kinetic energy in its fragment's co-moving, co-rotating frame (section 6) */
    const int n = w->n, nf = w->nfrag;
    const double *u = w->u;
    double *acc = w->fscratch;
    fragment_frames(w, acc);
    for (int f = 0; f < nf; f++) tmax[f] = isnan(acc[15 * f + 12]) ? INFINITY : 0.0;
    for (int k = 0; k < n; k++) {
        if (isnan(acc[15 * w->label[k] + 12])) continue;
        const double *fr = w->frag + 7 * w->label[k], *Om = acc + 15 * w->label[k] + 12;
        double s[3], oxs[3], e = 0.0;
        for (int a = 0; a < 3; a++) s[a] = u[a * n + k] - fr[1 + a];
        v3_cross(Om, s, oxs);
        for (int a = 0; a < 3; a++) {
            double dv = u[(3 + a) * n + k] - fr[4 + a] - oxs[a];
            double dw = u[(6 + a) * n + k] - Om[a];
            e += 0.5 * dv * dv + 0.5 * HYB_I_P * dw * dw;
        }
        if (!(e <= tmax[w->label[k]])) tmax[w->label[k]] = e;
    }
}

void hyb_fragments_relax(hyb_ws *w, double factor) {
    /* every particle's velocity and spin in its fragment's co-moving, co-rotating frame (the
     * frame of the freezing temperature, section 6) times factor:
     *   v_k <- V + Omega x s_k + factor (v_k - V - Omega x s_k),
     *   w_k <- Omega + factor (w_k - Omega).
     * The internal motion carries no momentum (V is the mean) and no angular momentum
     * (Omega = I^-1 L, spins included), so both are kept exactly. */
    const int n = w->n;
    double *u = w->u, *acc = w->fscratch;
    fragment_frames(w, acc);
    for (int k = 0; k < n; k++) {
        if (isnan(acc[15 * w->label[k] + 12])) continue; /* never in practice: I >= I_P */
        const double *fr = w->frag + 7 * w->label[k], *Om = acc + 15 * w->label[k] + 12;
        double s[3], oxs[3];
        for (int a = 0; a < 3; a++) s[a] = u[a * n + k] - fr[1 + a];
        v3_cross(Om, s, oxs);
        for (int a = 0; a < 3; a++) {
            double rigid = fr[4 + a] + oxs[a];
            u[(3 + a) * n + k] = rigid + factor * (u[(3 + a) * n + k] - rigid);
            u[(6 + a) * n + k] = Om[a] + factor * (u[(6 + a) * n + k] - Om[a]);
        }
    }
}

int hyb_fragments_all_quiet(hyb_ws *w, double temperature) {
    double *tmax = w->fscratch + 15 * (size_t)w->n; /* past the accumulators */
    hyb_fragments_temperatures(w, tmax);
    for (int f = 0; f < w->nfrag; f++)
        if (!(tmax[f] < temperature)) return 0;
    return 1;
}

int hyb_fragments_isolated(hyb_ws *w, double factor) {
    /* every pair of fragments farther apart than factor x the larger extent (section 6) */
    const int n = w->n, nf = w->nfrag;
    const double *u = w->u;
    double *rho = w->fscratch; /* per fragment: extent */
    for (int f = 0; f < nf; f++) rho[f] = 0.0;
    for (int k = 0; k < n; k++) {
        const double *fr = w->frag + 7 * w->label[k];
        double s[3] = {u[k] - fr[1], u[n + k] - fr[2], u[2 * n + k] - fr[3]};
        double r = v3_norm(s) + HYB_R;
        if (r > rho[w->label[k]]) rho[w->label[k]] = r;
    }
    for (int f = 0; f < nf; f++)
        for (int g = f + 1; g < nf; g++) {
            const double *a = w->frag + 7 * f, *b = w->frag + 7 * g;
            double d[3] = {a[1] - b[1], a[2] - b[2], a[3] - b[3]};
            if (v3_norm(d) <= factor * fmax(rho[f], rho[g])) return 0;
        }
    return 1;
}
