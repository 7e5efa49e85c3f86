"""Rule accuracy_collect: every run of the study -> accuracy.nc (studies.accuracy.collect)."""

from studies.accuracy import collect
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
p = sm.params
collect(sm.input.runs, p.runs, p.cases, p.reference, p.cutoff_reference, p.chaos_variant, p.sample_every,
        p.trajectory_time, p.steady_fraction, p.converged, sm.output[0], rule_log(sm))
