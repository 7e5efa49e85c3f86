"""Rule simulate: one simcore run of a study (studies.runs.simulate, the run's
studies.spec.RunSpec), on GPU devices of its own when the job holds gpu slots
(gpu_slot.claim)."""

import os

from gpu_slot import claim
from studies.common import rule_log
from studies.runs import simulate

sm = snakemake  # noqa: F821 - provided by Snakemake
log = rule_log(sm)
# before anything touches CUDA (simcore starts it lazily); held until this process ends
slots = claim(sm.params.gpus, sm.resources.gpu)
if slots:
    log.info("gpu slots %s: CUDA_VISIBLE_DEVICES=%s", [s for s, _ in slots], os.environ["CUDA_VISIBLE_DEVICES"])
try:
    simulate(sm.params.run, sm.threads, sm.output.run, sm.output.params, log)
except KeyboardInterrupt as e:  # SIGINT or SIGTERM (simcore.errors.Interrupted): stopped between two steps
    log.error("interrupted: %s", e)
    raise SystemExit(130) from None
