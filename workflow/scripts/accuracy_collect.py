"""Rule accuracy_collect: every run of the study -> accuracy.nc (studies.accuracy.collect)."""

from studies.accuracy import collect
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
collect(sm.params.spec, sm.input.runs, sm.output[0], rule_log(sm))
