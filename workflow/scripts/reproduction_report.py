"""Rule reproduction_report: every grid's summary.nc and timeseries.nc -> REPRODUCTION.md,
verdict.csv (studies.reproduction.report)."""

from studies.common import rule_log
from studies.reproduction import report

sm = snakemake  # noqa: F821 - provided by Snakemake
grids = {g: {"summary": s, "timeseries": t}
         for g, s, t in zip(sm.params.grids, sm.input.summaries, sm.input.timeseries)}
report(grids, {"md": sm.output.md, "csv": sm.output.csv}, rule_log(sm), extensions=sm.params.extensions,
       command=sm.params.command, roles=sm.params.roles)
