/* internal.h -- the collision workspace shared by the core's translation units (not public). */
#ifndef HYB_INTERNAL_H
#define HYB_INTERNAL_H

#include "hyb.h"

/* Everything declared below is internal to the library: hidden symbols are called directly
 * (no PLT) and may be inlined across the calls of one translation unit. */
#pragma GCC visibility push(hidden)

#define HYB_R 0.5          /* particle radius [d] (physics.md section 0) */
#define HYB_R_EFF 0.25     /* effective radius of two equal spheres */
#define HYB_M_EFF 0.5      /* effective mass of two equal spheres */
#define HYB_I_P 0.1        /* moment of inertia of one sphere, (2/5) m R^2 */

/*
 * Workspace of one collision; allocated once in hyb_collide, nothing allocated per step
 * except the rare growth of the contact arrays.
 * State u: 9 blocks of n doubles (struct of arrays): x, y, z, vx, vy, vz, wx, wy, wz.
 * Contacts: candidate pairs (i < j) of the current step, sorted by (i, j), each with a
 * spring state of HYB_SPRING_LEN doubles (physics.md section 3).
 */
/* Paper-mode freezing (physics.md section 6): rigid agglomerates inside the resolved DEM. */
typedef struct {
    int enabled;
    int nb, cap;               /* rigid bodies and capacity */
    hyb_rigid_body *b, *b0;    /* state, state at the start of the step */
    double *F, *J, *d;         /* per body: force, torque (3 each), derivative (13) */
    int *body;                 /* per particle: its rigid body, or -1 (soft) */
    double *offs;              /* per particle: body-frame offset (3) */
    double *q_soft;            /* charges, zero for frozen particles (soft Coulomb loop) */
    double *quiet_since;       /* per particle: time since its fragment is quiet, or -1 */
    double *ftemp, *frho;      /* per fragment: largest particle temperature, extent */
    double *latest;            /* per fragment: latest quiet_since of its members */
    double *gather;            /* 10 n doubles of scratch for freezing */
    int *frag_first;           /* per body: first member (fragment labelling) */
    int *rep;                  /* per fragment: first member */
    int n_freeze, n_unfreeze;  /* events so far */
    int nst, stcap;            /* springs of the contacts inside frozen bodies */
    int *sti, *stj, *stb;
    double *sts;
} hyb_frozen;

typedef struct {
    int n;
    double *u, *u0, *du;
    double *q;
    int *origin;           /* 0 for particles of body a, 1 for body b */
    int nc, cap;           /* candidate pairs and capacity */
    int *ci, *cj;
    double *sp, *sp0, *dsp;
    double *vmid;          /* per candidate: v_t, v_r, w_s at the last evaluation (classic SDS) */
    double *fnmid;         /* per candidate: clamped F_n at the last evaluation (classic SDS) */
    int *ci_new, *cj_new;  /* scratch for rebuilding the candidate list */
    double *sp_new, *dsp_new;
    int nv, vcap;          /* Verlet list: pairs closer than 1 + skin at the last rebuild */
    int *vi, *vj;
    double *xref;          /* positions (3 blocks of n) at the last rebuild */
    double skin;
    int *parent, *label;   /* fragments (connected components of the contact graph) */
    int nfrag;
    double *frag;          /* per fragment: M, X (3), V (3) */
    double *fscratch;      /* per fragment: 15 doubles of scratch */
    int *members, *fstart; /* scratch: particles grouped by fragment, group starts */
    double max_overlap;
    hyb_frozen fz;
    /* fast mode's Coulomb splitting (integrate.c): while every > 0, hyb_eval leaves the
     * Coulomb forces out and hyb_split_step applies them as impulses */
    struct {
        int every, k;      /* midpoint steps per outer step; steps taken in this one */
        int valid;         /* fc holds the forces of the current positions */
        double dt;         /* the step of every midpoint step of this outer step [tau] */
        double *fc, *fk;   /* all-pairs Coulomb forces; scratch (3 blocks of n doubles) */
        int nn, cap;       /* near pairs: the Verlet list at the outer step's start, */
        int *ni, *nj;      /* whose Coulomb forces stay in the midpoint steps */
    } split;
    /* fast mode's velocity Verlet (integrate.c): the forces F, T in du and the spring rates
     * in dsp belong to the current state while valid; the candidate list carries dsp */
    struct {
        int on, valid;
    } verlet;
} hyb_ws;

/* contact.c: the contact laws of all candidate pairs at once (sections 2-3), vectorised
 * over pairs, added to the forces F and torques T (3 blocks of n doubles each; F_i on i,
 * -F_i on j) in contact order, and the largest overlap into *max_overlap.  C-SDS: fills the
 * spring rates dsp.  Classic SDS: dsp is zero, and vmid (v_t, v_r, w_s) and fnmid (clamped
 * F_n) receive what the springs' reset needs. */
void hyb_contacts_eval(const hyb_params *p, int nc, const int *ci, const int *cj, int n,
                       const double *u, const double *sp, double *dsp, double *vmid,
                       double *fnmid, double *F, double *T, double *max_overlap);

/* params.c: the largest step of the sliders' ODEs (section 5), min(dt_max,
 * slider_dt_fraction / fastest rate) */
double hyb_dt_limit(const hyb_params *p);

/* 1 / sqrt(r2) for a normal r2 > 0, to within 4.3e-16 relative (2 ulp; 1 / sqrt rounds
 * twice, to 1 ulp): the bit-level initial guess 0x5fe6eb50c7b537a9 - bits / 2 (3.4 %)
 * and four Newton steps y (3/2 - r2 y^2 / 2), each squaring the error.  Only multiplies
 * and subtractions, no divider: 1.1-1.3x faster per pair than sqrt and a division in the
 * vectorised Coulomb loop (coulomb.c; bench/coulomb_kernel.py), with the same bits in every
 * instruction-set clone (no FMA, -ffp-contract=off).  r2 = 0 gives a finite y, and a zero
 * force along dx = 0. */
static inline double hyb_rsqrt(double r2) {
    unsigned long long bits;
    __builtin_memcpy(&bits, &r2, sizeof bits);
    bits = 0x5fe6eb50c7b537a9ULL - (bits >> 1);
    double y;
    __builtin_memcpy(&y, &bits, sizeof y);
    const double h = 0.5 * r2;
    y = y * (1.5 - h * y * y);
    y = y * (1.5 - h * y * y);
    y = y * (1.5 - h * y * y);
    y = y * (1.5 - h * y * y);
    return y;
}

/* Coulomb force on a charge qi at (xi, yi, zi) from qj at (xj, yj, zj) (physics.md
 * sections 0 and 4: q_i q_j r_ij / |r_ij|^3), with 1/|r_ij| from sqrt and a division
 * (lanes = 0: a lone pair, the near pairs of fast mode's splitting in integrate.c and a
 * row's remainder in coulomb.c, which would wait on the Newton steps' latency) or from
 * hyb_rsqrt (lanes = 1: the vectorised lanes of the all-pairs loop, where it is faster). */
static inline void coulomb_pair(int lanes, double xi, double yi, double zi, double qi,
                                double xj, double yj, double zj, double qj, double *sx,
                                double *sy, double *sz) {
    double dx = xi - xj, dy = yi - yj, dz = zi - zj, r2 = dx * dx + dy * dy + dz * dz;
    double ir = lanes ? hyb_rsqrt(r2) : 1.0 / __builtin_sqrt(r2);
    double s = qi * qj * ir * ir * ir;
    *sx = s * dx;
    *sy = s * dy;
    *sz = s * dz;
}

static inline void hyb_coulomb_pair(double xi, double yi, double zi, double qi, double xj,
                                    double yj, double zj, double qj, double *sx, double *sy,
                                    double *sz) {
    coulomb_pair(0, xi, yi, zi, qi, xj, yj, zj, qj, sx, sy, sz);
}

static inline void hyb_coulomb_pair_lane(double xi, double yi, double zi, double qi, double xj,
                                         double yj, double zj, double qj, double *sx,
                                         double *sy, double *sz) {
    coulomb_pair(1, xi, yi, zi, qi, xj, yj, zj, qj, sx, sy, sz);
}

/* coulomb.c (section 4, first bullet) */
void hyb_coulomb_forces(int n, const double *x, const double *y, const double *z,
                        const double *q, double *fx, double *fy, double *fz);
double hyb_coulomb_energy(int n, const double *x, const double *y, const double *z,
                          const double *q);

/* contacts.c: candidate list and spring history (section 3, contact lifecycle) */
int hyb_ws_reserve(hyb_ws *w, int cap);
/* workspace.c */
int hyb_ws_alloc(hyb_ws *w, int n, int cap);
void hyb_ws_free(hyb_ws *w);
int hyb_candidates_build(hyb_ws *w, const hyb_params *p, double *g_max);
void hyb_candidates_finish_step(hyb_ws *w, const hyb_params *p, double dt);

/* integrate.c: forces and the explicit midpoint step (section 5) */
void hyb_eval(hyb_ws *w, const hyb_params *p, const double *u, const double *sp, double *du,
              double *dsp);
void hyb_midpoint_step(hyb_ws *w, const hyb_params *p, double dt);
/* fast mode: one kick-drift-kick step of the same equations (no rigid bodies inside) */
void hyb_verlet_step(hyb_ws *w, const hyb_params *p, double dt);
/* fast mode: one midpoint step of the contact forces inside a Coulomb-split outer step;
 * returns 1 when the outer step is complete and the state synchronised, 0 when not, -1 when
 * out of memory */
int hyb_split_step(hyb_ws *w, const hyb_params *p, double dt);
void hyb_split_close(hyb_ws *w); /* complete the outer step now (no-op when synchronised) */
void hyb_split_near_forces(const hyb_ws *w, const double *u, double sign, double *F);
void hyb_ws_energies(const hyb_ws *w, const hyb_params *p, double e[HYB_N_ENERGY]);
void hyb_ws_momenta(const hyb_ws *w, double P[3], double L[3]);

/* fragments.c (section 7) */
int hyb_fragments(hyb_ws *w);
/* every pair of fragments receding and, unless rule is HYB_END_RECEDING, unbound: kinetic
 * energy of the relative CoM motion plus the pairwise Coulomb energy between them > 0
 * (section 7) */
int hyb_fragments_separated(hyb_ws *w, int rule);
int hyb_fragments_all_quiet(hyb_ws *w, double temperature);
void hyb_fragments_temperatures(hyb_ws *w, double *tmax);
int hyb_fragments_isolated(hyb_ws *w, double factor);
/* every fragment's internal motion (velocities and spins in its co-moving, co-rotating
 * frame) times factor; momentum and angular momentum kept */
void hyb_fragments_relax(hyb_ws *w, double factor);

/* freeze.c: paper-mode freezing (section 6) */
int hyb_frozen_alloc(hyb_ws *w);
void hyb_frozen_free(hyb_frozen *fz);
void hyb_frozen_forces(hyb_ws *w, const double *u, const hyb_rigid_body *b, double *du);
void hyb_frozen_sync(hyb_ws *w);
int hyb_frozen_update(hyb_ws *w, const hyb_params *p, double t);
int hyb_frozen_release_all(hyb_ws *w);
void hyb_frozen_energies(const hyb_ws *w, const hyb_params *p, double *hertz, double *spring);
int hyb_contacts_sort(hyb_ws *w);

/* fast.c: rigid-body phases of the fast mode */
typedef struct {
    int nb;               /* bodies */
    int *start;           /* members of body f: members[start[f] .. start[f+1]) */
    int *members;         /* particle indices grouped by body */
    double *s;            /* body-frame offsets of the members (3 each) */
    double *qk;           /* member charges */
    double *smax;         /* per body: largest |s_k| */
    double *world;        /* scratch: member offsets rotated into the lab frame */
    double *gather;       /* scratch: 9 n doubles for freezing / unfreezing */
    double *fj;           /* scratch: forces and torques on the bodies */
    hyb_rigid_body *b;    /* per body: M, X, V, q, L, inertia, moments (rigid.c) */
    double *y;            /* ODE state: X, V, q, L per body */
    const hyb_params *p;
} hyb_bodies;

typedef struct {
    double t_cap;
    double *recede_time;  /* t_r, set when first found (NaN before) */
    double thaw_gap;      /* hand back to the resolved DEM when a gap closes to this [d] */
    long steps;
} hyb_bodies_ctl;

enum { HYB_PHASE_GAP = 0, HYB_PHASE_END, HYB_PHASE_CAP, HYB_PHASE_NUMERIC, HYB_PHASE_NOMEM };

int hyb_bodies_freeze(hyb_ws *w, hyb_bodies *rb);
void hyb_bodies_unfreeze(hyb_ws *w, hyb_bodies *rb);
void hyb_bodies_free(hyb_bodies *rb);
int hyb_bodies_run(hyb_bodies *rb, const hyb_params *p, hyb_bodies_ctl *ctl, double *t);
double hyb_fragments_min_gap(const hyb_ws *w);

/* multipole.c (section 4): a rigid source with CoM X acting on n point charges in
 * struct-of-arrays layout; adds F_k = q_k E(x_k - X) to (fx, fy, fz) and the reaction
 * -sum F_k, -sum (x_k - X) x F_k to F_src, J_src (either may be NULL). */
void hyb_multipole_add_charges(const hyb_multipole *src, const double X[3], int n,
                               const double *x, const double *y, const double *z,
                               const double *q, double *fx, double *fy, double *fz,
                               double F_src[3], double J_src[3]);

#pragma GCC visibility pop

#endif
