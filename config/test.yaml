# Tiny configuration for CI and quick checks of the whole workflow: 3 charges x 2
# populations of 20 dimers over 2 simulated years with the DEM core (a few seconds per
# population; the whole workflow well under a minute on 2 cores).  The numbers mean
# nothing physically.  With --configfile this file is merged over config/config.yaml, so it
# sets every key that config.yaml sets.  Every key: config/schema/config.schema.yaml.
results: results
kmc:
  seed: 1
  charges: [0.9, 1.0, 1.1]
  populations: 2
  n_dimers: 20             # N_A,init
  t_end_yr: 2.0            # [yr], 1 yr = 1.33e10 tau
  output_times_yr: 4       # four equally spaced times up to t_end_yr
  relative_velocity: oc07_intermediate
  backend: dem
  collision_mode: fast     # statistically equivalent to `paper` (README "Collision modes")
  checkpoint_every_collisions: 20
  checkpoint_every_seconds: 60.0
analysis:
  seed: 2025
  bootstrap: 50            # resamples over populations (few: 2 populations)
  mean_size_times: 40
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
    min_tail_count: 3
