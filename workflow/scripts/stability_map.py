"""Rule stability_map: trials.csv -> table.csv, table.md, the map (studies.stability.stability_map)."""

from studies.common import rule_log
from studies.stability import stability_map

sm = snakemake  # noqa: F821 - provided by Snakemake
stability_map(sm.params.spec, sm.input.trials, sm.output, rule_log(sm))
