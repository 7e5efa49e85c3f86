# Local runs on one machine:
#   snakemake --cores 2 --workflow-profile workflow/profiles/default
# The workflow runs the same without this profile; it adds conveniences and
# names the threads of every rule whose jobs run simcore.
# Runs take one thread each, so `--cores N` runs N of them side by side: on a
# shared 2-core machine two one-thread runs finish sooner than one two-thread
# run at a time (numba's threads slow down badly when anything else runs).
# A timing (bench, accuracy_timing, accuracy_solvers) has the machine to
# itself: Snakemake caps a job's threads at --cores, so 1024 means every core
# it was given, what those rules take without a profile.
set-threads:
  simulate: 1
  stability_search: 1
  stability_spectral: 1
  accuracy_collect: 1     # a converged evaluation per run
  bench: 1024
  accuracy_timing: 1024
  accuracy_solvers: 1024
# The backend of every run whose study config names none (the study config's
# top-level `backend`); local runs are CPU runs. A `--config` on the command
# line replaces this list: repeat backend=cpu in it.
config:
  - backend=cpu
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
