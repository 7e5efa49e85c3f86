"""The accuracy and stability studies: property tests of the core on random
small systems, the run-time guards, and the studies' Snakemake targets.

Property tests (hypothesis) draw 2-40 particles in a dilute box (phi set so
that h >= 2 R_c) at random positions without overlap (r_ij >= 2a), many of
them in chains near contact (gaps 0-0.2a, along or across the field), and random
valid parameters (k_rep 12-20, shear rate 0-2000 1/s, H0 5e4-2e5 A/m, fixed
or mutual dipoles with 1-5 cold or warm sweeps, float32 or float64):

* every force of the first evaluation is finite;
* the pair forces sum to zero (Newton's third law);
* one Heun step at the documented stable time step leaves every pair at
  r >= 0.9 * 2a (the stability study's bounded-overlap criterion).
"""

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import snakemake as run_snakemake
from conftest import workdir
import simcore
from simcore.runs.checkpoint import load as load_checkpoint
from simcore.model.params import make_params
from simcore.model.geometry import minimum_image

REPO = Path(__file__).resolve().parents[2]

# The documented stable time step (results/stability/CONCLUSION.md): 4e-7 s
# at the paper's H0 and eta, half the smallest dt_stable of the stability map
# (7.7e-7 s: warm-started mutual dipoles, k_rep = 20, 2000 1/s) and the quick
# study's dt. It scales with the time unit t0 = C_d a / F0, i.e. with eta / H0^2.
DT_STABLE = 4.0e-7  # [s]
PAPER = make_params({})


def documented_dt(p):
    """The documented stable dt [s] for run ``p``, scaled by its t0 = C_d a / F0."""
    return DT_STABLE * (p.C_d * p.a / p.F0) / (PAPER.C_d * PAPER.a / PAPER.F0)


@st.composite
def small_systems(draw):
    n = draw(st.integers(2, 40))
    cutoff = draw(st.sampled_from([4.0, 6.0, 8.0]))
    h_over_a = draw(st.floats(2.05 * cutoff, 3.0 * cutoff))
    model = draw(st.sampled_from(["fixed", "mutual"]))
    cfg = {
        "N": n, "phi": n * 4.0 / 3.0 * math.pi / h_over_a**3, "cutoff": cutoff,
        "k_rep": draw(st.floats(12.0, 20.0)), "shear_rate": draw(st.floats(0.0, 2000.0)),
        "H0": draw(st.floats(5.0e4, 2.0e5)), "dipole_model": model,
        "dipole_iterations": draw(st.integers(1, 5)), "moment_init": draw(st.sampled_from(["cold", "warm"])),
        "precision": draw(st.sampled_from(["float32", "float64"])), "backend": "cpu",
    }
    p = make_params(cfg)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    chained = draw(st.floats(0.0, 0.9))  # chance that a particle continues a chain
    h = p.h / p.a
    pos = np.empty((0, 3))
    while len(pos) < n:  # random sequential placement, no pair closer than 2a
        if len(pos) and rng.uniform() < chained:
            # near contact with the last particle: along the field (head to tail) or across it
            u = np.array([0.0, 1.0, 0.0]) if rng.uniform() < 0.7 else np.array([1.0, 0.0, 0.0])
            x = pos[-1] + (2.0 + rng.uniform(0.0, 0.2)) * u + rng.normal(0.0, 0.05, 3)
            x[[0, 2]] = np.mod(x[[0, 2]], h)
            if not 1.0 <= x[1] <= h - 1.0:
                continue
        else:
            x = np.array([rng.uniform(0, h), rng.uniform(1.0, h - 1.0), rng.uniform(0, h)])
        d = minimum_image(pos - x, h)
        if len(pos) == 0 or (d**2).sum(axis=1).min() >= 4.0:
            pos = np.vstack([pos, x])
    return p, pos


def min_pair_distance(pos, h):
    """Smallest pair distance (minimum image in x and z); pos (N, 3), h in the same units."""
    r = np.sqrt((minimum_image(pos[:, None, :] - pos[None, :, :], h) ** 2).sum(axis=-1))
    r[np.diag_indices(len(pos))] = np.inf
    return r.min()


FEW = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
MANY = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def check_forces(system):
    p, pos = system
    ev = simcore.evaluate(p, pos * p.a, np.zeros(p.N, np.int8))
    m, f = ev.moments, ev.forces
    assert np.isfinite(m).all() and np.isfinite(f).all()
    tol = 1e-5 if p.precision == "float32" else 1e-12
    assert np.abs(f.sum(axis=0)).max() <= tol * max(np.abs(f).sum(), 1e-300)


def check_one_step(system):
    p, pos = system
    dt = documented_dt(p)
    cfg = dict(p.as_dict(), dt=dt, t_end=dt, snapshot_every=1, metrics_every=1)
    ds = simcore.run(cfg, (pos * p.a, np.zeros(p.N, np.int8)), progress=False)
    final = ds["position"].isel(frame=-1).values / p.a
    assert np.isfinite(final).all()
    assert min_pair_distance(final, p.h / p.a) >= 0.9 * 2.0


@FEW
@given(small_systems())
def test_forces_are_finite_and_obey_newtons_third_law(system):
    check_forces(system)


@FEW
@given(small_systems())
def test_no_overlap_after_one_step_at_the_documented_stable_dt(system):
    check_one_step(system)


@pytest.mark.slow
@MANY
@given(small_systems())
def test_forces_are_finite_and_obey_newtons_third_law_many(system):
    check_forces(system)


@pytest.mark.slow
@MANY
@given(small_systems())
def test_no_overlap_after_one_step_at_the_documented_stable_dt_many(system):
    check_one_step(system)


# ---- run-time guards ------------------------------------------------------------

GUARD = {"N": 300, "dt": 1.0e-5, "t_end": 2.0e-4, "metrics_every": 1, "snapshot_every": 1,
         "checkpoint_every": 1, "backend": "cpu"}  # 9x the mutual dipoles' dt_stable (1.1e-6 s)


def cli(*args):
    return subprocess.run([sys.executable, "-m", "simcore", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_time_step_far_above_the_limit_stops_cleanly_and_keeps_the_checkpoint(tmp_path):
    config = tmp_path / "guard.yaml"
    config.write_text(yaml.safe_dump(GUARD))
    out = tmp_path / "run.nc"
    ckpt = tmp_path / "run.nc.ckpt"
    first = cli("run", str(config), "--out", str(out), "--quiet")
    assert first.returncode == 1, first.stderr
    assert "simulation failed: step" in first.stderr, first.stderr
    step = int(first.stderr.split("simulation failed: step ")[1].split(",")[0].split(":")[0])
    assert not out.exists(), "a failed run wrote its run file"
    assert not list(tmp_path.glob(".*tmp*")), "temporary files left behind"
    # the last checkpoint is usable: it loads, holds no NaN, and belongs to a step before the failure
    state, _ = load_checkpoint(str(ckpt))
    assert state is not None and 1 <= state["step"] <= step
    assert np.isfinite(state["backend"]["pos"]).all()
    if state["backend"].get("moments") is not None:
        assert np.isfinite(state["backend"]["moments"]).all()
    for _, metrics in state["samples"]:
        assert all(np.isfinite(v) for v in metrics.values())
    for frame in state["frames"]:  # (step, position, moment, pinned, chain sizes...)
        assert np.isfinite(frame[1]).all() and np.isfinite(frame[2]).all()
    # the same command again resumes from it and fails again, at the same step, cleanly
    again = cli("run", str(config), "--out", str(out), "--quiet")
    assert again.returncode == 1
    assert "resuming" in again.stderr and f"simulation failed: step {step}" in again.stderr, again.stderr
    assert not out.exists()
    assert load_checkpoint(str(ckpt))[0]["step"] == state["step"]


def test_python_api_names_the_step():
    with pytest.raises(simcore.SimulationError) as e:
        simcore.run({k: v for k, v in GUARD.items() if k != "checkpoint_every"}, progress=False)
    assert isinstance(e.value.step, int) and f"step {e.value.step}" in str(e.value)


# ---- the studies' Snakemake targets ---------------------------------------------

def snakemake(cwd, *args, timeout=300):
    return run_snakemake(cwd, *args, timeout=timeout)


@pytest.mark.slow  # every dry run parses both studies already (test_workflow.py)
@pytest.mark.parametrize("target, rules", [
    ("accuracy", ("simulate", "accuracy_collect", "accuracy_timing", "accuracy_solvers", "accuracy_solvers_table",
                  "accuracy_table", "accuracy_figure")),
    ("stability", ("stability_search", "stability_trials", "stability_map", "simulate", "stability_spectral",
                   "stability_spectral_report")),
])
def test_study_target_lists_its_jobs(tmp_path, target, rules):
    out = snakemake(workdir(tmp_path), "-n", target)
    assert out.returncode == 0, out.stderr
    for rule in rules:
        assert f"rule {rule}:" in out.stdout, rule


@pytest.mark.parametrize("study, edit, names", [
    ("accuracy", lambda c: c["variants"]["dt_x2"]["set"].update(dtt=1e-7), ["variants.dt_x2.set.dtt", "did you mean dt"]),
    pytest.param("accuracy", lambda c: c["variants"]["dt_x2"]["runs"].update(n999=1), ["variants.dt_x2.runs.n999"], marks=pytest.mark.slow),
    pytest.param("accuracy", lambda c: c["variants"]["dt_x2"]["set"].update(dt=7e-8), ["dt_x2", "sample_every"], marks=pytest.mark.slow),
    ("stability", lambda c: c["settings"].update(k_rp=[12]), ["settings.k_rp", "did you mean k_rep"]),
    pytest.param("stability", lambda c: c["search"].update(min_gap=2), ["search.min_gap"], marks=pytest.mark.slow),
])
def test_bad_study_config_names_the_key(tmp_path, study, edit, names):
    wd = workdir(tmp_path)
    path = wd / "config" / f"{study}.yaml"
    cfg = yaml.safe_load(path.read_text())
    edit(cfg[study])  # the study's keys sit under its name
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    out = snakemake(wd, "-n", study)
    assert out.returncode != 0
    for name in names:
        assert name in out.stdout + out.stderr, out.stdout + out.stderr


# ---- the studies end to end, on tiny configs (slow) ------------------------------

def tiny_accuracy(cfg):
    """config/accuracy.yaml cut to N = 500 and 600, a few variants and spans of 8 and 4 samples."""
    acc = cfg["accuracy"]
    acc.update(spans={"long": 1.28e-5, "short": 6.4e-6}, trajectory_time=6.4e-6,
               cases={"n500_g0": {"N": 500, "shear_rate": 0, "span": "long"},  # N >= 478 for cutoff 10
                      "n500_g500": {"N": 500, "shear_rate": 500, "span": "long"},
                      "n600_g500": {"N": 600, "shear_rate": 500, "span": "short"}},
               figure_variants=["dt_x16", "warm1"])
    long3 = {"n500_g0": "long", "n500_g500": "long", "n600_g500": "short"}
    long2 = {"n500_g0": "long", "n500_g500": "long"}
    keep = {"reference": long3, "paper": long3, "seed1": long2, "seed2": long2, "perturbed": long2,
            "dt_x16": long3, "warm1": long2, "cut10": {"n500_g0": "short", "n500_g500": "long"},
            "float32": {"n500_g500": "long"}, "dt_x128": long2}
    acc["variants"] = {name: dict(acc["variants"][name], runs=runs) for name, runs in keep.items()}
    acc["variants"]["reference"]["set"]["dt"] = 2.5e-8  # half the steps of the study's reference
    acc["timing"] = {"warmup": 1, "repeats": 2, "states": {"n500_g500": 2, "n600_g500": 1}}
    acc["solvers"].update(repeats=1, settings={k: acc["solvers"]["settings"][k] for k in ("fixed", "jacobi3", "cg_1e-6")},
                          states={"initial": {"case": "n500_g500", "frame": "initial"},
                                  "final": {"case": "n500_g0", "frame": "final"}})
    return cfg


def tiny_stability(cfg):
    st_ = cfg["stability"]
    st_["base"]["N"] = 300
    st_["settings"] = {"precision": ["float64"], "dipoles": {"mutual3": st_["settings"]["dipoles"]["mutual3"]},
                       "shear_rate": [500]}
    st_["search"].update(t_end=2.0e-5, dt_start=1.6e-6, bisections=1, frames=20)
    sp = st_["spectral"]
    sp.update(t_end=4e-6, sweeps=50, chain_states={"n300_g500": {"N": 300, "shear_rate": 500}},
              quick_final_state="given/final_state.nc",  # a copy: no rule of the paper study makes it
              clusters={"chain10": {"lattice": "chain", "size": 10}, "fcc13": {"lattice": "fcc", "radius": 2.0}})
    return cfg


def edit_config(wd, study, edit):
    path = wd / "config" / f"{study}.yaml"
    path.write_text(yaml.safe_dump(edit(yaml.safe_load(path.read_text())), sort_keys=False))


@pytest.mark.slow
def test_accuracy_study_end_to_end(tmp_path):
    wd = workdir(tmp_path)
    edit_config(wd, "accuracy", tiny_accuracy)
    out = snakemake(wd, "accuracy", "--cores", "2", timeout=1200)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-6000:]
    res = wd / "results" / "accuracy"
    import xarray as xr

    ds = xr.open_dataset(res / "accuracy.nc")
    assert ds.sizes["case"] == 3 and "reference" in ds["variant"].values
    assert np.isfinite(ds["moment_error_final"].sel(case="n500_g500", variant="paper")).item()
    assert float(ds["moment_error_final"].sel(case="n500_g500", variant="reference")) < 1e-6
    assert int(ds["failed"].sel(case="n500_g0", variant="dt_x128")) == 1  # 6.4e-6 s: unstable
    assert str(ds["error"].sel(case="n500_g0", variant="dt_x128").values).startswith("step ")
    table = simcore.read_csv(str(res / "table.csv"))
    assert {r["variant"] for r in table} >= {"paper", "dt_x16", "warm1"}
    timing = simcore.read_csv(str(res / "timing.csv"))
    assert {r["case"] for r in timing} == {"n500_g500", "n600_g500"}
    assert all(float(r["seconds_per_step"]) > 0 for r in timing)
    paper3 = next(r for r in timing if r["variant"] == "paper" and r["case"] == "n500_g500")
    assert float(paper3["products_per_evaluation"]) == 3.0
    solvers = simcore.read_csv(str(res / "solvers.csv"))
    assert {r["setting"] for r in solvers} == {"fixed", "jacobi3", "cg_1e-6"}
    assert all(r["status"] == "ok" for r in solvers)
    for fig in ("pareto", "timeseries", "trajectory", "solvers"):
        assert (res / "figures" / f"{fig}.png").read_bytes()[:4] == b"\x89PNG"
    assert "unstable" in (res / "table.md").read_text()


@pytest.mark.slow
def test_stability_study_end_to_end(tmp_path):
    wd = workdir(tmp_path)
    edit_config(wd, "stability", tiny_stability)
    (wd / "given").mkdir()
    shutil.copy(REPO / "results" / "quick" / "n1380" / "final_state.nc", wd / "given" / "final_state.nc")
    out = snakemake(wd, "stability", "--cores", "2", timeout=1200)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-6000:]
    res = wd / "results" / "stability"
    trials = simcore.read_csv(str(res / "trials.csv"))
    assert any(r["stable"] == "True" for r in trials) and any(r["stable"] == "False" for r in trials)
    table = simcore.read_csv(str(res / "table.csv"))
    assert len(table) == 1 and float(table[0]["dt_stable"]) < float(table[0]["dt_unstable"])
    spectral = simcore.read_csv(str(res / "spectral.csv"))
    kinds = {r["kind"] for r in spectral}
    assert {"run initial", "run final", "quick study final", "cluster (chain)", "cluster (fcc)"} <= kinds
    for r in spectral:  # power iteration approaches max |eigenvalue| of the independent build from below
        top = max(abs(float(r["lambda_min"])), abs(float(r["lambda_max"])))
        assert 0.99 * top <= float(r["spectral_radius"]) <= top * (1 + 1e-6), r["state"]
    assert "included" in (res / "spectral.md").read_text()
