$schema: "https://json-schema.org/draft/2020-12/schema"
title: sensitivity study configuration (config/sensitivity.yaml, the keys under `sensitivity:`)
description: >
  One sub-study per knob around the paper's point: every run is `base` with
  one simcore parameter (the knob) swept, over seeds; a sub-study is an
  ordinary study config (config.schema.yaml) with the knob and seed as sweep
  dimensions. Model parameters are simcore's (simcore/model/params.py SPEC), SI
  units; workflow/scripts/studies/sensitivity_spec.py checks the names, every
  sub-study against config.schema.yaml and every run through simcore.make_params.
type: object
additionalProperties: false
required: [base, base_seeds, scale_dt, knobs, stability, fits, paper_peak_stress]
properties:
  base:
    type: object
    additionalProperties: {type: [number, string]}
    description: simcore parameter -> value of the paper's point (every run, but its knob)
  base_seeds:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 0}
    description: seeds of the base sub-study (the seed-to-seed spread at the paper's point)
  scale_dt:
    type: boolean
    description: >
      true: each run's dt is simcore.model.timescales.scaled_dt(run, base) and its
      metrics_every keeps the base's sample interval; false: base dt everywhere
  knobs:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [values, seeds]
      properties:
        parameter: {type: string, description: "the simcore parameter swept (default: the knob's name)"}
        values:
          type: array
          minItems: 2
          uniqueItems: true
          items: {type: [number, string]}
          description: values of the parameter (SI units)
        seeds:
          type: array
          minItems: 1
          uniqueItems: true
          items: {type: integer, minimum: 0}
        set:
          type: object
          additionalProperties: {type: [number, string]}
          description: base parameters changed for the whole sub-study (e.g. N)
  stability:
    type: object
    additionalProperties: false
    required: [settings, search]
    properties:
      settings:
        type: object
        minProperties: 1
        additionalProperties: {type: array, minItems: 1, uniqueItems: true, items: {type: [number, string]}}
        description: simcore parameter -> values; one dt search of the base per combination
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
  fits:
    type: array
    uniqueItems: true
    items: {type: string}
    description: knobs whose steady and peak stress are fitted to a power law of the knob
  paper_peak_stress: {type: number, exclusiveMinimum: 0, description: "[Pa] the paper's peak stress (Fig. 8)"}
  snapshots:
    default: first_last
    oneOf:
      - {const: first_last}
      - {type: integer, minimum: 1}
    description: frames each run keeps, as in config.schema.yaml
  steady_fraction:
    type: number
    exclusiveMinimum: 0
    maximum: 1
    default: 0.5
    description: the steady window, as in config.schema.yaml
