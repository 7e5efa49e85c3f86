"""Rule stability_map: every setting's trials -> trials.csv, table.csv, table.md, map (studies.stability.stability_map)."""

from studies.common import rule_log
from studies.stability import stability_map

sm = snakemake  # noqa: F821 - provided by Snakemake
stability_map(sm.input.trials, sm.params.settings, sm.params.search, sm.params.paper_dt, sm.output, rule_log(sm))
