# The reproduction study: do the paper's forces carry no 1/(4 pi)? (issue 20;
# docs/reproduction.md, "In the pipeline").
#
#   snakemake reproduction --cores 2          (hours: do not start it casually)
#
# Its config, config/reproduction.yaml (the keys under `reproduction:`), is
# read and checked (workflow/schemas/reproduction.schema.yaml,
# studies/reproduction_spec.py) when a target of the study is asked for. Each
# grid reproduction/<grid> is an ordinary study with force_convention a sweep
# dimension: its runs are made by the simulate rule (a run of the strain grid
# continues the 2 ms run of its point), aggregated by the aggregate rule and
# drawn by the figure rule (Figs. 4-9). Data path: <grid>/runs/<point>/run.nc
# -> <grid>/summary.nc, timeseries.nc -> figures; every grid's datasets ->
# REPRODUCTION.md, verdict.csv.


rule reproduction:
    input:
        reproduction_targets,


localrules:
    reproduction_report,
    main_reproduction_report,


# The main study's verdict, when its grids sweep both conventions (config/config.yaml).
rule main_reproduction_report:
    input:
        summaries=lambda wildcards: [f"{p.results}/summary.nc" for p in MAIN.parts.values()],
        timeseries=lambda wildcards: [f"{p.results}/timeseries.nc" for p in MAIN.parts.values()],
    output:
        md=f"{RESULTS}/REPRODUCTION.md",
        csv=f"{RESULTS}/verdict.csv",
    params:
        grids=lambda wildcards: list(MAIN.parts),
        extensions=[],
        roles={},
        command="snakemake --cores 2",
    log:
        f"{RESULTS}/logs/report.log",
    benchmark:
        f"{RESULTS}/benchmarks/report.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/reproduction_report.py"


rule reproduction_report:
    input:
        summaries=lambda wildcards: [f"results/reproduction/{g}/summary.nc" for g in reproduction_grids()],
        timeseries=lambda wildcards: [f"results/reproduction/{g}/timeseries.nc" for g in reproduction_grids()],
    output:
        md="results/reproduction/REPRODUCTION.md",
        csv="results/reproduction/verdict.csv",
    params:
        grids=lambda wildcards: reproduction_grids(),
        extensions=lambda wildcards: reproduction_extensions(),
        roles=lambda wildcards: reproduction_roles(),
        command="snakemake reproduction",
    log:
        "results/reproduction/logs/report.log",
    benchmark:
        "results/reproduction/benchmarks/report.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/reproduction_report.py"
