"""Rule sensitivity_figure: one knob's figure from table.csv (studies.sensitivity.figure)."""

from studies.common import rule_log
from studies.sensitivity import figure

sm = snakemake  # noqa: F821 - provided by Snakemake
figure(sm.params.spec, sm.input[0], sm.wildcards.parameter, sm.output, rule_log(sm))
