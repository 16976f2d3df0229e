# The paper's full run (section 3 of the paper): 3 charges x 56 populations of 500 neutral
# dimers each, evolved to 98 yr with the fast collision mode (the paper's outcome statistics,
# README "Collision modes"; `collision_mode: paper` is the paper's method, whose runtime was
# up to two weeks per population).  168 evolve jobs: run it on a cluster,
#   snakemake --configfile config/paper.yaml --workflow-profile profiles/slurm
# Merged over config/config.yaml, so it sets every key that file sets.
results: results
kmc:
  seed: 1
  charges: [0.9, 1.0, 1.1]
  populations: 56
  n_dimers: 500            # N_A,init
  t_end_yr: 98.0           # [yr]
  output_times_yr: 49      # every 2 yr
  relative_velocity: oc07_intermediate
  backend: dem
  collision_mode: fast     # statistically equivalent to `paper` (README "Collision modes")
  checkpoint_every_collisions: 1000
  checkpoint_every_seconds: 600.0
analysis:
  seed: 2025
  bootstrap: 1000
  mean_size_times: 490     # <M>(t) every 0.2 yr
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
