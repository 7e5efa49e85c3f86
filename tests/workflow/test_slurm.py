"""SLURM for real: a tiny study through workflow/profiles/slurm on a one-node
cluster brought up on this machine (tests/workflow/slurm_cluster.py) gives the same
summary.nc as a local run.

Marked ``slurm`` (not in the default run): it needs root, and installs
slurmctld, slurmd, slurm-client and munge with apt-get when they are absent.
Run it with ``python -m pytest -m slurm -n 0``; .ci/run does.
"""

import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr
import yaml

from conftest import snakemake as run_snakemake
from conftest import workdir as shared_workdir
from slurm_cluster import LocalSlurm

pytestmark = pytest.mark.slurm

REPO = Path(__file__).resolve().parents[2]
TINY = {
    "study": "tiny",
    "sweep": {"N": [300], "shear_rate": [200, 500]},
    "fixed": {"t_end": 2.0e-6, "metrics_every": 10, "backend": "cpu"},
    "bench": {"N": [300], "steps": 3, "repeats": 2},
}
TARGET = "results/tiny/summary.nc"
# wall time per step differs between any two runs; everything else must not
WALL_TIME = ["seconds_per_step"]


def workdir(path: Path) -> Path:
    return shared_workdir(path, TINY)


def snakemake(cwd, *args, env=None):
    return run_snakemake(cwd, *args, env=env, check=True)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    with LocalSlurm(tmp_path_factory.mktemp("slurm")) as c:
        yield c


def test_tiny_study_through_slurm_equals_local_run(cluster, tmp_path):
    local = workdir(tmp_path / "local")
    snakemake(local, TARGET, "--cores", "2", "--configfile", "study.yaml")

    remote = workdir(tmp_path / "slurm")
    # the site values of this cluster, in a per-user profile made from the tracked template
    subprocess.run([sys.executable, "workflow/profiles/make_site.py", "--partition", "debug",
                    "--gpu-partition", "debug", "--no-gpu"], cwd=remote, check=True, timeout=60)
    site = yaml.safe_load((remote / "workflow/profiles/site/config.yaml").read_text())
    assert site["executor"] == "slurm" and site["set-resources"]["simulate"]["slurm_partition"] == "debug"
    out = snakemake(remote, TARGET, "--profile", "workflow/profiles/site", "--configfile", "study.yaml",
                    # no accounting database here: query squeue, and soon (docs/pipeline.md)
                    "--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks", "1",
                    "--slurm-keep-successful-logs", "--latency-wait", "5", env=cluster.env)
    log = out.stdout + out.stderr
    # the simulations ran as SLURM jobs (their logs), the aggregation on this machine (localrules)
    slurm_logs = list((remote / ".snakemake" / "slurm_logs").rglob("*.log"))
    assert len([p for p in slurm_logs if "rule_simulate" in str(p)]) == 2, (slurm_logs, log)
    assert not [p for p in slurm_logs if "rule_aggregate" in str(p)]
    assert "Job 0 has been submitted with SLURM jobid" in log or "SLURM jobid" in log

    a = xr.open_dataset(local / TARGET).load()
    b = xr.open_dataset(remote / TARGET).load()
    assert set(a.data_vars) == set(b.data_vars) and "c_over_c0_steady" in a
    xr.testing.assert_identical(a.drop_vars(WALL_TIME), b.drop_vars(WALL_TIME))
    assert (b["seconds_per_step"] > 0).all()
