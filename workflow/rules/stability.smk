# The stability study: the largest stable time step per setting, and the
# spectral radius of the mutual-dipole iteration (docs/stability.md); the dt
# search also serves the sensitivity study.
#
#   snakemake stability --cores 2
#
# Its config, config/stability.yaml (the keys under `stability:`), is read and
# checked (workflow/schemas/stability.schema.yaml, studies/stability_spec.py)
# when a target of the study is asked for. Data path: config ->
# search/<setting>/trials.csv -> trials.csv -> table.csv, table.md, the map;
# chains/runs/state~<state>/run.nc (the simulate rule) + the quick study's
# final_state.nc + clusters -> spectral.csv -> spectral.md, the figure.


rule stability:
    input:
        "results/stability/table.csv",
        "results/stability/table.md",
        "results/stability/trials.csv",
        "results/stability/spectral.csv",
        "results/stability/spectral.md",
        [f"results/stability/figures/{fig}.{ext}" for fig in ("map", "spectral") for ext in ("png", "pdf", "txt")],
        "results/stability/table_schemes.md",
        [f"results/stability/figures/map_schemes.{ext}" for ext in ("png", "pdf", "txt")],


if not FROM_DATASETS:

    # The trials of one setting of a search study (stability/search, sensitivity/stability):
    # a bisection on dt from the setting's parameters (its spec's point).
    rule stability_search:
        output:
            "results/{study}/{point}/trials.csv",
        params:
            run=lambda wildcards: study(wildcards.study).run(wildcards.point),
            search=lambda wildcards: study(wildcards.study).settings["search"],
            gpus=machine_gpus,
        resources:
            gpu=0,  # profiles give the search jobs a GPU (set-resources)
        log:
            "results/{study}/logs/search/{point}.log",
        benchmark:
            "results/{study}/benchmarks/search/{point}.tsv"
        conda:
            "../envs/simcore.yaml"
        script:
            "../scripts/stability_search.py"

    rule stability_trials:
        input:
            trials=lambda wildcards: [f"results/stability/search/{s}/trials.csv"
                                      for s in study("stability/search").points],
        output:
            "results/stability/trials.csv",
        log:
            "results/stability/logs/trials.log",
        benchmark:
            "results/stability/benchmarks/trials.tsv"
        conda:
            "../envs/simcore.yaml"
        script:
            "../scripts/stability_trials.py"

    rule stability_scheme_trials:
        input:
            trials=lambda wildcards: [f"results/stability/schemes/{s}/trials.csv"
                                      for s in study("stability/schemes").points],
        output:
            "results/stability/schemes/trials.csv",
        log:
            "results/stability/logs/scheme_trials.log",
        benchmark:
            "results/stability/benchmarks/scheme_trials.tsv"
        conda:
            "../envs/simcore.yaml"
        script:
            "../scripts/stability_trials.py"

    rule stability_spectral:
        input:
            chains=lambda wildcards: study("stability/chains").run_files(),
            quick_final_state=lambda wildcards: study("stability").settings["spectral"]["quick_final_state"],
        output:
            "results/stability/spectral.csv",
        params:
            spec=lambda wildcards: study("stability"),
        log:
            "results/stability/logs/spectral.log",
        benchmark:
            "results/stability/benchmarks/spectral.tsv"
        conda:
            "../envs/simcore.yaml"
        script:
            "../scripts/stability_spectral.py"


localrules:
    stability_map,
    stability_scheme_map,
    stability_spectral_report,


rule stability_map:
    input:
        trials="results/stability/trials.csv",
    output:
        table="results/stability/table.csv",
        md="results/stability/table.md",
        png="results/stability/figures/map.png",
        pdf="results/stability/figures/map.pdf",
        caption="results/stability/figures/map.txt",
    params:
        spec=lambda wildcards: study("stability"),
    log:
        "results/stability/logs/map.log",
    benchmark:
        "results/stability/benchmarks/map.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/stability_map.py"


rule stability_scheme_map:
    input:
        trials="results/stability/schemes/trials.csv",
    output:
        table="results/stability/table_schemes.csv",
        md="results/stability/table_schemes.md",
        png="results/stability/figures/map_schemes.png",
        pdf="results/stability/figures/map_schemes.pdf",
        caption="results/stability/figures/map_schemes.txt",
    params:
        spec=lambda wildcards: study("stability/schemes"),
    log:
        "results/stability/logs/map_schemes.log",
    benchmark:
        "results/stability/benchmarks/map_schemes.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/stability_map.py"


rule stability_spectral_report:
    input:
        spectral="results/stability/spectral.csv",
    output:
        md="results/stability/spectral.md",
        png="results/stability/figures/spectral.png",
        pdf="results/stability/figures/spectral.pdf",
        caption="results/stability/figures/spectral.txt",
    params:
        quick_final_state=lambda wildcards: study("stability").settings["spectral"]["quick_final_state"],
    log:
        "results/stability/logs/spectral_report.log",
    benchmark:
        "results/stability/benchmarks/spectral_report.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/stability_spectral_report.py"
