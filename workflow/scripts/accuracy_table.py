"""Rule accuracy_table: accuracy.nc + timing.csv -> table.csv, table.md (studies.accuracy_table.table)."""

from studies.accuracy_table import table
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
p = sm.params
table(sm.input.collected, sm.input.timing, {"csv": sm.output.csv, "md": sm.output.md}, rule_log(sm),
      variants=p.variants, cases=p.cases, reference=p.reference, cutoff_reference=p.cutoff_reference,
      seed_variants=p.seed_variants, chaos_variant=p.chaos_variant, paper_dt=p.paper_dt)
