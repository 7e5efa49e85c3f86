"""Rule aggregate: the run files -> timeseries.nc, summary.nc (studies.paper.aggregate)."""

from studies.common import rule_log
from studies.paper import aggregate

sm = snakemake  # noqa: F821 - provided by Snakemake
p = sm.params
aggregate(sm.input.runs, p.points, p.sweep, p.dims, p.coord_attrs, p.fixed, p.steady_fraction, p.study,
          {"timeseries": sm.output.timeseries, "summary": sm.output.summary}, rule_log(sm))
