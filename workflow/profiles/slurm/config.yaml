# A SLURM cluster, through snakemake-executor-plugin-slurm. This is the
# template every site shares; it holds no account and no partition. Make your
# per-user profile from it once (git-ignored, docs/profiles.md):
#   python workflow/profiles/make_site.py --account ACCOUNT --partition CPU_PART --gpu-partition GPU_PART
#   snakemake --configfile config/paper.yaml --profile workflow/profiles/site
# Every job that may run simcore on CUDA (simulate, the dt searches, bench)
# asks for one GPU; simulate jobs ask for memory and time as functions of N
# (workflow/rules/resources.smk); the CPU timings and evaluations ask for
# their own; aggregation, figures and tables run on the submitting machine
# (localrules).
executor: slurm
jobs: 40                 # jobs queued at once
latency-wait: 60         # s, for a shared file system
retries: 1
rerun-incomplete: true
printshellcmds: true
default-resources:
  runtime: 30            # min
  mem_mb: 4000
set-threads:
  simulate: 2
  stability_search: 2
  bench: 2               # overrides the rule's "all local cores"
  accuracy_timing: 2     # the job's own share of a node: times on one thread beside nothing else
  accuracy_solvers: 2
  stability_spectral: 2
  accuracy_collect: 1
set-resources:
  simulate:
    gpu: 1
  stability_search:      # one setting's trials, each up to 2e-4 s of N = 1380
    gpu: 1
    runtime: 120
  bench:
    gpu: 1
    runtime: 60
    mem_mb: 32000
  accuracy_timing:       # every variant at N = 1380 and 10480
    runtime: 120
    mem_mb: 8000
  accuracy_solvers:
    runtime: 60
    mem_mb: 8000
  accuracy_collect:      # a converged evaluation of every run's last frame
    runtime: 60
    mem_mb: 8000
  stability_spectral:    # sparse eigenvalues of C_p T at N = 10480
    runtime: 120
    mem_mb: 16000
  final_state:
    mem_mb: 16000        # one frame of the largest run, chains with networkx (1e6 particles)
# The backend of every run whose study config names none (the study config's
# top-level `backend`): the GPU jobs above run on CUDA (make_site.py --no-gpu
# writes backend=cpu). A `--config` on the command line replaces this list.
config:
  - backend=cuda
