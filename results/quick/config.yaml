study: quick
grids:
  n10480:
    sweep:
      N:
      - 10480
      shear_rate:
      - 500
      force_convention:
      - si
      - paper
      seed:
      - 0
    priority: 10
  n1380:
    sweep:
      N:
      - 1380
      shear_rate:
      - 50
      - 100
      - 200
      - 500
      - 1000
      force_convention:
      - si
      - paper
      seed:
      - 0
      - 1
    priority: 0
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
  time_scheme: rosenbrock
  dt: 1.6e-06
  implicit_tolerance: 0.01
  moment_init: warm
  dipole_iterations: 1
  far_every: 8
  r_split: 4.0
  t_end: 0.002
  seed: 0
  precision: float32
  skin: 1.0
  metrics_every: 2
  topology: 'on'
  checkpoint_every: 500
scale_dt: true
figures:
- fig3
- fig4
- fig5
- fig6
- fig7
- fig8
- fig9
snapshots: first_last
steady_fraction: 0.5
bench:
  N:
  - 1380
  - 10480
  steps: 20
  repeats: 5
  backend: cpu
  precision: float32
sweep: {}
backend: auto
