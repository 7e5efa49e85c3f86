"""The command line: a tiny run end to end, the run-file schema, bad input,
atomic output and resume after a kill."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
import yaml

TINY = {"N": 300, "t_end": 30 * 5e-8, "shear_rate": 500.0, "metrics_every": 10, "snapshot_every": 15}
METRICS = ["stress", "stress_bottom", "c", "c_over_c0", "L", "L_over_L0",
           "n_chains", "n_spanning", "n_pinned_top", "n_pinned_bottom",
           "n_branch_points", "cycle_rank", "n_load_paths", "largest_chain_fraction"]


def simcore_cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "simcore", *args], capture_output=True, text=True, timeout=timeout)


def write_config(path, cfg):
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("tiny")
    cfg = write_config(d / "tiny.yaml", TINY)
    res = simcore_cli("run", cfg, "--set", "seed=4", "--out", str(d / "run.nc"))
    assert res.returncode == 0, res.stderr
    return xr.open_dataset(d / "run.nc", engine="netcdf4"), res


def test_run_file_schema(tiny_run):
    ds, _ = tiny_run
    sizes = dict(ds.sizes)
    assert sizes.pop("continuation_byte") > 0  # the last state, for `simcore run --continue`
    assert sizes == {"time": 4, "frame": 3, "particle": 300, "axis": 3, "chain_size": 25, "gap_bin": 20}
    assert list(ds.axis.values) == ["x", "y", "z"]
    assert list(ds.step.values) == [0, 10, 20, 30]
    assert list(ds.frame_step.values) == [0, 15, 30]
    np.testing.assert_allclose(ds.time.values, ds.step.values * 5e-8)
    np.testing.assert_allclose(ds.frame_time.values, ds.frame_step.values * 5e-8)
    assert ds.time.attrs["units"] == "s" and ds.frame_time.attrs["units"] == "s"
    for name in METRICS:
        assert ds[name].dims == ("time",)
    assert ds.stress.attrs["units"] == "Pa" and ds.stress_bottom.attrs["units"] == "Pa"
    assert ds.position.dims == ("frame", "particle", "axis") and ds.position.attrs["units"] == "m"
    assert ds.moment.dims == ("frame", "particle", "axis") and ds.moment.attrs["units"] == "A m2"
    assert ds.pinned.dims == ("frame", "particle") and ds.pinned.dtype == np.int8
    assert ds.chain_particles.dims == ("frame", "chain_size") and (ds.chain_particles.sum("chain_size") == 300).all()
    for key in ["N", "phi", "a", "mu_f", "mu_p", "H0", "eta", "shear_rate", "dt", "t_end", "k_rep",
                "cutoff", "contact", "dipole_model", "dipole_iterations", "repulsion_Q", "precision",
                "seed", "moment_init", "backend", "metrics_every", "snapshot_every", "checkpoint_every",
                "h", "L0", "c0", "seconds_per_step", "simcore_version", "simcore_source_hash", "numerics_id",
                "force_convention", "initial_state"]:
        assert key in ds.attrs, key
    assert ds.attrs["seed"] == 4 and ds.attrs["backend"] == "cpu" and ds.attrs["precision"] == "float64"


def test_run_file_values_are_consistent(tiny_run):
    ds, _ = tiny_run
    h = ds.attrs["h"]
    pos = ds.position.values
    assert (pos[..., 0] >= 0).all() and (pos[..., 0] < h).all()
    assert (pos[..., 1] >= 3.5e-6 * (1 - 1e-9)).all() and (pos[..., 1] <= h - 3.5e-6 * (1 - 1e-9)).all()
    np.testing.assert_allclose(ds.c_over_c0.values, ds.c.values / ds.attrs["c0"])
    np.testing.assert_allclose(ds.L_over_L0.values, ds.L.values / ds.attrs["L0"])
    m = np.linalg.norm(ds.moment.values, axis=-1)
    assert (m > 0.5 * 5.38e-11).all() and (m < 3 * 5.38e-11).all()
    # pinned counts in the samples agree with the frames at the same steps
    for s in (0, 30):
        pin = ds.pinned.sel(frame=int(np.nonzero(ds.frame_step.values == s)[0][0])).values
        sample = ds.sel(time=s * 5e-8)
        assert int(sample.n_pinned_top) == int((pin > 0).sum())
        assert int(sample.n_pinned_bottom) == int((pin < 0).sum())


def test_progress_goes_to_stderr(tiny_run):
    _, res = tiny_run
    assert "step 30/30" in res.stderr


def test_initial_state_file(tmp_path, tiny_run):
    ds, _ = tiny_run
    state = xr.Dataset({"position": (("particle", "axis"), ds.position.values[-1]),
                        "pinned": (("particle",), ds.pinned.values[-1])})
    state.to_netcdf(tmp_path / "state.nc")
    cfg = write_config(tmp_path / "c.yaml", {**TINY, "t_end": 5e-8})
    res = simcore_cli("run", cfg, "--initial", str(tmp_path / "state.nc"), "--out", str(tmp_path / "o.nc"))
    assert res.returncode == 0, res.stderr
    out = xr.open_dataset(tmp_path / "o.nc")
    np.testing.assert_array_equal(out.position.values[0], ds.position.values[-1])
    np.testing.assert_array_equal(out.pinned.values[0], ds.pinned.values[-1])


@pytest.mark.parametrize(
    "override, key",
    [
        ("bogus=1", "bogus"),
        ("N=lots", "N"),
        ("N=1", "N"),
        ("N=100", "N"),
        ("phi=0.7", "phi"),
        ("phi=0", "phi"),
        ("dt=0", "dt"),
        ("dt=-1e-9", "dt"),
        ("dipole_model=rigid", "dipole_model"),
        ("backend=tpu", "backend"),
    ],
)
def test_bad_input_is_refused(tmp_path, override, key):
    cfg = write_config(tmp_path / "c.yaml", TINY)
    out = tmp_path / "run.nc"
    res = simcore_cli("run", cfg, "--set", override, "--out", str(out))
    assert res.returncode == 2
    assert key in res.stderr
    assert not out.exists() and not list(tmp_path.glob("*.nc*"))


@pytest.mark.parametrize("every", ["0", "-1", "nan"])
def test_bad_progress_interval_is_refused(tmp_path, every):
    cfg = write_config(tmp_path / "c.yaml", TINY)
    out = tmp_path / "run.nc"
    res = simcore_cli("run", cfg, "--progress-every", every, "--out", str(out))
    assert res.returncode == 2 and "--progress-every" in res.stderr, res.stderr
    assert not out.exists() and not list(tmp_path.glob("*.nc*"))


def test_bad_config_file_is_refused(tmp_path):
    bad = tmp_path / "c.yaml"
    bad.write_text("N: 300\nwrong_key: 3\n")
    res = simcore_cli("run", str(bad), "--out", str(tmp_path / "r.nc"))
    assert res.returncode == 2 and "wrong_key" in res.stderr
    assert not (tmp_path / "r.nc").exists()


@pytest.mark.parametrize("variables", [{"pos": ((300, 3))}, {"position": (299, 3)}, {"position": (300, 2)}])
def test_bad_initial_file_is_refused(tmp_path, variables):
    ds = xr.Dataset({k: (("particle", "axis"), np.ones(s)) for k, s in variables.items()})
    ds.to_netcdf(tmp_path / "init.nc")
    cfg = write_config(tmp_path / "c.yaml", TINY)
    res = simcore_cli("run", cfg, "--initial", str(tmp_path / "init.nc"), "--out", str(tmp_path / "r.nc"))
    assert res.returncode == 2 and "initial" in res.stderr, res.stderr
    assert not (tmp_path / "r.nc").exists()


def test_failing_run_leaves_no_file(tmp_path):
    cfg = write_config(tmp_path / "c.yaml", {**TINY, "dt": 2e-5, "t_end": 2e-3, "checkpoint_every": 1})
    res = simcore_cli("run", cfg, "--out", str(tmp_path / "r.nc"))
    assert res.returncode == 1
    assert "step" in res.stderr and "particle" in res.stderr
    assert not (tmp_path / "r.nc").exists()
    assert not list(tmp_path.glob(".*tmp"))


def _start(cfg, out):
    return subprocess.Popen([sys.executable, "-m", "simcore", "run", cfg, "--out", out, "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


@pytest.mark.slow
def test_kill_then_resume_equals_uninterrupted_run(tmp_path):
    cfg = write_config(tmp_path / "c.yaml", {**TINY, "t_end": 240 * 5e-8, "checkpoint_every": 40,
                                             "moment_init": "warm"})
    out = tmp_path / "run.nc"
    ckpt = tmp_path / "run.nc.ckpt"
    proc = _start(cfg, str(out))
    deadline = time.time() + 300
    while not ckpt.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert ckpt.exists(), "no checkpoint was written"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists()
    res = simcore_cli("run", cfg, "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "resuming" in res.stderr
    assert not ckpt.exists()
    ref_out = tmp_path / "ref.nc"
    cfg_ref = write_config(tmp_path / "ref.yaml", {**TINY, "t_end": 240 * 5e-8, "checkpoint_every": 0,
                                                   "moment_init": "warm"})
    assert simcore_cli("run", cfg_ref, "--out", str(ref_out)).returncode == 0
    a = xr.open_dataset(out)
    b = xr.open_dataset(ref_out)
    for name in list(a.data_vars) + ["time", "frame_step"]:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_bench_prints_seconds_per_step_and_machine(tmp_path):
    out = tmp_path / "bench.csv"
    res = simcore_cli("bench", "--N", "300", "--steps", "2", "--repeats", "2", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "machine:" in res.stdout and "s/step" in res.stdout
    import csv

    with open(out) as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
    assert reader.fieldnames == ["N", "h_mm", "backend", "precision", "seconds_per_step", "min", "max",
                                 "pairs_per_second", "pairs_in_cutoff", "neighbour_list_rebuilds", "paper_gtx480_s",
                                 "machine", "peak_rss_mb", "settings"]  # the workflow's table1 reads these
    assert rows[0]["N"] == "300" and float(rows[0]["seconds_per_step"]) > 0
    assert float(rows[0]["pairs_per_second"]) > 0 and rows[0]["machine"]
