"""The study under faults, with Snakemake: a point that fails with a model
error, a crash that is not the model's, kill -9 of the whole `snakemake
--cores 2` process group and the documented recovery (docs/pipeline.md, "When something
fails"), SIGINT (Ctrl-C). All slow.

Each test runs a tiny study (N = 300) in a copy of the workflow (test_workflow.workdir).
"""

import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from test_workflow import snakemake, workdir

pytestmark = pytest.mark.slow

BENCH = {"N": [300], "steps": 3, "repeats": 2}
# one point diverges at step 0 (dt = 1e-4 s, ~90x the largest stable dt), the other runs 250 steps
FAILING = {
    "study": "faulty",
    "sweep": {"N": [300], "shear_rate": [500], "dt": [4.0e-7, 1.0e-4]},
    "fixed": {"t_end": 1.0e-4, "metrics_every": 10, "backend": "cpu"},
    "bench": BENCH,
}
# two runs of 12000 steps, checkpoints every 500: long enough to be killed while both run. Both
# checkpoints must exist at once, and the two jobs start a few seconds apart (Python, numba,
# the cache); 1500 steps took 0.85 s on a Zen 5, too short a window there.
LONG = {
    "study": "long",
    "sweep": {"N": [300], "shear_rate": [200, 500]},
    "fixed": {"t_end": 12000 * 4.0e-7, "dt": 4.0e-7, "moment_init": "warm", "dipole_iterations": 1,
              "metrics_every": 50, "checkpoint_every": 500, "backend": "cpu"},
    "bench": BENCH,
}
POINTS = ("N~300/shear_rate~200", "N~300/shear_rate~500")
WALL_TIME = {"seconds_per_step"}


def start(wd, *args):
    """`snakemake --cores 2 ...` in its own process group (as a shell runs a job)."""
    return subprocess.Popen([sys.executable, "-m", "snakemake", "--cores", "2", "--configfile", "study.yaml", *args],
                            cwd=wd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)


def wait_for_checkpoints(proc, results, timeout=600):
    ckpts = [results / "runs" / p / "run.nc.ckpt" for p in POINTS]
    deadline = time.time() + timeout
    while not all(c.exists() for c in ckpts) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.2)
    assert all(c.exists() for c in ckpts), "no checkpoints to interrupt at"
    assert proc.poll() is None, "the study ended before it could be interrupted"


def assert_same_results(got, ref):
    for name in ("timeseries.nc", "summary.nc"):
        a, b = xr.open_dataset(got / name), xr.open_dataset(ref / name)
        assert sorted(a.data_vars) == sorted(b.data_vars), name
        for var in a.data_vars:
            if var not in WALL_TIME:
                np.testing.assert_array_equal(a[var].values, b[var].values, err_msg=f"{name}: {var}")
        for var in a.coords:
            np.testing.assert_array_equal(a[var].values, b[var].values, err_msg=f"{name}: {var}")


def resumed_steps(results):
    """{point: step it resumed at} from the runs' simulate logs."""
    out = {}
    for p in POINTS:
        log = (results / "logs" / "simulate" / f"{p}.log").read_text()
        m = re.search(r"resumed from the checkpoint \S+ at step (\d+) of (\d+)", log)
        out[p] = int(m.group(1)) if m else 0
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The LONG study, uninterrupted."""
    wd = workdir(tmp_path_factory.mktemp("reference"), LONG)
    snakemake(wd, "--cores", "2", "--configfile", "study.yaml")
    return wd / "results" / "long"


def test_a_failed_point_does_not_stop_the_study(tmp_path):
    wd = workdir(tmp_path, FAILING)
    proc = snakemake(wd, "all", "trajectories", "--cores", "2", "--configfile", "study.yaml")  # exit 0, or it raises
    res = wd / "results" / "faulty"
    tail = proc.stderr[-3000:]
    assert "WARNING: 1 of 2 runs of study faulty FAILED" in tail, tail
    assert "N~300/shear_rate~500/dt~0.0001: step 0, particle" in tail, tail
    log = (res / "logs" / "simulate" / "N~300/shear_rate~500/dt~0.0001.log").read_text()
    assert "ERROR" in log and "FAILED" in log, log
    assert "the run failed at step 0" in (res / "logs" / "aggregate.log").read_text()
    for name in ("timeseries.nc", "summary.nc"):
        ds = xr.open_dataset(res / name)
        assert ds["failed"].dims == ("N", "shear_rate", "dt") and ds["failed"].dtype == np.int8
        assert ds["failed"].values.ravel().tolist() == [0, 1]
        assert ds["error"].values.ravel()[1].startswith("step 0, particle")
        metric = ds["stress"] if name == "timeseries.nc" else ds["stress_steady"]
        assert np.isnan(metric.sel(dt=1.0e-4)).all() and np.isfinite(metric.sel(dt=4.0e-7)).all()
    for fig in ("fig4", "fig5", "fig6", "fig7", "fig8", "fig9"):
        caption = (res / "figures" / f"{fig}.txt").read_text()
        assert "Left out: 1 failed run" in caption and "dt = 0.0001 s (step 0, particle" in caption, fig
    assert xr.open_dataset(res / "final_state.nc").attrs["point"] == "N~300/shear_rate~500/dt~4e-07"
    assert xr.open_dataset(res / "runs/N~300/shear_rate~500/dt~0.0001/trajectory.nc").attrs["failed"] == 1

    # a crash that is not the model's still fails the job: a damaged run file (every job that
    # reads it fails; --keep-going, so that aggregate runs even when another reader failed first)
    (res / "runs/N~300/shear_rate~500/dt~4e-07/run.nc").write_bytes(b"not netCDF")
    bad = snakemake(wd, "--cores", "2", "--configfile", "study.yaml", "--forcerun", "aggregate", "--keep-going",
                    check=False)
    assert bad.returncode != 0
    assert "Error in rule aggregate" in bad.stderr, bad.stderr[-3000:]


def test_kill_9_then_the_readme_recovery_resumes_and_equals_an_uninterrupted_run(tmp_path, reference):
    wd = workdir(tmp_path, LONG)
    res = wd / "results" / "long"
    proc = start(wd)
    wait_for_checkpoints(proc, res)
    os.killpg(proc.pid, signal.SIGKILL)  # snakemake and its jobs, as a lost node or `kill -9 -PGID`
    proc.wait()
    for p in POINTS:
        assert not (res / "runs" / p / "run.nc").exists()
    # the killed jobs are marked incomplete, and Snakemake left its lock: both reruns are refused
    plain = snakemake(wd, "--cores", "2", "--configfile", "study.yaml", check=False)
    assert plain.returncode != 0 and "IncompleteFilesException" in plain.stderr, plain.stderr[-2000:]
    locked = snakemake(wd, "--cores", "2", "--configfile", "study.yaml", "--rerun-incomplete", check=False)
    assert locked.returncode != 0 and "Directory cannot be locked" in locked.stderr, locked.stderr[-2000:]
    # the documented recovery (docs/pipeline.md, "When something fails")
    snakemake(wd, "--unlock", "--configfile", "study.yaml")
    snakemake(wd, "--cores", "2", "--configfile", "study.yaml", "--rerun-incomplete")
    steps = resumed_steps(res)
    assert all(s > 0 for s in steps.values()), steps  # less work than a fresh run: 12000 - step steps each
    for p in POINTS:
        with xr.open_dataset(res / "runs" / p / "run.nc") as run:
            assert run.attrs["resumed_from_step"] == steps[p]
        assert not (res / "runs" / p / "run.nc.ckpt").exists()
    assert_same_results(res, reference)
    assert not list(res.rglob(".*.tmp*")), "temporary files left behind"


def test_ctrl_c_stops_snakemake_cleanly_and_the_next_run_resumes(tmp_path, reference):
    wd = workdir(tmp_path, LONG)
    res = wd / "results" / "long"
    proc = start(wd)
    wait_for_checkpoints(proc, res)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C in a terminal: the foreground process group
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode != 0
    for p in POINTS:
        assert not (res / "runs" / p / "run.nc").exists(), out
        assert (res / "runs" / p / "run.nc.ckpt").exists()
    assert not list(res.rglob(".*.tmp*")), "temporary files left behind"
    again = snakemake(wd, "--cores", "2", "--configfile", "study.yaml", "--rerun-incomplete")
    steps = resumed_steps(res)
    assert all(s > 0 for s in steps.values()), (steps, again.stderr[-2000:])
    assert_same_results(res, reference)
