"""Rules accuracy_reference, accuracy_run: one run of the accuracy study (studies.accuracy.run)."""

from studies.accuracy import run
from studies.common import rule_log

sm = snakemake  # noqa: F821 - provided by Snakemake
run(sm.params.config, sm.params.perturb, sm.params.keep_frames_until, sm.threads, sm.output[0], rule_log(sm))
