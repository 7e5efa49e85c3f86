"""Rule accuracy_timing: seconds per step of every variant -> timing.csv (studies.accuracy.timing)."""

from studies.accuracy import timing
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
p = sm.params
timing(sm.input.states, p.steps, p.jobs, p.warmup, p.repeats, p.paper_dt, sm.output[0], rule_log(sm))
