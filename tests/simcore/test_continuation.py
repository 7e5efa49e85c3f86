"""Continuing a finished run to a later t_end gives, bit for bit, the run made that long
from the start (simcore/runs/continuation.py), also with the multirate far field held
across the boundary, and refuses what it cannot continue."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
import yaml

import simcore
from simcore import cache
from simcore.runs import checkpoint, continuation, replay

# far_every 4 with 7 steps: the far field held at the boundary is 3 steps old;
# metrics_every 3: the short run's last sample (step 7) is not on the long run's schedule
BASE = {"N": 300, "dt": 4.0e-7, "shear_rate": 500.0, "metrics_every": 3, "snapshot_every": 5,
        "moment_init": "warm", "dipole_iterations": 1, "far_every": 4, "r_split": 4.0, "backend": "cpu"}
SHORT, LONG = 7, 16


def same_run(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        if name == "continuation":
            continue
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    for name in ("time", "frame_time"):
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


@pytest.fixture(scope="module")
def runs():
    short = simcore.run(dict(BASE, t_end=SHORT * BASE["dt"]))
    direct = simcore.run(dict(BASE, t_end=LONG * BASE["dt"]))
    return short, direct


def test_continuing_a_run_equals_the_long_run(runs):
    short, direct = runs
    assert short["step"].values.tolist() == [0, 3, 6, 7]
    cont = simcore.run(dict(BASE, t_end=LONG * BASE["dt"]), continue_from=short)
    same_run(cont, direct)
    assert cont.attrs["resumed_from_step"] == SHORT
    np.testing.assert_array_equal(cont["continuation"].values, direct["continuation"].values)


def test_continuing_twice_and_through_the_command_line(runs, tmp_path):
    short, direct = runs
    path = tmp_path / "short.nc"
    short.to_netcdf(path)
    mid = simcore.run(dict(BASE, t_end=11 * BASE["dt"]), continue_from=str(path))
    cfg = tmp_path / "c.yaml"
    cfg.write_text(yaml.safe_dump(dict(BASE, t_end=LONG * BASE["dt"])))
    mid_path = tmp_path / "mid.nc"
    mid.to_netcdf(mid_path)
    out = tmp_path / "long.nc"
    res = subprocess.run([sys.executable, "-m", "simcore", "run", str(cfg), "--continue", str(mid_path),
                          "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert f"continuing {mid_path} from step 11" in res.stderr
    with xr.open_dataset(out) as got:
        same_run(got.load(), direct)


@pytest.mark.parametrize("change, message", [
    ({"seed": 1}, "belongs to another run"),
    ({"t_end": 3 * BASE["dt"]}, "past this run's last step 3"),
])
def test_a_continuation_of_another_run_is_refused(runs, change, message):
    short, _ = runs
    cfg = dict(BASE, t_end=LONG * BASE["dt"])
    cfg.update(change)
    with pytest.raises(simcore.ConfigError, match=message) as e:
        simcore.run(cfg, continue_from=short)
    assert e.value.key == "continue"


def test_a_file_without_continuation_is_refused(runs, tmp_path):
    short, _ = runs
    path = tmp_path / "old.nc"
    short.drop_vars("continuation").to_netcdf(path)
    cfg = tmp_path / "c.yaml"
    cfg.write_text(yaml.safe_dump(dict(BASE, t_end=LONG * BASE["dt"])))
    res = subprocess.run([sys.executable, "-m", "simcore", "run", str(cfg), "--continue", str(path),
                          "--out", str(tmp_path / "x.nc")], capture_output=True, text=True, timeout=600)
    assert res.returncode == 2 and "continue: " in res.stderr and "holds no continuation" in res.stderr, res.stderr
    assert not (tmp_path / "x.nc").exists()


# ---- another build: replay, then continue or refuse (simcore/runs/replay.py) -------------------------
# The real edits of the source are in tests/simcore/test_cross_build.py (slow: cold compiles); here the
# stored build is renamed, so that this build replays its own run.

def as_other_build(state):
    state = dict(state)
    state["builds"] = [("0" * 64, 0, "0.0.0")]
    return state


def rewrite_continuation(ds, change):
    arrays, _ = checkpoint.from_bytes(ds["continuation"].values.tobytes())
    state = change(checkpoint.unpack(arrays))
    out = ds.drop_vars("continuation")
    continuation.attach(out, state)
    return out


def test_another_build_that_reproduces_the_last_interval_continues(runs, capfd):
    short, direct = runs
    other = rewrite_continuation(short, as_other_build)
    cont = simcore.run(dict(BASE, t_end=LONG * BASE["dt"]), continue_from=other)
    assert "reproduced the last interval of build 0000000000000000 (simcore 0.0.0)" in capfd.readouterr().err
    same_run(cont, direct)
    build = cache.active().build_hash
    assert cont.attrs["simcore_builds"] == \
        f"from step 0: build {'0' * 64} (simcore 0.0.0); from step {SHORT}: build {build} (simcore {simcore.__version__})"


@pytest.mark.parametrize("where, name", [("backend", "backend.pos"), ("replay", "backend.moments"),
                                         ("sample", "sample stress at step 6")])
def test_another_build_that_does_not_reproduce_it_is_refused(runs, where, name):
    short, _ = runs

    def perturb(state):
        state = as_other_build(state)
        if where == "sample":  # the stored sample at the replay's first step
            return state
        tree = state["backend"] if where == "backend" else state["replay"]["backend"]
        tree["pos"] = tree["pos"].copy()
        tree["pos"][5, 0] = np.nextafter(tree["pos"][5, 0], np.inf)  # one ulp
        return state

    other = rewrite_continuation(short, perturb)
    if where == "sample":
        other["stress"].values[short["step"].values.tolist().index(6)] *= 1 + 2 ** -52
    with pytest.raises(simcore.ConfigError, match="does not reproduce it") as e:
        simcore.run(dict(BASE, t_end=LONG * BASE["dt"]), continue_from=other)
    msg = str(e.value)
    assert "build 0000000000000000 (simcore 0.0.0)" in msg and cache.active().build_hash[:16] in msg
    assert name in msg and "after replaying steps 6-6" in msg, msg


def test_a_state_of_another_numerics_id_is_refused_without_a_replay(runs, monkeypatch):
    short, _ = runs
    other = rewrite_continuation(short, lambda st: dict(as_other_build(st), numerics_id="n0"))
    monkeypatch.setattr(replay, "verify", lambda *a: pytest.fail("replayed"))
    with pytest.raises(simcore.ConfigError, match="computed with numerics n0, this simcore computes numerics"):
        simcore.run(dict(BASE, t_end=LONG * BASE["dt"]), continue_from=other)


def test_a_checkpoint_of_another_build_is_replayed_and_resumed(tmp_path, capsys):
    cfg = dict(BASE, t_end=LONG * BASE["dt"], checkpoint_every=6)
    ckpt = tmp_path / "run.ckpt"
    simcore.run(dict(cfg, t_end=SHORT * BASE["dt"]), checkpoint=str(ckpt))
    state, _ = checkpoint.load(str(ckpt))
    assert state["step"] == 6 and state["replay"]["step"] == 3  # the last sample step before it
    checkpoint.save(str(ckpt), as_other_build(state))
    capsys.readouterr()
    got = simcore.run(cfg, checkpoint=str(ckpt))
    err = capsys.readouterr().err
    assert "reproduced the last interval" in err and "resuming from" in err, err
    assert got.attrs["resumed_from_step"] == 6
    same_run(got, simcore.run(dict(BASE, t_end=LONG * BASE["dt"])))
