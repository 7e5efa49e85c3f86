# The quick study: N = 1380 and 10480 at four shear rates, the paper's model
# with the time step and dipole sweeps the accuracy study chose, over the paper's 2 ms.
# `snakemake --cores 2` runs it (docs/pipeline.md).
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
  repulsion_Q: contact
  # Departures from the paper, chosen by the accuracy study
  # (results/accuracy/CONCLUSION.md, table.md): an 8x longer time step and one
  # warm-started Jacobi sweep per evaluation (the paper: dt = 5e-8 s, 3 cold
  # sweeps). Variant x8_warm1 there: 8.9x cheaper per simulated time than the
  # paper's settings and within 0.31 % of the reference (float64, dt = 1.25e-8 s,
  # CG-converged dipoles) on every steady figure metric, where the paper's
  # settings themselves are off by up to 11 % (L/L0, the 3 cold sweeps leave
  # ~3 % error in the moments). dt = 4e-7 s is 4x below the smallest unstable
  # step found (1.6e-6 s).
  dt: 4.0e-7                # [s]
  moment_init: warm
  dipole_iterations: 1
  # Departure: the multirate far field (docs/MODEL.md), variant x8_warm1_f8_r4 of
  # results/accuracy/multirate.md: pairs beyond 4a held for 8 steps. Within
  # 0.80 % of the reference on every steady metric (x8_warm1 alone: 0.31 %),
  # time-series error 2.3 % (4.4 %), 3.1x cheaper per step at N = 10480.
  far_every: 8
  r_split: 4.0              # in radii
  # The paper's span, 2 ms: chain formation (~0.2 ms at 100 kA/m) and a strain
  # of 0.2-2.
  t_end: 2.0e-3             # [s]
  seed: 0
  # No backend: the profile sets it (docs/pipeline.md "Profiles"); the run
  # file records the one each run took.
  precision: auto           # float64 on the CPU, float32 on CUDA
  metrics_every: 10         # one sample every 4 us
  checkpoint_every: 500     # steps: a killed run resumes from its last checkpoint

snapshots: first_last       # frames at step 0 and the last step (Fig. 3)
steady_fraction: 0.5        # steady values: mean over the last half of each run

bench:                      # Table 1: dedicated short timing jobs
  N: [1380, 10480]
  steps: 20
  repeats: 5
  backend: cpu
