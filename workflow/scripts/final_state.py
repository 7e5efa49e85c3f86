"""Rule final_state: the final frame of the largest run that did not fail, chains labelled
(studies.paper.final_state)."""

from studies.common import rule_log
from studies.paper import final_state

sm = snakemake  # noqa: F821 - provided by Snakemake
final_state(sm.params.spec, sm.input.runs, sm.output[0], rule_log(sm))
