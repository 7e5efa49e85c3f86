"""Rule accuracy_figure: one figure of the accuracy study (studies.accuracy_figures.figure)."""

from studies.accuracy_figures import figure
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
rule_log(sm)
figure(sm.wildcards.accfig, sm.params.spec, dict(sm.input.items()), sm.output)
