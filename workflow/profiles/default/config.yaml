# Local runs on one machine:
#   snakemake --cores 2 --workflow-profile workflow/profiles/default
# The workflow runs the same without this profile; it only adds conveniences.
# Simulation jobs take one thread each, so `--cores N` runs N of them side by
# side: on a shared 2-core machine two one-thread runs finish sooner than one
# two-thread run at a time (numba's threads slow down badly when anything
# else runs). A benchmark job takes all --cores (see workflow/rules/simulate.smk).
set-threads:
  simulate: 1
# The backend of every run whose study config names none (the study config's
# top-level `backend`); local runs are CPU runs. A `--config` on the command
# line replaces this list: repeat backend=cpu in it.
config:
  - backend=cpu
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
