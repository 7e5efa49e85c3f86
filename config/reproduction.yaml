# The reproduction study: do the paper's forces carry no 1/(4 pi)?
# simcore's force_convention: si (docs/MODEL.md) or paper (every magnetic and
# contact force x 4 pi, moments and field unchanged). Every grid is an
# ordinary study of the main pipeline, results/reproduction/<grid>/ (the
# simulate and aggregate rules, the paper's Figs. 4-9), with force_convention
# as a sweep dimension; the verdict, from every grid's summary.nc and
# timeseries.nc: results/reproduction/REPRODUCTION.md and verdict.csv.
#   snakemake reproduction --cores 2          (hours; N = 103100 starts first)
# Read when a reproduction target is asked for, checked against
# workflow/schemas/reproduction.schema.yaml, every grid against the main study
# schema (config.schema.yaml); the keys sit under `reproduction:`.
reproduction:
  # The quick study's settings (config/config.yaml `fixed`: the Rosenbrock-W step at
  # 1.6e-6 s, one warm-started sweep, the far field held 8 steps beyond 4a, the stage
  # solves to 1e-2, float32 pair arithmetic, skin 1a) over the paper's 2 ms, the topology recorded (the verdict
  # reads L under both readings and the load paths). Every run is this with its grid's
  # point (and its grid's `set`).
  base:
    N: 1380
    phi: 0.25
    a: 3.5e-6                 # [m]
    H0: 1.0e+5                # [A/m]
    eta: 0.25                 # [Pa s]
    k_rep: 20.0
    cutoff: 8.0               # R_c in radii
    contact: 2.2              # in radii
    dipole_model: mutual
    repulsion_Q: contact
    time_scheme: rosenbrock
    dt: 1.6e-6                # [s] the reference time step, scaled per run (below)
    implicit_tolerance: 1.0e-2
    skin: 1.0                 # [a] fewer list rebuilds at the larger step
    moment_init: warm
    dipole_iterations: 1
    far_every: 8              # steps between far-field evaluations (kept in steps when dt is scaled)
    r_split: 4.0              # in radii
    t_end: 2.0e-3             # [s] the span of the paper's figures
    seed: 0
    precision: float32        # the pair arithmetic (positions and the stages: float64); the profile sets the backend
    metrics_every: 2          # at the reference dt: one sample every 3.2 us (kept per run)
    topology: "on"
    checkpoint_every: 500     # steps: a killed run resumes from its last checkpoint

  # Time step per run: simcore.model.timescales.aligned_dt(run, base), as the
  # sensitivity study scales it: force_convention paper makes every force 4 pi
  # larger, so dt = 1.6e-6 s / 13 and metrics_every = 13 x 2 (every run samples
  # every 3.2 us).
  scale_dt: true
  snapshots: first_last
  steady_fraction: 0.5
  figures: [fig4, fig5, fig6, fig7, fig8, fig9]

  # grid -> its sweep (a directory level and a dataset dimension per key, as
  # a study's sweep), the shear rates of config/paper.yaml; `set`: parameters of
  # this grid on top of `base`; `scale_dt`: this grid's own; `min_strain`: run
  # every rate to at least this strain (t_end = max(2 ms, min_strain / rate));
  # `continues`: each run continues that grid's run of the same point instead
  # of recomputing it; `role`: how the verdict reads the grid; `priority`:
  # Snakemake's, higher first.
  grids:
    n1380:
      sweep: {N: [1380], shear_rate: [50, 100, 200, 500, 1000], force_convention: [si, paper], seed: [0, 1, 2]}
    n10480:
      sweep: {N: [10480], shear_rate: [50, 100, 200, 500, 1000], force_convention: [si, paper], seed: [0]}
    # a strain of 2 at every rate (40 ms at 50 1/s), from the 2 ms runs of n1380
    strain:
      sweep: {N: [1380], shear_rate: [50, 100, 200, 500, 1000], force_convention: [si, paper], seed: [0]}
      min_strain: 2.0
      continues: n1380
    # The referee's tests. The paper's own method: its dt for both conventions (no
    # scaling), 3 cold sweeps, every pair every step, Heun's step, a sample every 1 us.
    method1380:
      sweep: {N: [1380], shear_rate: [50, 500], force_convention: [si, paper], seed: [0, 1, 2]}
      set: {time_scheme: heun, dt: 5.0e-8, dipole_iterations: 3, moment_init: cold, far_every: 1, skin: 0.5, precision: float64,
            metrics_every: 20}
      scale_dt: false
      role: method
    method10480:
      sweep: {N: [10480], shear_rate: [500], force_convention: [si, paper], seed: [0]}
      set: {time_scheme: heun, dt: 5.0e-8, dipole_iterations: 3, moment_init: cold, far_every: 1, skin: 0.5, precision: float64,
            metrics_every: 20}
      scale_dt: false
      role: method
      priority: -5
    # The formation time without a reference time: at rest and at 500 1/s, both
    # conventions, three seeds, a sample every 1 us (dt 2.5e-7 s for both: 8x the quick
    # step under paper, a sixth of it under si).
    formation:
      sweep: {N: [10480], shear_rate: [0, 500], force_convention: [si, paper], seed: [0, 1, 2]}
      set: {dt: 2.5e-7, metrics_every: 4}
      scale_dt: false
      role: formation
    # the largest system, both conventions: first, on one core, while the other core
    # runs the smaller grids (its paper run is the longest single job)
    n103100:
      sweep: {N: [103100], shear_rate: [500], force_convention: [si, paper], seed: [0]}
      role: large
      priority: 5
