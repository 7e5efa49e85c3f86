"""Rule stability_spectral_report: spectral.csv -> spectral.md, the figure (studies.spectral.spectral_report)."""

from studies.common import rule_log
from studies.spectral import spectral_report

sm = snakemake  # noqa: F821 - provided by Snakemake
spectral_report(sm.input.spectral, sm.params.quick_final_state, sm.output, rule_log(sm))
