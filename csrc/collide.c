/*
 * collide.c -- one collision of two agglomerates: setup on the Coulomb orbit, midpoint
 * integration, end criterion and fragments (physics.md section 7; time step of section 5).
 * "paper" mode integrates the resolved DEM throughout; "fast" mode hands quiescent,
 * well-separated agglomerates over to the rigid-body phases of fast.c.
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <time.h>

#include "internal.h"
#include "vec.h"

#define FAIL(code, ...)                                     \
    do {                                                    \
        snprintf(out->message, HYB_MSG_LEN, __VA_ARGS__);   \
        status = (code);                                    \
        goto done;                                          \
    } while (0)

static int all_finite(const double *a, size_t count, size_t *bad) {
    for (size_t k = 0; k < count; k++)
        if (!isfinite(a[k])) {
            *bad = k;
            return 0;
        }
    return 1;
}

static hyb_status check_body(const hyb_body *b, char name, const hyb_params *p, char *msg) {
    size_t bad;
    if (!b || b->n < 1 || !b->pos || !b->vel || !b->omega || !b->charge) {
        snprintf(msg, HYB_MSG_LEN, "body %c: needs at least one particle and all arrays", name);
        return HYB_ERR_INPUT;
    }
    const char *names[] = {"positions", "velocities", "angular velocities"};
    const double *arrs[] = {b->pos, b->vel, b->omega};
    for (int k = 0; k < 3; k++)
        if (!all_finite(arrs[k], 3 * (size_t)b->n, &bad)) {
            snprintf(msg, HYB_MSG_LEN, "body %c: %s of particle %zu are not finite", name,
                     names[k], bad / 3);
            return HYB_ERR_INPUT;
        }
    if (!all_finite(b->charge, (size_t)b->n, &bad)) {
        snprintf(msg, HYB_MSG_LEN, "body %c: charge of particle %zu is not finite", name, bad);
        return HYB_ERR_INPUT;
    }
    if (b->n_contacts < 0 || (b->n_contacts > 0 && (!b->pairs || !b->springs))) {
        snprintf(msg, HYB_MSG_LEN, "body %c: contact arrays missing", name);
        return HYB_ERR_INPUT;
    }
    for (int c = 0; c < b->n_contacts; c++) {
        int i = b->pairs[2 * c], j = b->pairs[2 * c + 1];
        if (i < 0 || j < 0 || i >= b->n || j >= b->n || i == j) {
            snprintf(msg, HYB_MSG_LEN, "body %c: contact %d names invalid particles (%d, %d)",
                     name, c, i, j);
            return HYB_ERR_INPUT;
        }
    }
    if (!all_finite(b->springs, HYB_SPRING_LEN * (size_t)b->n_contacts, &bad)) {
        snprintf(msg, HYB_MSG_LEN, "body %c: spring of contact %zu is not finite", name,
                 bad / HYB_SPRING_LEN);
        return HYB_ERR_INPUT;
    }
    /* particles may touch (xi > 0) but not overlap grossly */
    double rmin = 1.0 - p->max_initial_overlap;
    for (int i = 0; i < b->n; i++)
        for (int j = i + 1; j < b->n; j++) {
            double d[3] = {b->pos[3 * i] - b->pos[3 * j], b->pos[3 * i + 1] - b->pos[3 * j + 1],
                           b->pos[3 * i + 2] - b->pos[3 * j + 2]};
            double r = v3_norm(d);
            if (r < rmin) {
                snprintf(msg, HYB_MSG_LEN,
                         "body %c: particles %d and %d overlap by %g d (more than %g)", name, i,
                         j, 1.0 - r, p->max_initial_overlap);
                return HYB_ERR_INPUT;
            }
        }
    return HYB_OK;
}

static int check_rotation(const double *R) {
    size_t bad;
    if (!all_finite(R, 9, &bad)) return 0;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double s = 0.0;
            for (int c = 0; c < 3; c++) s += R[3 * a + c] * R[3 * b + c];
            if (fabs(s - (a == b)) > 1e-9) return 0;
        }
    double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                 R[2] * (R[3] * R[7] - R[4] * R[6]);
    return det > 0.0;
}

static double extent(const hyb_body *b) { /* section 1: rho = max |x_k| + R */
    double r = 0.0;
    for (int k = 0; k < b->n; k++) {
        double x = v3_norm(b->pos + 3 * k);
        if (x > r) r = x;
    }
    return r + HYB_R;
}

static double total_charge(const hyb_body *b) {
    double q = 0.0;
    for (int k = 0; k < b->n; k++) q += b->charge[k];
    return q;
}

/* Place body b (offset `off` in the workspace) rotated by R at CoM X moving with V. */
static void place(hyb_ws *w, const hyb_body *b, int off, const double R[9], const double X[3],
                  const double V[3], int origin) {
    const int n = w->n;
    for (int k = 0; k < b->n; k++) {
        double x[3], v[3], om[3];
        m3_apply(R, b->pos + 3 * k, x);
        m3_apply(R, b->vel + 3 * k, v);
        m3_apply(R, b->omega + 3 * k, om);
        for (int a = 0; a < 3; a++) {
            w->u[a * n + off + k] = X[a] + x[a];
            w->u[(3 + a) * n + off + k] = V[a] + v[a];
            w->u[(6 + a) * n + off + k] = om[a];
        }
        w->q[off + k] = b->charge[k];
        w->origin[off + k] = origin;
    }
}

/* Internal contacts of both bodies -> the workspace's sorted spring list, springs rotated
 * with their body (section 1).  Swapping (i, j) negates xi_t only (section 3 geometry). */
static hyb_status load_contacts(hyb_ws *w, const hyb_body *a, const hyb_body *b,
                                const hyb_setup *s, char *msg) {
    int m = a->n_contacts + b->n_contacts;
    if (m == 0) return HYB_OK;
    if (!hyb_ws_reserve(w, m)) {
        snprintf(msg, HYB_MSG_LEN, "out of memory");
        return HYB_ERR_NOMEM;
    }
    int c = 0;
    const hyb_body *bodies[2] = {a, b};
    const double *rots[2] = {s->rot_a, s->rot_b};
    for (int k = 0; k < 2; k++) {
        int off = k ? a->n : 0;
        for (int q = 0; q < bodies[k]->n_contacts; q++, c++) {
            int i = bodies[k]->pairs[2 * q] + off, j = bodies[k]->pairs[2 * q + 1] + off;
            const double *src = bodies[k]->springs + (size_t)q * HYB_SPRING_LEN;
            double *dst = w->sp + (size_t)c * HYB_SPRING_LEN;
            double sgn = 1.0;
            if (i > j) {
                int t = i; i = j; j = t;
                sgn = -1.0;
            }
            w->ci[c] = i;
            w->cj[c] = j;
            m3_apply(rots[k], src, dst);
            m3_apply(rots[k], src + 3, dst + 3);
            dst[6] = src[6];
            for (int d = 0; d < 3; d++) dst[d] *= sgn;
        }
    }
    w->nc = m;
    if (!hyb_contacts_sort(w)) {
        snprintf(msg, HYB_MSG_LEN, "out of memory");
        return HYB_ERR_NOMEM;
    }
    for (int q = 1; q < m; q++)
        if (w->ci[q] == w->ci[q - 1] && w->cj[q] == w->cj[q - 1]) {
            snprintf(msg, HYB_MSG_LEN, "contact (%d, %d) is listed twice", w->ci[q], w->cj[q]);
            return HYB_ERR_INPUT;
        }
    return HYB_OK;
}

static void trace_row(hyb_ws *w, const hyb_params *p, const hyb_setup *s,
                      hyb_result *out, double t, double dt) {
    if (!s->trace || out->n_trace >= s->trace_capacity) return;
    double *row = s->trace + (size_t)out->n_trace * HYB_TRACE_COLS;
    row[0] = t;
    hyb_ws_energies(w, p, row + 1);
    hyb_ws_momenta(w, row + 6, row + 9);
    int touching = 0;
    const int n = w->n;
    for (int c = 0; c < w->nc; c++) {
        int i = w->ci[c], j = w->cj[c];
        double r[3] = {w->u[i] - w->u[j], w->u[n + i] - w->u[n + j],
                       w->u[2 * n + i] - w->u[2 * n + j]};
        touching += v3_norm(r) < 1.0;
    }
    row[12] = touching;
    row[13] = dt;
    /* the state of the fragments (physics.md sections 6-7; hyb_fragments ran on this state):
     * diagnostics only, the scratch of the temperatures is not read by any decision after
     * the trace */
    double *tmax = w->fscratch + 15 * (size_t)n;
    hyb_fragments_temperatures(w, tmax);
    row[14] = w->nfrag;
    row[15] = row[17] = 0.0;
    for (int f = 0; f < w->nfrag; f++) {
        if (tmax[f] > row[15]) row[15] = tmax[f];
        if (!(tmax[f] < p->temperature)) row[17] += w->frag[7 * f]; /* its particles */
    }
    row[16] = w->nfrag > 1 ? hyb_fragments_min_gap(w) : NAN;
    if (s->trace_pos) { /* positions of this row, written into the caller's buffer */
        double *x = s->trace_pos + (size_t)out->n_trace * 3 * (size_t)n;
        for (int k = 0; k < n; k++)
            for (int c = 0; c < 3; c++) x[3 * k + c] = w->u[c * n + k];
    }
    out->n_trace++;
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* fast mode (physics.md sections 6-7, README "Collision modes"): may the current fragments,
 * all quiescent, move as rigid bodies?  1: far
 * apart, every gap beyond freeze_gap_factor x switch_gap, handing back to the resolved DEM
 * below the switch gap (*thaw_gap).  2: after t_r with fast_rigid_after_recede (the
 * outcome settled: every fragment quiescent, receding and unbound), every gap beyond the
 * switch gap itself, the same hysteresis one factor lower: back below switch_gap /
 * freeze_gap_factor.  0: not yet. */
static int may_freeze_quiet(hyb_ws *w, const hyb_params *p, int settled, double *thaw_gap) {
    *thaw_gap = p->switch_gap;
    if (w->nfrag < 2) return 1;
    if (p->fast_paper_thaw && !hyb_fragments_isolated(w, p->freeze_distance_factor)) return 0;
    const double gap = hyb_fragments_min_gap(w);
    if (gap > p->freeze_gap_factor * p->switch_gap) return 1;
    if (!settled || !(gap > p->switch_gap)) return 0;
    *thaw_gap = p->switch_gap / p->freeze_gap_factor;
    return 2;
}

/* fast_relax_rate: is the outcome of the collision decided, so that the fragments' internal
 * motion may be damped?  There are several fragments, every gap is beyond the switch gap and
 * every pair recedes unbound (section 7); latched in *latched_nf until the count of
 * fragments changes.  Not a single fragment: a slow bounce of large agglomerates stays one
 * fragment for several tau, and damping it then turned bounces into mergers.  The caller
 * asks only after the first contact unless fast_relax_passby is set: then the tidal heating
 * of a pass-by (bodies that never touched) is damped by the same rule. */
static int outcome_decided(hyb_ws *w, const hyb_params *p, int *latched_nf) {
    const int nf = w->nfrag;
    if (nf != *latched_nf) *latched_nf = 0;
    if (nf < 2) return 0;
    /* cheapest test first: receding is O(fragments^2), the gap and the energies O(n^2) */
    if (!*latched_nf && hyb_fragments_separated(w, HYB_END_RECEDING) &&
        hyb_fragments_min_gap(w) > p->switch_gap && hyb_fragments_separated(w, HYB_END_UNBOUND))
        *latched_nf = nf;
    return *latched_nf == nf;
}

static int touching_between_bodies(const hyb_ws *w) {
    const int n = w->n;
    for (int c = 0; c < w->nc; c++) {
        int i = w->ci[c], j = w->cj[c];
        if (w->origin[i] == w->origin[j]) continue;
        double r[3] = {w->u[i] - w->u[j], w->u[n + i] - w->u[n + j],
                       w->u[2 * n + i] - w->u[2 * n + j]};
        if (v3_norm(r) < 1.0) return 1;
    }
    return 0;
}

hyb_status hyb_collide(const hyb_params *p, const hyb_body *a, const hyb_body *b,
                       const hyb_setup *s, hyb_result *out) {
    if (!out) return HYB_ERR_INPUT;
    gsl_set_error_handler_off(); /* GSL reports through return codes, never aborts */
    hyb_status status = HYB_OK;
    hyb_ws w;
    memset(&w, 0, sizeof w);
    hyb_bodies rb;
    memset(&rb, 0, sizeof rb);
    out->message[0] = '\0';
    out->n_trace = 0;
    out->capped = 0;
    if ((status = hyb_params_check(p, out->message)) != HYB_OK) return status;
    if ((status = check_body(a, 'a', p, out->message)) != HYB_OK) return status;
    if ((status = check_body(b, 'b', p, out->message)) != HYB_OK) return status;
    if (!s) FAIL(HYB_ERR_INPUT, "setup is NULL");
    if (!(isfinite(s->v) && s->v >= 0)) FAIL(HYB_ERR_INPUT, "free speed v = %g is invalid", s->v);
    if (!(isfinite(s->b) && s->b >= 0))
        FAIL(HYB_ERR_INPUT, "impact parameter b = %g is invalid", s->b);
    if (!check_rotation(s->rot_a) || !check_rotation(s->rot_b))
        FAIL(HYB_ERR_INPUT, "rotations must be proper orthogonal 3x3 matrices");
    if (s->max_steps < 0 || s->trace_every < 0 || (s->trace_every > 0 && !s->trace))
        FAIL(HYB_ERR_INPUT, "invalid step limit or trace settings");
    if (!out->pos || !out->vel || !out->omega || !out->label || out->contact_capacity < 0 ||
        (out->contact_capacity > 0 && (!out->pairs || !out->springs)))
        FAIL(HYB_ERR_INPUT, "output arrays missing");

    /* setup (section 7) */
    const int n = a->n + b->n;
    const double Ma = a->n, Mb = b->n, Mt = Ma + Mb, m_red = Ma * Mb / Mt;
    const double Qa = total_charge(a), Qb = total_charge(b);
    const double rho = fmax(extent(a), extent(b));
    const double d_init = p->d_init_factor * rho;
    const double disc = s->v * s->v - 2.0 * Qa * Qb / (m_red * d_init);
    out->d_init = d_init;
    if (!(disc > 0.0))
        FAIL(HYB_ERR_NO_COLLISION,
             "Coulomb barrier: v = %g cannot bring charges %g and %g to d_init = %g", s->v, Qa,
             Qb, d_init);
    const double v_init = sqrt(disc), v_perp = s->b * s->v / d_init;
    out->v_init = v_init;
    if (v_perp > v_init)
        FAIL(HYB_ERR_INPUT,
             "impact parameter b = %g too large: the orbit does not reach d_init = %g", s->b,
             d_init);
    const double v_rad = sqrt(v_init * v_init - v_perp * v_perp);
    if (!hyb_ws_alloc(&w, n, 8 * n + 16)) FAIL(HYB_ERR_NOMEM, "out of memory (n = %d)", n);
    /* relative position r = X_b - X_a along +x, relative velocity inward with v_perp along +y;
     * both in the two-body CoM frame */
    const double r_rel[3] = {d_init, 0.0, 0.0}, u_rel[3] = {-v_rad, v_perp, 0.0};
    double Xa[3], Xb[3], Va[3], Vb[3];
    for (int c = 0; c < 3; c++) {
        Xa[c] = -Mb / Mt * r_rel[c];
        Xb[c] = Ma / Mt * r_rel[c];
        Va[c] = -Mb / Mt * u_rel[c];
        Vb[c] = Ma / Mt * u_rel[c];
    }
    place(&w, a, 0, s->rot_a, Xa, Va, 0);
    place(&w, b, a->n, s->rot_b, Xb, Vb, 1);
    if ((status = load_contacts(&w, a, b, s, out->message)) != HYB_OK) goto done;
    if (s->mode == HYB_MODE_PAPER && p->freezing && !hyb_frozen_alloc(&w))
        FAIL(HYB_ERR_NOMEM, "out of memory (freezing)");

    hyb_ws_energies(&w, p, out->energy_initial);
    hyb_ws_momenta(&w, out->momentum_initial, out->angmom_initial);
    w.max_overlap = 0.0;
    out->first_contact_time = NAN;
    out->recede_time = NAN;
    const double dt_top = hyb_dt_limit(p); /* dt_max, or less for stiff sliders */
    out->dt_min = dt_top;
    out->rigid_steps = 0;
    out->n_freeze = out->n_unfreeze = 0;
    out->rigid_time = out->relax_time = out->wall_dem = out->wall_rigid = 0.0;
    const int fast = s->mode == HYB_MODE_FAST;
    if (s->mode != HYB_MODE_PAPER && !fast) FAIL(HYB_ERR_INPUT, "unknown mode %d", s->mode);
    w.split.every = fast ? p->fast_coulomb_every : 0; /* paper mode: the midpoint step */
    w.verlet.on = fast && p->fast_verlet;

    const double t_cap = p->t_cap_factor * d_init / v_init;
    double t = 0.0, t_quiet = -1.0, t_quiet_all = -1.0, wall0 = now(), thaw_gap = p->switch_gap;
    const int relax = fast && p->fast_relax_rate > 0;
    double t_synced = 0.0; /* fast_relax_rate: the last synchronised state */
    int relax_nf = 0;      /* the count of fragments when the outcome was decided, or 0 */
    long steps = 0, trace_next = s->trace_every;
    int rigid = 0; /* 1, or 2: entered with the lower hysteresis after t_r */
    /* after t_r, the lower hysteresis of may_freeze_quiet until a rigid phase entered with
     * it hands back; only where t_r means unbound (the paper's literal "receding" does not) */
    int settled_rigid = fast && p->fast_rigid_after_recede && !p->fast_paper_thaw &&
                        p->end_rule != HYB_END_RECEDING;
    hyb_fragments(&w);
    /* bodies from a previous collision ended quiescent: freeze them at once if they still are */
    if (fast && hyb_fragments_all_quiet(&w, p->temperature))
        rigid = may_freeze_quiet(&w, p, 0, &thaw_gap);
    if (s->trace_every > 0) {
        double g0;
        if (!hyb_candidates_build(&w, p, &g0)) FAIL(HYB_ERR_NOMEM, "out of memory");
        trace_row(&w, p, s, out, 0.0, 0.0);
    }
    for (;;) {
        if (rigid) {
            const int entered = rigid;
            double t_enter = t, w_enter = now();
            out->wall_dem += w_enter - wall0;
            if (!hyb_bodies_freeze(&w, &rb)) FAIL(HYB_ERR_NOMEM, "out of memory (freezing)");
            out->n_freeze++;
            hyb_bodies_ctl ctl = {t_cap, &out->recede_time, thaw_gap, 0};
            int why = hyb_bodies_run(&rb, p, &ctl, &t);
            hyb_bodies_unfreeze(&w, &rb);
            hyb_bodies_free(&rb);
            w.split.valid = w.verlet.valid = 0; /* the bodies have moved */
            rigid = 0;
            out->rigid_steps += ctl.steps;
            out->rigid_time += t - t_enter;
            wall0 = now();
            out->wall_rigid += wall0 - w_enter;
            hyb_fragments(&w);
            t_synced = t;
            if (why == HYB_PHASE_NOMEM) FAIL(HYB_ERR_NOMEM, "out of memory (rigid phase)");
            if (why == HYB_PHASE_NUMERIC)
                FAIL(HYB_ERR_NUMERIC, "rigid-body integration failed at t = %g", t);
            if (why == HYB_PHASE_END) break;
            if (why == HYB_PHASE_CAP) {
                out->capped = 1;
                break;
            }
            out->n_unfreeze++; /* a gap closed to thaw_gap: back to the resolved DEM */
            t_quiet_all = -1.0;
            if (entered == 2) settled_rigid = 0;
        }
        double g_max;
        if (!hyb_candidates_build(&w, p, &g_max)) FAIL(HYB_ERR_NOMEM, "out of memory");
        /* section 5: dt = min(t_c(g_max) / n_c, dt_max), and within the sliders' stability */
        double dt = fmin(hyb_contact_time(p, g_max) / p->steps_per_contact, dt_top);
        if (w.split.k > 0) dt = w.split.dt; /* inside a Coulomb-split outer step */
        if (dt < out->dt_min) out->dt_min = dt;
        int synced = 1;
        if (w.split.every > 0) {
            if ((synced = hyb_split_step(&w, p, dt)) < 0)
                FAIL(HYB_ERR_NOMEM, "out of memory (Coulomb splitting)");
        } else if (w.verlet.on)
            hyb_verlet_step(&w, p, dt);
        else
            hyb_midpoint_step(&w, p, dt);
        hyb_candidates_finish_step(&w, p, dt);
        t += dt;
        steps++;
        size_t bad;
        if (!all_finite(w.u, 9 * (size_t)n, &bad))
            FAIL(HYB_ERR_NUMERIC, "non-finite state of particle %zu at t = %g (step %ld)",
                 bad % (size_t)n, t, steps);
        /* inside a Coulomb-split outer step the velocities lack the closing impulse: every
         * decision below, and every trace row, looks at synchronised states only */
        if (!synced && (s->max_steps <= 0 || steps < s->max_steps)) {
            if (isnan(out->first_contact_time) && touching_between_bodies(&w))
                out->first_contact_time = t; /* positions only */
            continue;
        }
        hyb_split_close(&w); /* no-op when synchronised */
        int nf = hyb_fragments(&w);
        if (w.fz.enabled && !hyb_frozen_update(&w, p, t)) FAIL(HYB_ERR_NOMEM, "out of memory");
        if (isnan(out->first_contact_time) && touching_between_bodies(&w))
            out->first_contact_time = t;
        /* fast_relax_rate: once the outcome is decided, the fragments' internal motion decays
         * at that rate, exactly over the time since the last synchronised state */
        if (relax && (p->fast_relax_passby || !isnan(out->first_contact_time)) &&
            outcome_decided(&w, p, &relax_nf)) {
            hyb_fragments_relax(&w, exp(-p->fast_relax_rate * (t - t_synced)));
            out->relax_time += t - t_synced;
            w.verlet.valid = 0; /* the dashpots' forces were those of the velocities before */
        }
        t_synced = t;
        /* section 7: t_r is the first time the fragments have separated (every pair
         * receding, and unbound unless end_rule is RECEDING) and, for a single fragment or
         * with end_rule SETTLED, all have been quiescent for temperature_window.  Contacts
         * of a quiescent Coulomb-bound agglomerate may open for a moment: only heat, not
         * such a flicker of the fragment count, restarts the window. */
        int settle = nf < 2 || p->end_rule == HYB_END_SETTLED;
        int separated = -1, quiet = -1; /* not yet evaluated in this step */
        if (isnan(out->recede_time)) {
            if (!settle) {
                if ((separated = hyb_fragments_separated(&w, p->end_rule))) out->recede_time = t;
            } else if ((quiet = hyb_fragments_all_quiet(&w, p->temperature))) {
                if (t_quiet < 0) t_quiet = t;
                if (t - t_quiet >= p->temperature_window &&
                    (separated = nf < 2 || hyb_fragments_separated(&w, p->end_rule)))
                    out->recede_time = t;
            } else {
                t_quiet = -1.0;
            }
        }
        if (s->trace_every > 0 && steps >= trace_next) { /* every trace_every steps */
            trace_row(&w, p, s, out, t, dt);
            while (trace_next <= steps) trace_next += s->trace_every;
        }
        /* with end_rule SETTLED the end state must itself be separated (not a flicker) */
        if (!isnan(out->recede_time) && t >= p->end_factor * out->recede_time) {
            if (p->end_rule != HYB_END_SETTLED || nf < 2) break;
            if (separated < 0) separated = hyb_fragments_separated(&w, p->end_rule);
            if (separated) break;
        }
        if (t >= t_cap) {
            out->capped = 1;
            break;
        }
        if (s->max_steps > 0 && steps >= s->max_steps) {
            out->capped = 2;
            break;
        }
        if (fast && (quiet >= 0 ? quiet : hyb_fragments_all_quiet(&w, p->temperature))) {
            if (t_quiet_all < 0) t_quiet_all = t;
            if (t - t_quiet_all >= p->temperature_window)
                rigid = may_freeze_quiet(&w, p, settled_rigid && !isnan(out->recede_time),
                                         &thaw_gap);
        } else {
            t_quiet_all = -1.0;
        }
    }
    out->wall_dem += now() - wall0;

    /* outputs: final state, fragments, touching pairs with their springs */
    if (w.fz.nb > 0 && !hyb_frozen_release_all(&w)) FAIL(HYB_ERR_NOMEM, "out of memory");
    out->n_freeze += w.fz.n_freeze;
    out->n_unfreeze += w.fz.n_unfreeze;
    out->steps = steps;
    out->simulated_time = t;
    out->max_overlap = w.max_overlap;
    out->n_fragments = w.nfrag;
    hyb_ws_energies(&w, p, out->energy_final);
    hyb_ws_momenta(&w, out->momentum_final, out->angmom_final);
    for (int k = 0; k < n; k++) {
        for (int c = 0; c < 3; c++) {
            out->pos[3 * k + c] = w.u[c * n + k];
            out->vel[3 * k + c] = w.u[(3 + c) * n + k];
            out->omega[3 * k + c] = w.u[(6 + c) * n + k];
        }
        out->label[k] = w.label[k];
    }
    if (w.nc > out->contact_capacity)
        FAIL(HYB_ERR_CAPACITY, "%d contacts at the end, capacity %d", w.nc,
             out->contact_capacity);
    out->n_contacts = w.nc;
    for (int c = 0; c < w.nc; c++) {
        out->pairs[2 * c] = w.ci[c];
        out->pairs[2 * c + 1] = w.cj[c];
        memcpy(out->springs + (size_t)c * HYB_SPRING_LEN, w.sp + (size_t)c * HYB_SPRING_LEN,
               HYB_SPRING_LEN * sizeof(double));
    }
done:
    hyb_bodies_free(&rb);
    hyb_ws_free(&w);
    return status;
}
