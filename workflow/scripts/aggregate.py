"""Rule aggregate: a study's run files -> timeseries.nc, summary.nc (studies.paper.aggregate)."""

from studies.common import rule_log
from studies.paper import aggregate

sm = snakemake  # noqa: F821 - provided by Snakemake
aggregate(sm.params.spec, sm.input.runs, {"timeseries": sm.output.timeseries, "summary": sm.output.summary},
          rule_log(sm))
