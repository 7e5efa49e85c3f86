"""The reproduction study's verdict: every claim of the paper's Figs. 4-9, judged point by
point under both force conventions (docs/reproduction.md).

Inputs: each grid's aggregated datasets (summary.nc, timeseries.nc) with
``force_convention`` as a dimension (si, paper), ``shear_rate``, ``N`` and,
where there are several, ``seed``. Outputs: results/reproduction/verdict.csv
(one row per claim, convention and system size: the paper's value, the
tolerance, ours as the mean and the seed spread, pass or fail) and
REPRODUCTION.md (the same as tables, with the claims and how each is
measured).

Every number comes from the datasets; the tolerances are those of the
study's definition (CLAIMS). Steady values are the summaries' (the last
whole units of strain, or the last half of a shorter run); the peak is the
largest mean over a strain window of 0.05 (simcore.measure.analysis.windowed_peak);
the chain-formation time is simcore.measure.analysis.formation_time of c/c0.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .common import write_csv, write_text

CONVENTIONS = ("si", "paper")
# The paper's reported values (Sherman, Paley & Wereley, SMASIS 2011) and the tolerances of the verdict.
L_BAND = (3.5, 1.5)  # Figs. 4, 5: L/L0 about 3.5, judged within +- 1.5
L_FLAT = 1.5  # Fig. 4: flat in shear rate and N within this factor (max / min)
C_LOW, C_LOW_TOL = 1.15, 0.10  # Fig. 6: c/c0 at the lowest shear rate
C_HIGH, C_HIGH_TOL = 1.7, 0.15  # Fig. 6: c/c0 at the highest shear rate
C_PLATEAU, C_PLATEAU_T, C_PLATEAU_TOL = 1.2, 0.2e-3, 0.05  # Fig. 7: c/c0 at 0.2 ms, 500 1/s
C_LATE, C_LATE_T = 1.6, 2.0e-3  # Fig. 7: at least this by 2 ms
STRESS_PEAK, STRESS_TOL, STRESS_N_TOL = 6.0e3, 0.40, 0.20  # Fig. 8: 6 kPa +- 40 %; the two N within 20 %
FORMATION, FORMATION_TOL = 0.2e-3, 0.5  # chain formation at 100 kA/m: 0.2 ms +- 50 %
FIG5_RATE, FIG5_AFTER = 200.0, 0.5e-3  # Fig. 5: L/L0 against time at 200 1/s, judged after 0.5 ms
FIG7_RATE = 500.0  # Figs. 7, 9
STRAIN_JUDGED = 0.4  # Fig. 8 is judged at the rates whose run reaches this strain (the lattice yields at 0.39)
READINGS = (("L_over_L0", "clusters of >= 2 particles"),
            ("L_all_over_L0", "every connected component (isolated particles as graphs of size 1)"))


# ---- reading the grids ------------------------------------------------------------------------

class Grids(dict):
    """{grid: (summary, timeseries)}, the grids reported apart from the claims (``extensions``:
    every grid whose role is not ``claims``) and every grid's role (``roles``)."""

    extensions = ()
    roles = {}


def load(grids, extensions=(), roles=None):
    """{grid: (summary Dataset, timeseries Dataset)} of the grids' files, loaded; ``roles``
    {grid: role} (:mod:`.reproduction_readings`), ``extensions`` the grids of role extension."""
    out = Grids()
    out.roles = dict(roles or {})
    for g in extensions:
        out.roles.setdefault(g, "extension")
    out.extensions = tuple(g for g in grids if out.roles.get(g, "claims") != "claims")
    for name, paths in grids.items():
        with xr.open_dataset(paths["summary"], engine="netcdf4") as s, \
                xr.open_dataset(paths["timeseries"], engine="netcdf4") as t:
            out[name] = (s.load(), t.load())
    return out


def systems(data, extensions=()):
    """[(grid, N)] of the grids run over the paper's span that hold both conventions, in ascending
    N: the extension grids (every rate run to a strain) and single-convention grids are
    reported apart."""
    out = []
    for name, (s, _) in data.items():
        if "force_convention" not in s.dims or set(s["force_convention"].values) != set(CONVENTIONS):
            continue
        if name in extensions:
            continue
        for n in np.atleast_1d(s["N"].values):
            out.append((name, int(n)))
    return sorted(out, key=lambda x: x[1])


def data_ext(data):
    return getattr(data, "extensions", ())


def pick(ds, name, conv, n, **sel):
    """``ds[name]`` at force_convention ``conv``, N ``n`` and ``sel`` (e.g. shear_rate), seeds kept."""
    da = ds[name]
    if "force_convention" in da.dims:
        da = da.sel(force_convention=conv)
    if "N" in da.dims:
        da = da.sel(N=n)
    for k, v in sel.items():
        da = da.sel({k: v}, method="nearest") if k == "shear_rate" else da.sel({k: v})
    return da


def seeds_mean(da):
    """(mean, standard deviation over seeds (NaN with one), number of seeds) of ``da`` over ``seed``."""
    if "seed" not in da.dims:
        return da, None, 1
    n = int(da.sizes["seed"])
    return da.mean("seed"), (da.std("seed", ddof=1) if n > 1 else None), n


def scalar(da):
    """(mean, sd or NaN, seeds) of a per-seed scalar."""
    m, sd, n = seeds_mean(da)
    return float(m), (float(sd) if sd is not None else math.nan), n


def value_at(t, x, when, half_width=2.5e-5):
    """The mean of ``x`` over the samples within ``half_width`` of time ``when`` [s] (NaN if none)."""
    t = np.asarray(t)
    sel = np.abs(t - when) <= half_width + 1e-12
    return float(np.nanmean(np.asarray(x)[sel])) if sel.any() else math.nan


# ---- the claims ---------------------------------------------------------------------------------

def fmt(mean, sd=math.nan, digits=3):
    if not math.isfinite(mean):
        return "–"
    return f"{mean:.{digits}g}" + (f" ± {sd:.2g}" if math.isfinite(sd) else "")


def row(claim, figure, paper, tolerance, conv, n, ours, ok, detail=""):
    return {"claim": claim, "figure": figure, "paper": paper, "tolerance": tolerance, "force_convention": conv,
            "N": n, "ours": ours, "verdict": "pass" if ok else "fail", "detail": detail}


def l_rows(data, reading, label):
    """Fig. 4 (steady L/L0 at every rate in the band; flat in rate and N) and Fig. 5 (L/L0 against
    time at 200 1/s in the band after 0.5 ms) under one reading of L."""
    lo, hi = L_BAND[0] - L_BAND[1], L_BAND[0] + L_BAND[1]
    out = []
    for conv in CONVENTIONS:
        every = []
        for grid, n in systems(data, data_ext(data)):
            s, ts = data[grid]
            means = [scalar(pick(s, f"{reading}_steady", conv, n, shear_rate=r)) for r in s["shear_rate"].values]
            vals = [m for m, _, _ in means]
            every += vals
            text = ", ".join(f"{r:g}: {fmt(m, sd)}" for r, (m, sd, _) in zip(s["shear_rate"].values, means))
            out.append(row(f"steady L/L0 ({label}) at every shear rate", "4", "≈ 3.5",
                           f"[{lo:g}, {hi:g}]", conv, n, text, all(lo <= v <= hi for v in vals)))
            series, _, _ = seeds_mean(pick(ts, reading, conv, n, shear_rate=FIG5_RATE))
            t = series["time"].values
            late = series.values[t > FIG5_AFTER]
            late = late[np.isfinite(late)]
            inside = float(np.mean((late >= lo) & (late <= hi))) if late.size else math.nan
            out.append(row(f"L/L0 ({label}) against time at 200 1/s after 0.5 ms", "5", "≈ 3.5",
                           f"[{lo:g}, {hi:g}] at every sample", conv, n,
                           f"{np.nanmin(late):.3g} … {np.nanmax(late):.3g} ({100 * inside:.0f} % of samples inside)"
                           if late.size else "–", late.size > 0 and inside == 1.0))
        ratio = max(every) / min(every) if every and min(every) > 0 else math.inf
        out.append(row(f"steady L/L0 ({label}) flat in shear rate and N", "4", "flat",
                       f"max / min <= {L_FLAT:g}", conv, "all", f"max / min = {ratio:.3g}", ratio <= L_FLAT))
    return out


def c_rows(data):
    """Fig. 6 (steady c/c0 at the lowest and highest rate) and Fig. 7 (c/c0 at 0.2 ms and by
    2 ms at 500 1/s)."""
    out = []
    for conv in CONVENTIONS:
        for grid, n in systems(data, data_ext(data)):
            s, ts = data[grid]
            rates = s["shear_rate"].values
            ends = ((rates.min(), C_LOW, C_LOW_TOL, "lowest"), (rates.max(), C_HIGH, C_HIGH_TOL, "highest"))
            for r, target, tol, which in (ends if rates.size > 1 else ()):  # Fig. 6 needs a range of rates
                m, sd, _ = scalar(pick(s, "c_over_c0_steady", conv, n, shear_rate=r))
                out.append(row(f"steady c/c0 at the {which} shear rate ({r:g} 1/s)", "6", f"{target:g}",
                               f"± {tol:g}", conv, n, fmt(m, sd), abs(m - target) <= tol))
            series = pick(ts, "c_over_c0", conv, n, shear_rate=FIG7_RATE)
            at = [value_at(series["time"].values, series.sel(seed=k).values if "seed" in series.dims else
                           series.values, C_PLATEAU_T) for k in (series["seed"].values if "seed" in series.dims
                                                                 else [None])]
            m, sd = float(np.mean(at)), (float(np.std(at, ddof=1)) if len(at) > 1 else math.nan)
            out.append(row("c/c0 at 0.2 ms, 500 1/s", "7", f"{C_PLATEAU:g}", f"± {C_PLATEAU_TOL:g}", conv, n,
                           fmt(m, sd), abs(m - C_PLATEAU) <= C_PLATEAU_TOL))
            late = [value_at(series["time"].values, series.sel(seed=k).values if "seed" in series.dims else
                             series.values, C_LATE_T) for k in (series["seed"].values if "seed" in series.dims
                                                                else [None])]
            m, sd = float(np.mean(late)), (float(np.std(late, ddof=1)) if len(late) > 1 else math.nan)
            out.append(row("c/c0 at 2 ms, 500 1/s (rising towards 1.8)", "7", f">= {C_LATE:g}", "", conv, n,
                           fmt(m, sd), m >= C_LATE))
    return out


def stress_rows(data):
    """Fig. 8 (the windowed peak of the plate stress at every rate within 6 kPa +- 40 %, the two N
    within 20 %), the bulk stress beside it, and Fig. 9 (the relative stress fluctuation falls
    from the smaller to the larger N)."""
    lo, hi = STRESS_PEAK * (1 - STRESS_TOL), STRESS_PEAK * (1 + STRESS_TOL)
    out = []
    for conv in CONVENTIONS:
        peaks = {}
        for var, what, kind in (("stress", "plate", "windowed"), ("stress", "plate", "largest"),
                                ("stress_bulk", "bulk", "windowed")):
            for grid, n in systems(data, data_ext(data)):
                s, _ = data[grid]
                name = f"{var}_peak_windowed" if kind == "windowed" and f"{var}_peak_windowed" in s else f"{var}_peak"
                if name not in s:
                    continue
                rates = s["shear_rate"].values
                vals = [scalar(pick(s, name, conv, n, shear_rate=r)) for r in rates]
                strain = [float(np.nanmean(pick(s, "strain_end", conv, n, shear_rate=r).values))
                          if "strain_end" in s else math.inf for r in rates]
                judged = [(r, v) for r, v, e in zip(rates, vals, strain) if e >= STRAIN_JUDGED]
                if var == "stress" and kind == "windowed":
                    peaks[n] = (grid, {float(r): m for r, (m, _, _) in zip(rates, vals)})
                text = ", ".join(f"{r:g}: {fmt(m / 1e3, sd / 1e3)}" + ("" if e >= STRAIN_JUDGED else
                                                                        f" (strain {e:.2g}, not judged)")
                                 for r, (m, sd, _), e in zip(rates, vals, strain))
                label = "windowed peak (largest mean over a strain window of 0.05)" if kind == "windowed" \
                    else "largest sample"
                out.append(row(f"{what} stress [kPa], {label}, at every rate whose run reaches a strain of "
                               f"{STRAIN_JUDGED:g}", "8", "≈ 6 kPa", f"[{lo / 1e3:g}, {hi / 1e3:g}] kPa", conv, n,
                               text, bool(judged) and all(lo <= m <= hi for _, (m, _, _) in judged)))
        ns = sorted(peaks)
        if len(ns) >= 2:
            (g_small, _), (g_large, _) = peaks[ns[0]], peaks[ns[-1]]
            small, large = seed0_peaks(data, g_small, conv, ns[0]), seed0_peaks(data, g_large, conv, ns[-1])
            common = sorted(set(small) & set(large))
            dev = [abs(large[r] / small[r] - 1) for r in common if small[r] > 0]
            out.append(row(f"windowed peak of the plate stress, N = {ns[-1]} against N = {ns[0]}, the same seed (0)",
                           "8", "the same", f"within {100 * STRESS_N_TOL:g} % at every rate", conv, "both",
                           "largest difference " + (f"{100 * max(dev):.0f} %" if dev else "–"),
                           bool(dev) and max(dev) <= STRESS_N_TOL))
        rel = {}
        for grid, n in systems(data, data_ext(data)):
            s, _ = data[grid]
            m, _, _ = scalar(pick(s, "stress_steady", conv, n, shear_rate=FIG7_RATE))
            sd, _, _ = scalar(pick(s, "stress_steady_std", conv, n, shear_rate=FIG7_RATE))
            rel[n] = sd / m if m else math.nan
        if len(rel) >= 2:
            ns = sorted(rel)
            out.append(row("relative stress fluctuation (std / mean over the steady window), 500 1/s",
                           "9", "falls with N", "smaller at the larger N", conv, "both",
                           ", ".join(f"N = {n}: {rel[n]:.3g}" for n in ns), rel[ns[-1]] < rel[ns[0]]))
    return out


def seed0_peaks(data, grid, conv, n):
    """{shear rate: windowed peak of the plate stress [Pa]} of seed 0 (equal seeds across N)."""
    s, _ = data[grid]
    out = {}
    for r in s["shear_rate"].values:
        da = pick(s, "stress_peak_windowed", conv, n, shear_rate=r)
        if "seed" in da.dims:
            da = da.sel(seed=0)
        out[float(r)] = float(da)
    return out


def formation_rows(data):
    """The chain-formation time at 100 kA/m (the study's field): 0.2 ms +- 50 %, at 500 1/s,
    with its range over the shear rates."""
    lo, hi = FORMATION * (1 - FORMATION_TOL), FORMATION * (1 + FORMATION_TOL)
    out = []
    for conv in CONVENTIONS:
        for grid, n in systems(data, data_ext(data)):
            s, _ = data[grid]
            if "formation_time" not in s:
                continue
            m, sd, _ = scalar(pick(s, "formation_time", conv, n, shear_rate=FIG7_RATE))
            allr = pick(s, "formation_time", conv, n).values
            out.append(row("chain-formation time at 100 kA/m [ms], 500 1/s", "text", "≈ 0.2 ms",
                           f"[{lo * 1e3:g}, {hi * 1e3:g}] ms", conv, n,
                           f"{fmt(m * 1e3, sd * 1e3)} (all rates: {np.nanmin(allr) * 1e3:.3g} … "
                           f"{np.nanmax(allr) * 1e3:.3g})", lo <= m <= hi))
    return out


def extension_rows(data):
    """The strain-2 runs (one seed): the windowed peak and the steady plate stress over whole
    units of strain at every rate, and steady c/c0 and L/L0 there (informative: the paper ran 2 ms)."""
    out = []
    for name, (s, _) in data.items():
        if getattr(data, "roles", {}).get(name) != "extension" or "force_convention" not in s.dims:
            continue  # the referee's grids (method, formation, large) have their own sections
        for conv in [c for c in CONVENTIONS if c in s["force_convention"].values]:
            for n in np.atleast_1d(s["N"].values):
                for var, label, scale in (("stress_peak_windowed", "peak plate stress [kPa]", 1e3),
                                          ("stress_steady", "steady plate stress [kPa]", 1e3),
                                          ("c_over_c0_steady", "steady c/c0", 1.0),
                                          ("L_over_L0_steady", "steady L/L0 (clusters)", 1.0),
                                          ("L_all_over_L0_steady", "steady L/L0 (every component)", 1.0)):
                    if var not in s:
                        continue
                    vals = [scalar(pick(s, var, conv, int(n), shear_rate=r))[0] / scale
                            for r in s["shear_rate"].values]
                    out.append({"quantity": label, "force_convention": conv, "N": int(n),
                                **{f"{r:g} 1/s": f"{v:.3g}" for r, v in zip(s["shear_rate"].values, vals)}})
    return out


def large_rows(data):
    """A single-convention grid (N = 103100 at 500 1/s): its headline numbers."""
    out = []
    for name, (s, ts) in data.items():
        if "force_convention" in s.dims and set(s["force_convention"].values) == set(CONVENTIONS):
            continue
        conv = str(np.atleast_1d(s["force_convention"].values)[0]) if "force_convention" in s else "si"
        for n in np.atleast_1d(s["N"].values):
            one = s.sel(N=n) if "N" in s.dims else s
            one = one.sel(force_convention=conv) if "force_convention" in one.dims else one
            one = one.squeeze()
            out.append({"grid": name, "force_convention": conv, "N": int(n),
                        "shear_rate": f"{float(one['shear_rate']):g}",
                        "peak plate stress [kPa]": f"{float(one['stress_peak_windowed']) / 1e3:.3g}",
                        "steady plate stress [kPa]": f"{float(one['stress_steady']) / 1e3:.3g}",
                        "steady bulk stress [kPa]": f"{float(one['stress_bulk_steady']) / 1e3:.3g}",
                        "steady c/c0": f"{float(one['c_over_c0_steady']):.3g}",
                        "steady L/L0": f"{float(one['L_over_L0_steady']):.3g}",
                        "steady L_all/L0": f"{float(one['L_all_over_L0_steady']):.3g}",
                        "seconds per step": f"{float(one['seconds_per_step']):.3g}"})
    return out


def verdict_rows(data):
    rows = []
    for reading, label in READINGS:
        rows += l_rows(data, reading, label)
    return rows + c_rows(data) + stress_rows(data) + formation_rows(data)


# ---- the report -----------------------------------------------------------------------------------

def _table(rows, columns):
    lines = ["| " + " | ".join(columns) + " |", "| " + " | ".join("---" for _ in columns) + " |"]
    lines += ["| " + " | ".join(str(r.get(c, "")) for c in columns) + " |" for r in rows]
    return lines


def tally(rows):
    """{convention: (passed, judged)} over the verdict rows."""
    return {c: (sum(r["verdict"] == "pass" for r in rows if r["force_convention"] == c),
                sum(1 for r in rows if r["force_convention"] == c)) for c in CONVENTIONS}


def grid_lines(data, absent=None):
    """One line per grid of the verdict: its sweep (the summary's coordinates), and whether it
    is the whole grid or the finished part of one (the ``partial_of`` attribute that
    workflow/scripts/finished_aggregate.py writes); then the grids ``absent`` names, with why."""
    out = []
    for name, (s, _) in data.items():
        dims = [d for d in ("N", "shear_rate", "force_convention", "seed") if d in s.coords]
        sweep = "; ".join(f"{d} " + ", ".join(f"{v:g}" if isinstance(v, (float, np.floating)) else str(v)
                                              for v in np.atleast_1d(s[d].values).tolist()) for d in dims)
        part = s.attrs.get("partial_of")
        out.append(f"- `{name}`: {sweep} " + (f"(the finished runs of the sweep {part})" if part else "(complete)"))
    for name, why in (absent or {}).items():
        out.append(f"- `{name}`: not in this verdict ({why})")
    return out


def sections(data):
    """{title: rows} of the evidence beside the claims (:mod:`.reproduction_readings`)."""
    from . import reproduction_readings as rr

    roles = getattr(data, "roles", {})
    claims = systems(data, data_ext(data))
    of = lambda role: [g for g in data if roles.get(g) == role]  # noqa: E731
    return {
        "What discriminates the conventions": rr.discrimination(claims, data),
        "Fig. 7's shape at 500 1/s: a plateau, then a rise": rr.plateau_and_rise(claims, data),
        "Every reading of the chain-formation time (500 1/s), and what it favours": rr.formation_readings(
            claims, data, of("formation")),
        "The paper's own method (dt = 5e-8 s, 3 cold sweeps, every pair every step)": rr.method_rows(
            of("method"), data, claims),
        "The metrics against N (500 1/s, seed 0)": rr.scale_rows(claims, data, of("large")),
    }


def markdown(rows, extension, large, data, absent=None, command="snakemake reproduction", evidence=None):
    counts = tally(rows)
    lines = [
        "# Reproducing Sherman, Paley & Wereley (SMASIS 2011), Figs. 4-9: the verdict",
        "",
        f"Made by `{command}` (workflow/scripts/studies/reproduction.py) from the study's",
        "datasets; every number below is measured there. The hypothesis under test: the paper's",
        "forces carry no 1/(4π) (`force_convention: paper`, every magnetic and contact force × 4π;",
        "docs/MODEL.md). Each claim is judged under both conventions against the tolerance stated.",
        "",
        "**Grids in this verdict:**",
        "",
        *grid_lines(data, absent),
        "",
    ]
    evidence = evidence or {}
    first = "What discriminates the conventions"
    if evidence.get(first):
        cols = list(dict.fromkeys(k for r in evidence[first] for k in r))
        lines += [f"## {first}", "", *_table(evidence[first], cols), "",
                  "The chain-formation time (below) depends on how it is read, and L/L0 on which graphs",
                  "are counted: neither decides between the conventions.", ""]
    lines += [
        "## The tally",
        "",
        "Passed: " + "; ".join(f"**{c}** {p} of {n}" for c, (p, n) in counts.items()) + ".",
        "",
        "Definitions: steady = mean over the last whole units of strain, or the last half of a run",
        "shorter than 2 units; windowed peak = the largest mean over a strain window of 0.05, beside",
        "the largest single sample; Fig. 8 is judged only at the rates whose run reaches a strain of",
        f"{STRAIN_JUDGED:g} (the ideal chain lattice yields at 0.39); seed spread = standard deviation",
        "over seeds; N is compared at the same seed; L/L0 under both readings of the paper's \"mean",
        "size of the graphs formed by particle connections\"; the verdict's chain-formation time =",
        "the first time after its early minimum that c/c0 recovers 90 % of its rise to its 0.4 ms",
        "value (the other readings are below).",
        "",
        "## The claims, point by point",
        "",
    ]
    lines += _table(rows, ("figure", "claim", "paper", "tolerance", "force_convention", "N", "ours", "verdict"))
    for title, part in evidence.items():
        if title == first or not part:
            continue
        cols = list(dict.fromkeys(k for r in part for k in r))
        lines += ["", f"## {title}", "", *_table(part, cols)]
    if extension:
        cols = list(dict.fromkeys(k for r in extension for k in r))
        lines += ["", "## Beyond the paper's 2 ms: every rate to a strain (the extension grids, one seed)", ""]
        lines += _table(extension, cols)
    if large:
        cols = list(dict.fromkeys(k for r in large for k in r))
        lines += ["", "## The largest system", ""]
        lines += _table(large, cols)
    return "\n".join(lines) + "\n"


def report(grids, out, log=None, extensions=(), absent=None, command="snakemake reproduction", roles=None):
    """Judge every claim from the grids' datasets; write ``out["csv"]`` and ``out["md"]``.

    ``grids``: {grid: {"summary": path, "timeseries": path}}; ``extensions``: the
    grids that run every rate to a strain, reported apart; ``roles``: {grid: role} of
    the grids reported apart from the claims (:mod:`.reproduction_readings`); ``absent``:
    {grid: why} of the study's grids left out of a partial verdict, named in its list of grids.
    """
    data = load(grids, extensions, roles)
    rows = verdict_rows(data)
    write_csv(out["csv"], rows, fieldnames=list(rows[0]) if rows else list(row("", "", "", "", "", "", "", True)))
    extension = extension_rows(data)
    large = [r for r in large_rows(data)]
    write_text(out["md"], markdown(rows, extension, large, data, absent, command, sections(data)))
    if log:
        for c, (p, n) in tally(rows).items():
            log.info("force_convention %s: %d of %d claims pass", c, p, n)
    return rows
