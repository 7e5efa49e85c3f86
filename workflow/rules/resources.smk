# Resources of the simulate jobs as functions of the run's parameters (N above
# all): memory and time limits that a cluster needs (docs/pipeline.md "Resources").

import math
import os


# Memory and time limits of a simulate job from N (docs/pipeline.md "Resources").
# Peak RSS of `simcore run` (paper settings, 2 frames, /usr/bin/time -v):
# 249 MB at N = 10480 and 556 MB at N = 103100, i.e. 209 MB + 3.32 kB per particle.
MEM_BASE_MB, MEM_PER_PARTICLE_MB = 209.0, 3.32e-3
FRAME_BYTES_PER_PARTICLE = 3 * 49  # position, moment (f8) and pinned (i1), held about 3 times
# Seconds per step at the paper's settings, CPU backend, 2 threads, idle
# (results/bench/cpu_bench.csv: 0.0403 s at N = 10480, 0.356 s at N = 103100):
# 4.6 ms + 3.41 us per particle. GPU runs: the paper's GTX 480 (Table 1, 0.179 s
# at N = 103100: 1.74 us per particle) bounds any current GPU from above.
CPU_STEP_S, CPU_STEP_PER_PARTICLE_S = 4.6e-3, 3.41e-6
GPU_STEP_PER_PARTICLE_S = 1.74e-6
MEM_MARGIN = 1.5
TIME_MARGIN = {"cpu": 3.0, "gpu": 1.5}  # the GTX 480 bound is already generous


def simulate_mem_mb(wildcards):
    """MB: MEM_MARGIN x (base + per particle + the frames beyond the 2 measured)."""
    prm = RUN_PARAMETERS[wildcards.point]
    n_steps = int(round(prm["t_end"] / prm["dt"]))
    k = prm["snapshot_every"]
    frames = n_steps // k + 1 + (n_steps % k > 0) if k else 0  # steps 0, k, 2k, ... and the last
    extra = max(frames - 2, 0) * FRAME_BYTES_PER_PARTICLE * prm["N"] / 1e6
    return int(math.ceil(MEM_MARGIN * (MEM_BASE_MB + MEM_PER_PARTICLE_MB * prm["N"] + extra)))


def simulate_runtime(wildcards):
    """Minutes: the margin x steps x seconds per step, + 10 min for start-up and compilation."""
    prm = RUN_PARAMETERS[wildcards.point]
    n_steps = int(round(prm["t_end"] / prm["dt"]))
    if prm["backend"] == "cpu":
        per_step, margin = CPU_STEP_S + CPU_STEP_PER_PARTICLE_S * prm["N"], TIME_MARGIN["cpu"]
    else:  # auto or cuda: the jobs that hold a GPU
        per_step, margin = GPU_STEP_PER_PARTICLE_S * prm["N"], TIME_MARGIN["gpu"]
    return int(math.ceil(margin * n_steps * per_step / 60.0)) + 10


# GPUs: each job that holds `gpu` slots of the machine's `resources: gpu: D`
# (profile gpu-local) runs through workflow/scripts/gpu_slot.py, which gives it
# devices of its own through CUDA_VISIBLE_DEVICES (docs/pipeline.md "Profiles").
# relative to the working directory, so that a moved checkout does not change the rules' params
GPU_SLOT = os.path.relpath(os.path.normpath(os.path.join(workflow.current_basedir, "..", "scripts", "gpu_slot.py")))


def machine_gpus(wildcards):
    """D: the machine's gpu resource (`--resources gpu=D`); 0 when none is declared (SLURM jobs)."""
    res = workflow.global_resources.get("gpu")
    return int(getattr(res, "value", res) or 0)
