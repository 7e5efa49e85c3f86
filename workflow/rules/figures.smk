# The paper's figures of every study that draws them (the main study,
# reproduction/<grid>), and Table 1, from the aggregated datasets only.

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
        unpack(figure_input),
    output:
        png=report(
            "results/{study}/figures/{fig}.png",
            caption="../report/figure.rst",
            category="Figures",
            labels={"figure": "{fig}"},
        ),
        pdf="results/{study}/figures/{fig}.pdf",
        caption="results/{study}/figures/{fig}.txt",
    params:
        study=lambda wildcards: wildcards.study,
    log:
        "results/{study}/logs/figures/{fig}.log",
    benchmark:
        "results/{study}/benchmarks/figures/{fig}.tsv"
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
