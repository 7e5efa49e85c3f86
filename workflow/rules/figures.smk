# Figures 3-9 and Table 1, from the aggregated datasets only.

# Small jobs: on a cluster they run on the submitting machine, not as SLURM jobs.
localrules:
    figures,
    figure,
    table1_markdown,


rule figures:
    input:
        figure_files(),
        table_files(),
        f"{RESULTS}/config.yaml",


rule figure:
    input:
        unpack(lambda wildcards: figure_inputs(wildcards.fig)),
    output:
        png=report(
            f"{RESULTS}/figures/{{fig}}.png",
            caption="../report/figure.rst",
            category="Figures",
            labels={"figure": "{fig}"},
        ),
        pdf=f"{RESULTS}/figures/{{fig}}.pdf",
        caption=f"{RESULTS}/figures/{{fig}}.txt",
    params:
        study=STUDY,
    log:
        f"{RESULTS}/logs/figures/{{fig}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/{{fig}}.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/figure.py"


rule table1_markdown:
    input:
        f"{RESULTS}/table1.csv",
    output:
        report(f"{RESULTS}/table1.md", caption="../report/table1.rst", category="Table 1"),
    log:
        f"{RESULTS}/logs/table1_markdown.log",
    benchmark:
        f"{RESULTS}/benchmarks/table1_markdown.tsv"
    conda:
        "../envs/simcore.yaml"
    script:
        "../scripts/table1_markdown.py"
