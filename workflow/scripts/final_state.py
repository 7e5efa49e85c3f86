"""Rule final_state: the largest run's final frame, chains labelled (studies.paper.final_state)."""

from studies.common import rule_log
from studies.paper import final_state

sm = snakemake  # noqa: F821 - provided by Snakemake
final_state(sm.input.run, sm.params.point, sm.params.coords, sm.output[0], rule_log(sm))
