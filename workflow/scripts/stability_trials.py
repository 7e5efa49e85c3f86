"""Rule stability_trials: every setting's trials -> trials.csv (studies.stability.merge_trials)."""

from studies.common import rule_log
from studies.stability import merge_trials

sm = snakemake  # noqa: F821 - provided by Snakemake
merge_trials(sm.input.trials, sm.output[0], rule_log(sm))
