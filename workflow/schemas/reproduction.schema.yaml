$schema: "https://json-schema.org/draft/2020-12/schema"
title: reproduction study configuration (config/reproduction.yaml, the keys under `reproduction:`)
description: >
  Grids of runs under both force conventions (simcore's force_convention: si
  or paper), each an ordinary study of the main pipeline
  (results/reproduction/<grid>/) with the grid's sweep over `base`. Model
  parameters are simcore's (simcore/model/params.py SPEC), SI units;
  workflow/scripts/studies/reproduction_spec.py checks the names, every grid
  against config.schema.yaml and every run through simcore.make_params.
type: object
additionalProperties: false
required: [base, grids]
properties:
  base:
    type: object
    additionalProperties: {type: [number, string]}
    description: simcore parameter -> value of every run (its grid's point changes some)
  scale_dt:
    type: boolean
    default: true
    description: >
      true: each run's dt is simcore.model.timescales.aligned_dt(run, base) and its
      metrics_every keeps the base's sample interval; false: base dt everywhere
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
  figures:
    type: array
    uniqueItems: true
    items: {enum: [fig3, fig4, fig5, fig6, fig7, fig8, fig9, profile, topology, chain_sizes]}
    default: [fig4, fig5, fig6, fig7, fig8, fig9]
    description: the paper's figures every grid draws (fig3 also needs its final state)
  grids:
    type: object
    minProperties: 1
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
          description: simcore parameter -> values, a study's sweep (results/reproduction/<grid>/runs/<point>/)
        set:
          type: object
          additionalProperties: {type: [number, string]}
          description: simcore parameter -> value for this grid's runs, on top of `base` (e.g. the paper's own method)
        scale_dt:
          type: boolean
          description: this grid's own `scale_dt` (default the study's)
        role:
          enum: [claims, extension, method, formation, large]
          description: >
            how the verdict reads the grid: claims (judged claim by claim; the default),
            extension (every rate to a strain; default with min_strain), method (the paper's
            own method beside the claims' runs), formation (the formation time at 0 and
            500 1/s), large (the metrics against N)
        min_strain:
          type: number
          exclusiveMinimum: 0
          description: "[1] every run lasts at least this strain: t_end = max(base t_end, min_strain / shear_rate)"
        continues:
          type: string
          description: >
            an earlier grid whose run of the same point each run continues
            (simcore.run's continue_from) instead of recomputing it
        priority:
          type: integer
          default: 0
          description: Snakemake's priority of the grid's runs (higher first)
