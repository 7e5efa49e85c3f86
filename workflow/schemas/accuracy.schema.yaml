$schema: "https://json-schema.org/draft/2020-12/schema"
title: accuracy study configuration (config/accuracy.yaml, the keys under `accuracy:`)
description: >
  Run time against error. Every run is the paper's settings (`paper`) changed
  by one variant's `set`, in one case (N, shear rate), over a short or a long
  simulated span; errors are measured against the reference variant of the
  same case. Model parameters are simcore's (simcore/model/params.py SPEC), SI units.
  workflow/scripts/studies/accuracy_spec.py checks the parameter names and every run's
  complete parameter set through simcore.make_params.
type: object
additionalProperties: false
required: [paper, sample_every, spans, trajectory_time, steady_fraction, cases,
           reference_variant, cutoff_reference, seed_variants, chaos_variant, figure_variants, variants,
           timing, solvers]
properties:
  paper:
    type: object
    additionalProperties: {type: [number, string]}
    description: the paper's settings, simcore parameter -> value; every run starts from these
  checkpoint_every:
    type: integer
    minimum: 0
    default: 0
    description: >
      [steps] every run writes a checkpoint (run.nc.ckpt) this often, 0 = none;
      a killed run resumes from its last one (docs/pipeline.md, "When something fails")
  sample_every:
    type: number
    exclusiveMinimum: 0
    description: >
      [s] metrics and snapshots of every run on this common grid; every dt must
      divide it or be a multiple of it (a variant with a larger dt samples every step)
  spans:
    type: object
    additionalProperties: false
    required: [long, short]
    properties:
      long: {type: number, exclusiveMinimum: 0, description: "[s] simulated span of a long run (statistics)"}
      short: {type: number, exclusiveMinimum: 0, description: "[s] simulated span of a short run (trajectory error)"}
  trajectory_time:
    type: number
    exclusiveMinimum: 0
    description: "[s] the time at which the short-time trajectory error is read (<= spans.short)"
  steady_fraction:
    type: number
    exclusiveMinimum: 0
    maximum: 1
    description: "[1] steady value = mean over the last steady_fraction of a run's span"
  cases:
    type: object
    minProperties: 1
    additionalProperties:
      type: object
      additionalProperties: false
      required: [N, shear_rate, span]
      properties:
        N: {type: integer, minimum: 2, description: "number of particles"}
        shear_rate: {type: number, minimum: 0, description: "[1/s] imposed shear rate"}
        span: {enum: [long, short], description: "span of the reference run of this case"}
        set:
          type: object
          additionalProperties: {type: [number, string]}
          description: simcore parameter -> value for every run of this case (e.g. force_convention)
        time_scale:
          type: number
          minimum: 1
          default: 1
          description: >
            every time of the design (each variant's dt, sample_every, the spans, trajectory_time)
            divided by this in the case's runs; the datasets' time axis is the run's time times it
  reference_variant: {type: string, description: the variant every error is measured against}
  cutoff_reference: {type: string, description: the variant the cutoff group is also compared with (the largest cutoff)}
  seed_variants:
    type: array
    minItems: 2
    items: {type: string}
    description: variants that differ only in seed; their spread is the noise floor of the statistics
  chaos_variant: {type: string, description: the variant run from a perturbed initial state}
  figure_variants:
    type: array
    items: {type: string}
    description: variants drawn in the time-series figure beside the reference, the paper and the seeds
  variants:
    type: object
    minProperties: 1
    additionalProperties:
      type: object
      additionalProperties: false
      required: [group, set, runs]
      properties:
        group: {type: string, description: "the family of the variant (figure colour)"}
        set:
          type: object
          additionalProperties: {type: [number, string]}
          description: simcore parameter -> value, changes to `paper`
        runs:
          type: object
          minProperties: 1
          additionalProperties: {enum: [long, short]}
          description: case -> span of this variant's run in that case
        perturb:
          type: number
          exclusiveMinimum: 0
          description: "[a] rms random displacement added to the initial state"
  timing:
    type: object
    additionalProperties: false
    required: [warmup, repeats, states]
    properties:
      warmup: {type: integer, minimum: 0, description: untimed steps before the timed repeats}
      repeats: {type: integer, minimum: 1, description: timed repeats; the median is reported}
      states:
        type: object
        minProperties: 1
        additionalProperties: {type: integer, minimum: 1}
        description: >
          case -> timed steps per repeat; a variant is timed at each N it runs
          at, on the final frame of that case's paper run
  solvers:
    type: object
    additionalProperties: false
    required: [converged, repeats, settings, states]
    properties:
      converged:
        type: object
        additionalProperties: {type: [number, string]}
        description: the settings of the converged moments every solver is compared with
      repeats: {type: integer, minimum: 1, description: timed evaluations per setting}
      settings:
        type: object
        minProperties: 1
        additionalProperties:
          type: object
          additionalProperties: {type: [number, string]}
        description: name -> changes to `paper` (dipole settings)
      states:
        type: object
        minProperties: 1
        additionalProperties:
          type: object
          additionalProperties: false
          required: [case, frame]
          properties:
            case: {type: string}
            frame: {enum: [initial, final], description: "the random initial state, or the final frame of the case's paper run"}
