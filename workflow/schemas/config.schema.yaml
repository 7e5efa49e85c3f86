$schema: "https://json-schema.org/draft/2020-12/schema"
title: MR-fluid study configuration
description: >
  One study: a grid of simcore runs (the Cartesian product of `sweep`, with
  `fixed` setting the other model parameters), the aggregated datasets, the
  figures and Table 1. Model parameter names, meanings, units and defaults are
  those of simcore (simcore/params.py SPEC, docs MODEL.md); SI units
  throughout. A parameter named in neither `sweep` nor `fixed` takes simcore's
  default, listed here under $defs/param (simcore checks every value).
type: object
additionalProperties: false
properties:
  study:
    type: string
    pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"
    default: quick
    description: name of the study; its outputs go to results/<study>/
  sweep:
    type: object
    default: {}
    # Keys are checked against simcore's parameters (workflow/rules/common.smk),
    # and every run's values by simcore itself: a parameter simcore gains
    # before it is documented here can be swept already.
    additionalProperties: {type: array, minItems: 1, uniqueItems: true, items: {type: [number, string]}}
    description: >
      model parameter -> list of values. Runs are the Cartesian product, in
      this key order; every key becomes a directory level of the run path
      (results/<study>/runs/N~10480/shear_rate~500/...) and a dimension of the
      aggregated datasets.
    properties:
      N: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/N"}}
      phi: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/phi"}}
      a: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/a"}}
      mu_f: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/mu_f"}}
      mu_p: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/mu_p"}}
      H0: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/H0"}}
      eta: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/eta"}}
      shear_rate: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/shear_rate"}}
      dt: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/dt"}}
      t_end: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/t_end"}}
      k_rep: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/k_rep"}}
      cutoff: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/cutoff"}}
      repulsion_cutoff: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/repulsion_cutoff"}}
      contact: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/contact"}}
      dipole_model: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/dipole_model"}}
      dipole_iterations: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/dipole_iterations"}}
      dipole_solver: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/dipole_solver"}}
      dipole_tolerance: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/dipole_tolerance"}}
      repulsion_Q: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/repulsion_Q"}}
      force_convention: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/force_convention"}}
      precision: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/precision"}}
      seed: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/seed"}}
      moment_init: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/moment_init"}}
      backend: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/backend"}}
      far_every: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/far_every"}}
      r_split: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/r_split"}}
      metrics_every: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/metrics_every"}}
      checkpoint_every: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/param/checkpoint_every"}}
  fixed:
    type: object
    default: {}
    additionalProperties: {type: [number, string]}
    description: model parameter -> value, for every run of the study (a key may not also be swept)
    properties:
      N: {$ref: "#/$defs/param/N"}
      phi: {$ref: "#/$defs/param/phi"}
      a: {$ref: "#/$defs/param/a"}
      mu_f: {$ref: "#/$defs/param/mu_f"}
      mu_p: {$ref: "#/$defs/param/mu_p"}
      H0: {$ref: "#/$defs/param/H0"}
      eta: {$ref: "#/$defs/param/eta"}
      shear_rate: {$ref: "#/$defs/param/shear_rate"}
      dt: {$ref: "#/$defs/param/dt"}
      t_end: {$ref: "#/$defs/param/t_end"}
      k_rep: {$ref: "#/$defs/param/k_rep"}
      cutoff: {$ref: "#/$defs/param/cutoff"}
      repulsion_cutoff: {$ref: "#/$defs/param/repulsion_cutoff"}
      contact: {$ref: "#/$defs/param/contact"}
      dipole_model: {$ref: "#/$defs/param/dipole_model"}
      dipole_iterations: {$ref: "#/$defs/param/dipole_iterations"}
      dipole_solver: {$ref: "#/$defs/param/dipole_solver"}
      dipole_tolerance: {$ref: "#/$defs/param/dipole_tolerance"}
      repulsion_Q: {$ref: "#/$defs/param/repulsion_Q"}
      force_convention: {$ref: "#/$defs/param/force_convention"}
      precision: {$ref: "#/$defs/param/precision"}
      seed: {$ref: "#/$defs/param/seed"}
      moment_init: {$ref: "#/$defs/param/moment_init"}
      backend: {$ref: "#/$defs/param/backend"}
      far_every: {$ref: "#/$defs/param/far_every"}
      r_split: {$ref: "#/$defs/param/r_split"}
      metrics_every: {$ref: "#/$defs/param/metrics_every"}
      checkpoint_every: {$ref: "#/$defs/param/checkpoint_every"}
  snapshots:
    description: >
      which frames (positions, moments, pinning) a run file keeps:
      `first_last` (step 0 and the last step; the last one feeds Fig. 3) or a
      number of steps between frames (simcore's snapshot_every; frames at 0,
      every k steps and the last step). simcore's snapshot_every itself is
      set from this key and may not be given in sweep or fixed.
    default: first_last
    oneOf:
      - {const: first_last}
      - {type: integer, minimum: 1}
  steady_fraction:
    type: number
    exclusiveMinimum: 0
    maximum: 1
    default: 0.5
    description: >
      the steady window is the last steady_fraction of each run's simulated
      time span [1]; steady values are the mean over it, their spread the
      standard deviation over it
  bench:
    type: object
    default: {}
    additionalProperties: false
    description: the dedicated short benchmark jobs behind Table 1 (python -m simcore bench)
    properties:
      N:
        type: [array, "null"]
        items: {type: integer, minimum: 2}
        minItems: 1
        uniqueItems: true
        default: null
        description: particle counts to time; null = the study's N values
      steps:
        type: integer
        minimum: 1
        default: 50
        description: timed steps per repeat
      repeats:
        type: integer
        minimum: 1
        default: 5
        description: timed repeats; Table 1 gives their median seconds per step
      backend:
        enum: [cpu, cuda]
        default: cpu
        description: backend to time
      precision:
        enum: [float32, float64, null]
        default: null
        description: arithmetic precision to time; null = the backend's default (float64 on cpu, float32 on cuda)
  from_datasets:
    type: boolean
    default: false
    description: >
      treat the aggregated datasets (timeseries.nc, summary.nc,
      final_state.nc, table1.csv) as given: no simulation, aggregation or
      benchmark rule is defined, so figures and tables are rebuilt from what
      is on disk (`snakemake figures --cores 1 --config from_datasets=True`)
  accuracy:
    type: object
    description: the accuracy study's config (config/accuracy.yaml; its own schema, accuracy.schema.yaml)
  stability:
    type: object
    description: the stability study's config (config/stability.yaml; its own schema, stability.schema.yaml)
  sensitivity:
    type: object
    description: the sensitivity study's config (config/sensitivity.yaml; its own schema, sensitivity.schema.yaml)
$defs:
  param:
    N: {type: integer, minimum: 2, default: 1380, description: "number of particles [1]; the box must be at least 2 R_c wide (N >= 245 at phi = 0.25, R_c = 8a)"}
    phi: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.6, default: 0.25, description: "volume fraction [1]"}
    a: {type: number, exclusiveMinimum: 0, default: 3.5e-6, description: "particle radius [m]"}
    mu_f: {type: number, exclusiveMinimum: 0, default: 1.2566370614359173e-6, description: "fluid permeability [H/m] (mu0)"}
    mu_p: {type: number, exclusiveMinimum: 0, default: 2.513e-3, description: "particle permeability [H/m]"}
    H0: {type: number, exclusiveMinimum: 0, default: 1.0e+5, description: "applied field along +y [A/m]"}
    eta: {type: number, exclusiveMinimum: 0, default: 0.25, description: "carrier viscosity [Pa s]"}
    shear_rate: {type: number, minimum: 0, default: 0.0, description: "imposed shear rate [1/s]"}
    dt: {type: number, exclusiveMinimum: 0, default: 5.0e-8, description: "time step [s]"}
    t_end: {type: number, exclusiveMinimum: 0, default: 2.0e-3, description: "simulated time [s]"}
    k_rep: {type: number, exclusiveMinimum: 0, default: 20.0, description: "exponential repulsion constant k [1]"}
    cutoff: {type: number, exclusiveMinimum: 2, default: 8.0, description: "interaction cutoff R_c in radii [1]"}
    repulsion_cutoff: {type: number, minimum: 0, default: 0.0, description: "range of the contact exponential in radii [1] (0 = all of R_c)"}
    contact: {type: number, exclusiveMinimum: 0, default: 2.2, description: "connection threshold r_ij < contact a, in radii [1]"}
    dipole_model: {enum: [mutual, fixed], default: mutual, description: "mutual (Eq. 12) or fixed (Eq. 11) dipoles"}
    dipole_iterations: {type: integer, minimum: 0, default: 3, description: "Jacobi sweeps of Eq. 12 per force evaluation [1]"}
    dipole_solver: {enum: [jacobi, cg], default: jacobi, description: "mutual-dipole solver: Jacobi sweeps (Eq. 12) or conjugate gradients"}
    dipole_tolerance: {type: number, minimum: 0, default: 0.0, description: "relative change (jacobi) or residual (cg) to iterate to [1]; 0 = exactly dipole_iterations sweeps"}
    repulsion_Q: {enum: [contact, paper_eq15], default: contact, description: "repulsion strength Q_ij: head-to-tail attraction at contact, or the paper's printed Eq. 15"}
    force_convention: {enum: [si, paper], default: si, description: "force prefactors: si (docs/MODEL.md) or paper (every magnetic and contact force x 4 pi, the moments and the field unchanged: the hypothesis that the paper's forces carry no 1/(4 pi)); paper refuses repulsion_Q paper_eq15"}
    precision: {enum: [auto, float32, float64], default: auto, description: "arithmetic precision; auto = float64 on cpu, float32 on cuda"}
    seed: {type: integer, minimum: 0, default: 0, description: "seed of the random initial state [1]"}
    moment_init: {enum: [cold, warm], default: cold, description: "start of the dipole sweeps: cold (C_p H0) or warm (last step's moments)"}
    backend: {enum: [auto, cpu, cuda], default: auto, description: "compute backend"}
    far_every: {type: integer, minimum: 1, default: 1, description: "steps between evaluations of the far field (pairs beyond r_split) [1], held in between; 1 = every evaluation"}
    r_split: {type: number, exclusiveMinimum: 2, default: 4.0, description: "radius beyond which a pair is far, in radii [1] (used when far_every > 1)"}
    metrics_every: {type: integer, minimum: 1, default: 100, description: "steps between measurement samples [1]"}
    checkpoint_every: {type: integer, minimum: 0, default: 0, description: "steps between checkpoints [1], 0 = none"}
