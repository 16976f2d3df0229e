# Tiny configuration for CI and quick checks: a few tens of dimers over a few simulated
# years with the DEM backend (well under a minute per population).  Only the `kmc` section
# is read by `python -m pyhybrid evolve`; see README (Configuration) for every key.
kmc:
  seed: 1
  charges: [0.9, 1.0, 1.1]
  populations: 2
  n_dimers: 40             # N_A,init
  t_end_yr: 3.0            # [yr], 1 yr = 1.33e10 tau
  output_times_yr: 6       # six equally spaced times up to t_end_yr
  relative_velocity: oc07_intermediate
  backend: dem
  checkpoint_every_collisions: 20
  checkpoint_every_seconds: 60.0
