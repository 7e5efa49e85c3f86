"""Rules stability_map and stability_scheme_map: trials.csv -> table, md, the map (studies.stability)."""

from studies.common import rule_log
from studies.stability import scheme_map, stability_map

sm = snakemake  # noqa: F821 - provided by Snakemake
draw = scheme_map if sm.params.spec.name == "stability/schemes" else stability_map
draw(sm.params.spec, sm.input.trials, sm.output, rule_log(sm))
