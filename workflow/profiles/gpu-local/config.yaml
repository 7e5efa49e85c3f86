# One machine with CUDA GPUs:
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/gpu-local
# `resources: gpu` is the machine's GPU count (here 1; on a 4-GPU machine
# give 4, or `--resources gpu=4`). Every simulate and bench job holds
# `gpu: 1`, so at most that many run at once, and each runs on a device of
# its own: workflow/scripts/gpu_slot.py takes a free device slot and sets
# CUDA_VISIBLE_DEVICES for the job. Aggregation and figures use the CPU.
cores: all
resources:
  gpu: 1
set-resources:
  simulate:
    gpu: 1
  sensitivity_simulate:
    gpu: 1
  bench:
    gpu: 1
# The backend of every run whose study config names none (the study config's
# top-level `backend`): the GPU jobs above run on CUDA. A `--config` on the
# command line replaces this list: repeat backend=cuda in it.
config:
  - backend=cuda
set-threads:
  simulate: 1   # the host side of a CUDA run
  bench: 1
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
