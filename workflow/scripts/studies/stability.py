"""The stability study: the largest stable time step per setting, by bisection
on dt (trials.csv per setting, every setting's in one trials.csv, then the map:
table.csv, table.md and figures/map), docs/stability.md. Its settings and the
short chain-forming runs the spectral measurement reads: :mod:`.stability_spec`;
the spectral radius itself: :mod:`.spectral`.

A trial runs the setting for ``t_end`` [s] at time step dt [s] from the
random initial state (:func:`.common.run_point`). It is stable when simcore
raises no SimulationError (r < a, non-finite forces or positions, diverging
sweeps), every sample and every snapshot is finite, and the smallest pair
distance (minimum image in x and z) over the checked snapshots stays >=
``min_gap`` * 2a. Snapshots are checked every step, or at most ``frames``
evenly spaced ones.

Search: from ``dt_start`` double while stable (or halve while unstable) to a
bracket [stable, unstable], then ``bisections`` geometric bisections. The
largest stable trial below the smallest unstable one is the result; this
assumes stability is monotone in dt, which the trials of the map support (no
stable trial above an unstable one is seen, or the table says so).
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

import simcore  # noqa: E402
from simcore.model.timescales import aligned_dt  # noqa: E402

from .common import failure_error, read_csv, run_point, write_csv, write_text  # noqa: E402
from .plotkit import label_cells, save_figure  # noqa: E402

PAPER_DT = 5.0e-8  # [s] the paper's time step, the map's unit
TRIAL_COLUMNS = ("dt", "stable", "reason", "min_gap", "fail_step", "steps", "c_over_c0_end", "L_over_L0_end",
                 "wall_seconds")


# ---- one setting: bisection on dt ---------------------------------------------------

def min_gap(positions, h, a):
    """min over frames of the smallest pair distance / 2a; positions (F, N, 3) [m] (simcore.min_gap)."""
    return simcore.min_gap(positions, h, a)


def trial(base, dt, search, threads, log):
    """One trial of setting ``base`` at ``dt`` [s]: a row of trials.csv (see the module)."""
    prm = dict(base, dt=dt, t_end=search["t_end"])
    p = simcore.make_params(prm)
    every = max(1, p.n_steps // search["frames"])
    prm.update(snapshot_every=every, metrics_every=every)
    row = {"dt": dt, "steps": p.n_steps, "fail_step": "", "min_gap": math.nan,
           "c_over_c0_end": math.nan, "L_over_L0_end": math.nan}
    ds = run_point(prm, threads)
    if ds.attrs["failed"]:
        row.update(stable=False, reason=str(failure_error(ds.attrs)), fail_step=int(ds.attrs["error_step"]))
    else:
        finite = all(np.isfinite(ds[v].values).all() for v in ("position", "moment", "stress", "c_over_c0"))
        gap = min_gap(ds["position"].values, ds.attrs["h"], p.a) if finite else math.nan
        row.update(min_gap=gap, c_over_c0_end=float(ds["c_over_c0"][-1]), L_over_L0_end=float(ds["L_over_L0"][-1]))
        if not finite:
            row.update(stable=False, reason="non-finite value in the run")
        elif gap < search["min_gap"]:
            row.update(stable=False, reason=f"contact overlap: min r / 2a = {gap:.3f} < {search['min_gap']}")
        else:
            row.update(stable=True, reason="")
    row["wall_seconds"] = ds.attrs["wall_seconds"]
    log.info("dt = %.4g s: %s %s (min r/2a %.4f, %.1f s)", dt, "stable" if row["stable"] else "UNSTABLE",
             row["reason"], row["min_gap"], row["wall_seconds"])
    return row


def search_dt(is_stable, search):
    """The dt [s] tried, in order, by the search of the module on ``is_stable(dt) -> bool``."""
    tried = []

    def run(dt):
        tried.append(dt)
        return is_stable(dt)

    lo = hi = None
    dt = search["dt_start"]
    if run(dt):
        lo = dt
        while dt * 2 <= search["dt_max"]:
            dt *= 2
            if not run(dt):
                hi = dt
                break
            lo = dt
    else:
        hi = dt
        while dt / 2 >= search["dt_min"]:
            dt /= 2
            if run(dt):
                lo = dt
                break
            hi = dt
    if lo is not None and hi is not None:
        for _ in range(search["bisections"]):
            mid = math.sqrt(lo * hi)
            if run(mid):
                lo = mid
            else:
                hi = mid
    return tried


def dt_unit(base, search_cfg):
    """The unit [s] of the search's dt values: 1 s, or with ``dt_unit`` the quick study's time step
    aligned to the setting (:func:`simcore.model.timescales.aligned_dt`: ``dt_unit`` under force_convention
    si, dt_unit / 13 under paper), so that a value is a multiple of the quick study's step."""
    if not search_cfg.get("dt_unit"):
        return 1.0
    reference = dict(base, dt=search_cfg["dt_unit"], force_convention="si")
    return aligned_dt(dict(base, dt=search_cfg["dt_unit"]), reference)


def search(run, search_cfg, threads, out_path, log):
    """The trials of one setting (``run``: its :class:`.spec.RunSpec`, the parameters of the
    first trial and the setting's values as ``coords``) -> ``out_path`` (trials.csv: the
    setting's axes, then TRIAL_COLUMNS). With ``dt_unit`` the search runs over multiples of
    :func:`dt_unit`, recorded as ``dt_multiple``."""
    base, point = dict(run.params), run.coords
    rows = []
    unit = dt_unit(base, search_cfg)

    def is_stable(value):
        rows.append(trial(base, value * unit, search_cfg, threads, log))
        rows[-1]["dt_multiple"] = value
        return rows[-1]["stable"]

    search_dt(is_stable, search_cfg)
    setting = dict(point)
    setting.update({k: base[k] for k in ("dipole_model", "dipole_iterations", "moment_init", "N") if k not in setting})
    write_csv(out_path, [{**setting, **r} for r in rows], list(setting) + list(TRIAL_COLUMNS) + ["dt_multiple"])


# ---- all settings: the map ---------------------------------------------------------

def read_trials(path):
    rows = read_csv(path)
    for r in rows:
        r["dt"] = float(r["dt"])
        r["stable"] = r["stable"] == "True"
        r["dt_multiple"] = float(r.get("dt_multiple") or r["dt"])
    return rows


def summarise(rows, keys, paper_dt, multiples=False):
    stable = [r for r in rows if r["stable"]]
    unstable = [r for r in rows if not r["stable"]]
    hi = min(unstable, key=lambda r: r["dt"]) if unstable else None
    below = [r for r in stable if hi is None or r["dt"] < hi["dt"]]
    lo = max(below, key=lambda r: r["dt"]) if below else None
    out = {k: rows[0][k] for k in keys}
    out.update(
        dt_stable=lo["dt"] if lo else math.nan,
        dt_unstable=hi["dt"] if hi else math.nan,
        dt_stable_over_paper=(lo["dt"] / paper_dt) if lo else math.nan,
        **({"multiple_stable": lo["dt_multiple"] if lo else math.nan,
            "multiple_unstable": hi["dt_multiple"] if hi else math.nan} if multiples else {}),
        min_gap_at_dt_stable=float(lo["min_gap"]) if lo else math.nan,
        c_over_c0_end_at_dt_stable=float(lo["c_over_c0_end"]) if lo else math.nan,
        failure_at_dt_unstable=hi["reason"] if hi else "none up to dt_max",
        trials=len(rows),
        monotone=not any(s["dt"] > hi["dt"] for s in stable) if hi else True,
    )
    return out


def table_rows(table, keys, heads, cells, failed="why dt_unstable failed"):
    """The Markdown header, rule and rows of a stability table: the columns ``keys``, then
    ``heads`` with the strings ``cells(r)``, then the smallest gap and c/c0 at dt_stable
    (right-aligned) and the failure at dt_unstable (headed ``failed``, left-aligned)."""
    heads = list(heads) + ["min r/2a at dt_stable", "c/c0 at t_end", failed]
    out = ["| " + " | ".join(keys) + " | " + " | ".join(heads) + " |",
           "| " + " | ".join("---" for _ in keys) + " | " + " | ".join(["---:"] * (len(heads) - 1) + ["---"])
           + " |"]
    for r in table:
        row = cells(r) + [f"{r['min_gap_at_dt_stable']:.3f}", f"{r['c_over_c0_end_at_dt_stable']:.3f}",
                          r["failure_at_dt_unstable"][:140]]
        out.append("| " + " | ".join(str(r[k]) for k in keys) + " | " + " | ".join(row) + " |")
    return out


def render(table, keys, search):
    lines = [
        "# Stability map: the largest stable time step",
        "",
        f"N = {table[0].get('N', 1380)}, the paper's physics otherwise; each trial runs "
        f"{search['t_end']:g} s from the random initial state (seed 0). Stable: no SimulationError "
        f"(r < a, non-finite value, diverging sweeps), all values finite, min r_ij / 2a >= "
        f"{search['min_gap']} in every checked snapshot. Bisection: the limit lies in "
        "[dt_stable, dt_unstable]. Dipoles: fixed = the fixed model; mutual3 = the paper's 3 Jacobi sweeps "
        "from the cold start; warm2 = 2 Jacobi sweeps from the previous evaluation's moments.",
        "",
    ]
    lines += table_rows(table, keys, ["dt_stable [s]", "dt_unstable [s]", "dt_stable / 5e-8 s"], lambda r: [
        f"{r['dt_stable']:.3g}", f"{r['dt_unstable']:.3g}", f"{r['dt_stable_over_paper']:.1f}"])
    ok = [r["dt_stable"] for r in table if np.isfinite(r["dt_stable"])]
    if ok:
        worst = min(table, key=lambda r: r["dt_stable"])
        lines += ["", f"Smallest dt_stable over the map: {min(ok):.3g} s ({min(ok) / 5e-8:.1f} x the paper's 5e-8 s), "
                  f"at " + ", ".join(f"{k} = {worst[k]}" for k in keys) + "."]
    if not all(r["monotone"] for r in table):
        lines += ["", "Not monotone (a stable trial above an unstable one): "
                  + ", ".join("/".join(str(r[k]) for k in keys) for r in table if not r["monotone"])]
    return "\n".join(lines) + "\n"


def figure(table, keys, out, paper_dt, search):
    rows_keys = keys[:2]  # precision and dipoles: rows; k_rep and shear rate: columns
    col_keys = [k for k in keys if k not in rows_keys]
    row_vals = list(dict.fromkeys(tuple(r[k] for k in rows_keys) for r in table))
    col_vals = list(dict.fromkeys(tuple(r[k] for k in col_keys) for r in table))
    grid = np.full((len(row_vals), len(col_vals)), np.nan)
    for r in table:
        grid[row_vals.index(tuple(r[k] for k in rows_keys)), col_vals.index(tuple(r[k] for k in col_keys))] = r["dt_stable"]
    fig, ax = plt.subplots(figsize=(1.5 * len(col_vals) + 2.5, 0.9 * len(row_vals) + 2))
    im = ax.imshow(grid, cmap="viridis", norm=LogNorm(vmin=np.nanmin(grid), vmax=np.nanmax(grid)), aspect="auto")
    label_cells(ax, grid, lambda i, j, v: f"{v:.2g} s\n({v / paper_dt:.0f}x)", fontsize=7)
    ax.set_xticks(range(len(col_vals)))
    ax.set_xticklabels(["\n".join(f"{k}={v}" for k, v in zip(col_keys, c)) for c in col_vals], fontsize=7)
    ax.set_yticks(range(len(row_vals)))
    ax.set_yticklabels([", ".join(str(v) for v in r) for r in row_vals], fontsize=8)
    fig.colorbar(im, ax=ax, label="largest stable dt [s]")
    ax.set_title("largest stable time step (bisection), N = 1380", fontsize=10)
    save_figure(fig, out, f"""Stability map: the largest stable time step of each setting (rows:
precision and dipoles: fixed model, mutual3 = the paper's 3 cold Jacobi
sweeps, warm2 = 2 warm-started sweeps, the accuracy study's cheapest setting
within 1%; columns: k_rep and shear rate [1/s]), by bisection on dt (resolution
2^(1/{2 ** search['bisections']})) at N = 1380, the paper's physics otherwise,
runs of {search['t_end']:g} s from the random initial state (seed 0). Stable:
no SimulationError (no pair closer than one radius, no non-finite value, no
diverging sweeps), all values finite, and min r_ij / 2a >= {search['min_gap']}
in every checked snapshot. In brackets: the ratio to the paper's 5e-8 s.
Table: table.md; every trial: trials.csv.
""", bbox_inches="tight")


def merge_trials(trial_paths, out_path, log):
    """Every setting's trials.csv -> one trials.csv (the settings' rows in turn)."""
    rows = []
    for path in trial_paths:
        rows += read_trials(path)
        log.info("%s: %d trials", path, len(rows))
    write_csv(out_path, rows)


def stability_map(spec, trials_path, out, log):
    """Every trial (trials.csv) -> ``out`` table, md and the map figure (png, pdf, caption);
    ``spec``: the study's (its ``settings`` and ``search``).

    Per setting: ``dt_stable`` [s], the largest stable trial below the smallest
    unstable one; ``dt_unstable`` [s], that smallest unstable trial (the limit
    lies between them); ``dt_stable_over_paper`` = dt_stable / the paper's dt; the
    smallest pair distance of the dt_stable trial (min r / 2a) and why the
    dt_unstable trial failed. ``monotone`` is false when some stable trial lies
    above an unstable one.
    """
    keys = list(spec.settings["settings"])
    search_cfg = spec.settings["search"]
    settings = {}
    for r in read_trials(trials_path):
        settings.setdefault(tuple(r[k] for k in keys), []).append(r)
    table = []
    for rows in settings.values():
        table.append(summarise(rows, keys + ["N"], PAPER_DT))
        log.info("%s: dt_stable %.3g s", "/".join(str(rows[0][k]) for k in keys), table[-1]["dt_stable"])
    write_csv(out["table"], table)
    write_text(out["md"], render(table, keys, search_cfg))
    figure(table, keys, out, PAPER_DT, search_cfg)


# ---- the time schemes: multiples of the quick study's time step ---------------------------

def render_schemes(table, keys, search):
    lines = [
        "# Stability map of the time schemes: multiples of the quick study's time step",
        "",
        f"N = {table[0].get('N', 1380)}; the quick study's settings otherwise (one warm-started Jacobi sweep, "
        "the far field beyond 4a held 8 steps, float64, k_rep = 20). The unit is the quick study's time step "
        f"aligned to the convention: {search['dt_unit']:g} s under `si`, {search['dt_unit']:g} s / 13 under "
        f"`paper`. Each trial runs {search['t_end']:g} s from the random initial state (seed 0). Stable: as in "
        f"table.md (no SimulationError, all values finite, min r_ij / 2a >= {search['min_gap']}). The search "
        f"stops at {search['dt_max']:g} units: a setting stable there has its limit above it.",
        "",
    ]
    lines += table_rows(table, keys, ["largest stable [units]", "smallest unstable [units]", "dt_stable [s]"],
                        lambda r: [f"{r['multiple_stable']:.3g}", f"{r['multiple_unstable']:.3g}",
                                   f"{r['dt_stable']:.3g}"], failed="why the smallest unstable failed")
    return "\n".join(lines) + "\n"


def figure_schemes(table, keys, out, search):
    rows_keys = [k for k in keys if k != "shear_rate"]
    row_vals = list(dict.fromkeys(tuple(r[k] for k in rows_keys) for r in table))
    rates = list(dict.fromkeys(r["shear_rate"] for r in table))
    grid = np.full((len(row_vals), len(rates)), np.nan)
    capped = np.zeros_like(grid, bool)
    for r in table:
        i, j = row_vals.index(tuple(r[k] for k in rows_keys)), rates.index(r["shear_rate"])
        grid[i, j] = r["multiple_stable"]
        capped[i, j] = not np.isfinite(r["multiple_unstable"])
    fig, ax = plt.subplots(figsize=(1.6 * len(rates) + 3, 0.8 * len(row_vals) + 1.8))
    im = ax.imshow(grid, cmap="viridis", norm=LogNorm(vmin=max(np.nanmin(grid), 0.1), vmax=np.nanmax(grid)),
                   aspect="auto")
    label_cells(ax, grid, lambda i, j, v: f"{'>= ' if capped[i, j] else ''}{v:.3g}x", fontsize=8)
    ax.set_xticks(range(len(rates)))
    ax.set_xticklabels([f"{g} 1/s" for g in rates], fontsize=8)
    ax.set_yticks(range(len(row_vals)))
    ax.set_yticklabels([", ".join(str(v) for v in r) for r in row_vals], fontsize=8)
    fig.colorbar(im, ax=ax, label="largest stable dt / the quick study's dt")
    ax.set_title("largest stable time step of each scheme, N = 1380", fontsize=10)
    save_figure(fig, out, f"""Stability map of the time schemes: the largest stable time step, as a
multiple of the quick study's (4e-7 s under si, 4e-7 s / 13 under paper), of
Heun's explicit step and of the Rosenbrock-W step with implicit contacts
(rows, with the force convention) at 0, 500 and 2000 1/s (columns); N = 1380,
the quick study's settings otherwise; trials of {search['t_end']:g} s from
the random initial state; bisection to 2^(1/{2 ** search['bisections']}). ">=":
stable up to the search's ceiling of {search['dt_max']:g}x. Table:
table_schemes.md; every trial: schemes/trials.csv.
""", bbox_inches="tight")


def scheme_map(spec, trials_path, out, log):
    """The schemes' trials -> ``out`` table, md and figure (as :func:`stability_map`, in multiples)."""
    keys = list(spec.settings["settings"])
    search_cfg = spec.settings["search"]
    settings = {}
    for r in read_trials(trials_path):
        settings.setdefault(tuple(r[k] for k in keys), []).append(r)
    table = [summarise(rows, keys + ["N"], PAPER_DT, multiples=True) for rows in settings.values()]
    for row in table:
        log.info("%s: stable up to %.3g units", "/".join(str(row[k]) for k in keys), row["multiple_stable"])
    write_csv(out["table"], table)
    write_text(out["md"], render_schemes(table, keys, search_cfg))
    figure_schemes(table, keys, out, search_cfg)
