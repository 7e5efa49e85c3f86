# The MR-fluid study: config -> simcore runs -> aggregated datasets -> figures and Table 1.
#
#   snakemake --cores 2                                   the quick study (config/config.yaml)
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/slurm
#   snakemake figures --cores 1 --config from_datasets=True   figures and tables only
#
# See docs/pipeline.md.

from snakemake.utils import min_version

min_version("9.0")


# A study config given with --configfile replaces the default one instead of
# being merged into it, so that two studies' sweeps never mix.
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"


# The side studies' configs, each under its study's key (accuracy:, stability:,
# sensitivity:). Every config file is read here, before common.smk, which
# validates, normalises and freezes the config once into CONFIG, the copy that
# everything after it reads (Snakemake puts the raw --configfile and --config
# values back into `config` at every configfile line).
configfile: "config/accuracy.yaml"
configfile: "config/stability.yaml"
configfile: "config/sensitivity.yaml"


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
        f"{RESULTS}/config.yaml",
        [] if FROM_DATASETS else trajectory_files(),


if not FROM_DATASETS:

    include: "workflow/rules/simulate.smk"
    include: "workflow/rules/aggregate.smk"


include: "workflow/rules/figures.smk"
include: "workflow/rules/report.smk"


include: "workflow/rules/accuracy.smk"
include: "workflow/rules/stability.smk"
include: "workflow/rules/sensitivity.smk"


# Nothing changed `config` after common.smk froze it (no configfile line below it).
check_config_unchanged(config)
