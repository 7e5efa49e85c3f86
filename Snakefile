# The MR-fluid studies: config -> simcore runs -> aggregated datasets -> figures and tables.
#
#   snakemake --cores 2                                   the quick study (config/config.yaml)
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/slurm
#   snakemake figures --cores 1 --config from_datasets=True   figures and tables only
#   snakemake trajectories --cores 2                     every run's frames for OVITO (AMBER NetCDF)
#   snakemake accuracy | stability | sensitivity | reproduction --cores 2   a side study
#
# See docs/pipeline.md.

from snakemake.utils import min_version

min_version("9.0")


# A study config given with --configfile replaces the default one instead of
# being merged into it, so that two studies' sweeps never mix. It is the only
# config file Snakemake reads: common.smk validates and freezes it into CONFIG,
# the copy that everything after it reads; a side study's config
# (config/<study>.yaml) is read only when one of its targets is asked for.
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/resources.smk"


report: "workflow/report/workflow.rst"


localrules:
    all,


# A run that stopped with a model error does not stop the study (docs/pipeline.md,
# "When something fails"); the end of the output names every such point.
onsuccess:
    warn_failed_points()


rule all:
    input:
        figure_files(),
        table_files(),
        main_verdict_files(),
        f"{RESULTS}/config.yaml",


# The runs' frames as AMBER NetCDF trajectories for OVITO and MDAnalysis, on request
# (`snakemake trajectories`): no figure or table reads them, so `all` does not make them.
if not FROM_DATASETS:

    localrules:
        trajectories,

    rule trajectories:
        input:
            trajectory_files(),


# With from_datasets, no rule that runs simcore or reads raw runs is defined: the
# datasets on disk are given (docs/pipeline.md, "Figures without re-simulating").
if not FROM_DATASETS:

    include: "workflow/rules/simulate.smk"
    include: "workflow/rules/aggregate.smk"


include: "workflow/rules/figures.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/accuracy.smk"
include: "workflow/rules/stability.smk"
include: "workflow/rules/sensitivity.smk"
include: "workflow/rules/reproduction.smk"


# Nothing changed `config` after common.smk froze it (no configfile line below it).
check_config_unchanged(config)
