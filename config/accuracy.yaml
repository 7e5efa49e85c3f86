# The accuracy study (issue 5): run time against error.
#   snakemake accuracy --cores 2          (docs/accuracy.md)
# Every run is the paper's settings (`paper`) changed by one variant's `set`,
# compared with a reference run of the same case. Results: results/accuracy/.
# Read when a target of the study is asked for (never for the quick study) and
# checked against workflow/schemas/accuracy.schema.yaml; the study's keys sit
# under `accuracy:`.
accuracy:
  checkpoint_every: 2000      # steps; a killed run resumes from its last checkpoint

  # The paper's settings (MODEL.md defaults, spelled out); every run starts here.
  paper:
    phi: 0.25
    a: 3.5e-6                 # [m]
    H0: 1.0e+5                # [A/m]
    eta: 0.25                 # [Pa s]
    k_rep: 20.0
    cutoff: 8.0               # R_c in radii
    repulsion_cutoff: 0.0     # 0 = the whole cutoff
    contact: 2.2              # in radii
    dipole_model: mutual
    dipole_solver: jacobi
    dipole_iterations: 3
    dipole_tolerance: 0.0
    moment_init: cold
    repulsion_Q: contact
    dt: 5.0e-8                # [s]
    precision: float64
    backend: cpu
    seed: 0

  # Every run samples its metrics and keeps its snapshots on this grid [s]: a
  # multiple of every variant's dt (1.6e-6 s = 32 paper steps = 128 reference
  # steps); a variant with a larger dt samples every step.
  sample_every: 1.6e-6
  spans:                      # simulated time of a run [s]
    # Cut: 0.192 ms, not 0.5 ms (chain formation ~0.2 ms), for a 2-core machine.
    # 0.192 ms = 120 samples = 30 steps of the largest dt (6.4e-6 s).
    long: 1.92e-4
    short: 1.92e-5            # 384 paper steps: the short-time trajectory window
  trajectory_time: 1.92e-5    # [s] the short-time trajectory error is read here
  steady_fraction: 0.25       # steady value: mean over the last quarter of a long run

  # Cases: N and shear rate; `span` is the reference's (and the paper's) run length.
  cases:
    n1380_g0: {N: 1380, shear_rate: 0, span: long}
    n1380_g500: {N: 1380, shear_rate: 500, span: long}
    # Cut: at N = 10480 only 500 1/s, the short window (chains barely start),
    # and the paper's settings, dt_x16 and three candidates.
    n10480_g500: {N: 10480, shear_rate: 500, span: short}
    # The paper's convention (forces x 4 pi, issue 28): the design of the si cases with every
    # time divided by 13 (dt, samples, spans), as the quick study aligns its dt under paper:
    # the same steps over the same magnetic time. The datasets' time axis is 13 x the run's.
    p1380_g0: {N: 1380, shear_rate: 0, span: long, set: {force_convention: paper}, time_scale: 13}
    p1380_g500: {N: 1380, shear_rate: 500, span: long, set: {force_convention: paper}, time_scale: 13}

  reference_variant: reference
  cutoff_reference: cut10     # cutoff variants are also compared with this run
  seed_variants: [paper, seed1, seed2]   # the seed spread, at the paper's settings
  chaos_variant: perturbed    # the paper's settings from a perturbed initial state
  # variants drawn in the time-series figure, beside the reference, the paper and the seeds
  figure_variants: [fixed, warm1, dt_x16, dt_x64, x16_warm2, x32_warm2]

  # name: group (figure colour), set (changes to `paper`), runs (case: span),
  # optional perturb (rms random displacement of the initial state [a]).
  # Short runs give the trajectory error only; long runs also the statistics.
  variants:
    reference:
      group: reference
      # float64, dt = paper / 4, CG to a relative residual of 1e-10 (warm start:
      # the same converged moments with fewer products).
      set: {dt: 1.25e-8, dipole_solver: cg, dipole_tolerance: 1.0e-10, dipole_iterations: 1000, moment_init: warm}
      runs: {n1380_g0: long, n1380_g500: long, n10480_g500: short, p1380_g0: long, p1380_g500: long}
    ref_dt2:                  # the reference at twice its time step: is dt/4 converged?
      group: reference
      set: {dt: 2.5e-8, dipole_solver: cg, dipole_tolerance: 1.0e-10, dipole_iterations: 1000, moment_init: warm}
      runs: {n1380_g0: short, n1380_g500: short}
    paper:
      group: paper
      set: {}
      runs: {n1380_g0: long, n1380_g500: long, n10480_g500: short, p1380_g0: long, p1380_g500: long}
    seed1:
      group: seed
      set: {seed: 1}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    seed2:
      group: seed
      set: {seed: 2}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    perturbed:
      group: chaos
      set: {}
      perturb: 1.0e-6
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}

    # ---- the time step: 5e-8 s times 2 ... 128, the paper's dipoles
    dt_x2: {group: time step, set: {dt: 1.0e-7}, runs: {n1380_g0: long, n1380_g500: long}}
    dt_x4: {group: time step, set: {dt: 2.0e-7}, runs: {n1380_g0: long, n1380_g500: long}}
    dt_x8: {group: time step, set: {dt: 4.0e-7}, runs: {n1380_g0: long, n1380_g500: long}}
    dt_x16: {group: time step, set: {dt: 8.0e-7}, runs: {n1380_g0: long, n1380_g500: long, n10480_g500: short}}
    dt_x32: {group: time step, set: {dt: 1.6e-6}, runs: {n1380_g0: long, n1380_g500: long}}
    dt_x64: {group: time step, set: {dt: 3.2e-6}, runs: {n1380_g0: long, n1380_g500: long}}
    dt_x128: {group: time step, set: {dt: 6.4e-6}, runs: {n1380_g0: long, n1380_g500: long}}

    # ---- the time step with converged dipoles (CG 1e-10): the dt error alone
    cg_x1:
      group: time step, converged dipoles
      set: {dipole_solver: cg, dipole_tolerance: 1.0e-10, dipole_iterations: 1000, moment_init: warm}
      runs: {n1380_g0: short, n1380_g500: short}
    cg_x4:
      group: time step, converged dipoles
      set: {dt: 2.0e-7, dipole_solver: cg, dipole_tolerance: 1.0e-10, dipole_iterations: 1000, moment_init: warm}
      runs: {n1380_g0: short, n1380_g500: short}
    cg_x16:
      group: time step, converged dipoles
      set: {dt: 8.0e-7, dipole_solver: cg, dipole_tolerance: 1.0e-10, dipole_iterations: 1000, moment_init: warm}
      runs: {n1380_g0: short, n1380_g500: short}

    # ---- dipoles: fixed model, Jacobi sweeps from a cold or a warm start
    fixed: {group: dipoles, set: {dipole_model: fixed}, runs: {n1380_g0: long, n1380_g500: long}}
    cold1: {group: dipoles, set: {dipole_iterations: 1}, runs: {n1380_g0: long, n1380_g500: long}}
    cold2: {group: dipoles, set: {dipole_iterations: 2}, runs: {n1380_g0: short, n1380_g500: short}}
    cold5: {group: dipoles, set: {dipole_iterations: 5}, runs: {n1380_g0: short, n1380_g500: short}}
    warm1: {group: dipoles, set: {dipole_iterations: 1, moment_init: warm}, runs: {n1380_g0: long, n1380_g500: long}}
    warm2: {group: dipoles, set: {dipole_iterations: 2, moment_init: warm}, runs: {n1380_g0: short, n1380_g500: short}}
    warm3: {group: dipoles, set: {dipole_iterations: 3, moment_init: warm}, runs: {n1380_g0: long, n1380_g500: long}}
    warm5: {group: dipoles, set: {dipole_iterations: 5, moment_init: warm}, runs: {n1380_g0: short, n1380_g500: short}}

    # ---- dipole solvers beyond the paper: Jacobi to a tolerance, conjugate gradients
    jacobi_1e-4:
      group: dipole solver
      set: {dipole_tolerance: 1.0e-4, dipole_iterations: 1000}
      runs: {n1380_g0: short, n1380_g500: short}
    jacobi_1e-6:
      group: dipole solver
      set: {dipole_tolerance: 1.0e-6, dipole_iterations: 1000}
      runs: {n1380_g0: short, n1380_g500: short}
    cg_1e-4:
      group: dipole solver
      set: {dipole_solver: cg, dipole_tolerance: 1.0e-4, dipole_iterations: 1000}
      runs: {n1380_g0: short, n1380_g500: short}
    cg_1e-6:
      group: dipole solver
      set: {dipole_solver: cg, dipole_tolerance: 1.0e-6, dipole_iterations: 1000}
      runs: {n1380_g0: short, n1380_g500: short}
    cgwarm_1e-4:
      group: dipole solver
      set: {dipole_solver: cg, dipole_tolerance: 1.0e-4, dipole_iterations: 1000, moment_init: warm}
      runs: {n1380_g0: short, n1380_g500: short}

    # ---- the cutoff (the reference for this group is cut10); cut: long runs at 500 1/s only
    cut4: {group: cutoff, set: {cutoff: 4.0}, runs: {n1380_g0: short, n1380_g500: long}}
    cut5: {group: cutoff, set: {cutoff: 5.0}, runs: {n1380_g0: short, n1380_g500: long}}
    cut6: {group: cutoff, set: {cutoff: 6.0}, runs: {n1380_g0: short, n1380_g500: long}}
    cut10: {group: cutoff, set: {cutoff: 10.0}, runs: {n1380_g0: short, n1380_g500: long}}

    # ---- precision, and the work the core can skip
    float32: {group: precision, set: {precision: float32}, runs: {n1380_g0: short, n1380_g500: long}}
    rep361: {group: skip work, set: {repulsion_cutoff: 3.61}, runs: {n1380_g0: short, n1380_g500: short}}
    rep3: {group: skip work, set: {repulsion_cutoff: 3.0}, runs: {n1380_g0: short, n1380_g500: short}}

    # ---- combinations aimed at >= 10x cheaper than the paper
    x8_warm1:
      group: combined
      set: {dt: 4.0e-7, dipole_iterations: 1, moment_init: warm}
      runs: {n1380_g0: long, n1380_g500: long}
    x8_warm1_f2_r3:       # the quick study's settings with the far field (r > 3a) held 2 steps
      group: multirate
      set: {dt: 4.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 2, r_split: 3.0}
      runs: {n1380_g0: long, n1380_g500: long}
    x8_warm1_f2_r4:       # the quick study's settings with the far field (r > 4a) held 2 steps
      group: multirate
      set: {dt: 4.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 2, r_split: 4.0}
      runs: {n1380_g0: long, n1380_g500: long}
    x8_warm1_f4_r3:       # the quick study's settings with the far field (r > 3a) held 4 steps
      group: multirate
      set: {dt: 4.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 4, r_split: 3.0}
      runs: {n1380_g0: long, n1380_g500: long}
    x8_warm1_f4_r4:       # the quick study's settings with the far field (r > 4a) held 4 steps
      group: multirate
      set: {dt: 4.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 4, r_split: 4.0}
      runs: {n1380_g0: long, n1380_g500: long}
    x8_warm1_f8_r3:       # the quick study's settings with the far field (r > 3a) held 8 steps
      group: multirate
      set: {dt: 4.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 3.0}
      runs: {n1380_g0: long, n1380_g500: long}
    x8_warm1_f8_r4:       # the quick study's settings with the far field (r > 4a) held 8 steps
      group: multirate
      set: {dt: 4.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    x16_warm1:
      group: combined
      set: {dt: 8.0e-7, dipole_iterations: 1, moment_init: warm}
      runs: {n1380_g0: long, n1380_g500: long, n10480_g500: short}
    x16_warm2:
      group: combined
      set: {dt: 8.0e-7, dipole_iterations: 2, moment_init: warm}
      runs: {n1380_g0: long, n1380_g500: long, n10480_g500: short}
    x32_warm2:
      group: combined
      set: {dt: 1.6e-6, dipole_iterations: 2, moment_init: warm}
      runs: {n1380_g0: long, n1380_g500: long, n10480_g500: short}
    x16_cgwarm:
      group: combined
      set: {dt: 8.0e-7, dipole_solver: cg, dipole_tolerance: 1.0e-4, dipole_iterations: 1000, moment_init: warm}
      runs: {n1380_g0: long, n1380_g500: long}
    x16_warm2_rep361:
      group: combined
      set: {dt: 8.0e-7, dipole_iterations: 2, moment_init: warm, repulsion_cutoff: 3.61}
      runs: {n1380_g0: long, n1380_g500: long}
    x16_warm2_cut6:
      group: combined
      set: {dt: 8.0e-7, dipole_iterations: 2, moment_init: warm, cutoff: 6.0}
      runs: {n1380_g0: long, n1380_g500: long}
    x16_warm2_f32:
      group: combined
      set: {dt: 8.0e-7, dipole_iterations: 2, moment_init: warm, precision: float32}
      runs: {n1380_g0: long, n1380_g500: long}

    # ---- the Rosenbrock-W step with implicit contacts (time_scheme rosenbrock, issue 28): the
    # quick study's settings (1 warm sweep, far field beyond 4a held 8 steps) at 1-16x its dt
    # (4e-7 s; / 13 in the paper-convention cases), and its knobs at 8x
    ros_x1: {group: rosenbrock, set: {dt: 4.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock}, runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}}
    ros_x2: {group: rosenbrock, set: {dt: 8.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock}, runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}}
    ros_x4: {group: rosenbrock, set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock}, runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long, n10480_g500: short}}
    ros_x8: {group: rosenbrock, set: {dt: 3.2e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock}, runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long, n10480_g500: short}}
    ros_x12: {group: rosenbrock, set: {dt: 4.8e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock}, runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}}
    ros_x16: {group: rosenbrock, set: {dt: 6.4e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock}, runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}}
    ros_x8_warm2: {group: rosenbrock, set: {dt: 3.2e-6, dipole_iterations: 2, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock}, runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long, n10480_g500: short}}
    ros_x16_warm2: {group: rosenbrock, set: {dt: 6.4e-6, dipole_iterations: 2, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock}, runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}}
    ros_x8_f4:
      group: rosenbrock
      set: {dt: 3.2e-6, dipole_iterations: 1, moment_init: warm, far_every: 4, r_split: 4.0, time_scheme: rosenbrock}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x8_f1:
      group: rosenbrock
      set: {dt: 3.2e-6, dipole_iterations: 1, moment_init: warm, time_scheme: rosenbrock}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x8_tol1e-3:
      group: rosenbrock
      set: {dt: 3.2e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, implicit_tolerance: 1.0e-3}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x8_tol1e-6:
      group: rosenbrock
      set: {dt: 3.2e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, implicit_tolerance: 1.0e-6}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x8_tol1e-2:
      group: rosenbrock
      set: {dt: 3.2e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, implicit_tolerance: 1.0e-2}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x4_tol1e-2:
      group: rosenbrock
      set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, implicit_tolerance: 1.0e-2}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x4_tol1e-3:
      group: rosenbrock
      set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, implicit_tolerance: 1.0e-3}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x4_f4:
      group: rosenbrock
      set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, far_every: 4, r_split: 4.0, time_scheme: rosenbrock}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x4_f2:
      group: rosenbrock
      set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, far_every: 2, r_split: 4.0, time_scheme: rosenbrock}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x4_f1:
      group: rosenbrock
      set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, time_scheme: rosenbrock}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x4_f4_tol1e-2:
      group: rosenbrock
      set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, far_every: 4, r_split: 4.0, time_scheme: rosenbrock, implicit_tolerance: 1.0e-2}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x2_tol1e-2:
      group: rosenbrock
      set: {dt: 8.0e-7, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, implicit_tolerance: 1.0e-2}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x8_f2:
      group: rosenbrock
      set: {dt: 3.2e-6, dipole_iterations: 1, moment_init: warm, far_every: 2, r_split: 4.0, time_scheme: rosenbrock}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x4_tol1e-2_f32:     # the quick study's settings (config/config.yaml)
      group: rosenbrock
      set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, implicit_tolerance: 1.0e-2, skin: 1.0, precision: float32}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long, n10480_g500: short}
    ros_x8_f32:
      group: rosenbrock
      set: {dt: 3.2e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, precision: float32}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}
    ros_x4_f32:
      group: rosenbrock
      set: {dt: 1.6e-6, dipole_iterations: 1, moment_init: warm, far_every: 8, r_split: 4.0, time_scheme: rosenbrock, precision: float32}
      runs: {n1380_g0: long, n1380_g500: long, p1380_g0: long, p1380_g500: long}

  # Seconds per step: every variant timed on one thread, on a chained state
  # (the final frame of the paper's run of the case named here), the repeats of
  # all variants interleaved so that a change in the machine's load hits them alike.
  timing:
    warmup: 3                 # untimed steps
    repeats: 9
    # case: timed steps per repeat. A variant is timed at each N it runs at, on
    # the final frame of the paper's run of the case named here for that N.
    states:
      n1380_g500: 10
      n10480_g500: 3

  # The dipole solvers on fixed states: moments and forces against converged ones.
  solvers:
    converged: {dipole_solver: cg, dipole_tolerance: 1.0e-12, dipole_iterations: 5000}
    repeats: 5                # timed evaluations per setting (median)
    settings:
      fixed: {dipole_model: fixed}
      jacobi1: {dipole_iterations: 1}
      jacobi2: {dipole_iterations: 2}
      jacobi3: {dipole_iterations: 3}
      jacobi5: {dipole_iterations: 5}
      jacobi10: {dipole_iterations: 10}
      jacobi_1e-3: {dipole_tolerance: 1.0e-3, dipole_iterations: 5000}
      jacobi_1e-4: {dipole_tolerance: 1.0e-4, dipole_iterations: 5000}
      jacobi_1e-6: {dipole_tolerance: 1.0e-6, dipole_iterations: 5000}
      jacobi_1e-10: {dipole_tolerance: 1.0e-10, dipole_iterations: 5000}
      cg_1e-3: {dipole_solver: cg, dipole_tolerance: 1.0e-3, dipole_iterations: 5000}
      cg_1e-4: {dipole_solver: cg, dipole_tolerance: 1.0e-4, dipole_iterations: 5000}
      cg_1e-6: {dipole_solver: cg, dipole_tolerance: 1.0e-6, dipole_iterations: 5000}
      cg_1e-10: {dipole_solver: cg, dipole_tolerance: 1.0e-10, dipole_iterations: 5000}
    # states: the random initial state of a case, or the final frame of a case's paper run
    states:
      n1380_initial: {case: n1380_g500, frame: initial}
      n1380_g0_final: {case: n1380_g0, frame: final}
      n1380_g500_final: {case: n1380_g500, frame: final}
