# The accuracy study: run time against error (docs/accuracy.md).
#
#   snakemake accuracy --cores 2
#
# Its config, config/accuracy.yaml (the keys under `accuracy:`), is read and
# checked (workflow/schemas/accuracy.schema.yaml, studies/accuracy_spec.py) when
# a target of the study is asked for. Its runs are made by the simulate rule
# (results/accuracy/runs/case~<case>/variant~<variant>/run.nc; the reference
# runs, the longest, first). Data path: runs -> accuracy.nc (+ timing.csv,
# solvers.csv) -> table.csv, table.md, solvers.md -> figures.

ACC_FIGURES = ("pareto", "timeseries", "trajectory", "solvers")


rule accuracy:
    input:
        "results/accuracy/table.csv",
        "results/accuracy/table.md",
        "results/accuracy/solvers.md",
        [f"results/accuracy/figures/{fig}.{ext}" for fig in ACC_FIGURES for ext in ("png", "pdf", "txt")],


if not FROM_DATASETS:

    rule accuracy_collect:
        input:
            runs=lambda wildcards: study("accuracy").run_files(),
        output:
            "results/accuracy/accuracy.nc",
        params:
            spec=lambda wildcards: study("accuracy"),
        log:
            "results/accuracy/logs/collect.log",
        benchmark:
            "results/accuracy/benchmarks/collect.tsv"
        conda:
            "../envs/simcore.yaml"
        script:
            "../scripts/accuracy_collect.py"

    # A timing needs the machine to itself: the job takes every core Snakemake was
    # given, and times on one thread (as every run of the study is run).
    rule accuracy_timing:
        input:
            states=lambda wildcards: [accuracy_file(case, "paper")
                                      for case in study("accuracy").settings["timing"]["states"]],
        output:
            "results/accuracy/timing.csv",
        params:
            spec=lambda wildcards: study("accuracy"),
        threads: lambda wildcards: workflow.cores
        log:
            "results/accuracy/logs/timing.log",
        benchmark:
            "results/accuracy/benchmarks/timing.tsv"
        conda:
            "../envs/simcore.yaml"
        script:
            "../scripts/accuracy_timing.py"

    rule accuracy_solvers:
        input:
            states=lambda wildcards: [accuracy_file(s["case"], "paper")
                                      for s in study("accuracy").settings["solvers"]["states"].values()],
        output:
            "results/accuracy/solvers.csv",
        params:
            spec=lambda wildcards: study("accuracy"),
        threads: lambda wildcards: workflow.cores
        log:
            "results/accuracy/logs/solvers.log",
        benchmark:
            "results/accuracy/benchmarks/solvers.tsv"
        conda:
            "../envs/simcore.yaml"
        script:
            "../scripts/accuracy_solvers.py"


localrules:
    accuracy_solvers_table,
    accuracy_table,
    accuracy_figure,


rule accuracy_solvers_table:
    input:
        "results/accuracy/solvers.csv",
    output:
        "results/accuracy/solvers.md",
    log:
        "results/accuracy/logs/solvers_table.log",
    benchmark:
        "results/accuracy/benchmarks/solvers_table.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_solvers_table.py"


rule accuracy_table:
    input:
        collected="results/accuracy/accuracy.nc",
        timing="results/accuracy/timing.csv",
    output:
        csv="results/accuracy/table.csv",
        md="results/accuracy/table.md",
    params:
        spec=lambda wildcards: study("accuracy"),
    log:
        "results/accuracy/logs/table.log",
    benchmark:
        "results/accuracy/benchmarks/table.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_table.py"


rule accuracy_figure:
    input:
        unpack(accuracy_figure_input),
    output:
        png="results/accuracy/figures/{accfig}.png",
        pdf="results/accuracy/figures/{accfig}.pdf",
        caption="results/accuracy/figures/{accfig}.txt",
    wildcard_constraints:
        accfig="|".join(ACC_FIGURES),
    params:
        spec=lambda wildcards: study("accuracy"),
    log:
        "results/accuracy/logs/figures/{accfig}.log",
    benchmark:
        "results/accuracy/benchmarks/figures/{accfig}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/accuracy_figure.py"
