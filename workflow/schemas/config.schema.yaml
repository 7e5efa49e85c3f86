$schema: "https://json-schema.org/draft/2020-12/schema"
title: MR-fluid study configuration
description: >
  One study: a grid of simcore runs (the Cartesian product of `sweep`, with
  `fixed` setting the other model parameters), the aggregated datasets, the
  figures and Table 1. Model parameter names, meanings, units and defaults are
  those of simcore (simcore/model/params.py SPEC, docs MODEL.md); SI units
  throughout. A parameter named in neither `sweep` nor `fixed` takes simcore's
  default, defined in params.schema.yaml (generated from simcore's parameter
  registry by `simcore params --schema`; simcore checks every value).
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
    # Keys are checked against simcore's parameters (workflow/scripts/studies/validate.py),
    # and every run's values by simcore itself: a parameter simcore gains
    # before it is documented here can be swept already.
    additionalProperties: {type: array, minItems: 1, uniqueItems: true, items: {type: [number, string]}}
    description: >
      model parameter -> list of values. Runs are the Cartesian product, in
      this key order; every key becomes a directory level of the run path
      (results/<study>/runs/N~10480/shear_rate~500/...) and a dimension of the
      aggregated datasets.
    properties:
      N: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/N"}}
      phi: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/phi"}}
      a: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/a"}}
      mu_f: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/mu_f"}}
      mu_p: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/mu_p"}}
      H0: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/H0"}}
      eta: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/eta"}}
      shear_rate: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/shear_rate"}}
      dt: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/dt"}}
      t_end: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/t_end"}}
      k_rep: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/k_rep"}}
      cutoff: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/cutoff"}}
      repulsion_cutoff: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/repulsion_cutoff"}}
      contact: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/contact"}}
      dipole_model: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/dipole_model"}}
      dipole_iterations: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/dipole_iterations"}}
      dipole_solver: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/dipole_solver"}}
      dipole_tolerance: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/dipole_tolerance"}}
      repulsion_Q: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/repulsion_Q"}}
      force_convention: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/force_convention"}}
      precision: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/precision"}}
      seed: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/seed"}}
      moment_init: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/moment_init"}}
      backend: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/backend"}}
      far_every: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/far_every"}}
      r_split: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/r_split"}}
      time_scheme: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/time_scheme"}}
      implicit_range: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/implicit_range"}}
      implicit_tolerance: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/implicit_tolerance"}}
      implicit_iterations: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/implicit_iterations"}}
      skin: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/skin"}}
      metrics_every: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/metrics_every"}}
      topology: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/topology"}}
      checkpoint_every: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "params.schema.yaml#/$defs/checkpoint_every"}}
  fixed:
    type: object
    default: {}
    additionalProperties: {type: [number, string]}
    description: model parameter -> value, for every run of the study (a key may not also be swept)
    properties:
      N: {$ref: "params.schema.yaml#/$defs/N"}
      phi: {$ref: "params.schema.yaml#/$defs/phi"}
      a: {$ref: "params.schema.yaml#/$defs/a"}
      mu_f: {$ref: "params.schema.yaml#/$defs/mu_f"}
      mu_p: {$ref: "params.schema.yaml#/$defs/mu_p"}
      H0: {$ref: "params.schema.yaml#/$defs/H0"}
      eta: {$ref: "params.schema.yaml#/$defs/eta"}
      shear_rate: {$ref: "params.schema.yaml#/$defs/shear_rate"}
      dt: {$ref: "params.schema.yaml#/$defs/dt"}
      t_end: {$ref: "params.schema.yaml#/$defs/t_end"}
      k_rep: {$ref: "params.schema.yaml#/$defs/k_rep"}
      cutoff: {$ref: "params.schema.yaml#/$defs/cutoff"}
      repulsion_cutoff: {$ref: "params.schema.yaml#/$defs/repulsion_cutoff"}
      contact: {$ref: "params.schema.yaml#/$defs/contact"}
      dipole_model: {$ref: "params.schema.yaml#/$defs/dipole_model"}
      dipole_iterations: {$ref: "params.schema.yaml#/$defs/dipole_iterations"}
      dipole_solver: {$ref: "params.schema.yaml#/$defs/dipole_solver"}
      dipole_tolerance: {$ref: "params.schema.yaml#/$defs/dipole_tolerance"}
      repulsion_Q: {$ref: "params.schema.yaml#/$defs/repulsion_Q"}
      force_convention: {$ref: "params.schema.yaml#/$defs/force_convention"}
      precision: {$ref: "params.schema.yaml#/$defs/precision"}
      seed: {$ref: "params.schema.yaml#/$defs/seed"}
      moment_init: {$ref: "params.schema.yaml#/$defs/moment_init"}
      backend: {$ref: "params.schema.yaml#/$defs/backend"}
      far_every: {$ref: "params.schema.yaml#/$defs/far_every"}
      r_split: {$ref: "params.schema.yaml#/$defs/r_split"}
      time_scheme: {$ref: "params.schema.yaml#/$defs/time_scheme"}
      implicit_range: {$ref: "params.schema.yaml#/$defs/implicit_range"}
      implicit_tolerance: {$ref: "params.schema.yaml#/$defs/implicit_tolerance"}
      implicit_iterations: {$ref: "params.schema.yaml#/$defs/implicit_iterations"}
      skin: {$ref: "params.schema.yaml#/$defs/skin"}
      metrics_every: {$ref: "params.schema.yaml#/$defs/metrics_every"}
      topology: {$ref: "params.schema.yaml#/$defs/topology"}
      checkpoint_every: {$ref: "params.schema.yaml#/$defs/checkpoint_every"}
  grids:
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [sweep]
      properties:
        sweep:
          type: object
          minProperties: 1
          additionalProperties: {type: array, minItems: 1, uniqueItems: true, items: {type: [number, string]}}
          description: model parameter -> values, as `sweep`
        priority:
          type: integer
          default: 0
          description: Snakemake's priority of the grid's runs (higher first)
    description: >
      several sweeps over `fixed` in place of one `sweep`: each grid is a
      sub-study results/<study>/<grid>/ with its runs, datasets and figures
      (N = 1380 at five rates with three seeds beside N = 10480 at one rate,
      which one Cartesian product cannot hold). When the grids sweep
      force_convention over si and paper, results/<study>/REPRODUCTION.md
      judges the paper's claims as the reproduction study does
  scale_dt:
    type: boolean
    default: false
    description: >
      with grids: each run's dt is simcore.model.timescales.aligned_dt(run, fixed)
      (dt / 13 under force_convention paper) and its metrics_every keeps the
      sample interval of `fixed`, as the reproduction study scales them
  figures:
    type: array
    uniqueItems: true
    items: {enum: [fig3, fig4, fig5, fig6, fig7, fig8, fig9, profile, topology, chain_sizes]}
    default: []
    description: with grids, the figures every grid draws; empty = all of them
  backend:
    enum: [auto, cpu, cuda]
    default: auto
    description: >
      the backend of every run whose `fixed` or `sweep` names none; the
      profile sets it (`config: [backend=cuda]` in workflow/profiles/gpu-local,
      docs/profiles.md). auto takes CUDA where a usable GPU is
      present and the CPU otherwise; the run file records the backend chosen
      and why CUDA was passed over (cuda_unavailable_reason)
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
      final_state.nc, table1.csv, and the side studies') as given: no rule
      that runs simcore or reads raw runs is defined, so figures and tables
      are rebuilt from what is on disk (`snakemake figures --cores 1 --config
      from_datasets=True`)
