"""Rule sensitivity_report: every sub-study's summary.nc and the stability trials ->
table.csv/.md, exponents.csv/.md, stability.csv (studies.sensitivity.report)."""

from studies.common import rule_log
from studies.sensitivity import report

sm = snakemake  # noqa: F821 - provided by Snakemake
report(sm.params.spec, dict(zip(sm.params.parts, sm.input.summaries)), sm.input.trials, dict(sm.output.items()),
       rule_log(sm))
