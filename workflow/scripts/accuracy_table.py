"""Rule accuracy_table: accuracy.nc + timing.csv -> table.csv, table.md (studies.accuracy_table.table)."""

from studies.accuracy_table import table
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
table(sm.params.spec, sm.input.collected, sm.input.timing, {"csv": sm.output.csv, "md": sm.output.md}, rule_log(sm))
