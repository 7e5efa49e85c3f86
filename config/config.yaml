# The quick study: the paper's model (force_convention paper, every magnetic and contact
# force x 4 pi) beside SI, at the paper's shear rates, over the paper's 2 ms, on the
# Rosenbrock-W step with implicit contacts. `snakemake --cores 2` runs it
# (docs/config.md, "Grids") and writes results/quick/REPRODUCTION.md, the verdict of this grid.
# The full grid (N = 10480 at every rate, a strain of 2, N = 103100, the referee's
# tests): `snakemake reproduction` (config/reproduction.yaml).
study: quick

# Two grids: N = 1380 at the five rates with two seeds, and N = 10480 at 500 1/s
# (Figs. 5, 7 and 9 need two N). The 10-minute budget on a 2-core Zen 3 sets the grid:
# with three seeds at N = 1380 the command took 11 min 01 s from a cold cache.
grids:
  n10480:
    sweep: {N: [10480], shear_rate: [500], force_convention: [si, paper], seed: [0]}
    priority: 10            # the longest runs first
  n1380:
    sweep: {N: [1380], shear_rate: [50, 100, 200, 500, 1000], force_convention: [si, paper], seed: [0, 1]}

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
  # Departures from the paper, chosen by the accuracy study (results/accuracy/CONCLUSION.md):
  # the Rosenbrock-W step with the contact stiffness implicit (docs/MODEL.md) at 4x the
  # earlier quick step of 4e-7 s (under paper / 13: scale_dt below), one warm-started
  # Jacobi sweep per evaluation, the far field beyond 4a held 8 steps, the stage solves
  # to a relative residual of 1e-2, the pair arithmetic in float32 (the accuracy study's
  # ros_x4_tol1e-2_f32), and a Verlet skin of 1a (fewer rebuilds at the larger step).
  time_scheme: rosenbrock
  dt: 1.6e-6                # [s] under si; 1.6e-6 / 13 s under paper
  implicit_tolerance: 1.0e-2
  moment_init: warm
  dipole_iterations: 1
  far_every: 8
  r_split: 4.0              # in radii
  t_end: 2.0e-3             # [s] the span of the paper's figures
  seed: 0
  # No backend: the profile sets it (docs/profiles.md); the run
  # file records the one each run took.
  precision: float32        # the pair arithmetic; positions and the stages are float64
  skin: 1.0                 # [a]
  metrics_every: 2          # one sample every 3.2 us (26 steps under paper)
  topology: "on"            # the verdict reads L under both readings and the load paths
  checkpoint_every: 500     # steps: a killed run resumes from its last checkpoint

# dt and metrics_every scaled with the force convention (simcore.model.timescales.aligned_dt):
# dt / 13 and metrics_every x 13 under paper, so that both sample at the same times.
scale_dt: true
figures: [fig3, fig4, fig5, fig6, fig7, fig8, fig9]
snapshots: first_last       # frames at step 0 and the last step (Fig. 3)
steady_fraction: 0.5        # steady values: mean over the last half of each run

bench:                      # Table 1: dedicated short timing jobs
  N: [1380, 10480]
  steps: 20
  repeats: 5
  backend: cpu
  # float32 pair arithmetic, as the paper's GTX 480 ran and as the runs above use: the
  # timing jobs then load the runs' compiled kernels instead of compiling float64 ones
  precision: float32
