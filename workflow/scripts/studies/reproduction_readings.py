"""The parts of the reproduction verdict that weigh the evidence rather than judge one claim:
what discriminates the two force conventions, every reading of the chain-formation time
with what it favours, and the referee's grids (the paper's own method, the formation time
at rest and at 500 1/s, the largest N). Each function returns rows (dicts) of numbers read
from the grids' datasets; :mod:`.reproduction` renders them.

Grid roles (config/reproduction.yaml ``role``): ``claims`` (the verdict's systems),
``extension`` (every rate to a strain), ``method`` (the paper's own dt and dipoles),
``formation`` (0 and 500 1/s, sampled every 1 us), ``large`` (one system, both conventions).
"""

from __future__ import annotations

import math

import numpy as np

CONVENTIONS = ("si", "paper")
FORMATION, FORMATION_TOL = 0.2e-3, 0.5  # the paper's chain formation at 100 kA/m: 0.2 ms, judged +- 50 %
STRAIN_JUDGED = 0.4  # a run below this strain has not reached the chain lattice's yield strain (0.39)
RATE = 500.0


def _sel(da, **sel):
    for k, v in sel.items():
        if k in da.dims:
            da = da.sel({k: v}, method="nearest") if k == "shear_rate" else da.sel({k: v})
    return da


def _seeds(da):
    """The per-seed series (list of 1-D arrays) of ``da``."""
    if "seed" in da.dims:
        return [da.sel(seed=s).values for s in da["seed"].values]
    return [da.values]


def _mean_sd(values):
    v = np.asarray([x for x in values if np.isfinite(x)], np.float64)
    if not v.size:
        return math.nan, math.nan
    return float(v.mean()), (float(v.std(ddof=1)) if v.size > 1 else math.nan)


def fmt(mean, sd=math.nan, scale=1.0, digits=3):
    if not math.isfinite(mean):
        return "–"
    return f"{mean * scale:.{digits}g}" + (f" ± {sd * scale:.2g}" if math.isfinite(sd) else "")


# ---- readings of a series -----------------------------------------------------------------

def late_mean(t, x):
    """(t, x) without x's non-finite samples, and x's mean over the run's last half (NaN with
    fewer than 4 finite samples)."""
    t, x = np.asarray(t), np.asarray(x, np.float64)
    ok = np.isfinite(x)
    t, x = t[ok], x[ok]
    if t.size < 4:
        return t, x, math.nan
    return t, x, float(np.mean(x[t >= 0.5 * t[-1]]))


def time_to_fraction(t, x, level=0.9):
    """The first time x reaches ``level`` of its plateau (its mean over the run's last half),
    counted from the start; NaN when it never does or the plateau is not positive."""
    t, x, plateau = late_mean(t, x)
    if not plateau > 0:
        return math.nan
    hit = np.flatnonzero(x >= level * plateau)
    return float(t[hit[0]]) if hit.size else math.nan


def settle_time(t, x, band=0.10):
    """The first time after which x stays within ``band`` of its mean over the run's last half."""
    t, x, final = late_mean(t, x)
    if not math.isfinite(final):
        return math.nan
    outside = np.flatnonzero(np.abs(x - final) > band * abs(final))
    if not outside.size:
        return float(t[0])
    k = int(outside[-1]) + 1
    return float(t[k]) if k < t.size else math.nan


def slope(t, x, t0, t1):
    """The least-squares slope of x over [t0, t1] [per s]."""
    t, x = np.asarray(t), np.asarray(x, np.float64)
    sel = (t >= t0) & (t <= t1) & np.isfinite(x)
    if sel.sum() < 3:
        return math.nan
    return float(np.polyfit(t[sel], x[sel], 1)[0])


def exponential_fit(t, c):
    """(c_inf, delta, tau [s]) of c(t) = c_inf - delta exp(-t' / tau) fitted after the early
    minimum (t' the time since it), by least squares (scipy); NaNs when the fit fails."""
    from scipy.optimize import curve_fit

    t, c = np.asarray(t, np.float64), np.asarray(c, np.float64)
    ok = np.isfinite(c)
    t, c = t[ok], c[ok]
    if t.size < 8:
        return math.nan, math.nan, math.nan
    early = t <= 0.4e-3
    i0 = int(np.argmin(np.where(early, c, np.inf)))
    tt, cc = t[i0:] - t[i0], c[i0:]
    guess = (cc[-1], cc[-1] - cc[0], max(tt[-1] / 10, 1e-6))
    try:
        (c_inf, delta, tau), _ = curve_fit(lambda s, a, b, k: a - b * np.exp(-s / k), tt, cc, p0=guess,
                                           bounds=([0, -10, 1e-7], [10, 10, 1.0]), maxfev=20000)
    except (RuntimeError, ValueError):
        return math.nan, math.nan, math.nan
    return float(c_inf), float(delta), float(tau)


def favours(values):
    """Which convention a reading favours: the one whose value lies within 0.2 ms +- 50 %
    when the other's does not; else "undecided"."""
    lo, hi = FORMATION * (1 - FORMATION_TOL), FORMATION * (1 + FORMATION_TOL)
    inside = {c: math.isfinite(v) and lo <= v <= hi for c, v in values.items()}
    if inside.get("si") and not inside.get("paper"):
        return "si"
    if inside.get("paper") and not inside.get("si"):
        return "paper"
    return "undecided"


# ---- the sections ---------------------------------------------------------------------------

def _rest_plateau_time(ts, sel, level=0.9):
    """The first time ``n_load_paths`` reaches ``level`` of the plateau of the same point at
    0 1/s (its mean over the run's last half)."""
    rest = dict(sel, shear_rate=0.0)
    t = ts["time"].values
    x0 = np.asarray(_sel(ts["n_load_paths"], **rest).values, np.float64)
    plateau = float(np.nanmean(x0[t >= 0.5 * t[-1]]))
    x = np.asarray(_sel(ts["n_load_paths"], **sel).values, np.float64)
    hit = np.flatnonzero(np.isfinite(x) & (x >= level * plateau))
    return float(t[hit[0]]) if hit.size and plateau > 0 else math.nan


def formation_readings(systems, data, formation_grids=()):
    """Every reading of the chain-formation time, per system (grid, N) at 500 1/s and, for the
    formation grids, at 0 and 500 1/s: the seeds' mean ± sd per convention, and what it favours."""
    from simcore.measure.analysis import formation_time

    common = (
        ("c/c0: 90 % of its rise to its 0.4 ms value (the verdict's)",
         lambda t, ts, sel: formation_time(t, _sel(ts["c_over_c0"], **sel).values, 4e-4)),
        ("c/c0: 90 % of its rise to its 1.0 ms value",
         lambda t, ts, sel: formation_time(t, _sel(ts["c_over_c0"], **sel).values, 1e-3)),
        ("load paths: 90 % of their own plateau",
         lambda t, ts, sel: time_to_fraction(t, _sel(ts["n_load_paths"], **sel).values)),
        ("L/L0 (every component): within 10 % of its plateau for good",
         lambda t, ts, sel: settle_time(t, _sel(ts["L_all_over_L0"], **sel).values)),
    )
    formation_only = (
        ("c/c0 fit c_inf - delta exp(-t/tau) after the early minimum: tau ln 10 (90 % of the rise)",
         lambda t, ts, sel: exponential_fit(t, _sel(ts["c_over_c0"], **sel).values)[2] * math.log(10)),
        ("load paths: 90 % of the plateau at 0 1/s", lambda t, ts, sel: _rest_plateau_time(ts, sel)),
    )
    cases = [(g, n, (RATE,), common) for g, n in systems]
    for g in formation_grids:
        rates = tuple(float(r) for r in data[g][0]["shear_rate"].values)
        cases += [(g, n, rates, common + formation_only) for n in np.atleast_1d(data[g][0]["N"].values).tolist()]
    out = []
    for grid, n, rates, readings in cases:
        _, ts = data[grid]
        t = ts["time"].values
        seeds = ts["seed"].values.tolist() if "seed" in ts.dims else [None]
        for rate in rates:
            for label, read in readings:
                if ("load paths" in label and "n_load_paths" not in ts) or ("every component" in label
                                                                           and "L_all_over_L0" not in ts):
                    continue
                if "0 1/s" in label and 0.0 not in rates:
                    continue
                values, text = {}, {}
                for conv in CONVENTIONS:
                    vals = []
                    for s in seeds:
                        sel = {"force_convention": conv, "N": n, "shear_rate": rate}
                        if s is not None:
                            sel["seed"] = s
                        vals.append(read(t, ts, sel))
                    values[conv], sd = _mean_sd(vals)
                    text[conv] = fmt(values[conv], sd, 1e3)
                out.append({"reading": label, "grid": grid, "N": int(n), "shear_rate": f"{rate:g}",
                            "seeds": len(seeds), "si [ms]": text["si"], "paper [ms]": text["paper"],
                            "favours": favours(values)})
    return out


def plateau_and_rise(systems, data):
    """Fig. 7's shape at 500 1/s: the slope of c/c0 over 0.15-0.25 ms against that over 1-2 ms
    [per ms], per system and convention."""
    out = []
    for grid, n in systems:
        _, ts = data[grid]
        t = ts["time"].values
        for conv in CONVENTIONS:
            series = _seeds(_sel(ts["c_over_c0"], force_convention=conv, N=n, shear_rate=RATE))
            early = _mean_sd([slope(t, x, 0.15e-3, 0.25e-3) for x in series])
            late = _mean_sd([slope(t, x, 1e-3, 2e-3) for x in series])
            out.append({"grid": grid, "N": int(n), "force_convention": conv,
                        "slope at 0.2 ms [1/ms]": fmt(*early, 1e-3), "slope over 1-2 ms [1/ms]": fmt(*late, 1e-3),
                        "plateau then rise": "yes" if early[0] < 0.5 * late[0] else "no"})
    return out


def discrimination(systems, data):
    """What tells the conventions apart, as numbers: the stress ratio, c/c0's plateau and rise,
    and why L/L0 cannot (the contact graph percolates from the start)."""
    out = []
    ratios, strains = [], []
    for grid, n in systems:
        s, ts = data[grid]
        for r in s["shear_rate"].values:
            si = np.nanmean(_sel(s["stress_peak_windowed"], force_convention="si", N=n, shear_rate=r).values)
            pa = np.nanmean(_sel(s["stress_peak_windowed"], force_convention="paper", N=n, shear_rate=r).values)
            if si > 0:
                ratios.append(pa / si)
                strains.append(float(r) * float(ts["time"].values[-1]))
    if ratios:
        out.append({"evidence": "the plate stress (Fig. 8)", "what": "windowed peak, paper / si, every rate and N",
                    "numbers": f"{min(ratios):.3g} … {max(ratios):.3g}", "decides": "yes: only paper reaches ≈ 6 kPa"})
    for grid, n in systems:
        s, ts = data[grid]
        if "largest_chain_fraction" not in ts:
            continue
        first = []
        for conv in CONVENTIONS:
            da = _sel(ts["largest_chain_fraction"], force_convention=conv, N=n)
            vals = np.asarray(da.values, np.float64)
            first.append(float(np.nanmean(vals[..., 0])))
        out.append({"evidence": "L/L0 (Figs. 4, 5)", "what": f"largest cluster / N at t = 0, N = {n}",
                    "numbers": f"si {first[0]:.2f}, paper {first[1]:.2f}",
                    "decides": "no: the contact graph percolates from the start, so L/L0 counts the fragments "
                               "beside one cluster"})
    return out


def _within(ours, quick):
    """"yes" when the seed means differ by at most twice the quick settings' seed spread."""
    if not (math.isfinite(quick[1]) and math.isfinite(ours[0])):
        return "–"
    return "yes" if abs(ours[0] - quick[0]) <= 2 * quick[1] else "no"


def _method_values(s, ts, sel):
    """(steady plate stress, c/c0 at 0.2 ms, c/c0 at 2 ms) as (mean, sd) over the seeds of a point."""
    out = [_mean_sd(np.atleast_1d(_sel(s["stress_steady"], **sel).values))]
    c = _sel(ts["c_over_c0"], **sel)
    for t in METHOD_TIMES:
        out.append(_mean_sd(np.atleast_1d(c.sel(time=t, method="nearest").values)))
    return out


METHOD_TIMES = (2.0e-4, 2.0e-3)  # [s] Fig. 7's plateau and its 2 ms value


def method_rows(method_grids, data, reference):
    """The paper's own method (its dt, 3 cold sweeps, every pair every step) against the quick
    settings' runs of the same points: did it run, and do its steady stress, its plateau (c/c0 at
    0.2 ms) and c/c0 at 2 ms fall within twice the quick settings' seed spread?"""
    out = []
    labels = ("steady plate stress [kPa]", "c/c0 at 0.2 ms", "c/c0 at 2 ms")
    scales = (1e-3, 1.0, 1.0)
    for grid in method_grids:
        s, ts = data[grid]
        for n in np.atleast_1d(s["N"].values).tolist():
            ref = next((g for g, m in reference if m == n), None)
            for conv in CONVENTIONS:
                for r in s["shear_rate"].values.tolist():
                    sel = {"force_convention": conv, "N": n, "shear_rate": r}
                    failed = int(np.nansum(_sel(s["failed"], **sel).values)) if "failed" in s else 0
                    row = {"grid": grid, "N": int(n), "force_convention": conv, "shear_rate": f"{r:g}",
                           "failed runs": failed}
                    ours = _method_values(s, ts, sel)
                    quick = _method_values(*data[ref], sel) if ref is not None else None
                    for k, (label, scale) in enumerate(zip(labels, scales)):
                        row[label] = fmt(*ours[k], scale)
                        if quick is not None:
                            row[f"{label}, quick settings"] = fmt(*quick[k], scale)
                            row[f"{label}: within"] = _within(ours[k], quick[k])
                    out.append(row)
    return out


def scale_rows(systems, data, large_grids):
    """The trend with N at 500 1/s, seed 0: the windowed peak of the plate stress and c/c0 at 2 ms,
    from the smallest system to the largest (the paper's claim: the metrics do not depend on N)."""
    out = []
    grids = list(systems) + [(g, n) for g in large_grids for n in np.atleast_1d(data[g][0]["N"].values).tolist()]
    for conv in CONVENTIONS:
        for grid, n in sorted(grids, key=lambda x: x[1]):
            s, ts = data[grid]
            if conv not in np.atleast_1d(s["force_convention"].values):
                continue
            sel = {"force_convention": conv, "N": n, "shear_rate": RATE, "seed": 0}
            peak = float(np.nanmean(_sel(s["stress_peak_windowed"], **sel).values))
            c = _sel(ts["c_over_c0"], **sel)
            t = c["time"].values
            vals = np.asarray(c.values, np.float64)
            at_end = float(np.nanmean(vals[(t >= 1.95e-3) & (t <= 2.05e-3)])) if (t >= 1.95e-3).any() else math.nan
            out.append({"force_convention": conv, "N": int(n), "grid": grid,
                        "windowed peak [kPa]": fmt(peak, scale=1e-3), "c/c0 at 2 ms": fmt(at_end)})
    return out


__all__ = ["formation_readings", "plateau_and_rise", "discrimination", "method_rows", "scale_rows",
           "time_to_fraction", "settle_time", "slope", "exponential_fit", "favours"]
