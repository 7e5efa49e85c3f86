# Resources of the simulate jobs as functions of the run's parameters (N above
# all): memory and time limits that a cluster needs (docs/profiles.md, "Resources").

import math
import os

from simcore import make_params
from simcore.runs.resources import host_bytes


# Memory and time limits of a simulate job from N (docs/profiles.md, "Resources").
# Memory: the estimate every run checks itself against before any work
# (simcore.runs.resources.host_bytes: measured bytes per particle, the frames kept),
# times a margin.
# Seconds per step at the paper's settings, CPU backend, 2 threads, idle
# (results/bench/cpu_bench.csv: 0.0403 s at N = 10480, 0.356 s at N = 103100):
# 4.6 ms + 3.41 us per particle. GPU runs: the paper's GTX 480 (Table 1, 0.179 s
# at N = 103100: 1.74 us per particle) bounds any current GPU from above.
CPU_STEP_S, CPU_STEP_PER_PARTICLE_S = 4.6e-3, 3.41e-6
GPU_STEP_PER_PARTICLE_S = 1.74e-6
MEM_MARGIN = 1.5
TIME_MARGIN = {"cpu": 3.0, "gpu": 1.5}  # the GTX 480 bound is already generous


def run_parameters(wildcards):
    """The complete parameters of the run of a simulate job."""
    return study(wildcards.study).points[wildcards.point]


def simulate_mem_mb(wildcards):
    """MB: MEM_MARGIN x simcore.runs.resources.host_bytes of the run."""
    return int(math.ceil(MEM_MARGIN * host_bytes(make_params(run_parameters(wildcards))) / 1e6))


def simulate_runtime(wildcards):
    """Minutes: the margin x steps x seconds per step, + 10 min for start-up and compilation."""
    prm = run_parameters(wildcards)
    n_steps = int(round(prm["t_end"] / prm["dt"]))
    if prm["backend"] != "cuda":  # auto may land on the CPU: the CPU's time bounds both
        per_step, margin = CPU_STEP_S + CPU_STEP_PER_PARTICLE_S * prm["N"], TIME_MARGIN["cpu"]
    else:  # the jobs that hold a GPU
        per_step, margin = GPU_STEP_PER_PARTICLE_S * prm["N"], TIME_MARGIN["gpu"]
    return int(math.ceil(margin * n_steps * per_step / 60.0)) + 10


# GPUs: each job that holds `gpu` slots of the machine's `resources: gpu: D`
# (profile gpu-local) runs through workflow/scripts/gpu_slot.py, which gives it
# devices of its own through CUDA_VISIBLE_DEVICES (docs/profiles.md).
# relative to the working directory, so that a moved checkout does not change the rules' params
GPU_SLOT = os.path.relpath(os.path.normpath(os.path.join(workflow.current_basedir, "..", "scripts", "gpu_slot.py")))


def machine_gpus(wildcards):
    """D: the machine's gpu resource (`--resources gpu=D`); 0 when none is declared (SLURM jobs)."""
    res = workflow.global_resources.get("gpu")
    return int(getattr(res, "value", res) or 0)
