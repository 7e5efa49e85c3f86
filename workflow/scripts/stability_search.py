"""Rule stability_search: the largest stable dt of one setting -> trials.csv (studies.stability.search),
on GPU devices of its own when the job holds gpu slots (gpu_slot.claim)."""

from gpu_slot import claim
from studies.common import rule_log
from studies.stability import search

sm = snakemake  # noqa: F821 - provided by Snakemake
log = rule_log(sm)
slots = claim(sm.params.gpus, sm.resources.gpu)  # before anything touches CUDA; held until this process ends
search(sm.params.run, sm.params.search, sm.threads, sm.output[0], log)
