# The sensitivity study (issue 14): one sub-study per knob around the paper's
# point, each an ordinary study of the main pipeline (the simulate and
# aggregate rules, results/sensitivity/<knob>/) with the knob as a sweep
# dimension.
#   snakemake sensitivity --cores 2          (docs/sensitivity.md, "In the pipeline")
# Read when a target of the study is asked for (never for the quick study) and
# checked against workflow/schemas/sensitivity.schema.yaml, then every
# sub-study against the main study schema (config.schema.yaml); the keys sit
# under `sensitivity:`.
sensitivity:

  # The paper's point (N = 1380, 500 1/s) with the quick study's settings
  # (config/config.yaml: dt 4e-7 s, one warm-started sweep, the far field
  # refreshed every 8 steps beyond 4a) over the paper's 2 ms. Every run is
  # this, with one knob changed.
  base:
    N: 1380
    shear_rate: 500.0         # [1/s]
    phi: 0.25
    a: 3.5e-6                 # [m]
    H0: 1.0e+5                # [A/m]
    eta: 0.25                 # [Pa s]
    k_rep: 20.0
    cutoff: 8.0               # R_c in radii
    contact: 2.2              # in radii
    dipole_model: mutual
    repulsion_Q: contact
    dt: 4.0e-7                # [s] the reference time step, scaled per run (below)
    moment_init: warm
    dipole_iterations: 1
    far_every: 8              # steps between far-field evaluations (kept in steps when dt is scaled)
    r_split: 4.0              # near/far split in radii
    t_end: 2.0e-3             # [s] the paper's span
    precision: auto           # float64 on the CPU, float32 on CUDA; the profile sets the backend
    metrics_every: 10         # at the reference dt: one sample every 4 us (kept per run)
    checkpoint_every: 500     # steps: a killed run resumes from its last checkpoint

  # The seed-to-seed spread at the paper's point: the `base` sub-study
  # (sweep: seed). A knob's run at the base values is the base run itself.
  base_seeds: [0, 1, 2, 3]

  # Time step per run: simcore.model.timescales.aligned_dt(run, base) = base dt / n,
  # n = ceil(tau_c(base) / tau_c(run)), tau_c = t0 / (k_rep q) the contact
  # relaxation time (t0 = C_d a / F0 ~ eta / H0^2, q = 4 pi for paper_eq15):
  # H0 = 4e5 A/m -> n = 16, k_rep = 30 -> 2, paper_eq15 -> 13; metrics_every
  # = n x 10, so that every run samples every 4 us.
  scale_dt: true

  # knob -> the sweep of its sub-study (results/sensitivity/<name>/):
  # `values` of the simcore parameter `parameter` (default: the name), over
  # `seeds`, with `set` changing other base parameters (the N = 10480 checks).
  knobs:
    H0: {values: [2.5e+4, 5.0e+4, 1.0e+5, 2.0e+5, 4.0e+5], seeds: [0, 1, 2]}   # [A/m]
    phi: {values: [0.10, 0.15, 0.25, 0.35], seeds: [0, 1]}
    a: {values: [1.75e-6, 3.5e-6, 7.0e-6], seeds: [0, 1]}              # [m]
    k_rep: {values: [12.0, 20.0, 30.0], seeds: [0, 1]}
    dipole_model: {values: [fixed, mutual], seeds: [0, 1]}
    repulsion_Q: {values: [contact, paper_eq15], seeds: [0]}
    cutoff: {values: [6.0, 8.0, 10.0, 12.0], seeds: [0, 1]}           # in radii
    # the checks at N = 10480 of the knobs that move the stress
    H0_N10480: {parameter: H0, values: [2.5e+4, 5.0e+4, 1.0e+5, 2.0e+5, 4.0e+5], seeds: [0], set: {N: 10480}}
    phi_N10480: {parameter: phi, values: [0.10, 0.25, 0.35], seeds: [0], set: {N: 10480}}
    dipole_model_N10480: {parameter: dipole_model, values: [fixed, mutual], seeds: [0], set: {N: 10480}}

  # The largest stable dt of the base with each repulsion_Q (bisection of the
  # stability study, its search function and rule script): where paper_eq15 is
  # stable, measured, against the dt the scaling gives it.
  stability:
    settings:
      repulsion_Q: [contact, paper_eq15]
    search:
      t_end: 1.0e-4           # [s]
      dt_start: 1.0e-7        # [s]
      dt_min: 1.0e-9          # [s]
      dt_max: 1.0e-5          # [s]
      bisections: 2           # 2^(1/4): 19 %
      min_gap: 0.9
      frames: 200

  # Fits of steady and peak stress ~ knob^exponent (least squares on the logs
  # of every run of the sub-study).
  fits: [H0, phi]

  paper_peak_stress: 6.0e+3   # [Pa] Fig. 8 of the paper
  snapshots: first_last
  steady_fraction: 0.5
