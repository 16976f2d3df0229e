/*
 * hyb.h -- public API of the pyhybrid collision core (the only header the cffi cdef mirrors).
 *
 * One call simulates one collision of two agglomerates with the resolved discrete element
 * method of "A hybrid simulation method for protoplanetary dust evolution" (A&A 694, A191,
 * 2025); the formulas are those of physics.md (sections cited in each source file).
 * Natural units throughout (physics.md section 0): particle diameter d = 1, mass m = 1,
 * reference charge 1, time tau = sqrt(m d^3 / q_ref^2); Gaussian electrostatics.
 *
 * Conventions: every array is caller-owned, row-major, doubles unless stated; an (n, 3) array
 * is passed as n*3 doubles.  No function allocates memory that outlives the call, keeps global
 * state, prints, exits or aborts: every failure is a status code plus a message.
 */
#ifndef HYB_H
#define HYB_H

#ifdef __cplusplus
extern "C" {
#endif

#define HYB_VERSION "0.1.0"
#define HYB_MSG_LEN 256
#define HYB_SPRING_LEN 7 /* xi_t (3), xi_r (3), xi_s (1): physics.md section 3 */
#define HYB_N_ENERGY 5   /* translational, rotational, Hertz elastic, springs, Coulomb */
#define HYB_TRACE_COLS 14

typedef enum {
    HYB_OK = 0,
    HYB_ERR_INPUT = 1,        /* bad argument: NaN, overlap, bad parameter, ... */
    HYB_ERR_NOMEM = 2,        /* allocation failed */
    HYB_ERR_NO_COLLISION = 3, /* Coulomb barrier: the pair cannot reach d_init */
    HYB_ERR_CAPACITY = 4,     /* an output buffer is too small (message says how large) */
    HYB_ERR_NUMERIC = 5       /* the integration produced a non-finite value */
} hyb_status;

/* Contact and integration parameters (physics.md Table 1, sections 2, 3, 5, 7). */
typedef struct {
    double k_n, gamma_n;             /* Hertz stiffness, Kuwabara-Kono damping (section 2) */
    double k_t, gamma_t, mu_t;       /* sliding C-SDS (section 3) */
    double k_r, gamma_r, mu_r;       /* rolling C-SDS */
    double k_s, gamma_s, mu_s;       /* torsion C-SDS (angular spring) */
    double rolling_radius;           /* R_r, default R_eff = 1/4 */
    double torsion_length;           /* l_s in the torsion Coulomb limit, default d = 1 */
    double dt_max;                   /* largest DEM step (section 5) */
    double steps_per_contact;        /* n_c: dt = t_c(g_max) / n_c */
    double tc_coeff, tc_exponent;    /* contact-time law t_c = coeff * g^exponent (section 2) */
    double d_init_factor;            /* d_init / max extent of the larger agglomerate (section 7) */
    double end_factor;               /* simulate until end_factor * t_r (section 7) */
    double t_cap_factor;             /* hard cap t <= t_cap_factor * d_init / v_init */
    double temperature;              /* quiescence threshold, energy per particle (section 6) */
    double temperature_window;       /* time the threshold must hold (section 6) */
    double max_initial_overlap;      /* reject inputs whose particles overlap by more than this */
    int classic_sds;                 /* 0: continuous C-SDS (default); 1: Luding's reset */
} hyb_params;

/* A view of one agglomerate: positions relative to its centre of mass, velocities in its
 * centre-of-mass frame, angular velocities, charges, and its internal contacts with their
 * spring history (pairs: n_contacts*2 local indices; springs: n_contacts*HYB_SPRING_LEN in
 * the agglomerate's frame, for the force on pairs[2k] from pairs[2k+1]). */
typedef struct {
    int n;
    const double *pos, *vel, *omega, *charge;
    int n_contacts;
    const int *pairs;
    const double *springs;
} hyb_body;

/* Collision inputs that are not properties of the bodies (section 7). */
typedef struct {
    double v;                  /* free relative speed at infinite separation [d/tau] */
    double b;                  /* asymptotic impact parameter [d] */
    double rot_a[9], rot_b[9]; /* rotation matrices applied to the two bodies (row-major) */
    long max_steps;            /* stop after this many steps (0: no limit); flagged as capped */
    int trace_every;           /* record a trace row every this many steps (0: no trace) */
    int trace_capacity;        /* rows available in trace */
    double *trace;             /* trace_capacity * HYB_TRACE_COLS doubles, or NULL */
} hyb_setup;

/* Trace columns: t, E_trans, E_rot, E_hertz, E_spring, E_coulomb, P (3), L (3),
 * number of touching pairs, dt. */

/* Outputs; the caller allocates n_a + n_b rows for the per-particle arrays and
 * contact_capacity rows for pairs / springs. */
typedef struct {
    double *pos, *vel, *omega; /* final state in the collision's CoM frame, particles of a then b */
    int *label;                /* fragment index of each particle, 0 .. n_fragments-1 */
    int contact_capacity;
    int n_contacts;            /* touching pairs at the end (global indices, i < j) */
    int *pairs;
    double *springs;
    int n_fragments;
    long steps;
    double simulated_time;     /* [tau] */
    double first_contact_time; /* first touch between the two bodies [tau]; NaN if none */
    double recede_time;        /* t_r of section 7 [tau]; NaN if not reached */
    double d_init, v_init;     /* initial CoM distance [d] and speed [d/tau] */
    double energy_initial[HYB_N_ENERGY], energy_final[HYB_N_ENERGY];
    double momentum_initial[3], momentum_final[3];
    double angmom_initial[3], angmom_final[3];
    double max_overlap;        /* largest overlap seen [d] */
    double dt_min;             /* smallest step taken [tau] */
    int capped;                /* 1: hit t_cap, 2: hit max_steps */
    int n_trace;               /* trace rows written */
    char message[HYB_MSG_LEN];
} hyb_result;

/* Default parameters (physics.md Table 1 and the Choices of sections 2-7). */
void hyb_params_default(hyb_params *p);

/* Check parameters once (LAMMPS-style validation at setup). */
hyb_status hyb_params_check(const hyb_params *p, char *msg);

/* Simulate one collision (physics.md section 7). */
hyb_status hyb_collide(const hyb_params *p, const hyb_body *a, const hyb_body *b,
                       const hyb_setup *setup, hyb_result *out);

/* Forces and torques on n particles in a given state: Coulomb plus the contact laws of the
 * listed pairs (springs as given).  dsprings (n_contacts*HYB_SPRING_LEN) receives the spring
 * derivatives of the C-SDS update, or may be NULL.  For tests and diagnostics. */
hyb_status hyb_forces(const hyb_params *p, int n, const double *pos, const double *vel,
                      const double *omega, const double *charge, int n_contacts,
                      const int *pairs, const double *springs, double *force, double *torque,
                      double *dsprings, char *msg);

/* Energies of a state (translational, rotational, Hertz, springs, Coulomb). */
hyb_status hyb_energies(const hyb_params *p, int n, const double *pos, const double *vel,
                        const double *omega, const double *charge, int n_contacts,
                        const int *pairs, const double *springs, double *energy, char *msg);

/* One spring-dashpot-slider of dimension dim (3: sliding/rolling, 1: torsion), section 3:
 * reaction F and C-SDS spring rate dxi for spring xi, relative velocity v, limit f_c. */
void hyb_slider(double k, double gamma, double f_c, int dim, const double *xi, const double *v,
                double *reaction, double *dxi);

/* Luding's classic reset: if |k xi + gamma v| > f_c, xi <- (f_c e - gamma v) / k. */
void hyb_slider_reset(double k, double gamma, double f_c, int dim, double *xi, const double *v);

/* Contact-time law t_c(g) of section 2 with the parameters' coefficients. */
double hyb_contact_time(const hyb_params *p, double g);

const char *hyb_version(void);
const char *hyb_build_hash(void);

#ifdef __cplusplus
}
#endif
#endif
