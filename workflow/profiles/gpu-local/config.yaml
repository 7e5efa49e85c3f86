# One machine with CUDA GPUs:
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/gpu-local
# `resources: gpu` is the machine's GPU count (here 1; on a 4-GPU machine
# give 4, or `--resources gpu=4`). Every job that may run simcore on CUDA
# (simulate, the dt searches, bench) holds `gpu: 1`, so at most that many run
# at once, and each runs on a device of its own: workflow/scripts/gpu_slot.py
# takes a free device slot and sets CUDA_VISIBLE_DEVICES for the job. A run
# whose study names backend cpu (the accuracy and stability studies) holds
# its slot on the CPU. Aggregation and figures use the CPU.
cores: all
resources:
  gpu: 1
set-resources:
  simulate:
    gpu: 1
  stability_search:
    gpu: 1
  bench:
    gpu: 1
  # they time and evaluate on the CPU (backend cpu in their code): no GPU
  accuracy_timing:
    gpu: 0
  accuracy_solvers:
    gpu: 0
  stability_spectral:
    gpu: 0
  accuracy_collect:
    gpu: 0
# The backend of every run whose study config names none (the study config's
# top-level `backend`): the GPU jobs above run on CUDA. A `--config` on the
# command line replaces this list: repeat backend=cuda in it.
config:
  - backend=cuda
set-threads:
  simulate: 1   # the host side of a CUDA run
  stability_search: 1
  bench: 1
  stability_spectral: 1
  accuracy_collect: 1
  # CPU timings have the machine to themselves (capped at the cores: every one)
  accuracy_timing: 1024
  accuracy_solvers: 1024
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
