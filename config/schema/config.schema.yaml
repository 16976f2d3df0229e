$schema: "https://json-schema.org/draft/2020-12/schema"
title: pyhybrid workflow configuration
description: >
  Configuration of the Snakemake workflow (checked before any job runs, together with
  pyhybrid.config.parse_config for the `kmc` section).  Natural units of the physics spec,
  section 0, unless a key says otherwise: particle diameter d, particle mass m, reference
  charge q_ref, time tau = 2.38e-3 s; 1 yr = 1.33e10 tau.  Defaults are the paper's run.
  In YAML write exponents with a decimal point (1.0e+7, not 1e7), or they are read as text.
type: object
additionalProperties: false
properties:
  results:
    type: string
    minLength: 1
    default: results
    description: Directory of all outputs and logs (relative to the working directory).

  kmc:
    type: object
    additionalProperties: false
    default: {}
    description: >
      The population runs (`python -m pyhybrid evolve` reads only this section; the keys and
      their checks are those of pyhybrid.config).
    properties:
      seed:
        type: integer
        minimum: 0
        default: 1
        description: >
          Base seed [1]; population i of charge q draws every random number from
          SeedSequence([seed, round(1000 q), i]).
      charges:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0}
        default: [0.9, 1.0, 1.1]
        description: >
          Charge factors q / q_ref of the ensembles [1]; round(1000 q) must be distinct.
          Paths use q with up to three decimals (results/q~1.0/...).
      populations:
        type: integer
        minimum: 1
        default: 56
        description: Independent populations per charge [1] (indices 0 .. populations - 1).
      n_dimers:
        type: integer
        minimum: 2
        default: 500
        description: N_A,init, neutral dimers a population starts with [1].
      t_end_yr:
        type: number
        exclusiveMinimum: 0
        default: 98.0
        description: Simulated end time [yr].
      output_times_yr:
        oneOf:
          - {type: integer, minimum: 1}
          - type: array
            minItems: 1
            items: {type: number, minimum: 0}
        default: 20
        description: >
          Times of the stored size lists and of the ASDs of Fig. 5 [yr]: a strictly increasing
          list within [0, t_end_yr], or a count n meaning k t_end_yr / n, k = 1 .. n.
      relative_velocity:
        enum: [oc07_intermediate, oc07_full]
        default: oc07_intermediate
        description: Turbulent relative-velocity model of the rates (physics spec, section 8).
      cross_section_extent:
        enum: [surface, centres]
        default: surface
        description: Radii of the cross-section - the maximal extent to the particle surfaces (surface) or to their centres (centres).
      collision_speed:
        enum: [rms, maxwell]
        default: rms
        description: >
          Free speed of each collision - the pair's rms speed (rms), or drawn per collision from
          the collision-weighted Maxwellian whose rms is that speed, with rates <v sigma(v)>/V
          (maxwell).
      backend:
        enum: [dem, merge]
        default: dem
        description: Collision model, the DEM core or perfect sticking (tests, quick looks).
      kernel:
        enum: [physical, constant]
        default: physical
        description: Pair rates, physical (section 8) or a constant kernel (only with merge).
      constant_kernel:
        type: number
        exclusiveMinimum: 0
        default: 1.0
        description: K of the constant kernel [d^3/tau].
      top_up:
        type: boolean
        default: true
        description: Duplicate the population when N_A <= N_A,init / 2 (Liffman 1992).
      collision_mode:
        enum: [paper, fast]
        default: fast
        description: >
          Mode of the collision core: `fast` (adaptive rigid-body phases while the
          agglomerates are quiescent and farther apart than the switch gap, the resolved DEM
          elsewhere with fast_dt_factor times the paper's step bounds; its populations cannot be told from paper mode's, see the README
          "Population-level equivalence") or `paper` (the paper's method: resolved DEM with
          freezing).
      checkpoint_every_collisions:
        type: integer
        minimum: 0
        default: 1000
        description: Checkpoint after this many KMC events [1] (0 - never on a count).
      checkpoint_every_seconds:
        type: number
        minimum: 0
        default: 600.0
        description: Checkpoint after this much wall time [s] (0 - never on time).
      gas:
        type: object
        additionalProperties: false
        default: {}
        description: Gas and turbulence parameters (Table 1).
        properties:
          t_L: {type: number, exclusiveMinimum: 0, default: 1.33e+10,
                description: "Orbital period = largest-eddy turnover time [tau] (1 yr)."}
          v_th: {type: number, exclusiveMinimum: 0, default: 3.59e+4,
                 description: "Thermal gas velocity in the stopping time [d/tau] (1.51e3 m/s)."}
          Re: {type: number, exclusiveMinimum: 0, default: 2.32e+7,
               description: "Turbulent Reynolds number [1]."}
          v_g: {type: number, exclusiveMinimum: 0, default: 439.0,
                description: "Turbulent velocity scale [d/tau] (18.5 m/s, alpha = 1e-4)."}
          rho_g: {type: number, exclusiveMinimum: 0, default: 7.69e-10,
                  description: "Gas density [m/d^3] (1e-6 kg/m^3)."}
          beta: {type: number, exclusiveMinimum: 0, default: 100.0,
                 description: "Gas-to-solid mass ratio [1]."}
          y_a: {type: number, exclusiveMinimum: 0, default: 1.6,
                description: "Ormel & Cuzzi constant in St* = y_a St1 [1]."}
          epstein_prefactor: {type: number, exclusiveMinimum: 0, default: 0.75,
                              description: "c in tau_s = c M / (rho_g v_th sigma_aer) [1] (3/4 or 1)."}
          aerodynamic_radius: {type: string, enum: [spheres, points, points_r2], default: spheres,
                               description: "sigma_aer = pi r_a^2 - spheres: r_g with each sphere's (3/5) R^2; points: point masses floored at R; points_r2: point masses plus R^2."}
      contact:
        type: object
        additionalProperties: false
        default: {}
        description: Contact laws and integration settings of the collision core (Table 1).
        properties:
          k_n: {type: number, exclusiveMinimum: 0, default: 5.0e+5,
                description: "Hertz stiffness [m d^(-1/2) tau^(-2)]."}
          gamma_n: {type: number, minimum: 0, default: 2000.0,
                    description: "Kuwabara-Kono damping [d^(-1/2) tau^(-1)]."}
          k_t: {type: number, exclusiveMinimum: 0, default: 2400.0,
                description: "Sliding spring [m tau^(-2)]."}
          gamma_t: {type: number, exclusiveMinimum: 0, default: 40.0,
                    description: "Sliding dashpot [m tau^(-1)]."}
          mu_t: {type: number, minimum: 0, default: 1.0,
                 description: "Sliding friction coefficient [1]."}
          k_r: {type: number, exclusiveMinimum: 0, default: 4600.0,
                description: "Rolling spring [m tau^(-2)]."}
          gamma_r: {type: number, exclusiveMinimum: 0, default: 240.0,
                    description: "Rolling dashpot [m tau^(-1)]."}
          mu_r: {type: number, minimum: 0, default: 1.0,
                 description: "Rolling friction coefficient [1]."}
          k_s: {type: number, exclusiveMinimum: 0, default: 1200.0,
                description: "Torsion (angular) spring [m d^2 tau^(-2)]."}
          gamma_s: {type: number, exclusiveMinimum: 0, default: 15.0,
                    description: "Torsion dashpot [m d^2 tau^(-1)]."}
          mu_s: {type: number, minimum: 0, default: 0.25,
                 description: "Torsion friction coefficient [1]."}
          rolling_radius: {type: number, exclusiveMinimum: 0, default: 0.25,
                           description: "Rolling radius R_r [d] (R_eff)."}
          torsion_length: {type: number, minimum: 0, default: 1.0,
                           description: "Length l_s of the torsion limit mu_s F_n l_s [d]."}
          dt_max: {type: number, exclusiveMinimum: 0, default: 0.001,
                   description: "Largest DEM step [tau]."}
          slider_dt_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 2, default: 0.5,
                               description: "dt x the fastest rate of the sliders' ODEs (the rolling dashpot) stays below this; the midpoint step is stable below 2 [1]."}
          fast_dt_factor: {type: number, minimum: 1, default: 2.0,
                           description: "Fast mode - every bound of the step rule times this, dt = min(t_c / (n_c / fast_dt_factor), fast_dt_factor x dt_max, fast_dt_factor x slider_dt_fraction / rate) [1]; slider_dt_fraction x fast_dt_factor < 2; paper mode always n_c, dt_max and slider_dt_fraction."}
          fast_coulomb_every: {type: integer, minimum: 0, default: 4,
                               description: "Fast mode - Coulomb forces evaluated once every this many DEM steps and applied as impulses at their ends (Strang splitting) [steps]; 0 - inside every midpoint step; paper mode always 0."}
          steps_per_contact: {type: number, minimum: 1, default: 50.0,
                              description: "n_c, steps per contact time [1]; fast mode n_c / fast_dt_factor."}
          dt_normal_speed: {type: [boolean, "null"], default: null,
                            description: "dt from the normal speed of candidate pairs instead of |v_ij| (section 5); null - the mode's rule (paper - |v_ij|, fast - the normal speed)."}
          contact_time_coeff: {type: number, exclusiveMinimum: 0, default: 0.0179,
                               description: "t_c(g) = coeff g^(-exponent): coeff [tau at g = 1 d/tau]."}
          contact_time_exponent: {type: number, minimum: 0, default: 0.192,
                                  description: "Exponent of the contact-time law [1]."}
          d_init_factor: {type: number, minimum: 2, default: 10.0,
                          description: "Initial CoM distance / extent of the larger agglomerate [1]."}
          end_factor: {type: number, minimum: 1, default: 2.0,
                       description: "A collision runs to end_factor x t_r [1]."}
          end_rule: {type: string, enum: [settled, unbound, receding], default: settled,
                     description: "What t_r waits for - settled: every fragment pair receding and unbound, every fragment quiescent; unbound: receding and unbound; receding: receding only (the paper's literal reading)."}
          t_cap_factor: {type: number, exclusiveMinimum: 0, default: 20.0,
                         description: "Hard cap on a collision's time [d_init / v_init]."}
          temperature: {type: number, exclusiveMinimum: 0, default: 0.001,
                        description: "Freezing / quiescence temperature [m d^2 / tau^2]."}
          temperature_window: {type: number, minimum: 0, default: 0.2,
                               description: "Time the temperature condition must hold [tau]."}
          max_initial_overlap: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.5,
                                default: 0.1,
                                description: "Largest particle overlap accepted in an input [d]."}
          classic_sds: {type: boolean, default: false,
                        description: "Luding's discrete spring reset instead of C-SDS."}
          switch_gap: {type: number, exclusiveMinimum: 0, default: 2.0,
                       description: "Fast mode - gap below which the resolved DEM takes over [d]."}
          freeze_gap_factor: {type: number, minimum: 1, default: 1.5,
                              description: "Fast mode - refreeze beyond this x switch_gap [1]."}
          ode_eps_rel: {type: number, exclusiveMinimum: 0, default: 1.0e-10,
                        description: "Fast mode - relative tolerance of the rigid-body ODE [1]."}
          ode_eps_abs: {type: number, exclusiveMinimum: 0, default: 1.0e-12,
                        description: "Fast mode - absolute tolerance of the rigid-body ODE [natural units]."}
          multipole_distance_factor: {type: number, minimum: 0, default: 3.0,
                                      description: "Rigid bodies beyond this x larger extent use multipoles [1]."}
          fast_paper_thaw: {type: boolean, default: false,
                            description: "Fast mode - also soft within the freezing distance (the paper's window); default - soft only inside the switch gap."}
          fast_rigid_after_recede: {type: boolean, default: true,
                                    description: "Fast mode - after t_r (fragments quiescent, receding, unbound) rigid bodies beyond the switch gap, soft again below switch_gap / freeze_gap_factor; false - rigid again only beyond freeze_gap_factor x switch_gap. No effect with fast_paper_thaw or end_rule receding."}
          fast_verlet: {type: boolean, default: false,
                        description: "Fast mode - the resolved phase by velocity Verlet, one force evaluation per step (angular momentum to round-off); false - the explicit midpoint method."}
          fast_relax_rate: {type: number, minimum: 0, default: 0.0,
                            description: "Fast mode - 0 - the contact laws alone; > 0 - once the fragments recede unbound beyond the switch gap, their internal motion decays at this rate on top of the contact laws [1/tau] (not the default - late agglomerates grew larger with it, README Collision modes)."}
          fast_relax_passby: {type: boolean, default: false,
                              description: "Fast mode, with fast_relax_rate > 0 - also damp the bodies of a pass-by (they never touched) by the same rule; false - only after a contact."}
          freezing: {type: boolean, default: true,
                     description: "Paper mode - freeze quiescent distant agglomerates."}
          freeze_distance_factor: {type: number, minimum: 1, default: 3.0,
                                   description: "Freezing distance / larger extent [1]."}
          min_freeze_size: {type: integer, minimum: 1, default: 3,
                            description: "Smallest agglomerate that may freeze [particles]."}

  analysis:
    type: object
    additionalProperties: false
    default: {}
    description: Combination, fits, figures (physics spec, section 9).
    properties:
      seed:
        type: integer
        minimum: 0
        default: 2025
        description: Base seed of the bootstraps and of the subsampling in Fig. 2 [1].
      bootstrap:
        type: integer
        minimum: 0
        default: 1000
        description: Bootstrap resamples over populations for the errors of Table 2 [1].
      mean_size_times:
        type: integer
        minimum: 3
        default: 200
        description: Intervals of the time grid of <M>(t) from 0 to t_end_yr [1].
      paper_comparison:
        type: object
        additionalProperties: false
        default: {}
        description: Our results beside the paper's published numbers (results/paper_comparison.md).
        properties:
          t_early_yr:
            type: number
            exclusiveMinimum: 0
            default: 5.0
            description: End of the window of the early slope of <M>(t) - 2 = s t [yr].
      outcomes:
        type: object
        additionalProperties: false
        default: {}
        description: >
          Outcome maps and kernel tables (results/outcomes/kernel_sizes.csv,
          kernel_speed.csv): the probability of every outcome class per bin of the two
          partners' sizes and per bin of the collision speed, pooled over populations.
          Bins are half-open [lo, hi); edges strictly increasing.
        properties:
          size_bins:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            default: [1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384]
            description: >
              Edges of the bins of the larger (M_1) and the smaller (M_2) partner's size
              [particles]; events outside are left out of the size map.
          speed_bins_d_per_tau:
            type: array
            items: {type: number, minimum: 0}
            minItems: 2
            default: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6,
                      2.8, 3.0]
            description: >
              Edges of the bins of the free relative speed v [d/tau] (1 d/tau = 4.2 cm/s; two
              dimers: 1.11 d/tau); events without a speed (constant kernel) or outside are
              left out of the speed map.
          min_events:
            type: integer
            minimum: 1
            default: 10
            description: Bins with fewer events are hatched (open markers) in the figure [1].
      structure:
        type: object
        additionalProperties: false
        default: {}
        description: >
          Structure of the grown agglomerates (results/structure/structure_q~{q}.csv,
          fractal_q~{q}.csv, figures/structure.png): r_g, filling factor, coordination
          number and Coulomb binding energy of every agglomerate at every output time, and
          the fractal dimension D_f at every output time.
        properties:
          m_min:
            type: integer
            minimum: 2
            default: 4
            description: >
              Smallest agglomerate [particles] in the fit of M = k_f r_g^D_f and in the mean
              structure per time.
      convergence:
        type: object
        additionalProperties: false
        default: {}
        description: Fit of <M>(t) = <M>_inf - (<M>_inf - 2) exp(-t / t*).
        properties:
          t_min_yr:
            type: number
            minimum: 0
            default: 0.0
            description: Start of the fit window [yr].
          t_max_yr:
            type: [number, "null"]
            exclusiveMinimum: 0
            default: null
            description: End of the fit window [yr] (null - t_end_yr).
      asd:
        type: object
        additionalProperties: false
        default: {}
        description: >
          Fits of the agglomerate size distribution at t_end_yr: a power law over the head
          and exp(-M / M*) over the tail; the windows scale with the mean size <M>.
        properties:
          head_min:
            type: number
            minimum: 1
            default: 1
            description: Smallest size of the power-law fit [particles].
          head_max_mean_factor:
            type: number
            exclusiveMinimum: 0
            default: 2.0
            description: Largest size of the power-law fit, in units of <M>(t_end) [1].
          tail_min_mean_factor:
            type: number
            exclusiveMinimum: 0
            default: 3.0
            description: Start of the exponential tail fit, in units of <M>(t_end) [1].
          tail_method:
            enum: [mle, lsq]
            default: mle
            description: >
              Tail fit - maximum likelihood of a discrete exponential (mle) or least squares
              of ln p against M (lsq).
          min_tail_count:
            type: integer
            minimum: 2
            default: 10
            description: Fewest agglomerates in the tail for an M* fit [1].
      figures:
        type: object
        additionalProperties: false
        default: {}
        description: Figure settings.
        properties:
          dpi:
            type: integer
            minimum: 50
            default: 150
            description: Resolution of the PNG files [dots per inch].
          velocity_map:
            type: object
            additionalProperties: false
            default: {}
            description: Grid of Fig. 1.
            properties:
              tau_min_s: {type: number, exclusiveMinimum: 0, default: 1.0,
                          description: "Smallest stopping time [s]."}
              tau_max_s: {type: number, exclusiveMinimum: 0, default: 1.0e+7,
                          description: "Largest stopping time [s] (below t_L = 3.15e7 s)."}
              n: {type: integer, minimum: 2, default: 121,
                  description: "Grid points per axis [1]."}
          fig2_max_points:
            type: integer
            minimum: 1
            default: 900
            description: Collisions shown per charge in Fig. 2 (random subset) [1].
          fig2_reference_slopes:
            type: array
            items: {type: number}
            default: [0.5, 1.0]
            description: Exponents of the reference power laws in Fig. 2 [1].
