# Default laptop run (`make reproduce` or `snakemake --cores 2`): all three charges of the
# paper, 14 populations of 50 dimers each, evolved to 50 yr with the fast collision mode
# (its populations cannot be told from the paper's method's, README "Collision modes"; set
# `collision_mode: paper` for the paper's method itself): 39 minutes on 2 cores of an AVX2
# machine (38 min 48 s measured with today's defaults, see the README).  It shows the growth
# of the mean size and of the size distribution, the collision statistics, the outcome maps,
# the structure of the grown agglomerates and the whole analysis chain; it is too short and
# too small to reach the stationary state (the paper's t* = 25-100 yr) or to resolve the
# exponential tail well, so its Table 2 is not a reproduction.  The paper's scale is
# config/paper.yaml (a cluster).
# Every key, with units and defaults: config/schema/config.schema.yaml.
results: results
kmc:
  seed: 1
  charges: [0.9, 1.0, 1.1]
  populations: 14
  n_dimers: 50             # N_A,init
  t_end_yr: 50.0           # [yr], 1 yr = 1.33e10 tau
  output_times_yr: 100     # every 0.5 yr
  relative_velocity: oc07_intermediate
  backend: dem
  collision_mode: fast     # populations equivalent to `paper` (README "Collision modes")
  checkpoint_every_collisions: 200
  checkpoint_every_seconds: 120.0
analysis:
  seed: 2025
  bootstrap: 1000          # resamples over populations
  mean_size_times: 500     # <M>(t) every 0.1 yr
  paper_comparison:
    t_early_yr: 5.0        # [yr] window of the early slope
  outcomes:                # outcome maps and kernel tables, bins [lo, hi)
    size_bins: [1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384]  # [particles]
    speed_bins_d_per_tau: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4,
                           2.6, 2.8, 3.0]  # [d/tau]
    min_events: 10         # fewer events per bin: hatched in the figure
  structure:               # structure of the grown agglomerates (README "Structure")
    m_min: 4               # smallest agglomerate [particles] in the fractal fit
  convergence:
    t_min_yr: 0.0
    t_max_yr: null
  asd:
    head_min: 1
    head_max_mean_factor: 2.0
    tail_min_mean_factor: 3.0
    tail_method: mle
    min_tail_count: 10
