"""Rule table1: the benchmark CSVs -> table1.csv (studies.paper.table1)."""

from studies.common import rule_log
from studies.paper import table1

sm = snakemake  # noqa: F821 - provided by Snakemake
table1(sm.input.bench, sm.params.bench, sm.output[0], rule_log(sm))
