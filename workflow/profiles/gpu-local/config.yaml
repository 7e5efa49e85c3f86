# One machine with one CUDA GPU:
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/gpu-local
# Every simulate and bench job holds the GPU (`gpu: 1` of the `gpu: 1` the
# machine has), so they run one at a time; aggregation and figures run on the
# CPU beside them. With more GPUs, raise resources.gpu.
cores: all
resources:
  gpu: 1
set-resources:
  simulate:
    gpu: 1
  bench:
    gpu: 1
set-threads:
  simulate: 1   # the host side of a CUDA run
  bench: 1
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
