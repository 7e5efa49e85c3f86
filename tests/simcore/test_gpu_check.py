"""The GPU check (bench/gpu_check.py, bench/gpu_check.sh): its parts here, its rehearsal under
numba's CUDA simulator (slow), and its stop without a GPU. Its comparison, tolerances and states
are simcore.testing's (tests/simcore/test_testing.py)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from simcore.bench import bench_config
from simcore.model.params import make_params
from simcore.testing import QUANTITIES, TOL

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
import gpu_check as check  # noqa: E402
import gpu_check_report as check_report  # noqa: E402

SUMMARY = ROOT / "results" / "quick" / "n10480" / "summary.nc"
STUDY = ["--config", "config/config.yaml", "--summary", "results/quick/n10480/summary.nc"]


def test_largest_n_from_memory():
    """docs/cuda.md: 1080 bytes per particle in float64 at phi = 0.25 (row capacity 200)."""
    bpp = check._bytes_per_particle(make_params(bench_config(10**6)), "float64")
    assert bpp == 1080
    assert check.largest_n(80e9, bpp) == 44 * 10**6  # 0.6 * 80e9 / 1080 = 4.44e7
    assert check.largest_n(80e9, bpp, fraction=1.0) == 74 * 10**6
    assert check.largest_n(1e9, bpp) == 0


def test_steady_is_the_mean_over_the_last_fraction():
    t = np.arange(11) * 4e-6  # 0 .. 40 us: the last half starts at 20 us (samples 5 .. 10)
    x = np.arange(11.0) ** 2
    mean, std = check.steady(t, x, 0.5)
    assert mean == pytest.approx(np.mean(x[5:])) and std == pytest.approx(np.std(x[5:]))


def test_both_summary_readers_agree():
    """h5py on the HDF5 file gives what xarray + netCDF4 give (the GPU image has only h5py)."""
    metrics = ("c_over_c0", "L_over_L0", "stress")
    a = check.read_cpu_summary(str(SUMMARY), 10480, 500.0, metrics, reader="h5py")
    b = check.read_cpu_summary(str(SUMMARY), 10480, 500.0, metrics, reader="xarray")
    assert a[0] == b[0] and a[1] == b[1] and a[2].startswith("h5py") and b[2].startswith("xarray")
    import xarray as xr

    with xr.open_dataset(SUMMARY) as ds:
        assert b[0]["stress"][0] == float(ds["stress_steady"].sel(N=10480, shear_rate=500.0, force_convention="si")
                                          .isel(seed=0))
    with pytest.raises(ValueError, match="no point"):
        check.read_cpu_summary(str(SUMMARY), 999, 500.0, metrics, reader="h5py")


def test_report_files(tmp_path):
    rep = check_report.Report(str(tmp_path), "gpu")
    rep.data["agreement"].append({"name": "N=1 x float64 forces", "error": 1e-16, "tolerance": 1e-10, "ok": True})
    rep.data["sections"]["agreement"] = {"status": "running"}
    rep.save()
    assert json.loads((tmp_path / "gpu_check.json").read_text())["ok"] is None  # not finished: no verdict
    rep.data["sections"]["agreement"] = {"status": "done"}
    rep.data["timings"].append({"N": 10**6, "precision": "float32", "state": "random", "seconds_per_step": 4e-3,
                                "min": 4e-3, "max": 5e-3, "steps": 5, "repeats": 5, "device_MB": 1000.0,
                                "pairs_per_second": float("nan"), "paper_gtx480_s": 1.69,
                                "speedup_vs_gtx480": 422.5})
    rep.save()
    d = json.loads((tmp_path / "gpu_check.json").read_text())
    assert d["ok"] is True and d["timings"][0]["pairs_per_second"] is None  # NaN is no JSON
    md = (tmp_path / "gpu_check.md").read_text()
    assert "| N=1 x float64 forces | 1.00e-16 | 1e-10 | ok |" in md
    assert "4.00 ms/step meets the 5 ms target" in md
    rep.data["agreement"].append({"name": "N=1 x float32 forces", "error": 1.0, "tolerance": 1e-4, "ok": False})
    rep.save()
    assert json.loads((tmp_path / "gpu_check.json").read_text())["ok"] is False
    assert "**FAIL**" in (tmp_path / "gpu_check.md").read_text()
    assert sorted(os.listdir(tmp_path)) == ["gpu_check.json", "gpu_check.md"]


def test_the_study_is_an_argument(tmp_path, capsys):
    """The check knows no study of its own: --config and --summary are required and must exist."""
    with pytest.raises(SystemExit) as e:
        check.main([str(tmp_path)])
    assert e.value.code == 2 and "--config" in capsys.readouterr().err
    assert check.run_check(str(tmp_path), False, None, str(tmp_path / "none.yaml"), str(SUMMARY)) == 2
    assert "no such file" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def _env():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("NUMBA_ENABLE_CUDASIM", None)
    return env


@pytest.mark.skipif(__import__("simcore.backends.cuda", fromlist=["available"]).available()[0],
                    reason="a GPU is present: the check would run")
def test_stops_early_without_a_gpu(tmp_path):
    from simcore.backends.cuda import available

    proc = subprocess.run([sys.executable, "bench/gpu_check.py", str(tmp_path), *STUDY], cwd=ROOT, env=_env(),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    reason = available()[1]
    assert f"no usable GPU: {reason}" in proc.stderr
    d = json.loads((tmp_path / "gpu_check.json").read_text())
    assert d["device"]["usable"] is False and d["device"]["reason"] == reason
    assert d["agreement"] == [] and d["timings"] == [] and d["ok"] is None
    assert f"**no usable GPU**: {reason}" in (tmp_path / "gpu_check.md").read_text()


def _rehearse(out, *args, budget=None):
    env = dict(_env(), SIMCORE_GPU_CHECK_SIM="1")
    if budget:
        env["SIMCORE_GPU_CHECK_LIMIT"] = str(budget)
    return subprocess.run(["bash", str(ROOT / "bench" / "gpu_check.sh"), str(out), *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.slow
@pytest.mark.cudasim
def test_rehearsal_under_the_simulator(tmp_path):
    """The whole check at the simulator's sizes: every section done, every case in tolerance (~4-6 min)."""
    proc = _rehearse(tmp_path)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    d = json.loads((tmp_path / "gpu_check.json").read_text())
    assert d["mode"] == "simulator" and d["ok"] is True
    assert d["device"]["name"] == "numba CUDA simulator"
    assert {s: v["status"] for s, v in d["sections"].items()} == {
        "device": "done", "agreement": "done", "physics": "done", "timings": "done"}
    sizes = check.SIZES["simulator"]
    # Heun: random and chained states at every size; the Rosenbrock-W step: the chained state at its sizes
    rosenbrock = len(sizes.scheme_n) * len(sizes.scheme_precisions) * len(QUANTITIES)
    assert len(d["agreement"]) == len(sizes.agree_n) * 2 * 2 * len(QUANTITIES) + rosenbrock
    assert sum("rosenbrock" in c["name"] for c in d["agreement"]) == rosenbrock
    assert [(r["N"], r["scheme"]) for r in d["scheme_timings"]] == [
        (n, s) for n in sizes.scheme_n for s in ("heun", "rosenbrock")]
    assert all(c["ok"] and c["error"] is not None and c["error"] <= c["tolerance"] for c in d["agreement"])
    f32 = [c["error"] for c in d["agreement"] if "float32 forces" in c["name"]]
    assert all(0 < e < TOL["float32"]["forces"] for e in f32)  # float32 differs from float64, a little
    rows = d["timings"]
    assert [(r["N"], r["precision"]) for r in rows] == [
        (n, prec) for n in (*sizes.time_n, sizes.largest) for prec in ("float32", "float64")]
    assert all(r["seconds_per_step"] > 0 and r["pairs_in_cutoff"] > 0 for r in rows)
    ph = d["physics"]
    assert [(r["metric"], r["run"]) for r in ph["rows"]] == [
        (m, "cuda float32") for m in ("c_over_c0", "L_over_L0", "stress")]
    with xr.open_dataset(SUMMARY) as cpu:  # the committed CPU result, read independently of the check
        want = float(cpu["c_over_c0_steady"].sel(N=10480, shear_rate=500.0, force_convention="si").isel(seed=0))
    assert ph["rows"][0]["cpu_steady"] == pytest.approx(want, rel=1e-12)
    md = (tmp_path / "gpu_check.md").read_text()
    for title in ("## Device", "## Agreement", "## Timings", "## Physics", "## Sections"):
        assert title in md
    assert (tmp_path / "env.txt").exists() and "exit status 0" in (tmp_path / "gpu_check.log").read_text()


@pytest.mark.slow
@pytest.mark.cudasim
def test_time_boxes_keep_partial_results(tmp_path):
    """A budget far too short: each section stops at its time box and the files hold what was done."""
    # in the environment, as bench/gpu_check.sh does
    proc = subprocess.run([sys.executable, "bench/gpu_check.py", str(tmp_path), *STUDY, "--sim", "--budget", "20"],
                          cwd=ROOT, env=dict(_env(), NUMBA_ENABLE_CUDASIM="1"), capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert "did not finish: no verdict" in proc.stderr
    d = json.loads((tmp_path / "gpu_check.json").read_text())
    assert d["ok"] is None
    assert [d["sections"][s]["status"] for s in ("agreement", "physics", "timings")] == ["stopped"] * 3
    assert d["device"]["compile_and_first_step_float32_s"] > 0
    assert "**incomplete**" in (tmp_path / "gpu_check.md").read_text()
