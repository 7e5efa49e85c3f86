# The sensitivity study: one sub-study per knob around the paper's point
# (docs/sensitivity.md, "In the pipeline"; docs/sensitivity.md).
#
#   snakemake sensitivity --cores 2
#
# Its config, config/sensitivity.yaml (the keys under `sensitivity:`), is read
# and checked (workflow/schemas/sensitivity.schema.yaml, studies/sensitivity_spec.py)
# when a target of the study is asked for. Each sub-study sensitivity/<knob>
# is an ordinary study: its runs are made by the simulate rule and aggregated
# by the aggregate rule into results/sensitivity/<knob>/timeseries.nc and
# summary.nc, with the knob and the seed as sweep dimensions; the dt searches
# of sensitivity/stability by the stability study's search rule. Data path:
# <knob>/runs/<point>/run.nc -> <knob>/summary.nc -> table.csv, exponents.csv,
# stability.csv -> figures; stability/<setting>/trials.csv -> stability.csv.

rule sensitivity:
    input:
        sensitivity_targets,


localrules:
    sensitivity_report,
    sensitivity_figure,


rule sensitivity_report:
    input:
        summaries=lambda wildcards: [f"results/sensitivity/{part}/summary.nc" for part in sensitivity_parts()],
        trials=lambda wildcards: [f"results/sensitivity/stability/{s}/trials.csv"
                                  for s in study("sensitivity/stability").points],
    output:
        table="results/sensitivity/table.csv",
        table_md="results/sensitivity/table.md",
        exponents="results/sensitivity/exponents.csv",
        exponents_md="results/sensitivity/exponents.md",
        stability="results/sensitivity/stability.csv",
    params:
        spec=lambda wildcards: study("sensitivity"),
        parts=lambda wildcards: sensitivity_parts(),
    log:
        "results/sensitivity/logs/report.log",
    benchmark:
        "results/sensitivity/benchmarks/report.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/sensitivity_report.py"


# One figure per knob parameter (every sub-study of that parameter), from table.csv.
rule sensitivity_figure:
    input:
        "results/sensitivity/table.csv",
    output:
        png="results/sensitivity/figures/{parameter}.png",
        pdf="results/sensitivity/figures/{parameter}.pdf",
        caption="results/sensitivity/figures/{parameter}.txt",
    wildcard_constraints:
        parameter="|".join(SPEC),
    params:
        spec=lambda wildcards: study("sensitivity"),
    log:
        "results/sensitivity/logs/figures/{parameter}.log",
    benchmark:
        "results/sensitivity/benchmarks/figures/{parameter}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/sensitivity_figure.py"
