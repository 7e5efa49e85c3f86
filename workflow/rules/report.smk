# The study's config as a report item (`snakemake --report report.html`,
# docs/pipeline.md "Report"). Small: runs on the submitting machine.

localrules:
    study_config,


rule study_config:
    output:
        report(f"{RESULTS}/config.yaml", caption="../report/config.rst", category="Study"),
    params:
        # the main study's keys (normalised, defaults filled in)
        config={k: v for k, v in CONFIG.items() if k != "from_datasets"},
    log:
        f"{RESULTS}/logs/study_config.log",
    benchmark:
        f"{RESULTS}/benchmarks/study_config.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/study_config.py"
