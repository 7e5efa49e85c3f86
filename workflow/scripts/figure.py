"""Rule figure: one of Figs. 3-9 from its dataset (studies.paper_figures.figure)."""

from studies.common import rule_log
from studies.paper_figures import figure

sm = snakemake  # noqa: F821 - provided by Snakemake
figure(sm.wildcards.fig, next(iter(sm.input)), sm.output, rule_log(sm))
