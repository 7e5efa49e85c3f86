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

REPO = Path(__file__).resolve().parents[2]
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


def test_claim_in_process_takes_a_free_slot_and_holds_it_while_open(tmp_path, monkeypatch):
    """The simulate job's way (workflow/scripts/simulate.py): gpu_slot.claim in the job's process."""
    from gpu_slot import claim

    monkeypatch.setenv("SIMCORE_GPU_LOCK_DIR", str(tmp_path))
    monkeypatch.delenv("CUDA_VISIBLE_DEVICES", raising=False)
    first = claim(2, 1)
    assert [slot for slot, _ in first] == [0] and os.environ["CUDA_VISIBLE_DEVICES"] == "0"
    monkeypatch.delenv("CUDA_VISIBLE_DEVICES")  # as in a second job's process
    second = claim(2, 1)  # slot 0 is held by the open file of the first claim
    assert [slot for slot, _ in second] == [1] and os.environ["CUDA_VISIBLE_DEVICES"] == "1"
    for _, fh in first:
        fh.close()
    monkeypatch.delenv("CUDA_VISIBLE_DEVICES")
    third = claim(2, 1)
    assert [slot for slot, _ in third] == [0] and os.environ["CUDA_VISIBLE_DEVICES"] == "0"
    for _, fh in second + third:
        fh.close()
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "3")
    assert claim(0, 1) == [] and claim(2, 0) == [] and os.environ["CUDA_VISIBLE_DEVICES"] == "3"


def dry_run(*args) -> str:
    """Every job of the DAG (--forceall: whatever results the checkout already holds)."""
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-p", "--forceall", *args],
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_rules_pass_the_machines_and_the_jobs_gpus():
    """Dry run of the paper grid with gpu-local and 2 GPUs: each simulate job holds gpu=1
    (its script claims 1 of the machine's slots), each bench job asks gpu_slot for 1 of 2."""
    out = dry_run("--configfile", "config/paper.yaml", "--profile", "workflow/profiles/gpu-local",
                  "--resources", "gpu=2")
    sims = re.findall(r"rule simulate:.*?resources: ([^\n]+)", out, re.S)
    assert len(sims) == 20 and all(re.search(r"\bgpu=1\b", r) for r in sims)
    benches = re.findall(r"--devices (\d+) --need (\d+) -- python -m simcore bench", out)
    assert benches and set(benches) == {("2", "1")}
    plain = dry_run()
    sims = re.findall(r"rule simulate:.*?resources: ([^\n]+)", plain, re.S)
    assert sims and all(re.search(r"\bgpu=0\b", r) for r in sims)


@pytest.mark.slow
def test_a_simulate_job_claims_its_device(tmp_path):
    """A real simulate job (N = 300, a few steps, CPU) under `--resources gpu=2` with gpu: 1:
    its log names the device its claim gave it, and the locks are free afterwards."""
    import shutil

    import yaml

    wd = tmp_path / "wd"
    wd.mkdir()
    shutil.copy(REPO / "Snakefile", wd / "Snakefile")
    for name in ("workflow", "config"):
        shutil.copytree(REPO / name, wd / name, ignore=shutil.ignore_patterns("__pycache__", "site"))
    study = {"study": "gpu", "sweep": {"N": [300], "shear_rate": [500]},
             "fixed": {"t_end": 1.0e-6, "metrics_every": 10, "backend": "cpu"}}
    (wd / "study.yaml").write_text(yaml.safe_dump(study))
    env = {**os.environ, "SIMCORE_GPU_LOCK_DIR": str(tmp_path / "locks")}
    env.pop("CUDA_VISIBLE_DEVICES", None)
    run = wd / "results" / "gpu" / "runs" / "N~300" / "shear_rate~500" / "run.nc"
    proc = subprocess.run([sys.executable, "-m", "snakemake", str(run.relative_to(wd)), "--cores", "1",
                           "--configfile", "study.yaml", "--resources", "gpu=2",
                           "--set-resources", "simulate:gpu=1"], cwd=wd, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    log = (wd / "results" / "gpu" / "logs" / "simulate" / "N~300" / "shear_rate~500.log").read_text()
    assert "CUDA_VISIBLE_DEVICES=0" in log
    from gpu_slot import take_slots

    held = take_slots(2, 2, str(tmp_path / "locks"), timeout=5)  # both free once the job ended
    for _, fh in held:
        fh.close()
