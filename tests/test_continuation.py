"""Continuing a finished run to a later t_end gives, bit for bit, the run made that long
from the start (simcore/continuation.py), also with the multirate far field held
across the boundary, and refuses what it cannot continue."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
import yaml

import simcore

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
