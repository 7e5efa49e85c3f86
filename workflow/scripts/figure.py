"""Rule figure: one of the paper's figures from its dataset (studies.figures.figure)."""

from studies.common import rule_log
from studies.figures import figure

sm = snakemake  # noqa: F821 - provided by Snakemake
figure(sm.wildcards.fig, next(iter(sm.input)), sm.output, rule_log(sm))
