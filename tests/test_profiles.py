"""Profiles: the tracked SLURM profile holds no site values, make_site.py
writes the per-user one, and the simulate jobs' memory and time follow the
measured lines of docs/pipeline.md "Resources" (a dry run of the paper grid)."""

import math
import re
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def test_tracked_slurm_profile_has_no_site_values():
    text = (REPO / "workflow/profiles/slurm/config.yaml").read_text()
    profile = yaml.safe_load(text)
    assert "CHANGE_ME" not in text
    assert profile["executor"] == "slurm"
    for block in [profile.get("default-resources", {})] + list(profile.get("set-resources", {}).values()):
        assert "slurm_account" not in block and "slurm_partition" not in block
    assert "workflow/profiles/site/" in (REPO / ".gitignore").read_text().splitlines()


def test_make_site_writes_the_per_user_profile(tmp_path):
    out = tmp_path / "site"
    subprocess.run([sys.executable, str(REPO / "workflow/profiles/make_site.py"), "--account", "proj42",
                    "--partition", "cpu", "--gpu-partition", "gpu", "--set", "simulate.gpu_model=a100",
                    "--out", str(out)], check=True, timeout=60)
    site = yaml.safe_load((out / "config.yaml").read_text())
    tracked = yaml.safe_load((REPO / "workflow/profiles/slurm/config.yaml").read_text())
    assert site["default-resources"] == {**tracked["default-resources"], "slurm_account": "proj42",
                                         "slurm_partition": "cpu"}
    assert site["set-resources"]["simulate"] == {"gpu": 1, "slurm_partition": "gpu", "gpu_model": "a100"}
    assert site["set-resources"]["bench"]["slurm_partition"] == "gpu"
    assert {k: v for k, v in site.items() if k not in ("default-resources", "set-resources")} == \
        {k: v for k, v in tracked.items() if k not in ("default-resources", "set-resources")}
    subprocess.run([sys.executable, str(REPO / "workflow/profiles/make_site.py"), "--partition", "debug",
                    "--gpu-partition", "debug", "--no-gpu", "--out", str(out)], check=True, timeout=60)
    site = yaml.safe_load((out / "config.yaml").read_text())
    assert "slurm_account" not in site["default-resources"]
    assert site["set-resources"]["simulate"]["gpu"] == 0 and site["set-resources"]["bench"]["gpu"] == 0
    assert site["config"] == ["backend=cpu"] and tracked["config"] == ["backend=cuda"]


def expected(N, n_steps, cpu):
    """docs/pipeline.md "Resources" (simcore.resources), with first_last frames (2: no extra)."""
    mem = math.ceil(1.5 * (362.0 + 3.37e-3 * N))
    per_step = 4.6e-3 + 3.41e-6 * N if cpu else 1.74e-6 * N
    return mem, math.ceil((3.0 if cpu else 1.5) * n_steps * per_step / 60) + 10


def simulate_resources(*args) -> dict:
    """{N: (mem_mb, runtime)} of the simulate jobs of a dry run."""
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--forceall", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    jobs = re.findall(r"rule simulate:.*?wildcards: point=N~(\d+)/shear_rate~\d+.*?resources: ([^\n]+)",
                      proc.stdout, re.S)
    seen = {}
    for n, res in jobs:
        values = dict(kv.split("=", 1) for kv in res.split(", "))
        seen.setdefault(int(n), set()).add((int(values["mem_mb"]), int(values["runtime"])))
    assert all(len(v) == 1 for v in seen.values())
    return {n: v.pop() for n, v in seen.items()}


def test_simulate_jobs_ask_memory_and_time_from_N():
    paper = simulate_resources("--configfile", "config/paper.yaml", "--profile", "workflow/profiles/gpu-local")
    assert sorted(paper) == [1380, 10480, 103100, 1000000]
    for n, got in paper.items():  # paper.yaml: backend cuda, 40000 steps
        assert got == expected(n, 40000, cpu=False), n
    assert paper[1000000] == (5598, 1750)
    # config/config.yaml names no backend, 2 ms at dt = 4e-7 s: without a profile the runs
    # are auto (the CPU's time limit bounds both), the gpu-local profile makes them cuda
    quick = simulate_resources()
    assert sorted(quick) == [1380, 10480]
    for n, got in quick.items():
        assert got == expected(n, 5000, cpu=True), n
    quick_gpu = simulate_resources("--profile", "workflow/profiles/gpu-local")
    for n, got in quick_gpu.items():
        assert got == expected(n, 5000, cpu=False), n
