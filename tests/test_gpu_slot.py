"""gpu-local: every job that holds a GPU gets a device of its own through
CUDA_VISIBLE_DEVICES (workflow/scripts/gpu_slot.py), and the rules pass the
machine's and the job's gpu resources to it (a dry run)."""

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SLOT = REPO / "workflow" / "scripts" / "gpu_slot.py"


def start(devices, need, out: Path, lock_dir: Path, hold: Path | None = None, visible=None):
    """A job that records its CUDA_VISIBLE_DEVICES, then waits until ``hold`` disappears."""
    env = {**os.environ, "SIMCORE_GPU_LOCK_DIR": str(lock_dir)}
    env.pop("CUDA_VISIBLE_DEVICES", None)
    if visible is not None:
        env["CUDA_VISIBLE_DEVICES"] = visible
    script = f'echo "${{CUDA_VISIBLE_DEVICES-unset}}" > {out}.tmp && mv {out}.tmp {out}'
    if hold is not None:
        script += f"; while [ -e {hold} ]; do sleep 0.05; done"
    return subprocess.Popen([sys.executable, str(SLOT), "--devices", str(devices), "--need", str(need),
                             "--", "sh", "-c", script], env=env, stderr=subprocess.PIPE, text=True)


def wait_for(path: Path, timeout=30.0) -> str:
    end = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < end, f"{path} not written"
        time.sleep(0.05)
    return path.read_text().strip()


def test_concurrent_jobs_get_distinct_devices_and_a_freed_one_is_reused(tmp_path):
    locks, hold = tmp_path / "locks", tmp_path / "hold"
    hold.touch()
    jobs = [start(3, 1, tmp_path / f"job{k}", locks, hold) for k in range(3)]
    seen = sorted(wait_for(tmp_path / f"job{k}") for k in range(3))
    assert seen == ["0", "1", "2"]  # three jobs, three devices, none shared
    # a fourth job waits: every slot is held
    late = start(3, 1, tmp_path / "late", locks)
    time.sleep(1.0)
    assert not (tmp_path / "late").exists() and late.poll() is None
    hold.unlink()  # the three finish and release their slots
    for job in jobs:
        assert job.wait(30) == 0
    assert wait_for(tmp_path / "late") in {"0", "1", "2"}
    assert late.wait(30) == 0


def test_a_two_gpu_job_gets_two_devices(tmp_path):
    job = start(4, 2, tmp_path / "two", tmp_path / "locks")
    assert job.wait(30) == 0
    assert len(set(wait_for(tmp_path / "two").split(","))) == 2


def test_slots_map_onto_the_callers_visible_devices(tmp_path):
    locks, hold = tmp_path / "locks", tmp_path / "hold"
    hold.touch()
    a = start(2, 1, tmp_path / "a", locks, hold, visible="5,7")
    b = start(2, 1, tmp_path / "b", locks, hold, visible="5,7")
    assert sorted([wait_for(tmp_path / "a"), wait_for(tmp_path / "b")]) == ["5", "7"]
    hold.unlink()
    assert a.wait(30) == 0 and b.wait(30) == 0


@pytest.mark.parametrize("devices,need", [(0, 1), (2, 0)])
def test_without_gpu_resources_the_command_runs_unchanged(tmp_path, devices, need):
    job = start(devices, need, tmp_path / "out", tmp_path / "locks", visible="3")
    assert job.wait(30) == 0
    assert wait_for(tmp_path / "out") == "3"


def test_a_job_needing_more_gpus_than_the_machine_has_fails(tmp_path):
    job = start(1, 2, tmp_path / "out", tmp_path / "locks")
    assert job.wait(30) != 0 and "needs 2 GPUs, the machine has 1" in job.stderr.read()


def test_rules_pass_the_machines_and_the_jobs_gpus(tmp_path):
    """Dry run of the paper grid with gpu-local and 2 GPUs: each simulate job asks gpu_slot for 1 of 2."""
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-p", "--configfile", "config/paper.yaml",
                           "--profile", "workflow/profiles/gpu-local", "--resources", "gpu=2"],
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    sims = re.findall(r"python (\S+) --devices (\d+) --need (\d+) -- python -m simcore run", proc.stdout)
    assert len(sims) == 20 and set(sims) == {("workflow/scripts/gpu_slot.py", "2", "1")}
    benches = re.findall(r"--devices (\d+) --need (\d+) -- python -m simcore bench", proc.stdout)
    assert benches and set(benches) == {("2", "1")}
    plain = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-p"], cwd=REPO,
                           capture_output=True, text=True, timeout=300)
    assert plain.returncode == 0 and "--devices 0 --need 0 -- python -m simcore run" in plain.stdout
