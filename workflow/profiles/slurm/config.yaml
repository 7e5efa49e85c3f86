# A SLURM cluster, through snakemake-executor-plugin-slurm:
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/slurm
# Site settings live here only: replace the CHANGE_ME values with your
# account and partitions (`sacctmgr show assoc user=$USER`, `sinfo -s`).
# Each simulate and bench job asks for one GPU; the rest run on CPU nodes.
executor: slurm
jobs: 40                 # jobs queued at once
latency-wait: 60         # s, for a shared file system
retries: 1
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_account: CHANGE_ME_ACCOUNT
  slurm_partition: CHANGE_ME_CPU_PARTITION
  runtime: 30            # min
  mem_mb: 4000
set-threads:
  simulate: 2
  bench: 2               # overrides the rule's "all local cores"
set-resources:
  simulate:
    slurm_partition: CHANGE_ME_GPU_PARTITION
    gpu: 1
    # gpu_model: a100    # optional, if the site names GPU models in gres
    runtime: 1440        # min; N = 1e6 over 2 ms took ~19 h on the paper's GTX 480
    mem_mb: 32000
  bench:
    slurm_partition: CHANGE_ME_GPU_PARTITION
    gpu: 1
    runtime: 60
    mem_mb: 32000
  final_state:
    mem_mb: 16000        # networkx on the largest run's frame (1e6 particles)
  aggregate:
    mem_mb: 16000
