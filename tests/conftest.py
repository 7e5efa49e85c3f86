"""Helpers shared by the test files: a copy of the workflow to run Snakemake in, and Snakemake
itself in a child process. (Plain functions: ``from conftest import workdir, snakemake``.)"""

import shutil
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def workdir(path: Path, config: dict | None = None, config_name: str = "study.yaml") -> Path:
    """``path`` with a copy of Snakefile, workflow/ and config/ (and ``config`` written as
    ``config_name``): a checkout in which Snakemake runs without touching the repository."""
    path.mkdir(parents=True, exist_ok=True)
    shutil.copy(REPO / "Snakefile", path / "Snakefile")
    for name in ("workflow", "config"):
        shutil.copytree(REPO / name, path / name, ignore=shutil.ignore_patterns("__pycache__", "site"),
                        dirs_exist_ok=True)
    if config is not None:
        (path / config_name).write_text(yaml.safe_dump(config, sort_keys=False))
    return path


def snakemake(cwd: Path, *args, check: bool = False, timeout: float = 900, env=None) -> subprocess.CompletedProcess:
    """``python -m snakemake ARGS`` in ``cwd``; with ``check`` a failure raises with its output."""
    proc = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc
