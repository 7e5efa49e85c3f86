"""Rule simulate: one simcore run per sweep point (studies.paper.simulate)."""

from studies.common import rule_log
from studies.paper import simulate

sm = snakemake  # noqa: F821 - provided by Snakemake
simulate(sm.params.config, sm.threads, sm.output.run, sm.output.params, rule_log(sm))
