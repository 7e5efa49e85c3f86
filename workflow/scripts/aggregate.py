"""Rule aggregate: a study's run files -> timeseries.nc, summary.nc (studies.runs.aggregate)."""

from studies.common import rule_log
from studies.runs import aggregate

sm = snakemake  # noqa: F821 - provided by Snakemake
aggregate(sm.params.spec, sm.input.runs, {"timeseries": sm.output.timeseries, "summary": sm.output.summary},
          rule_log(sm))
