"""Rule accuracy_timing: seconds per step of every variant -> timing.csv (studies.accuracy.timing)."""

from studies.accuracy import timing
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
timing(sm.params.spec, sm.input.states, sm.output[0], rule_log(sm))
