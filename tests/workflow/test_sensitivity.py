"""The sensitivity study: the time-step scaling (simcore.model.timescales), the power-law
fit against synthetic power laws, the validation of config/sensitivity.yaml and a
tiny study end to end.

The time scales are checked against the numbers MODEL.md states for the
defaults (t0 = 1.596e-4 s) and against the formula tau_c = C_d 2a / (k_rep Q)
written out here with the constants of MODEL.md, not with simcore's Params.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from conftest import snakemake as run_snakemake
from conftest import workdir
import simcore
from simcore.model.timescales import aligned_dt, contact_time, dt_factor, magnetic_time, scaled_dt

REPO = Path(__file__).resolve().parents[2]
BASE = {"H0": 1.0e5, "k_rep": 20.0, "repulsion_Q": "contact", "dt": 4.0e-7}


# ---- the time-step scaling -------------------------------------------------------

def contact_time_by_hand(a=3.5e-6, H0=1.0e5, eta=0.25, k_rep=20.0, eq15=False):
    """tau_c = C_d 2a / (k_rep Q) from MODEL.md's formulas, written out."""
    mu_f, mu_p = 4e-7 * math.pi, 2.513e-3
    chi = mu_p / mu_f
    m0 = 4.0 / 3.0 * math.pi * a**3 * 3 * (chi - 1) / (chi + 2) * H0
    Q = 3 * mu_f * m0**2 / (8 * a**4) if eq15 else 3 * mu_f * m0**2 / (32 * math.pi * a**4)
    return 6 * math.pi * a * eta * 2 * a / (k_rep * Q)


def test_magnetic_time_is_models_t0():
    assert magnetic_time({}) == pytest.approx(1.596e-4, rel=1e-3)  # MODEL.md, "Derived"


@pytest.mark.parametrize("change", [{}, {"H0": 4e5}, {"a": 7e-6}, {"k_rep": 30.0}, {"eta": 0.1},
                                    {"repulsion_Q": "paper_eq15"}])
def test_contact_time_matches_the_formula(change):
    by_hand = contact_time_by_hand(eq15=change.get("repulsion_Q") == "paper_eq15",
                                   **{k: v for k, v in change.items() if k != "repulsion_Q"})
    assert contact_time(change) == pytest.approx(by_hand, rel=1e-12)


def test_contact_time_scalings():
    t = contact_time(BASE)
    assert contact_time(dict(BASE, H0=4e5)) == pytest.approx(t / 16, rel=1e-12)
    assert contact_time(dict(BASE, k_rep=30.0)) == pytest.approx(t / 1.5, rel=1e-12)
    assert contact_time(dict(BASE, repulsion_Q="paper_eq15")) == pytest.approx(t / (4 * math.pi), rel=1e-12)
    for change in ({"a": 1.75e-6}, {"a": 7e-6}, {"phi": 0.1}, {"N": 10480}, {"cutoff": 12.0},
                   {"dipole_model": "fixed"}, {"shear_rate": 2000.0}):
        assert contact_time(dict(BASE, **change)) == pytest.approx(t, rel=1e-12), change


@pytest.mark.parametrize("change, dt, aligned", [
    ({"H0": 4e5}, 2.5e-8, 2.5e-8),
    ({"H0": 2e5}, 1e-7, 1e-7),
    ({"H0": 2.5e4}, 4e-7, 4e-7),          # slower contacts: the time step is never lengthened
    ({"k_rep": 30.0}, 4e-7 / 1.5, 2e-7),
    ({"k_rep": 12.0}, 4e-7, 4e-7),
    ({"repulsion_Q": "paper_eq15"}, 4e-7 / (4 * math.pi), 4e-7 / 13),
    ({"a": 7e-6, "phi": 0.35, "cutoff": 12.0, "dipole_model": "fixed"}, 4e-7, 4e-7),
])
def test_scaled_and_aligned_dt(change, dt, aligned):
    run = dict(BASE, **change)
    assert scaled_dt(run, BASE) == pytest.approx(dt, rel=1e-12)
    assert aligned_dt(run, BASE) == pytest.approx(aligned, rel=1e-12)
    n = BASE["dt"] / aligned_dt(run, BASE)
    assert abs(n - round(n)) < 1e-9 and aligned_dt(run, BASE) <= scaled_dt(run, BASE) * (1 + 1e-12)
    assert 0 < dt_factor(run, BASE) <= 1


def test_scaled_dt_takes_params():
    p = simcore.make_params(dict(BASE, H0=4e5))
    assert scaled_dt(p, simcore.make_params(BASE)) == pytest.approx(2.5e-8, rel=1e-12)


# ---- the study's config and rules ------------------------------------------------

def snakemake(cwd, *args, timeout=600):
    return run_snakemake(cwd, *args, timeout=timeout)


def edit_config(wd, edit):
    path = wd / "config" / "sensitivity.yaml"
    cfg = yaml.safe_load(path.read_text())
    edit(cfg["sensitivity"])
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))


@pytest.mark.parametrize("edit, names", [
    (lambda c: c["knobs"].update(k_rp={"values": [12, 30], "seeds": [0]}), ["knobs.k_rp", "did you mean k_rep"]),
    pytest.param(lambda c: c["knobs"]["phi"].update(values=[0.1, 0.7]), ["knobs.phi", "phi"],
                 marks=pytest.mark.slow),
    pytest.param(lambda c: c["knobs"]["H0"].update(set={"H0": 2e5}), ["knobs.H0.set.H0", "the knob itself"],
                 marks=pytest.mark.slow),
    pytest.param(lambda c: c["knobs"]["phi"].update(set={"N": 10480, "dtt": 1e-7}), ["knobs.phi.set.dtt", "did you mean dt"],
                 marks=pytest.mark.slow),
    pytest.param(lambda c: c["base"].update(seed=3), ["base.seed", "base_seeds"], marks=pytest.mark.slow),
    pytest.param(lambda c: c["knobs"]["a"].update(values=[3.5e-6]), ["knobs.a.values"], marks=pytest.mark.slow),
    pytest.param(lambda c: c.update(fits=["H0", "eta"]), ["fits[1]", "eta"], marks=pytest.mark.slow),
    pytest.param(lambda c: c["knobs"].update(base={"parameter": "H0", "values": [1e5, 2e5], "seeds": [0]}),
                 ["knobs.base"], marks=pytest.mark.slow),
])
def test_bad_sensitivity_config_names_the_key(tmp_path, edit, names):
    wd = workdir(tmp_path)
    edit_config(wd, edit)
    out = snakemake(wd, "-n", "sensitivity")
    assert out.returncode != 0
    for name in names:
        assert name in out.stdout + out.stderr, out.stdout[-2000:] + out.stderr[-2000:]


def tiny_sensitivity(c):
    """N = 300, 20 us: H0 (three values, one scaled dt) and the dipole model, two base seeds."""
    c["base"].update(N=300, t_end=2.0e-5, metrics_every=5)
    c["base_seeds"] = [1, 0]  # seed 1 has particles pinned to the top plate within 20 us: stress > 0
    c["knobs"] = {"H0": {"values": [5.0e4, 1.0e5, 2.0e5], "seeds": [1]},
                  "dipole_model": {"values": ["fixed", "mutual"], "seeds": [0, 1]}}
    c["stability"]["search"].update(t_end=4.0e-6, dt_start=1.6e-6, bisections=1, frames=10)
    c["fits"] = ["H0"]


@pytest.mark.slow
def test_sensitivity_study_end_to_end(tmp_path):
    wd = workdir(tmp_path)
    edit_config(wd, tiny_sensitivity)
    out = snakemake(wd, "sensitivity", "--cores", "2")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-6000:]
    res = wd / "results" / "sensitivity"
    # the knob's runs at the base values are the base runs: made once
    assert not (res / "H0" / "runs" / "H0~100000").exists()
    assert not (res / "dipole_model" / "runs" / "dipole_model~mutual").exists()
    fast = yaml.safe_load((res / "H0" / "runs" / "H0~200000" / "seed~1" / "params.yaml").read_text())
    assert fast["dt"] == pytest.approx(1e-7) and fast["metrics_every"] == 20  # 1/4 of dt, same sample times
    slow = yaml.safe_load((res / "H0" / "runs" / "H0~50000" / "seed~1" / "params.yaml").read_text())
    assert slow["dt"] == pytest.approx(4e-7) and slow["metrics_every"] == 5
    ds = xr.open_dataset(res / "H0" / "summary.nc")
    assert list(ds["H0"].values) == [5e4, 1e5, 2e5] and ds.sizes["seed"] == 1
    assert ds["H0"].attrs["units"] == "A/m" and ds.attrs["study"] == "sensitivity/H0"
    base = xr.open_dataset(res / "base" / "summary.nc")
    assert base.sizes["seed"] == 2
    # the base run, read through the H0 sub-study, is the same run
    assert float(ds["stress_peak"].sel(H0=1e5, seed=1).squeeze()) == float(base["stress_peak"].sel(seed=1).squeeze())
    dip = xr.open_dataset(res / "dipole_model" / "summary.nc")
    assert sorted(dip["dipole_model"].values) == ["fixed", "mutual"] and dip.sizes["seed"] == 2
    ts = xr.open_dataset(res / "H0" / "timeseries.nc")
    assert np.isfinite(ts["stress"].sel(H0=2e5)).all()  # sampled at the base's times
    table = simcore.read_csv(str(res / "table.csv"))
    assert len(table) == 2 + 3 + 4
    row = next(r for r in table if r["knob"] == "H0" and float(r["value"]) == 2e5)
    assert float(row["dt"]) == pytest.approx(1e-7) and int(row["steps"]) == 200
    exps = simcore.read_csv(str(res / "exponents.csv"))
    assert {r["quantity"] for r in exps} == {"stress_peak", "stress_steady"}
    x = np.array([5e4, 1e5, 2e5])
    y = np.array([float(next(r for r in table if r["knob"] == "H0" and float(r["value"]) == v)["stress_peak"])
                  for v in x])
    assert np.all(y > 0)
    peak = next(r for r in exps if r["quantity"] == "stress_peak")
    assert float(peak["exponent"]) == pytest.approx(np.polyfit(np.log(x), np.log(y), 1)[0], rel=1e-9)
    stab = simcore.read_csv(str(res / "stability.csv"))
    assert {r["repulsion_Q"] for r in stab} == {"contact", "paper_eq15"}
    for fig in ("H0", "dipole_model"):
        assert (res / "figures" / f"{fig}.png").read_bytes()[:4] == b"\x89PNG"
        assert (res / "figures" / f"{fig}.txt").read_text().strip()
    assert "exponent" in (res / "exponents.md").read_text()
