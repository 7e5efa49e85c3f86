"""Faults a study must survive: failed points, resources checked before any work,
unusable checkpoints, a full disk, SIGINT (the pipeline-level tests, with
Snakemake, are in test_fault_pipeline.py).

Runs are N = 300, a few steps. The failing run uses dt = 1e-4 s, which makes
the mutual-dipole sweeps diverge at step 0 (about 90x the largest stable dt,
1.1e-6 s, docs/stability.md).
"""

import errno
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

import simcore
import simcore.runs.checkpoint
import simcore.files.atomic
import simcore.files.io
from simcore.runs.checkpoint import load as load_checkpoint
from simcore.files.atomic import OutputError
from simcore.files.io import write_atomic
from simcore.runs.resources import HOST_BASE_BYTES, HOST_BYTES_PER_PARTICLE, check_memory, host_bytes
from studies import common, figures, paper, runs
from studies.plotkit import failed_sentence
from studies.spec import RunSpec, sweep_study

OK = {"N": 300, "dt": 4.0e-7, "t_end": 4 * 4.0e-7, "metrics_every": 2, "snapshot_every": 4, "backend": "cpu"}
BAD = dict(OK, dt=1.0e-4, t_end=1.0e-4)  # diverges at step 0


class Log:
    """A logger that keeps its messages."""

    def __init__(self):
        self.lines = []

    def _keep(self, level):
        return lambda msg, *args: self.lines.append((level, msg % args if args else msg))

    def __getattr__(self, level):
        return self._keep(level)


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "simcore", *args], capture_output=True, text=True, timeout=timeout)


def write_config(path, cfg):
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


# ---- 1. a failed point never loses the others ----------------------------------------

# the study: a sweep over shear_rate = 200 (runs) and 500 1/s (fails at step 0)
SPEC = sweep_study("faults", "test", {"N": [300], "shear_rate": [200.0, 500.0]},
                   lambda point, c: dict(OK if c["shear_rate"] == 200.0 else BAD, shear_rate=c["shear_rate"]))


def simulate(cfg, rate, path, params_path):
    runs.simulate(RunSpec("faults", f"N~300/shear_rate~{rate:g}", dict(cfg, shear_rate=rate)), 1, path, params_path)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """Run files of the study's points, shear_rate = 200 (ran) and 500 1/s (failed at step 0)."""
    folder = tmp_path_factory.mktemp("runs")
    paths = []
    for rate, cfg in ((200.0, OK), (500.0, BAD)):
        path = folder / f"shear_rate~{rate:g}.nc"
        simulate(cfg, rate, str(path), str(folder / f"{rate:g}.yaml"))
        paths.append(str(path))
    return paths


def aggregate(paths, out_dir, log=None):
    out = {"timeseries": str(out_dir / "timeseries.nc"), "summary": str(out_dir / "summary.nc")}
    runs.aggregate(SPEC, paths, out, log or Log())
    return out


def test_a_failed_point_is_kept_as_nan_with_its_error(two_runs, tmp_path):
    with xr.open_dataset(two_runs[1]) as bad:
        assert bad.attrs["failed"] == 1 and bad.attrs["error_step"] == 0
    log = Log()
    out = aggregate(two_runs, tmp_path, log)
    for name in ("timeseries", "summary"):
        ds = xr.open_dataset(out[name])
        assert ds["failed"].dtype == np.int8 and ds["failed"].dims == ("N", "shear_rate"), name
        assert ds["failed"].values.tolist() == [[0, 1]], name
        assert ds["error"].values[0, 0] == ""
        assert ds["error"].values[0, 1].startswith("step 0, particle ") and "diverge" in ds["error"].values[0, 1]
        assert ds.attrs["failed_runs"] == 1
        metrics = ["stress", "c_over_c0", "L_over_L0", "n_chains"] if name == "timeseries" else \
            ["stress_steady", "c_over_c0_steady", "L_over_L0_steady", "stress_peak", "seconds_per_step"]
        for m in metrics:
            assert np.isnan(ds[m].sel(shear_rate=500.0)).all(), (name, m)
            assert np.isfinite(ds[m].sel(shear_rate=200.0)).all(), (name, m)
    summary = xr.open_dataset(out["summary"])
    ran = xr.open_dataset(two_runs[0])
    assert float(summary["h"].sel(N=300, shear_rate=500.0)) == pytest.approx(ran.attrs["h"], rel=1e-12)
    errors = [msg for level, msg in log.lines if level == "error"]
    assert any("shear_rate~500.nc: the run failed at step 0" in m for m in errors), errors
    assert any("1 of 2 runs failed" in m for m in errors), errors


def test_figures_leave_the_failed_point_out_and_say_so(two_runs, tmp_path):
    out = aggregate(two_runs, tmp_path)
    for fig, source in (("fig4", "summary"), ("fig8", "summary"), ("fig7", "timeseries")):
        files = {k: str(tmp_path / f"{fig}.{k if k != 'caption' else 'txt'}") for k in ("png", "pdf", "caption")}
        figures.figure(fig, out[source], files, Log())
        caption = open(files["caption"]).read()
        assert "Left out: 1 failed run" in caption and "shear_rate = 500 1/s (step 0, particle" in caption, caption
    # the ran point alone in the dataset: no note
    summary = xr.open_dataset(out["summary"]).sel(shear_rate=[200.0])
    assert failed_sentence(summary) == ""


def test_final_state_and_trajectory_of_a_failed_run(two_runs, tmp_path):
    log = Log()
    # the failed run is the preferred one (nearest 500 1/s): the next one is shown
    assert SPEC.final_state_points() == ["N~300/shear_rate~500", "N~300/shear_rate~200"]
    paper.final_state(SPEC, two_runs[::-1], str(tmp_path / "final.nc"), log)
    final = xr.open_dataset(tmp_path / "final.nc")
    assert final.attrs["point"] == "N~300/shear_rate~200"
    assert final.attrs["skipped_failed_runs"] == "N~300/shear_rate~500"
    assert "Not shown, failed: N~300/shear_rate~500" in failed_sentence(final)
    assert runs.trajectory(two_runs[1], str(tmp_path / "traj.nc"), log) == 0
    note = xr.open_dataset(tmp_path / "traj.nc")
    assert note.attrs["failed"] == 1 and note.attrs["error"].startswith("step 0")
    assert runs.trajectory(two_runs[0], str(tmp_path / "traj_ok.nc"), log) == 2


def test_every_run_failed_stops_the_aggregation(two_runs, tmp_path):
    also_bad = tmp_path / "shear_rate~200.nc"
    simulate(BAD, 200.0, str(also_bad), str(tmp_path / "200.yaml"))
    with pytest.raises(ValueError, match="every run of the study failed: .*shear_rate~500.nc: the run failed"):
        aggregate([str(also_bad), two_runs[1]], tmp_path)
    assert not (tmp_path / "timeseries.nc").exists()


def test_a_crash_that_is_not_the_model_s_still_fails(monkeypatch, two_runs, tmp_path):
    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(simcore, "run", broken)
    with pytest.raises(RuntimeError, match="a bug"):
        common.run_point(OK, threads=1)
    monkeypatch.undo()
    with pytest.raises(FileNotFoundError):
        aggregate([two_runs[0], str(tmp_path / "missing.nc")], tmp_path)
    assert not (tmp_path / "summary.nc").exists()


# ---- 2. every study config checkpoints its runs ------------------------------------------

def _checkpoint_every(tree):
    """Every value of a `checkpoint_every` key anywhere in a YAML tree."""
    if isinstance(tree, dict):
        return [v for k, v in tree.items() if k == "checkpoint_every"] + \
            [x for v in tree.values() for x in _checkpoint_every(v)]
    return []


def test_every_study_config_sets_checkpoint_every():
    configs = sorted((Path(__file__).resolve().parents[2] / "config").glob("*.yaml"))
    assert len(configs) >= 4
    for path in configs:
        values = _checkpoint_every(yaml.safe_load(path.read_text()))
        assert values and all(isinstance(v, int) and v > 0 for v in values), path


# ---- 3. resources checked before any work ----------------------------------------------

def test_memory_estimate_from_bytes_per_particle():
    p = simcore.make_params(dict(OK, N=103100))
    assert host_bytes(p) == pytest.approx(HOST_BASE_BYTES + HOST_BYTES_PER_PARTICLE * 103100)
    # every frame beyond two adds position, moment and pinned (49 bytes), held 3 times
    more = simcore.make_params(dict(OK, N=103100, snapshot_every=1))  # steps 0..4: 5 frames
    assert host_bytes(more) - host_bytes(p) == pytest.approx(3 * 147 * 103100)
    with pytest.raises(simcore.ConfigError, match=r"N = 103100 needs about 0.709 GB of host memory.*than the memory given, 0.5 GB"):
        check_memory(p, "cpu", "float64", {"host": 0.5e9})
    check_memory(p, "cpu", "float64", {"host": 1e9})


def test_gpu_memory_is_checked_for_cuda_runs():
    p = simcore.make_params(dict(OK, N=10**6))
    with pytest.raises(simcore.ConfigError, match=r"N = 1000000 needs about .* GB of GPU memory \(\d+ bytes per particle in float32\)"):
        check_memory(p, "cuda", "float32", {"host": 1e12, "device": 1e8})
    check_memory(p, "cuda", "float32", {"host": 1e12, "device": 1e11})
    check_memory(p, "cpu", "float32", {"host": 1e12, "device": 1e8})  # no GPU, no GPU check


def test_a_run_too_large_for_the_machine_is_refused_before_any_work(tmp_path):
    cfg = write_config(tmp_path / "c.yaml", dict(OK, N=10**10))
    t0 = time.perf_counter()
    res = cli("run", cfg, "--out", str(tmp_path / "run.nc"))
    assert res.returncode == 2, res.stderr
    assert "N = 10000000000 needs about 3.37e+04 GB of host memory" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and "MemoryError" not in res.stderr
    assert time.perf_counter() - t0 < 120  # refused before the initial state, not after
    assert not list(tmp_path.glob("*.nc*"))
    with pytest.raises(simcore.ConfigError, match="N = 10000000000"):
        simcore.run(dict(OK, N=10**10))


# ---- 4. checkpoints that cannot be used ------------------------------------------------

def _foreign_checkpoint(path):
    """A checkpoint of another config (seed 1)."""
    other = dict(OK, seed=1, checkpoint_every=2)
    simcore.run(other, checkpoint=str(path))  # leaves the checkpoint of step 4, before the last sample
    state, why = load_checkpoint(str(path))
    assert state is not None and state["step"] == 4 and why == ""


@pytest.mark.parametrize("kind, reason", [
    ("truncated", "it cannot be read ("),
    ("garbage", "it is not a simcore checkpoint"),
    ("not_a_checkpoint", "it is a pickle"),
    ("foreign", "it belongs to another run"),
])
def test_an_unusable_checkpoint_is_reported_and_the_run_starts_fresh(tmp_path, capsys, kind, reason):
    cfg = dict(OK, checkpoint_every=2)
    ckpt = tmp_path / "run.nc.ckpt"
    if kind == "foreign":
        _foreign_checkpoint(ckpt)
    else:
        _foreign_checkpoint(tmp_path / "good.ckpt")
        good = (tmp_path / "good.ckpt").read_bytes()
        ckpt.write_bytes({"truncated": good[: len(good) // 2], "garbage": b"\x00not a pickle\xff" * 10,
                          "not_a_checkpoint": pickle.dumps({"step": 3})}[kind])
    capsys.readouterr()
    got = simcore.run(cfg, checkpoint=str(ckpt))
    err = capsys.readouterr().err
    assert f"simcore: checkpoint {ckpt} not used: {reason}" in err and "starting afresh" in err, err
    assert "resuming" not in err and got.attrs["resumed_from_step"] == 0
    ref = simcore.run(cfg)
    for name in ("stress", "c_over_c0", "position", "moment"):
        np.testing.assert_array_equal(got[name].values, ref[name].values, err_msg=name)
    state, why = load_checkpoint(str(ckpt))  # replaced by this run's own
    assert why == "" and state["step"] == 4
    capsys.readouterr()
    simcore.run(cfg, checkpoint=str(ckpt))
    assert f"resuming from {ckpt} at step 4" in capsys.readouterr().err


class _Exploit:
    """Pickles to a call of os.system: unpickling it runs a shell command."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.mark.parametrize("where", ["checkpoint", "cli"])
def test_a_malicious_pickle_checkpoint_runs_nothing_and_is_reported(tmp_path, capsys, where):
    marker = tmp_path / "pwned"
    payload = pickle.dumps({"key": _Exploit(str(marker)), "step": 2})
    pickle.loads(payload)  # the payload works: unpickling it runs the command
    assert marker.exists()
    marker.unlink()
    if where == "checkpoint":
        ckpt = tmp_path / "run.nc.ckpt"
        ckpt.write_bytes(payload)
        state, why = load_checkpoint(str(ckpt))
        assert state is None and why.startswith("it is a pickle") and not marker.exists()
        capsys.readouterr()
        got = simcore.run(dict(OK, checkpoint_every=2), checkpoint=str(ckpt))
        err = capsys.readouterr().err
        assert f"simcore: checkpoint {ckpt} not used: it is a pickle" in err and "starting afresh" in err, err
        assert got.attrs["resumed_from_step"] == 0
    else:  # the command line resumes from RUN.nc.ckpt when it finds one
        out = tmp_path / "run.nc"
        (tmp_path / "run.nc.ckpt").write_bytes(payload)
        res = cli("run", write_config(tmp_path / "c.yaml", dict(OK, checkpoint_every=2)), "--out", str(out),
                  "--quiet")
        assert res.returncode == 0, res.stderr
        assert f"checkpoint {out}.ckpt not used: it is a pickle" in res.stderr, res.stderr
        assert out.exists()
    assert not marker.exists()


def test_a_checkpoint_is_plain_data_with_a_checksum(tmp_path):
    ckpt = tmp_path / "run.nc.ckpt"
    _foreign_checkpoint(ckpt)
    with np.load(ckpt, allow_pickle=False) as z:  # no object arrays: loads without pickle
        names = set(z.files)
        assert str(z["format"]) == "simcore-checkpoint" and int(z["format_version"]) == 4
    for name in ("key", "numerics_id", "step", "backend", "precision", "checksum", "backend.pos", "backend.perm",
                 "backend.moments", "backend.ref", "builds.hash", "builds.step", "replay.step", "replay.backend.pos",
                 "samples.step", "samples.stress", "frames.step"):
        assert name in names, name
    arrays, why = simcore.runs.checkpoint.read_arrays(str(ckpt))
    assert why == ""
    arrays["backend.pos"] = arrays["backend.pos"].copy()
    arrays["backend.pos"][0, 0] += 1e-12  # one edited value
    with open(ckpt, "wb") as fh:
        np.savez(fh, **arrays)
    state, why = load_checkpoint(str(ckpt))
    assert state is None and "checksum does not match" in why


def test_a_checkpoint_of_another_backend_is_refused(tmp_path, capsys):
    ckpt = tmp_path / "run.nc.ckpt"
    cfg = dict(OK, checkpoint_every=2)
    simcore.run(cfg, checkpoint=str(ckpt))
    state, _ = load_checkpoint(str(ckpt))
    state["backend_name"], state["precision"] = "cuda", "float32"
    simcore.runs.checkpoint.save(str(ckpt), state)
    capsys.readouterr()
    got = simcore.run(cfg, checkpoint=str(ckpt))
    err = capsys.readouterr().err
    assert "written by the cuda backend in float32, this run uses cpu in float64" in err, err
    assert got.attrs["resumed_from_step"] == 0


# ---- 5. nothing half-written when the disk fills --------------------------------------

def _disk_full(monkeypatch, when=lambda path: True):
    """Make atomic_output's fsync fail with ENOSPC for files ``when`` accepts (the
    temporary file is complete but cannot reach the disk)."""
    real = os.fsync
    names = {}
    real_open = open

    def fake_open(path, mode="r", *args, **kwargs):
        fh = real_open(path, mode, *args, **kwargs)
        names[fh.fileno()] = str(path)
        return fh

    def fsync(fd):
        if when(names.get(fd, "")):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(simcore.files.atomic, "open", fake_open, raising=False)
    monkeypatch.setattr(simcore.files.atomic.os, "fsync", fsync)


def _no_temporaries(folder):
    return not [p for p in os.listdir(folder) if ".tmp" in p]


def test_a_full_disk_leaves_the_previous_run_file(tmp_path, monkeypatch):
    ds = simcore.run(OK)
    path = tmp_path / "run.nc"
    write_atomic(ds.copy(), str(path))
    before = path.read_bytes()
    _disk_full(monkeypatch)
    with pytest.raises(OutputError, match=rf"cannot write {path}: No space left on device"):
        write_atomic(ds.copy(), str(path))
    assert path.read_bytes() == before and _no_temporaries(tmp_path)
    path.unlink()
    with pytest.raises(OutputError):
        write_atomic(ds.copy(), str(path))
    assert not path.exists() and _no_temporaries(tmp_path)


def test_a_full_disk_leaves_the_previous_checkpoint(tmp_path, monkeypatch):
    ckpt = tmp_path / "run.nc.ckpt"
    cfg = dict(OK, t_end=8 * OK["dt"], checkpoint_every=2)
    saves = []
    real = simcore.runs.checkpoint.save

    def counted(path, state):
        saves.append(state["step"])
        return real(path, state)

    monkeypatch.setattr("simcore.runs.runner.save_checkpoint", counted)
    _disk_full(monkeypatch, when=lambda path: ".ckpt" in path and len(saves) >= 2)
    with pytest.raises(OutputError, match=rf"cannot write {ckpt}: No space left on device"):
        simcore.run(cfg, checkpoint=str(ckpt))
    state, why = load_checkpoint(str(ckpt))
    assert why == "" and state["step"] == 2 and saves == [2, 4]  # the first complete one
    assert _no_temporaries(tmp_path)


def test_the_command_line_says_which_file_it_could_not_write(tmp_path, monkeypatch, capsys):
    from simcore.cli import main

    cfg = write_config(tmp_path / "c.yaml", OK)
    _disk_full(monkeypatch, when=lambda path: path.endswith(".nc"))
    assert main(["run", cfg, "--out", str(tmp_path / "run.nc"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert f"simcore: error: cannot write {tmp_path / 'run.nc'}: No space left on device" in err, err
    assert not (tmp_path / "run.nc").exists() and _no_temporaries(tmp_path)


def test_a_full_disk_leaves_the_previous_datasets(two_runs, tmp_path, monkeypatch):
    out = aggregate(two_runs, tmp_path)
    before = {k: open(v, "rb").read() for k, v in out.items()}
    _disk_full(monkeypatch, when=lambda path: "summary" in path)
    with pytest.raises(OutputError, match="cannot write .*summary.nc: No space left on device"):
        aggregate(two_runs, tmp_path)
    assert open(out["summary"], "rb").read() == before["summary"]
    xr.open_dataset(out["timeseries"]).load()  # rewritten, complete
    assert _no_temporaries(tmp_path)


# ---- 7. SIGINT on `python -m simcore run` ----------------------------------------------

@pytest.mark.slow
def test_sigint_stops_the_command_cleanly_and_the_next_run_resumes(tmp_path):
    # 1000 steps (5-10 s idle, about a minute on a loaded machine) with a progress line
    # every 0.05 s: the signal comes once the loop runs, long before its end
    cfg = dict(OK, t_end=1000 * OK["dt"], metrics_every=100, snapshot_every=250, checkpoint_every=10000)
    config = write_config(tmp_path / "c.yaml", cfg)
    out = tmp_path / "run.nc"
    proc = subprocess.Popen([sys.executable, "-m", "simcore", "run", config, "--out", str(out),
                             "--progress-every", "0.05"], stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:
        if line.startswith("simcore: step "):
            break
    proc.send_signal(signal.SIGINT)
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 130, err
    assert "interrupted before step" in err and "Traceback" not in err, err
    step = int(err.split("interrupted before step ")[1].split(";")[0])
    assert 0 < step < 1000
    assert not out.exists() and _no_temporaries(tmp_path)
    state, why = load_checkpoint(str(out) + ".ckpt")
    assert why == "" and state["step"] == step  # written at the interruption, not at checkpoint_every
    res = cli("run", config, "--out", str(out), "--quiet")
    assert res.returncode == 0 and f"resuming from {out}.ckpt at step {step}" in res.stderr, res.stderr
    ref = simcore.run(dict(cfg, checkpoint_every=0))
    with xr.open_dataset(out) as got:
        for name in list(ref.data_vars) + ["time", "frame_step"]:
            np.testing.assert_array_equal(got[name].values, ref[name].values, err_msg=name)
    assert not os.path.exists(str(out) + ".ckpt")


# ---- 6. a large run: N = 10^5, checkpoints, a kill and a resume ---------------------------

# The quick study's settings (dt = 4e-7 s, one warm sweep) at 2000 1/s: the walls move
# by 0.1a a step relative to each other, so the list (skin 0.5a, rebuilt when a
# particle moved by more than 0.25a) is rebuilt every few steps (21 times in 60 steps here).
LARGE = {"N": 100000, "shear_rate": 2000.0, "dt": 4.0e-7, "t_end": 40 * 4.0e-7, "moment_init": "warm",
         "dipole_iterations": 1, "metrics_every": 5, "snapshot_every": 20, "checkpoint_every": 10,
         "backend": "cpu"}
PEAK_RSS = ("import resource, subprocess, sys; rc = subprocess.run(sys.argv[1:]).returncode; "
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024); sys.exit(rc)")


def run_measured(*args, **popen):
    """`python -m simcore run ...` under a parent that prints the child's peak RSS [bytes]."""
    return subprocess.Popen([sys.executable, "-c", PEAK_RSS, sys.executable, "-m", "simcore", "run", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)


@pytest.mark.slow
def test_large_run_resumes_after_a_kill_rebuilds_its_list_and_stays_within_the_memory_estimate(tmp_path):
    config = write_config(tmp_path / "large.yaml", LARGE)
    p = simcore.make_params(LARGE)
    ref_out, out, ckpt = tmp_path / "ref.nc", tmp_path / "run.nc", tmp_path / "run.nc.ckpt"
    ref = run_measured(config, "--set", "checkpoint_every=0", "--out", str(ref_out), "--quiet")
    rss, err = ref.communicate(timeout=1800)
    assert ref.returncode == 0, err
    peak = int(rss.strip())
    assert peak <= host_bytes(p), f"peak RSS {peak / 1e6:.0f} MB above the estimate {host_bytes(p) / 1e6:.0f} MB"
    with xr.open_dataset(ref_out) as r:
        rebuilds = int(r.attrs["neighbour_list_rebuilds"])
    assert rebuilds >= 10, rebuilds
    print(f"N = {p.N}: peak RSS {peak / 1e6:.0f} MB, estimate {host_bytes(p) / 1e6:.0f} MB, {rebuilds} list builds")

    proc = run_measured(config, "--out", str(out), "--quiet", start_new_session=True)
    deadline = time.time() + 1800
    while proc.poll() is None and time.time() < deadline:
        state, _ = load_checkpoint(str(ckpt)) if ckpt.exists() else (None, "")
        if state is not None and state["step"] >= 20:
            break
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # the run and the parent that measures it
    proc.wait()
    assert not out.exists()
    resumed = run_measured(config, "--out", str(out), "--quiet")
    rss, err = resumed.communicate(timeout=1800)
    assert resumed.returncode == 0, err
    assert "resuming from" in err, err
    assert int(rss.strip()) <= host_bytes(p)
    with xr.open_dataset(ref_out) as a, xr.open_dataset(out) as b:
        assert b.attrs["resumed_from_step"] in (20, 30), b.attrs["resumed_from_step"]  # less work: 10-20 of 40 steps
        for name in list(a.data_vars) + ["time", "frame_step"]:
            np.testing.assert_array_equal(b[name].values, a[name].values, err_msg=name)
