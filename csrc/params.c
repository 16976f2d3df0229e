/* params.c -- default parameters (physics.md Table 1 and the Choices of sections 2-7),
 * their validation, the contact-time law, and version strings. */
#include <math.h>
#include <stdio.h>

#include "internal.h"

#ifndef HYB_BUILD_HASH
#define HYB_BUILD_HASH "unknown"
#endif

void hyb_params_default(hyb_params *p) {
    p->k_n = 5e5;
    p->gamma_n = 2e3;
    p->k_t = 2.4e3;
    p->gamma_t = 40.0;
    p->mu_t = 1.0;
    p->k_r = 4.6e3;
    p->gamma_r = 240.0;
    p->mu_r = 1.0;
    p->k_s = 1.2e3;
    p->gamma_s = 15.0;
    p->mu_s = 0.25;
    p->rolling_radius = HYB_R_EFF; /* section 3 Choice: R_r = R_eff */
    p->torsion_length = 1.0;       /* section 3 Choice: l_s = d */
    p->dt_max = 1e-3;
    p->slider_dt_fraction = 0.5;
    p->steps_per_contact = 50.0;   /* section 5 Choice: n_c = 50 */
    p->tc_coeff = 0.0179;          /* section 2: t_c ~= 0.0179 g^-0.192 */
    p->tc_exponent = -0.192;
    p->d_init_factor = 10.0;
    p->end_factor = 2.0;           /* section 7 Choice */
    p->end_rule = HYB_END_SETTLED; /* section 7: receding, unbound and quiescent */
    p->t_cap_factor = 20.0;
    p->temperature = 1e-3;
    p->temperature_window = 0.2;   /* section 6 Choice */
    p->max_initial_overlap = 0.1;
    p->classic_sds = 0;
    p->switch_gap = 2.0;
    p->freeze_gap_factor = 1.5;
    p->ode_eps_rel = 1e-10;
    p->ode_eps_abs = 1e-12;
    p->multipole_distance_factor = 3.0; /* section 4: exact sum inside 3 rho_max */
    p->fast_paper_thaw = 1;        /* soft where the paper is: the validated window */
    p->fast_coulomb_every = 0;     /* fast mode: Coulomb inside the midpoint step */
    p->fast_rigid_after_recede = 0;
    p->fast_verlet = 0;            /* fast mode: the midpoint step, as paper mode */
    p->fast_relax_rate = 0.0;      /* fast mode: relaxation by the contact laws alone */
    p->fast_relax_passby = 0;      /* fast mode: pass-bys relax by the contact laws alone */
    p->dt_normal_speed = 0;
    p->freezing = 1;
    p->freeze_distance_factor = 3.0;
    p->min_freeze_size = 3;
}

#define CHECK(cond, name, val)                                                         \
    do {                                                                               \
        if (!(cond)) {                                                                 \
            if (msg) snprintf(msg, HYB_MSG_LEN, "parameter %s = %g is invalid (%s)", name, \
                              (double)(val), #cond);                                   \
            return HYB_ERR_INPUT;                                                      \
        }                                                                              \
    } while (0)

hyb_status hyb_params_check(const hyb_params *p, char *msg) {
    if (!p) {
        if (msg) snprintf(msg, HYB_MSG_LEN, "params is NULL");
        return HYB_ERR_INPUT;
    }
    CHECK(isfinite(p->k_n) && p->k_n > 0, "k_n", p->k_n);
    CHECK(isfinite(p->gamma_n) && p->gamma_n >= 0, "gamma_n", p->gamma_n);
    CHECK(isfinite(p->k_t) && p->k_t > 0, "k_t", p->k_t);
    CHECK(isfinite(p->gamma_t) && p->gamma_t > 0, "gamma_t", p->gamma_t);
    CHECK(isfinite(p->mu_t) && p->mu_t >= 0, "mu_t", p->mu_t);
    CHECK(isfinite(p->k_r) && p->k_r > 0, "k_r", p->k_r);
    CHECK(isfinite(p->gamma_r) && p->gamma_r > 0, "gamma_r", p->gamma_r);
    CHECK(isfinite(p->mu_r) && p->mu_r >= 0, "mu_r", p->mu_r);
    CHECK(isfinite(p->k_s) && p->k_s > 0, "k_s", p->k_s);
    CHECK(isfinite(p->gamma_s) && p->gamma_s > 0, "gamma_s", p->gamma_s);
    CHECK(isfinite(p->mu_s) && p->mu_s >= 0, "mu_s", p->mu_s);
    CHECK(isfinite(p->rolling_radius) && p->rolling_radius > 0, "rolling_radius",
          p->rolling_radius);
    CHECK(isfinite(p->torsion_length) && p->torsion_length >= 0, "torsion_length",
          p->torsion_length);
    CHECK(isfinite(p->dt_max) && p->dt_max > 0, "dt_max", p->dt_max);
    CHECK(p->slider_dt_fraction > 0 && p->slider_dt_fraction < 2, "slider_dt_fraction",
          p->slider_dt_fraction);
    CHECK(isfinite(p->steps_per_contact) && p->steps_per_contact >= 1, "steps_per_contact",
          p->steps_per_contact);
    CHECK(isfinite(p->tc_coeff) && p->tc_coeff > 0, "tc_coeff", p->tc_coeff);
    CHECK(isfinite(p->tc_exponent) && p->tc_exponent <= 0, "tc_exponent", p->tc_exponent);
    CHECK(isfinite(p->d_init_factor) && p->d_init_factor >= 2, "d_init_factor",
          p->d_init_factor);
    CHECK(isfinite(p->end_factor) && p->end_factor >= 1, "end_factor", p->end_factor);
    CHECK(p->end_rule >= HYB_END_RECEDING && p->end_rule <= HYB_END_SETTLED, "end_rule",
          p->end_rule);
    CHECK(isfinite(p->t_cap_factor) && p->t_cap_factor > 0, "t_cap_factor", p->t_cap_factor);
    CHECK(isfinite(p->temperature) && p->temperature > 0, "temperature", p->temperature);
    CHECK(isfinite(p->temperature_window) && p->temperature_window >= 0, "temperature_window",
          p->temperature_window);
    CHECK(isfinite(p->max_initial_overlap) && p->max_initial_overlap > 0 &&
              p->max_initial_overlap < 0.5,
          "max_initial_overlap", p->max_initial_overlap);
    CHECK(p->classic_sds == 0 || p->classic_sds == 1, "classic_sds", p->classic_sds);
    CHECK(isfinite(p->switch_gap) && p->switch_gap > 0, "switch_gap", p->switch_gap);
    CHECK(isfinite(p->freeze_gap_factor) && p->freeze_gap_factor >= 1, "freeze_gap_factor",
          p->freeze_gap_factor);
    CHECK(isfinite(p->ode_eps_rel) && p->ode_eps_rel > 0, "ode_eps_rel", p->ode_eps_rel);
    CHECK(isfinite(p->ode_eps_abs) && p->ode_eps_abs > 0, "ode_eps_abs", p->ode_eps_abs);
    CHECK(isfinite(p->multipole_distance_factor) && p->multipole_distance_factor >= 0,
          "multipole_distance_factor", p->multipole_distance_factor);
    CHECK(p->freezing == 0 || p->freezing == 1, "freezing", p->freezing);
    CHECK(p->fast_paper_thaw == 0 || p->fast_paper_thaw == 1, "fast_paper_thaw",
          p->fast_paper_thaw);
    CHECK(p->fast_rigid_after_recede == 0 || p->fast_rigid_after_recede == 1,
          "fast_rigid_after_recede", p->fast_rigid_after_recede);
    CHECK(p->fast_coulomb_every >= 0, "fast_coulomb_every", p->fast_coulomb_every);
    CHECK(p->fast_verlet == 0 || p->fast_verlet == 1, "fast_verlet", p->fast_verlet);
    /* classic SDS resets its springs after each step from the midpoint state (contacts.c) */
    CHECK(!p->fast_verlet || !p->classic_sds, "fast_verlet", p->fast_verlet);
    CHECK(isfinite(p->fast_relax_rate) && p->fast_relax_rate >= 0, "fast_relax_rate",
          p->fast_relax_rate);
    CHECK(p->fast_relax_passby == 0 || p->fast_relax_passby == 1, "fast_relax_passby",
          p->fast_relax_passby);
    CHECK(p->dt_normal_speed == 0 || p->dt_normal_speed == 1, "dt_normal_speed",
          p->dt_normal_speed);
    CHECK(isfinite(p->freeze_distance_factor) && p->freeze_distance_factor >= 1,
          "freeze_distance_factor", p->freeze_distance_factor);
    CHECK(p->min_freeze_size >= 1, "min_freeze_size", p->min_freeze_size);
    return HYB_OK;
}

double hyb_dt_limit(const hyb_params *p) {
    /* The sliders are ODEs of the midpoint step (section 3).  In slip a spring relaxes at the
     * rate k_X / gamma_X, and a dashpot damps the relative motion at gamma_X / m_X (m_t =
     * (2/7) m_eff = 1/7; rolling and torsion on I_eff = 0.05, rolling with lever R_r^2);
     * explicit midpoint is stable for rate x dt < 2.  Keep rate x dt <= slider_dt_fraction,
     * by default 0.5, a factor 4 below that: with Table 1 the bound is 1.7e-3 tau (the
     * rolling dashpot), inactive below dt_max = 1e-3. */
    const double i_eff = 0.05, rr2 = p->rolling_radius * p->rolling_radius;
    const double rates[6] = {p->k_t / p->gamma_t, p->k_r / p->gamma_r, p->k_s / p->gamma_s,
                             7.0 * p->gamma_t,    p->gamma_r * rr2 / i_eff,
                             p->gamma_s / i_eff};
    double dt = p->dt_max;
    for (int k = 0; k < 6; k++)
        if (rates[k] > 0.0 && isfinite(rates[k]))
            dt = fmin(dt, p->slider_dt_fraction / rates[k]);
    return dt;
}

double hyb_contact_time(const hyb_params *p, double g) {
    if (!(g > 0.0)) return INFINITY;
    return p->tc_coeff * pow(g, p->tc_exponent);
}

const char *hyb_version(void) { return HYB_VERSION; }
const char *hyb_build_hash(void) { return HYB_BUILD_HASH; }
