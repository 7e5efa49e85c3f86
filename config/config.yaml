# The quick study: N = 1380 and 10480 at four shear rates, the paper's physics
# over a shorter time span. `snakemake --cores 2` runs it (docs/pipeline.md).
study: quick

sweep:
  N: [1380, 10480]
  shear_rate: [100, 200, 500, 1000]   # [1/s]

fixed:
  # The paper's physics (MODEL.md defaults, spelled out).
  phi: 0.25
  a: 3.5e-6                 # [m]
  H0: 1.0e+5                # [A/m]
  eta: 0.25                 # [Pa s]
  k_rep: 20.0
  cutoff: 8.0               # R_c in radii
  contact: 2.2              # in radii
  dipole_model: mutual
  dipole_iterations: 3
  repulsion_Q: contact
  dt: 5.0e-8                # [s], the paper's time step
  # Departure from the paper: 0.2 ms instead of 2 ms, long enough for chain
  # formation (~0.2 ms at 100 kA/m) and the first stress response, short enough
  # for a 2-core laptop.
  # TODO(accuracy study): justify t_end (and any coarser dt) by the accuracy study.
  t_end: 2.0e-4             # [s]
  seed: 0
  backend: cpu
  precision: auto           # float64 on cpu
  metrics_every: 100        # one sample every 5 us

snapshots: first_last       # frames at step 0 and the last step (Fig. 3)
steady_fraction: 0.5        # steady values: mean over the last half of each run

bench:                      # Table 1: dedicated short timing jobs
  N: [1380, 10480]
  steps: 20
  repeats: 5
  backend: cpu
