$schema: "https://json-schema.org/draft/2020-12/schema"
title: stability study configuration (config/stability.yaml, the keys under `stability:`)
description: >
  The largest stable time step of each setting (the Cartesian product of
  `settings`, each run the `base` physics otherwise), found by bisection on
  dt; and the spectral radius of C_p T on chain states and close-packed
  clusters. Model parameters are simcore's (simcore/model/params.py SPEC), SI units;
  workflow/scripts/studies/stability_spec.py checks the names and every setting through
  simcore.make_params.
type: object
additionalProperties: false
required: [base, settings, search, spectral]
properties:
  checkpoint_every:
    type: integer
    minimum: 0
    default: 0
    description: >
      [steps] the chain-forming runs write a checkpoint (run.nc.ckpt) this often,
      0 = none; a killed run resumes from its last one. The bisection's short trials
      keep none
  base:
    type: object
    additionalProperties: {type: [number, string]}
    description: simcore parameter -> value for every run
  settings:
    type: object
    minProperties: 1
    additionalProperties:
      oneOf:
        - {type: array, minItems: 1, uniqueItems: true, items: {type: [number, string]}}
        - type: object
          minProperties: 1
          additionalProperties:
            type: object
            additionalProperties: {type: [number, string]}
    description: >
      axis -> values; the map is their Cartesian product. An axis is a simcore
      parameter with a list of values, or any name with presets (preset name ->
      {simcore parameter: value}) that set several parameters together
  search:
    type: object
    additionalProperties: false
    required: [t_end, dt_start, dt_min, dt_max, bisections, min_gap, frames]
    properties:
      t_end: {type: number, exclusiveMinimum: 0, description: "[s] simulated time of a trial"}
      dt_start: {type: number, exclusiveMinimum: 0, description: "[s] first trial time step"}
      dt_min: {type: number, exclusiveMinimum: 0, description: "[s] smallest time step tried"}
      dt_max: {type: number, exclusiveMinimum: 0, description: "[s] largest time step tried"}
      bisections: {type: integer, minimum: 0, description: geometric bisections of the bracket}
      min_gap: {type: number, exclusiveMinimum: 0, maximum: 1, description: "[1] smallest allowed min r_ij / 2a"}
      frames: {type: integer, minimum: 2, description: most snapshots checked per trial}
      dt_unit:
        type: number
        exclusiveMinimum: 0
        description: >
          [s] when given, dt_start, dt_min and dt_max are multiples of this time step aligned to
          the setting (simcore.model.timescales.aligned_dt: divided by 13 under force_convention paper)
  schemes:
    type: object
    additionalProperties: false
    required: [fixed, settings, search]
    description: >
      The map of the time schemes: a dt search per setting (the Cartesian product of its
      `settings`, `base` and `fixed` otherwise), in multiples of the quick study's step
    properties:
      fixed:
        type: object
        additionalProperties: {type: [number, string]}
        description: simcore parameter -> value for every setting of this map, on top of `base`
      settings: {$ref: "#/properties/settings"}
      search: {$ref: "#/properties/search"}
  spectral:
    type: object
    additionalProperties: false
    required: [dt, t_end, chain_states, quick_final_state, clusters, sweeps]
    properties:
      dt: {type: number, exclusiveMinimum: 0, description: "[s] time step of the chain-forming runs"}
      t_end: {type: number, exclusiveMinimum: 0, description: "[s] span of the chain-forming runs"}
      chain_states:
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          required: [N, shear_rate]
          properties:
            N: {type: integer, minimum: 2}
            shear_rate: {type: number, minimum: 0, description: "[1/s]"}
      quick_final_state: {type: string, description: "the quick study's final_state.nc, an input of the spectral rule"}
      clusters:
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          required: [lattice]
          properties:
            lattice: {enum: [chain, fcc, hcp, bct, sc]}
            size: {type: integer, minimum: 2, description: "spheres in a chain"}
            radius: {type: number, exclusiveMinimum: 0, description: "[a] lattice sites within this distance of a site"}
      sweeps: {type: integer, minimum: 1, description: most Jacobi sweeps (and CG products) of the guard check}
