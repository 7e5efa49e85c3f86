"""Rule table1_markdown: table1.csv -> table1.md (studies.paper.table1_markdown)."""

from studies.common import read_csv, rule_log, write_text
from studies.paper import table1_markdown

sm = snakemake  # noqa: F821 - provided by Snakemake
rows = read_csv(sm.input[0])
rule_log(sm).info("%d rows", len(rows))
write_text(sm.output[0], table1_markdown(rows))
