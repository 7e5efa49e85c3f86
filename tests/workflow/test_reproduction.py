"""The reproduction verdict (workflow/scripts/studies/reproduction.py) on synthetic grids whose
answers are set by construction: every claim passes under one convention and fails under the
other, and each number in the table is the one put in."""

import csv

import numpy as np
import pytest
import xarray as xr

from studies import reproduction as rep

RATES = [50.0, 100.0, 200.0, 500.0, 1000.0]
T = np.round(np.arange(0.0, 2.0e-3 + 1e-9, 2e-5), 12)


def grid(n, seeds, good, bad, t_end=2e-3):
    """Summary and timeseries of one grid: `paper` holds `good` values, `si` `bad` ones."""
    conv = ["si", "paper"]
    shape = (2, len(RATES), len(seeds), 1)
    dims = ("force_convention", "shear_rate", "seed", "N")
    coords = {"force_convention": conv, "shear_rate": RATES, "seed": seeds, "N": [n]}

    def field(key, per_rate=None):
        out = np.empty(shape)
        for c, vals in enumerate((bad, good)):
            v = vals[key]
            out[c] = (np.array(v)[:, None, None] if np.ndim(v) else v) * (1 + 1e-3 * np.arange(len(seeds))[None, :, None])
        return (dims, out)

    s = xr.Dataset({
        "L_over_L0_steady": field("L"), "L_all_over_L0_steady": field("L"),
        "c_over_c0_steady": field("c"), "stress_peak_windowed": field("peak"),
        "stress_bulk_peak_windowed": field("peak"), "stress_steady": field("steady"),
        "stress_steady_std": field("std"), "formation_time": field("tf"),
        "strain_end": (("shear_rate",), np.array(RATES) * t_end),
    }, coords=coords)
    series = np.empty((2, len(RATES), len(seeds), 1, T.size))
    for c, vals in enumerate((bad, good)):
        series[c] = vals["c_t"](T)
    lt = np.empty_like(series)
    for c, vals in enumerate((bad, good)):
        lt[c] = vals["L_t"]
    ts = xr.Dataset({"c_over_c0": (dims + ("time",), series), "L_over_L0": (dims + ("time",), lt),
                     "L_all_over_L0": (dims + ("time",), lt)}, coords=dict(coords, time=T))
    return s, ts


GOOD = {"L": 3.4, "c": [1.15, 1.3, 1.4, 1.6, 1.7], "peak": 6.0e3, "steady": 5e3, "tf": 0.2e-3,
        "c_t": lambda t: np.where(t < 1e-3, 1.2, 1.65), "L_t": 3.5}
BAD = {"L": [12.0, 10.0, 7.0, 5.5, 4.5], "c": 1.28, "peak": 0.7e3, "steady": 0.6e3, "tf": 0.5e-3,
       "c_t": lambda t: np.where(t < 1e-3, 1.1, 1.3), "L_t": 8.0}


@pytest.fixture
def grids(tmp_path):
    out = {}
    for name, n, seeds, std in (("n1380", 1380, [0, 1, 2], 300.0), ("n10480", 10480, [0], 100.0)):
        good = dict(GOOD, std=std, peak=6.0e3 if n == 1380 else 6.5e3)
        bad = dict(BAD, std=50.0 if n == 1380 else 80.0, peak=0.7e3 if n == 1380 else 1.0e3)  # rises with N
        s, ts = grid(n, seeds, good, bad)
        paths = {"summary": tmp_path / f"{name}_s.nc", "timeseries": tmp_path / f"{name}_t.nc"}
        s.to_netcdf(paths["summary"])
        ts.to_netcdf(paths["timeseries"])
        out[name] = {k: str(v) for k, v in paths.items()}
    return out


def test_every_claim_passes_under_one_convention_and_fails_under_the_other(grids, tmp_path):
    out = {"md": str(tmp_path / "R.md"), "csv": str(tmp_path / "v.csv")}
    rows = rep.report(grids, out)
    by = {}
    for r in rows:
        by.setdefault(r["force_convention"], []).append(r["verdict"])
    assert set(by["paper"]) == {"pass"}, [r for r in rows if r["force_convention"] == "paper" and r["verdict"] != "pass"]
    assert set(by["si"]) == {"fail"}, [r for r in rows if r["force_convention"] == "si" and r["verdict"] != "fail"]
    figures = {r["figure"] for r in rows}
    assert figures == {"4", "5", "6", "7", "8", "9", "text"}
    with open(out["csv"]) as fh:
        assert len(list(csv.DictReader(fh))) == len(rows)
    md = open(out["md"]).read()
    assert "**si** 0 of" in md and f"**paper** {len(by['paper'])} of {len(by['paper'])}" in md


def test_the_numbers_in_the_table_are_the_ones_put_in(grids, tmp_path):
    rows = rep.report(grids, {"md": str(tmp_path / "R.md"), "csv": str(tmp_path / "v.csv")})

    def find(claim, conv, n):
        return next(r for r in rows if r["claim"].startswith(claim) and r["force_convention"] == conv
                    and r["N"] == n)

    # three seeds at 1, 1.001, 1.002 times the value: the mean 1.001 times it, the sd 0.001 times it
    assert find("steady c/c0 at the lowest", "paper", 1380)["ours"] == "1.15 ± 0.0011"
    assert find("steady c/c0 at the highest", "si", 10480)["ours"] == "1.28"
    assert find("c/c0 at 0.2 ms", "paper", 10480)["ours"] == "1.2"
    windowed = find("plate stress [kPa], windowed peak", "si", 1380)["ours"]
    assert windowed.startswith("50: 0.7") and "(strain 0.1, not judged)" in windowed  # 2 ms at 50 1/s
    assert "500: 0.701" in windowed and "not judged" not in windowed.split("500:")[1]
    # N compared at the same seed (0): 6.5 against 6.0 kPa
    assert find("windowed peak of the plate stress, N = 10480", "paper", "both")["ours"] == "largest difference 8 %"
    assert find("chain-formation time", "si", 1380)["ours"].startswith("0.501 ± 0.0005")
    assert "N = 1380: 0.06" in find("relative stress fluctuation", "paper", "both")["ours"]


def test_the_verdict_names_its_grids_whole_partial_or_absent(grids, tmp_path):
    with xr.open_dataset(grids["n10480"]["summary"]) as s:  # as finished_aggregate.py marks a partial grid
        part = s.load()
    part.attrs["partial_of"] = "reproduction/n10480 (shear_rate: [50, 100, 200, 500, 1000, 2000])"
    part.to_netcdf(tmp_path / "part.nc")
    grids = dict(grids, n10480=dict(grids["n10480"], summary=str(tmp_path / "part.nc")))
    out = {"md": str(tmp_path / "R.md"), "csv": str(tmp_path / "v.csv")}
    rep.report(grids, out, absent={"n103100": "not run"})
    md = open(out["md"]).read()
    assert "- `n1380`: N 1380; shear_rate 50, 100, 200, 500, 1000; force_convention si, paper; seed 0, 1, 2 (complete)" in md
    assert ("- `n10480`: N 10480; shear_rate 50, 100, 200, 500, 1000; force_convention si, paper; seed 0 "
            "(the finished runs of the sweep reproduction/n10480 (shear_rate: [50, 100, 200, 500, 1000, 2000]))") in md
    assert "- `n103100`: not in this verdict (not run)" in md


def test_the_papers_method_is_judged_on_its_stress_its_plateau_and_c_at_2_ms():
    """The method grid against the quick settings' grid of the same N: equal stresses are within
    the spread; a plateau 0.05 higher under paper is not, its 2 ms value (the same) is."""
    from studies import reproduction_readings as rr

    quick = grid(1380, [0, 1, 2], dict(GOOD, std=300.0), dict(BAD, std=50.0))
    higher = dict(GOOD, std=300.0, c_t=lambda t: np.where(t < 1e-3, 1.25, 1.65))
    method = grid(1380, [0, 1, 2], higher, dict(BAD, std=50.0))
    rows = rr.method_rows(["m"], {"n1380": quick, "m": method}, [("n1380", 1380)])
    assert len(rows) == 2 * len(RATES) and all(r["failed runs"] == 0 for r in rows)
    for r in rows:
        assert r["steady plate stress [kPa]: within"] == "yes"
        assert r["c/c0 at 2 ms: within"] == "yes"
        assert r["c/c0 at 0.2 ms: within"] == ("no" if r["force_convention"] == "paper" else "yes")
    paper = next(r for r in rows if r["force_convention"] == "paper")
    assert paper["c/c0 at 0.2 ms"] == "1.25 ± 0" and paper["c/c0 at 0.2 ms, quick settings"] == "1.2 ± 0"


def test_the_rise_and_settling_times_of_an_exponential_approach():
    """x = 1 - exp(-t / tau) over 20 tau: its plateau (the last half's mean) is 1 to 2e-9, so
    it reaches 90 % of it, and stays within 10 % of it from then on, at tau ln 10, to the
    sample spacing; fewer than 4 finite samples, or a plateau that is not positive, give NaN."""
    from studies import reproduction_readings as rr

    tau, dt = 1e-4, 1e-6
    t = np.arange(0.0, 20 * tau + dt / 2, dt)
    x = 1.0 - np.exp(-t / tau)
    x[5] = np.nan  # a missing sample is skipped
    for reading in (rr.time_to_fraction, rr.settle_time):
        assert abs(reading(t, x) - tau * np.log(10.0)) <= dt
        assert np.isnan(reading(t[:3], x[:3]))
    assert np.isnan(rr.time_to_fraction(t, -x))
    assert rr.settle_time(t, np.ones_like(t)) == 0.0
