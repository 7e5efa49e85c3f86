# The stability study (issue 5): the largest stable time step of each setting,
# and the spectral radius of the mutual-dipole iteration on chain states and
# close-packed clusters.
#   snakemake stability --cores 2          (docs/stability.md)
# Read when a target of the study is asked for (never for the quick study) and
# checked against workflow/schemas/stability.schema.yaml; the study's keys sit
# under `stability:`.
stability:
  checkpoint_every: 200       # steps of the chain-forming runs; a killed run resumes from here

  # The paper's physics; every run starts here (N = 1380, the paper's smallest system).
  base:
    N: 1380
    phi: 0.25
    a: 3.5e-6                 # [m]
    H0: 1.0e+5                # [A/m]
    eta: 0.25                 # [Pa s]
    cutoff: 8.0               # R_c in radii
    repulsion_cutoff: 0.0
    contact: 2.2
    dipole_solver: jacobi
    dipole_tolerance: 0.0
    repulsion_Q: contact
    backend: cpu
    seed: 0

  # The stability map: the Cartesian product; each key a directory level. A
  # key holds a list of values of that simcore parameter, or named presets
  # (name: {parameter: value, ...}) that set several parameters together.
  settings:
    precision: [float32, float64]
    dipoles:
      fixed: {dipole_model: fixed}
      mutual3: {dipole_model: mutual, dipole_iterations: 3, moment_init: cold}   # the paper's
      # the accuracy study's cheapest setting within 1% (results/accuracy/CONCLUSION.md)
      warm2: {dipole_model: mutual, dipole_iterations: 2, moment_init: warm}
    k_rep: [12.0, 20.0]
    shear_rate: [0, 500, 2000]      # [1/s]

  # Bisection on dt. A trial is stable when it runs t_end without a
  # SimulationError (r < a, non-finite values, diverging sweeps), every sample
  # and snapshot is finite, and every pair keeps r / 2a >= min_gap in every
  # checked snapshot (every step, or `frames` evenly spaced snapshots).
  search:
    t_end: 2.0e-4             # [s] chain formation takes ~0.2 ms
    dt_start: 8.0e-7          # [s] the first trial; doubled or halved to a bracket
    dt_min: 1.0e-8            # [s] below this a setting is reported as unstable everywhere
    dt_max: 1.0e-4            # [s] above this the search stops (a lower bound)
    bisections: 4             # geometric bisections of the bracket: 2^(1/16), 4.4%
    min_gap: 0.9              # smallest allowed min r_ij / 2a
    frames: 400               # most snapshots checked per trial

  # The time schemes (issue 28): Heun's explicit step against the Rosenbrock-W step with
  # implicit contacts, under both force conventions, at the quick study's settings
  # (config/config.yaml `fixed`); dt in multiples of the quick study's step, aligned to the
  # convention (4e-7 s under si, 4e-7 s / 13 under paper), up to 32x.
  schemes:
    fixed: {precision: float32, k_rep: 20.0, dipole_model: mutual, dipole_iterations: 1, moment_init: warm,
            far_every: 8, r_split: 4.0, skin: 1.0, implicit_tolerance: 1.0e-2}
    settings:
      time_scheme: [heun, rosenbrock]
      force_convention: [si, paper]
      shear_rate: [0, 500, 2000]      # [1/s]
    search:
      t_end: 2.0e-4
      dt_unit: 4.0e-7         # [s] the quick study's time step under si
      dt_start: 1.0           # [units]
      dt_min: 0.125
      dt_max: 32.0
      bisections: 3           # 2^(1/8): 9%
      min_gap: 0.9
      frames: 400

  spectral:
    # short chain-forming runs, the paper's physics (mutual, 3 sweeps, k = 20,
    # float64) at dt = 4e-7 s, below every stable dt of the map
    dt: 4.0e-7                # [s]
    t_end: 2.0e-4             # [s]
    chain_states:
      n1380_g0: {N: 1380, shear_rate: 0}
      n1380_g500: {N: 1380, shear_rate: 500}
      n1380_g2000: {N: 1380, shear_rate: 2000}
      n10480_g500: {N: 10480, shear_rate: 500}
    # the quick study's final state (its t_end): an input of the spectral rule
    quick_final_state: results/quick/n10480/final_state.nc
    # close-packed clusters of touching spheres (nearest centres 2a apart):
    # a straight chain of `size` spheres along the field, or the lattice sites
    # within `radius` [a] of a site
    clusters:
      chain10: {lattice: chain, size: 10}
      chain40: {lattice: chain, size: 40}
      fcc13: {lattice: fcc, radius: 2.0}
      fcc_r4: {lattice: fcc, radius: 4.0}
      fcc_r6: {lattice: fcc, radius: 6.0}
      hcp_r6: {lattice: hcp, radius: 6.0}
      bct_r6: {lattice: bct, radius: 6.0}
      sc_r6: {lattice: sc, radius: 6.0}
    # the run-time guard on each state: Jacobi sweeps to 1e-10 (at most this
    # many), and CG to 1e-10
    sweeps: 500
