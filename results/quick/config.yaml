study: quick
sweep:
  N:
  - 1380
  - 10480
  shear_rate:
  - 100
  - 200
  - 500
  - 1000
fixed:
  phi: 0.25
  a: 3.5e-06
  H0: 100000.0
  eta: 0.25
  k_rep: 20.0
  cutoff: 8.0
  contact: 2.2
  dipole_model: mutual
  repulsion_Q: contact
  dt: 4.0e-07
  moment_init: warm
  dipole_iterations: 1
  far_every: 8
  r_split: 4.0
  t_end: 0.002
  seed: 0
  precision: auto
  metrics_every: 10
  checkpoint_every: 500
snapshots: first_last
steady_fraction: 0.5
bench:
  N:
  - 1380
  - 10480
  steps: 20
  repeats: 5
  backend: cpu
  precision: null
backend: auto
