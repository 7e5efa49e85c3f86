"""Unit tests of the study algorithms (workflow/scripts/studies): the dt bisection,
the stability map's verdict, steady values and time-series errors (as the
accuracy table takes them from simcore.measure.analysis), the steady window of the
aggregation, the smallest pair distance, the perturbed initial state and the
failure record of a study point."""

import logging
import math

import numpy as np
import pytest
import xarray as xr

from simcore.model.geometry import minimum_image
from simcore.model.params import make_params
from simcore.measure import analysis
from studies import common, runs, stability

SEARCH = {"dt_start": 1e-7, "dt_min": 1e-9, "dt_max": 1e-5, "bisections": 4}


@pytest.mark.parametrize("limit", [3.3e-7, 1.0e-7, 2.5e-8, 7.7e-7])
def test_search_brackets_a_threshold(limit):
    """Stable below ``limit``: doubling or halving to a bracket, then 4 geometric bisections."""
    tried = stability.search_dt(lambda dt: dt < limit, SEARCH)
    stable = [dt for dt in tried if dt < limit]
    unstable = [dt for dt in tried if dt >= limit]
    lo, hi = max(stable), min(unstable)
    assert lo < limit <= hi
    assert hi / lo == pytest.approx(2 ** (1 / 2**4), rel=1e-9)  # each bisection halves the log-ratio
    assert tried[0] == SEARCH["dt_start"]
    assert len(tried) == len(set(tried))


def test_search_stops_at_the_ends_of_the_range():
    always = stability.search_dt(lambda dt: True, SEARCH)
    assert always[-1] <= SEARCH["dt_max"] < 2 * always[-1]
    never = stability.search_dt(lambda dt: False, SEARCH)
    assert never[-1] >= SEARCH["dt_min"] > never[-1] / 2
    assert all(b == a * 2 for a, b in zip(always, always[1:]))


def trial_rows(spec):
    return [{"dt": dt, "stable": ok, "min_gap": 0.97, "c_over_c0_end": 1.2, "reason": "" if ok else "r < a",
             "precision": "float64"} for dt, ok in spec]


def test_map_summary():
    rows = trial_rows([(1e-7, True), (2e-7, True), (4e-7, False), (2.8e-7, True), (3.4e-7, False)])
    out = stability.summarise(rows, ["precision"], paper_dt=5e-8)
    assert (out["dt_stable"], out["dt_unstable"]) == (2.8e-7, 3.4e-7)
    assert out["dt_stable_over_paper"] == pytest.approx(5.6)
    assert out["monotone"] and out["trials"] == 5 and out["failure_at_dt_unstable"] == "r < a"
    odd = stability.summarise(trial_rows([(1e-7, False), (2e-7, True)]), ["precision"], 5e-8)
    assert not odd["monotone"] and math.isnan(odd["dt_stable"])  # no stable trial below the unstable one
    none = stability.summarise(trial_rows([(1e-7, True)]), ["precision"], 5e-8)
    assert none["failure_at_dt_unstable"] == "none up to dt_max" and none["dt_stable"] == 1e-7


def steady(x, t, span, fraction):
    """The accuracy table's steady value: the mean over the last fraction of the common span [0, span]."""
    return analysis.steady(t, x, fraction, end=span)[0]


def test_steady_value_is_the_mean_of_the_last_fraction():
    t = np.linspace(0.0, 1.0, 11)
    x = t**2
    assert steady(x, t, 1.0, 0.25) == pytest.approx(np.mean(x[8:]))  # t >= 0.75
    x[9] = np.nan  # a missing sample is left out
    assert steady(x, t, 1.0, 0.25) == pytest.approx(np.mean(x[[8, 10]]))
    assert steady(x, t, 0.5, 0.0) == pytest.approx(0.25)  # the window [span, span]
    assert math.isnan(steady(x, t, 0.55, 0.0))  # no sample in it


def test_time_series_error():
    t = np.arange(5.0)
    ref = np.array([9.0, 2.0, 2.0, 4.0, 4.0])
    x = ref + np.array([100.0, 0.3, -0.3, 0.3, -0.3])  # t = 0 is not counted
    assert analysis.series_error(t, x, ref) == pytest.approx(0.3 / 3.0)  # rms 0.3 over mean |ref| 3
    assert analysis.series_error(t, ref, ref) == 0.0
    assert math.isnan(analysis.series_error(t, np.full(5, np.nan), ref))
    assert math.isnan(analysis.series_error(t, x, np.zeros(5)))


def _series(stress, t):
    data = {m: ("time", stress if m.startswith("stress") else np.arange(float(t.size)), {"units": "1"})
            for m in runs.STEADY}
    data["stress_carrier"] = ((), 0.0, {"units": "Pa"})
    for m in runs.PROFILE_VARS:
        data[m] = (("gap_bin",), np.zeros(3), {"units": "1"})
    return xr.Dataset(data, coords={"time": t})


def test_run_summary_window_and_peak():
    t = np.arange(0, 11) * 1e-4
    stress = np.array([0, 5, 9, 4, 3, 2, 3, 4, 3, 2, 3], float)
    ts = _series(stress, t)
    attrs = {"seconds_per_step": 0.1, "h": 1e-4, "L0": 14.0, "c0": 1300.0, "shear_rate": 500.0}
    out = runs.run_summary(ts, attrs, steady_fraction=0.5)
    assert float(out["steady_start"]) == pytest.approx(5e-4)  # strain 0.5: no whole unit, the last half
    assert int(out["steady_samples"]) == 6 and int(out["steady_strain_units"]) == 0  # t = 0.5 ... 1 ms
    assert float(out["stress_steady"]) == pytest.approx(np.mean(stress[5:]))
    assert float(out["stress_steady_std"]) == pytest.approx(np.std(stress[5:]))
    assert (float(out["stress_peak"]), float(out["stress_peak_time"])) == (9.0, pytest.approx(2e-4))
    # a strain window of 0.05 at 500 1/s is 0.1 ms: two samples; the best pair is 5, 9
    assert float(out["stress_peak_windowed"]) == pytest.approx(7.0)
    assert float(out["stress_peak_windowed_time"]) == pytest.approx(1.5e-4)
    assert float(out["strain_end"]) == pytest.approx(0.5)


def test_run_summary_averages_whole_units_of_strain():
    t = np.round(np.arange(0, 31) * 1e-4, 12)  # 3 ms at 1000 1/s: strain 3
    stress = np.arange(31.0)
    out = runs.run_summary(_series(stress, t), {"seconds_per_step": 0.1, "h": 1e-4, "L0": 14.0, "c0": 1300.0,
                                                  "shear_rate": 1000.0}, steady_fraction=0.5)
    assert int(out["steady_strain_units"]) == 1  # floor(0.5 x 3): the last unit, 2 ... 3 ms
    assert float(out["steady_start"]) == pytest.approx(2e-3)
    assert float(out["stress_steady"]) == pytest.approx(np.mean(stress[20:]))


def test_min_gap_matches_brute_force():
    rng = np.random.default_rng(1)
    h, a = 40e-6, 3.5e-6
    frames = rng.uniform(0, h, (3, 60, 3))
    frames[1, 0] = [h - 1e-7, 5e-6, 1e-6]  # a pair across the periodic x face
    frames[1, 1] = [2e-7, 5e-6, 1e-6]
    best = min(np.sqrt((minimum_image(f[:, None] - f[None], h) ** 2).sum(-1) + np.eye(60) * 1e9).min()
               for f in frames)
    assert stability.min_gap(frames, h, a) == pytest.approx(best / (2 * a), rel=1e-12)
    assert best == pytest.approx(3e-7, rel=1e-6)


def test_perturbed_initial_state():
    p = make_params({"N": 300})
    pos, pinned = common.perturbed_initial(p, 1e-3)
    base, _ = common.simcore.random_state(p)
    d = minimum_image(pos - base, p.h) / p.a
    assert np.sqrt(np.mean(d**2)) == pytest.approx(1e-3, rel=0.1)
    assert (pos[:, 1] >= p.a).all() and (pos[:, 1] <= p.h - p.a).all()
    assert ((pos[:, [0, 2]] >= 0) & (pos[:, [0, 2]] < p.h)).all() and not pinned.any()
    again, _ = common.perturbed_initial(p, 1e-3)
    np.testing.assert_array_equal(pos, again)


def test_run_point_records_a_failure():
    bad = {"N": 300, "dt": 1.0e-5, "t_end": 2.0e-4, "backend": "cpu", "metrics_every": 1}  # far above dt_stable
    ds = common.run_point(bad, threads=1)
    assert ds.attrs["failed"] == 1 and ds.attrs["error_step"] >= 0 and ds.attrs["error"]
    assert ds.attrs["dt"] == 1.0e-5 and not ds.data_vars
    e = common.failure_error(ds.attrs)
    assert e.step == ds.attrs["error_step"] and str(e).startswith(f"step {e.step}")
    ok = common.run_point({"N": 300, "dt": 1e-7, "t_end": 2e-7, "backend": "cpu"}, threads=1)
    assert ok.attrs["failed"] == 0 and ok.sizes["time"] == 2 and ok.attrs["wall_seconds"] > 0


def test_run_point_writes_its_progress_to_the_log(monkeypatch, caplog):
    """A study point with a log gets simcore's progress lines there, the last at the final step."""
    monkeypatch.setattr(common, "PROGRESS_EVERY", 1e-9)  # a line at every chance
    log = logging.getLogger("test_progress")
    with caplog.at_level(logging.INFO, logger="test_progress"):
        ds = common.run_point({"N": 300, "dt": 1e-7, "t_end": 5e-7, "backend": "cpu"}, threads=1, log=log)
    assert ds.attrs["failed"] == 0
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("simcore: step ")]
    assert lines and lines[-1].startswith("simcore: step 5/5 (100.0%)")


def test_log_lines_hands_on_whole_lines_only(caplog):
    log = logging.getLogger("test_lines")
    stream = common.LogLines(log)
    with caplog.at_level(logging.INFO, logger="test_lines"):
        stream.write("first par")
        assert not caplog.records
        stream.write("t\n\nsecond\nthi")
    assert [r.getMessage() for r in caplog.records] == ["first part", "second"] and stream.pending == "thi"
