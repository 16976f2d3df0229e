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
#define HYB_TRACE_COLS 18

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
    double slider_dt_fraction;       /* and dt x (fastest rate of the sliders' ODEs) <= this:
                                        the midpoint step is stable below 2 (params.c) */
    double steps_per_contact;        /* n_c: dt = t_c(g_max) / n_c */
    double tc_coeff, tc_exponent;    /* contact-time law t_c = coeff * g^exponent (section 2) */
    double d_init_factor;            /* d_init / max extent of the larger agglomerate (section 7) */
    double end_factor;               /* simulate until end_factor * t_r (section 7) */
    int end_rule;                    /* what t_r waits for (section 7): HYB_END_RECEDING,
                                        every pair of fragments receding (the paper's
                                        literal reading); HYB_END_UNBOUND, receding and
                                        unbound by the two-body energy; HYB_END_SETTLED
                                        (default), unbound receding pairs of fragments
                                        that are all quiescent over temperature_window */
    double t_cap_factor;             /* hard cap t <= t_cap_factor * d_init / v_init */
    double temperature;              /* quiescence threshold, energy per particle (section 6) */
    double temperature_window;       /* time the threshold must hold (section 6) */
    double max_initial_overlap;      /* reject inputs whose particles overlap by more than this */
    int classic_sds;                 /* 0: continuous C-SDS (default); 1: Luding's reset */
    int dt_normal_speed;             /* 0: g_max = largest |v_ij| of the candidate pairs
                                        (section 5); 1: largest normal speed |v_ij . r_ij|/r_ij,
                                        the speed that sets the HKK contact time */
    /* fast mode (architecture.md "Collision phases") */
    double switch_gap;               /* hand over to the resolved DEM below this gap [d] */
    double freeze_gap_factor;        /* freeze again only above factor * switch_gap */
    double ode_eps_rel, ode_eps_abs; /* error control of the adaptive rigid-body integrator */
    double multipole_distance_factor;/* multipoles between rigid bodies beyond this x rho_max */
    int fast_coulomb_every;          /* fast mode: Coulomb forces as impulses once every
                                        this many midpoint steps of the contact forces
                                        (integrate.c); 0: inside every step, as paper mode */
    int fast_verlet;                 /* fast mode: 1: the resolved phase by velocity Verlet
                                        (kick-drift-kick, one force evaluation per step,
                                        integrate.c); 0: the explicit midpoint method */
    double fast_relax_rate;          /* fast mode: > 0: once the fragments recede unbound
                                        beyond the switch gap (collide.c), their internal
                                        motion decays at this rate [1/tau] on top of the
                                        contact laws; 0 (default): the contact laws alone */
    int fast_relax_passby;           /* fast mode, with fast_relax_rate > 0: 1: also the
                                        bodies of a pass-by once they recede unbound beyond
                                        the switch gap; 0 (default): only after a contact */
    int fast_paper_thaw;             /* 1 (default): fast mode also thaws within
                                        freeze_distance_factor x rho_max and refreezes only
                                        beyond it (the paper's window); 0: switch gap only */
    int fast_rigid_after_recede;     /* 1: after t_r (every fragment quiescent, receding,
                                        unbound) fast mode freezes the fragments beyond
                                        switch_gap, thaws below switch_gap /
                                        freeze_gap_factor (collide.c); 0: the same
                                        hysteresis as before t_r */
    /* paper-mode freezing (physics.md section 6) */
    int freezing;                    /* 1: freeze quiescent, distant agglomerates (paper) */
    double freeze_distance_factor;   /* freeze beyond, unfreeze within, this x rho_max */
    int min_freeze_size;             /* smallest agglomerate that may freeze */
} hyb_params;

typedef enum { HYB_MODE_PAPER = 0, HYB_MODE_FAST = 1 } hyb_mode;

typedef enum { HYB_END_RECEDING = 0, HYB_END_UNBOUND = 1, HYB_END_SETTLED = 2 } hyb_end_rule;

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
    int mode;                  /* hyb_mode */
    long max_steps;            /* stop after this many steps (0: no limit); flagged as capped */
    int trace_every;           /* record a trace row every this many steps (0: no trace);
                                  with fast mode's Coulomb splitting at the first
                                  synchronised step at or after each multiple */
    int trace_capacity;        /* rows available in trace */
    double *trace;             /* trace_capacity * HYB_TRACE_COLS doubles, or NULL */
    double *trace_pos;         /* NULL, or trace_capacity * (n_a + n_b) * 3 doubles: the
                                  particle positions (CoM frame, particles of a then b) at
                                  each trace row; rows of rigid phases (fast mode) are not
                                  recorded */
} hyb_setup;

/* Trace columns: t, E_trans, E_rot, E_hertz, E_spring, E_coulomb, P (3), L (3),
 * number of touching pairs, dt, number of fragments, the largest fragment temperature (the
 * largest particle kinetic energy in its fragment's co-moving, co-rotating frame: the
 * quantity of the freezing and end criteria, physics.md sections 6-7), the smallest gap
 * between particles of different fragments [d] (NaN for one fragment) and the number of
 * particles in fragments that are not quiet (temperature >= the freezing temperature). */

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
    long rigid_steps;          /* adaptive steps of the rigid-body phases (fast mode) */
    int n_freeze, n_unfreeze;  /* hand-overs between the resolved DEM and rigid phases */
    double rigid_time;         /* simulated time spent in rigid phases [tau] */
    double relax_time;         /* resolved time with the fast_relax_rate damping on [tau] */
    double wall_dem, wall_rigid; /* wall-clock seconds in the two kinds of phase */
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

/* --- multipoles and rigid bodies (physics.md sections 4-5) --- */

#define HYB_RIGID_BODY_DOF 13  /* derivative of a rigid body: X (3), V (3), q (4), L (3) */
#define HYB_RIGID_BODY_WORK 19 /* doubles of work space per body for hyb_rigid_body_step */

/* Multipole moments about a body's CoM (section 1): total charge Q, dipole p, traceless
 * quadrupole theta (row-major 3x3, symmetric).  13 contiguous doubles. */
typedef struct {
    double Q;
    double p[3];
    double theta[9];
} hyb_multipole;

/* A rigid (frozen) agglomerate (sections 5-6).  q = (w, x, y, z) is the unit quaternion that
 * maps body-frame vectors to the lab frame (v_lab = R(q) v_body); L is the angular momentum
 * about the CoM in the lab frame; I_b the inertia tensor about the CoM in the body frame
 * (including each sphere's own (2/5) m R^2) and I_b_inv its inverse; moments_b the body-frame
 * multipoles. */
typedef struct {
    double M;
    double X[3], V[3];
    double q[4];
    double L[3];
    double I_b[9], I_b_inv[9];
    hyb_multipole moments_b;
} hyb_rigid_body;

/* Forces F (nb * 3) and torques J about each CoM (nb * 3, lab frame) on nb rigid bodies in
 * the given state at time t; user is passed through.  Must write every entry. */
typedef hyb_status (*hyb_rigid_body_force_fn)(void *user, double t, int nb,
                                              const hyb_rigid_body *bodies, double *F, double *J);

/* Q, p, theta of n point charges at pos (n * 3, relative to the CoM), section 1.
 * HYB_ERR_INPUT for bad arguments or non-finite results. */
hyb_status hyb_moments(int n, const double *pos, const double *charge, double *Q, double p[3],
                       double theta[9]);

/* Body-frame moments to the lab frame: p = R p_b, theta = R theta_b R^T (section 4).
 * body and lab may be the same struct. */
void hyb_multipole_rotate(const double R[9], const hyb_multipole *body, hyb_multipole *lab);

/* Field E of a source at displacement x (!= 0) from its CoM, its gradient G[3g+d] = dE_g/dx_d
 * and second derivatives H[9g+3d+e] = d2E_g/dx_d dx_e (section 4); G and H may be NULL. */
void hyb_multipole_field(const hyb_multipole *src, const double x[3], double E[3], double G[9],
                         double H[27]);

/* Force F on the target and torque J about the target's CoM, all nine source/target order
 * combinations, x = X_target - X_source (section 4).  The reaction on the source is
 * F_src = -F, J_src = -J - x cross F. */
void hyb_multipole_interaction(const hyb_multipole *src, const hyb_multipole *tgt,
                               const double x[3], double F[3], double J[3]);

/* Interaction energy of the same nine terms: U = Q' phi + p'.grad phi + (1/6) theta' : grad
 * grad phi at x = X_target - X_source (F = -dU/dx). */
double hyb_multipole_energy(const hyb_multipole *src, const hyb_multipole *tgt,
                            const double x[3]);

/* A rigid source with CoM X acting on n point charges (section 4): force (n * 3) receives
 * F_k = q_k E(x_k - X); F_src and J_src (may be NULL) the reaction on the source,
 * -sum F_k and -sum (x_k - X) x F_k. */
void hyb_multipole_charges(const hyb_multipole *src, const double X[3], int n,
                           const double *pos, const double *charge, double *force,
                           double F_src[3], double J_src[3]);

/* Exact pairwise Coulomb force on a target body and torque about its CoM from a source body
 * (section 4 Choice); positions relative to each CoM in the lab frame, x = X_t - X_s. */
void hyb_pairwise_interaction(int n_src, const double *pos_src, const double *q_src, int n_tgt,
                              const double *pos_tgt, const double *q_tgt, const double x[3],
                              double F[3], double J[3]);

/* Rotation matrix (row-major) of a quaternion (w, x, y, z); q is normalised first. */
void hyb_quat_to_matrix(const double q[4], double R[9]);

/* dq/dt = (1/2) (0, omega) (x) q for a lab-frame angular velocity omega (section 5). */
void hyb_quat_derivative(const double q[4], const double omega[3], double dq[4]);

/* omega = R I_b^-1 R^T L (lab frame), section 5. */
void hyb_rigid_body_omega(const hyb_rigid_body *b, double omega[3]);

/* Kinetic energy M V^2 / 2 + L.omega / 2. */
double hyb_rigid_body_energy(const hyb_rigid_body *b);

/* Lab-frame moments of a body: moments_b rotated by R(q). */
void hyb_rigid_body_moments(const hyb_rigid_body *b, hyb_multipole *lab);

/* Time derivative d (HYB_RIGID_BODY_DOF) of a body under force F and torque J (either may be NULL:
 * zero): dX/dt = V, dV/dt = F/M, dq/dt = (1/2) (0, omega) (x) q, dL/dt = J (section 5). */
void hyb_rigid_body_derivative(const hyb_rigid_body *b, const double F[3], const double J[3],
                               double d[13]);

/* out = b0 + h d, quaternion renormalised; out may be b0.  With hyb_rigid_body_derivative these are
 * the stages of the midpoint method for a caller that integrates rigid bodies together with
 * other variables. */
void hyb_rigid_body_advance(const hyb_rigid_body *b0, const double d[13], double h,
                            hyb_rigid_body *out);

/* One explicit midpoint step (section 5) of nb bodies from time t under the forces of fn
 * (NULL: free motion), evaluated at t and t + dt/2.  scratch: nb bodies, work:
 * HYB_RIGID_BODY_WORK * nb doubles, both caller-owned (nothing is allocated).  msg may be NULL. */
hyb_status hyb_rigid_body_step(int nb, hyb_rigid_body *bodies, double t, double dt,
                               hyb_rigid_body_force_fn fn, void *user, hyb_rigid_body *scratch,
                               double *work, char *msg);

/* A hyb_rigid_body_force_fn: mutual multipole forces and torques of all pairs (section 4); user
 * and t are unused. */
hyb_status hyb_rigid_body_multipole_forces(void *user, double t, int nb,
                                           const hyb_rigid_body *bodies, double *F, double *J);

/* steps midpoint steps of nb bodies, free (interact = 0) or under their mutual multipole
 * interaction (interact = 1).  For tests and the rigid phases of a collision. */
hyb_status hyb_rigid_body_evolve(int nb, hyb_rigid_body *bodies, double dt, long steps,
                                 int interact, char *msg);

/* Torque-free top (section 10) from q = identity, L = L0: energy (steps + 1) and lab-frame
 * L ((steps + 1) * 3) histories and the final quaternion q_out (4); any output may be NULL. */
hyb_status hyb_rigid_free_top(const double I_b[9], const double L0[3], double dt, long steps,
                              double *energy_out, double *L_out, double *q_out, char *msg);

/* Freezing (section 6) of n unit-mass spheres: the body (q = identity, body frame = lab frame)
 * and the body-frame offsets s_k = x_k - X (n * 3).  charge (n) may be NULL (no moments). */
hyb_status hyb_rigid_body_freeze(int n, const double *pos, const double *vel,
                                 const double *omega, const double *charge, hyb_rigid_body *body,
                                 double *offsets, char *msg);

/* Unfreezing (section 6): x_k = X + R s_k, v_k = V + omega x R s_k, w_k = omega. */
hyb_status hyb_rigid_body_unfreeze(const hyb_rigid_body *body, int n, const double *offsets,
                                   double *pos, double *vel, double *omega);

#ifdef __cplusplus
}
#endif
#endif
