# The accuracy study: run time against error (docs/accuracy.md).
#
#   snakemake accuracy --cores 2
#
# Its config, config/accuracy.yaml (the keys under `accuracy:`), is read by
# Snakemake's configfile and checked against workflow/schemas/accuracy.schema.yaml
# by the validator of common.smk when Snakemake reads the workflow: a bad key
# stops the workflow with a message naming it. Data path: config ->
# runs/<case>/<variant>/run.nc -> accuracy.nc (+ timing.csv, solvers.csv) ->
# table.csv, table.md -> figures.


include: "accuracy_config.smk"


rule accuracy:
    input:
        f"{ACC_RESULTS}/table.csv",
        f"{ACC_RESULTS}/table.md",
        f"{ACC_RESULTS}/solvers.md",
        [f"{ACC_RESULTS}/figures/{fig}.{ext}" for fig in ACC_FIGURES for ext in ("png", "pdf", "txt")],


# The references are the longest jobs: start them first.
ruleorder: accuracy_reference > accuracy_run


rule accuracy_reference:
    output:
        acc_run_file("{case}", ACC_REF),
    params:
        config=lambda wildcards: ACC_RUNS[(wildcards.case, ACC_REF)],
        perturb=lambda wildcards: ACC["variants"][ACC_REF].get("perturb", 0.0),
        keep_frames_until=ACC["trajectory_time"],
    priority: 100
    log:
        f"{ACC_RESULTS}/logs/runs/{{case}}/{ACC_REF}.log",
    benchmark:
        f"{ACC_RESULTS}/benchmarks/runs/{{case}}/{ACC_REF}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_run.py"


rule accuracy_run:
    output:
        acc_run_file("{case}", "{variant}"),
    wildcard_constraints:
        variant=r"[^/]+",
    params:
        config=lambda wildcards: ACC_RUNS[(wildcards.case, wildcards.variant)],
        perturb=lambda wildcards: ACC["variants"][wildcards.variant].get("perturb", 0.0),
        keep_frames_until=ACC["trajectory_time"],
    log:
        f"{ACC_RESULTS}/logs/runs/{{case}}/{{variant}}.log",
    benchmark:
        f"{ACC_RESULTS}/benchmarks/runs/{{case}}/{{variant}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_run.py"


rule accuracy_collect:
    input:
        runs=[acc_run_file(c, v) for c, v in ACC_RUNS],
    output:
        f"{ACC_RESULTS}/accuracy.nc",
    params:
        runs=acc_run_table(),
        cases=ACC["cases"],
        reference=ACC_REF,
        cutoff_reference=ACC["cutoff_reference"],
        chaos_variant=ACC["chaos_variant"],
        sample_every=ACC["sample_every"],
        trajectory_time=ACC["trajectory_time"],
        steady_fraction=ACC["steady_fraction"],
        converged=ACC["solvers"]["converged"],
    log:
        f"{ACC_RESULTS}/logs/collect.log",
    benchmark:
        f"{ACC_RESULTS}/benchmarks/collect.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_collect.py"


# A timing needs the machine to itself: the job takes every core Snakemake was
# given, and times on one thread (as every run of the study is run).
rule accuracy_timing:
    input:
        states=[acc_run_file(case, "paper") for case in ACC["timing"]["states"]],
    output:
        f"{ACC_RESULTS}/timing.csv",
    params:
        jobs=acc_timing_jobs(),
        warmup=ACC["timing"]["warmup"],
        repeats=ACC["timing"]["repeats"],
        steps=ACC["timing"]["states"],
        paper_dt=float(ACC["paper"]["dt"]),
    threads: lambda wildcards: workflow.cores
    log:
        f"{ACC_RESULTS}/logs/timing.log",
    benchmark:
        f"{ACC_RESULTS}/benchmarks/timing.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_timing.py"


rule accuracy_solvers:
    input:
        states=[acc_run_file(s["case"], "paper") for s in ACC["solvers"]["states"].values()],
    output:
        csv=f"{ACC_RESULTS}/solvers.csv",
        md=f"{ACC_RESULTS}/solvers.md",
    params:
        frames={name: s["frame"] for name, s in ACC["solvers"]["states"].items()},
        settings=ACC_SOLVER_PARAMS,
        repeats=ACC["solvers"]["repeats"],
    threads: lambda wildcards: workflow.cores
    log:
        f"{ACC_RESULTS}/logs/solvers.log",
    benchmark:
        f"{ACC_RESULTS}/benchmarks/solvers.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_solvers.py"


rule accuracy_table:
    input:
        collected=f"{ACC_RESULTS}/accuracy.nc",
        timing=f"{ACC_RESULTS}/timing.csv",
    output:
        csv=f"{ACC_RESULTS}/table.csv",
        md=f"{ACC_RESULTS}/table.md",
    params:
        variants=ACC["variants"],
        cases=ACC["cases"],
        reference=ACC_REF,
        cutoff_reference=ACC["cutoff_reference"],
        seed_variants=ACC["seed_variants"],
        chaos_variant=ACC["chaos_variant"],
        paper_dt=float(ACC["paper"]["dt"]),
    log:
        f"{ACC_RESULTS}/logs/table.log",
    benchmark:
        f"{ACC_RESULTS}/benchmarks/table.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_table.py"


rule accuracy_figure:
    input:
        unpack(lambda wildcards: acc_figure_inputs(wildcards.accfig)),
    output:
        png=f"{ACC_RESULTS}/figures/{{accfig}}.png",
        pdf=f"{ACC_RESULTS}/figures/{{accfig}}.pdf",
        caption=f"{ACC_RESULTS}/figures/{{accfig}}.txt",
    wildcard_constraints:
        accfig="|".join(ACC_FIGURES),
    params:
        variants=ACC["variants"],
        cases=ACC["cases"],
        reference=ACC_REF,
        seed_variants=ACC["seed_variants"],
        chaos_variant=ACC["chaos_variant"],
        figure_variants=ACC["figure_variants"],
        spans=ACC["spans"],
    log:
        f"{ACC_RESULTS}/logs/figures/{{accfig}}.log",
    benchmark:
        f"{ACC_RESULTS}/benchmarks/figures/{{accfig}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_figure.py"
