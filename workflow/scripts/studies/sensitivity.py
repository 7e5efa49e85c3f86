"""The sensitivity study: one sub-study per knob around the paper's point, each an
ordinary study (runs -> timeseries.nc, summary.nc by :mod:`.paper`), and here
what joins them: the table of every run, the power-law fits, the stability of
each repulsion_Q and one figure per knob.

* table.csv: one row per sub-study point (knob, parameter, value, N, seed,
  dt [s], steps, and the summary's stress_peak, stress_steady [Pa],
  c_over_c0_steady, L_over_L0_steady, n_spanning_steady, stress_peak_time [s]),
  each quantity also relative to the base's seed mean (``*_rel``).
* exponents.csv: per fitted knob and quantity, the exponent of the least-squares
  line through (log value, log quantity) of every run, its standard error
  (from the fit's residuals; none with two values), the prefactor, the points,
  and the local exponents between successive values (NaN where a stress is not
  positive: nothing pinned to the plate yet).
* stability.csv: per repulsion_Q setting, the largest stable dt of the base
  (the stability study's bisection), the dt the study gave it, and the margin
  dt_stable / dt.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from simcore import SPEC, make_params  # noqa: E402
from simcore.measure.analysis import fit_power_law, local_exponents  # noqa: E402
from simcore.model.timescales import aligned_dt  # noqa: E402

from .common import read_csv, write_csv, write_text  # noqa: E402
from .plotkit import save_figure  # noqa: E402
from .sensitivity_spec import BASE, SEARCH, figure_parameters, knob_parameters  # noqa: E402
from .stability import read_trials, summarise  # noqa: E402

QUANTITIES = ("stress_peak", "stress_steady", "c_over_c0_steady", "L_over_L0_steady", "n_spanning_steady",
              "stress_peak_time")
TABLE_COLUMNS = ("knob", "parameter", "value", "N", "seed", "dt", "steps", "t_end") + QUANTITIES + tuple(
    f"{q}_rel" for q in QUANTITIES[:4])
FIT_QUANTITIES = ("stress_peak", "stress_steady")
EXPONENT_COLUMNS = ("knob", "parameter", "N", "quantity", "exponent", "exponent_stderr", "prefactor", "points",
                    "value_min", "value_max", "local_exponents")


# ---- the table of every run --------------------------------------------------------

def read_summary(path, parameter):
    """{quantity: DataArray over (parameter, seed)} of one sub-study's summary.nc (N and
    shear_rate, length 1, squeezed)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds = ds.load()
    drop = [d for d in ds.dims if d not in (parameter, "seed")]
    return ds.isel({d: 0 for d in drop})


def table_rows(summaries, subs, runs, base_name="base"):
    """Rows of table.csv. ``summaries``: {sub: path}; ``subs``: {sub: {"parameter", "N"}};
    ``runs``: {sub: [{"coords", "dt" [s], "steps", "t_end" [s]}]}."""
    base = read_summary(summaries[base_name], "seed")
    ref = {q: float(base[q].mean()) for q in QUANTITIES[:4]}
    rows = []
    for name, path in summaries.items():
        parameter = subs[name]["parameter"]
        ds = read_summary(path, parameter)
        for run in runs[name]:
            c = run["coords"]
            sel = {d: c[d] for d in ("seed", parameter) if d in ds.dims}
            point = ds.sel(sel)
            row = {"knob": name, "parameter": parameter, "value": c.get(parameter, ""), "N": subs[name]["N"],
                   "seed": c["seed"], "dt": run["dt"], "steps": run["steps"], "t_end": run["t_end"]}
            for q in QUANTITIES:
                row[q] = float(point[q])
            for q in QUANTITIES[:4]:
                row[f"{q}_rel"] = row[q] / ref[q]
            rows.append(row)
    return rows


def exponent_rows(rows, fits):
    """Rows of exponents.csv: every sub-study whose parameter is a fitted knob."""
    out = []
    params = {r["knob"]: r["parameter"] for r in rows}
    for name, parameter in params.items():
        if parameter not in fits:
            continue
        sel = [r for r in rows if r["knob"] == name]
        x = np.array([float(r["value"]) for r in sel])
        for q in FIT_QUANTITIES:
            y = np.array([r[q] for r in sel])
            if np.all(y > 0):
                alpha, err, pref = fit_power_law(x, y)
                local = " ".join(f"{e:.3f}" for e in local_exponents(x, y))
            else:  # no stress on the plates yet (a short run): no power law to fit
                alpha = err = pref = math.nan
                local = "not all values positive"
            out.append({"knob": name, "parameter": parameter, "N": sel[0]["N"], "quantity": q, "exponent": alpha,
                        "exponent_stderr": err, "prefactor": pref, "points": len(sel), "value_min": x.min(),
                        "value_max": x.max(),
                        "local_exponents": local})
    return out


def stability_rows(trial_paths, settings, study_dt):
    """Rows of stability.csv: ``settings`` {setting: point}, ``study_dt`` {setting: the dt
    the study's runs of that setting use [s]}."""
    rows = []
    for setting, path in zip(settings, trial_paths):
        trials = read_trials(path)
        keys = list(settings[setting])
        s = summarise(trials, keys, 5e-8)
        rows.append({**{k: trials[0][k] for k in keys}, "dt_stable": s["dt_stable"], "dt_unstable": s["dt_unstable"],
                     "study_dt": study_dt[setting], "margin": s["dt_stable"] / study_dt[setting],
                     "c_over_c0_end_at_dt_stable": s["c_over_c0_end_at_dt_stable"],
                     "failure_at_dt_unstable": s["failure_at_dt_unstable"], "trials": s["trials"]})
    return rows


# ---- Markdown ------------------------------------------------------------------------

def _f(v, fmt):
    try:
        v = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "-" if not math.isfinite(v) else format(v, fmt)


def render_table(rows, paper_peak, where):
    lines = ["# Sensitivity study: every run", "",
             f"The base: {where}; every other run changes one knob (and N where the knob's name says so), dt "
             "scaled per run (simcore.model.timescales.aligned_dt). steady = mean over the steady window; rel = relative "
             f"to the mean of the base seeds. The paper's peak stress: {paper_peak / 1e3:g} kPa.", "",
             "| knob | value | N | seed | dt [s] | steps | span [ms] | peak stress [kPa] | peak at [ms] "
             "| steady stress [kPa] | c/c0 | L/L0 | spanning | peak rel | c/c0 rel | L/L0 rel |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
             "| ---: |"]
    for r in rows:
        lines.append(f"| {r['knob']} | {_f(r['value'], 'g')} | {r['N']} | {r['seed']} | {_f(r['dt'], '.3g')} "
                     f"| {r['steps']} | {_f(r['t_end'] * 1e3, 'g')} | {_f(r['stress_peak'] / 1e3, '.3f')} "
                     f"| {_f(r['stress_peak_time'] * 1e3, '.3f')} | {_f(r['stress_steady'] / 1e3, '.3f')} "
                     f"| {_f(r['c_over_c0_steady'], '.3f')} | {_f(r['L_over_L0_steady'], '.2f')} "
                     f"| {_f(r['n_spanning_steady'], '.1f')} | {_f(r['stress_peak_rel'], '.2f')} "
                     f"| {_f(r['c_over_c0_steady_rel'], '.3f')} | {_f(r['L_over_L0_steady_rel'], '.2f')} |")
    return "\n".join(lines) + "\n"


def render_exponents(rows, stab, where):
    lines = ["# Fitted exponents: stress ~ knob^exponent", "",
             f"Least squares on the logs of every run of the sub-study (base: {where}); +- is the standard error "
             "of the slope from the residuals (none with two values). Local: d log stress / d log knob between "
             "successive values.", "",
             "| knob | N | quantity | exponent | +- | points | range | local exponents |",
             "| --- | ---: | --- | ---: | ---: | ---: | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['parameter']} | {r['N']} | {r['quantity']} | {_f(r['exponent'], '.3f')} "
                     f"| {_f(r['exponent_stderr'], '.3f')} | {r['points']} | {_f(r['value_min'], 'g')} - "
                     f"{_f(r['value_max'], 'g')} | {r['local_exponents']} |")
    lines += ["", "## Where each repulsion_Q is stable", "",
              f"The base ({where}), trials of the stability study's bisection (studies.stability.search).", "",
              "| repulsion_Q | dt_stable [s] | dt_unstable [s] | study dt [s] | dt_stable / study dt | c/c0 at t_end "
              "| failure above |", "| --- | ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in stab:
        lines.append(f"| {r['repulsion_Q']} | {_f(r['dt_stable'], '.3g')} | {_f(r['dt_unstable'], '.3g')} "
                     f"| {_f(r['study_dt'], '.3g')} | {_f(r['margin'], '.2f')} "
                     f"| {_f(r['c_over_c0_end_at_dt_stable'], '.3f')} | {r['failure_at_dt_unstable'][:90]} |")
    return "\n".join(lines) + "\n"


# ---- figures -------------------------------------------------------------------------

PANELS = (("stress", "stress [kPa]"), ("c_over_c0_steady", "steady c/c0"), ("L_over_L0_steady", "steady L/L0"))


def knob_figure(rows, parameter, paper_peak, where, out):
    """Peak and steady stress, steady c/c0 and L/L0 against one knob (every N of it):
    the mean over seeds, error bars the standard deviation over seeds where there are
    several; the grey band the base's seed spread (mean +- 1 std)."""
    base = [r for r in rows if r["knob"] == "base"]
    sel = [r for r in rows if r["parameter"] == parameter and r["knob"] != "base"]
    numeric = all(isinstance(r["value"], (int, float)) for r in sel)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    labels = sorted({r["value"] for r in sel}, key=lambda v: v if numeric else str(v))
    pos = (lambda v: float(v)) if numeric else (lambda v: labels.index(v))
    for ax, (key, ylabel) in zip(axes, PANELS):
        series = [("stress_peak", "peak", "o-"), ("stress_steady", "steady", "s--")] if key == "stress" else [
            (key, None, "o-")]
        scale = 1e-3 if key == "stress" else 1.0
        for n_i, N in enumerate(sorted({r["N"] for r in sel})):
            for q, name, style in series:
                xs, ms, ss = [], [], []
                for v in labels:
                    ys = [r[q] * scale for r in sel if r["value"] == v and r["N"] == N]
                    if ys:
                        xs.append(pos(v))
                        ms.append(np.mean(ys))
                        ss.append(np.std(ys) if len(ys) > 1 else 0.0)
                label = f"N = {N}" + (f", {name}" if name else "")
                ax.errorbar(xs, ms, yerr=ss, fmt=style if numeric else style[0], color=f"C{n_i}", ms=5, capsize=3,
                            label=label,
                            mfc="none" if name == "steady" else None)
            for q, name, _ in series:
                if base and N == base[0]["N"] and all(r["t_end"] == base[0]["t_end"] for r in sel):
                    b = np.array([r[q] * scale for r in base])
                    ax.axhspan(b.mean() - b.std(), b.mean() + b.std(), color="0.85", zorder=0)
        if key == "stress":
            ax.axhline(paper_peak * 1e-3, color="k", ls=":", lw=1, label=f"paper peak {paper_peak / 1e3:g} kPa")
            if numeric:
                ax.set_yscale("log")
        if numeric:  # log axis, one labelled tick per value
            ax.set_xscale("log")
            ax.set_xticks([float(v) for v in labels])
            ax.set_xticklabels([f"{float(v):g}" for v in labels])
            ax.xaxis.set_minor_formatter(NullFormatter())
        else:
            ax.set_xticks(range(len(labels)))
            ax.set_xticklabels(labels)
        ax.set_xlabel(axis_label(parameter))
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7)
    fig.suptitle(f"sensitivity to {parameter} ({where})", fontsize=10)
    fig.tight_layout()
    caption = (f"Sensitivity to {parameter} around the paper's point ({where}; dt scaled per run, "
               f"simcore.model.timescales.aligned_dt). Left: peak (largest sample) and steady (mean over the steady "
               f"window) top-plate stress, the paper's "
               f"{paper_peak / 1e3:g} kPa dotted; middle: steady c/c0; right: steady L/L0. Points: mean over "
               f"seeds, error bars the standard deviation over seeds where there are several; grey bands: the "
               f"base's seed spread (mean +- 1 std), drawn where the knob's runs span the base's time.")
    save_figure(fig, out, caption, bbox_inches="tight")


def axis_label(parameter):
    """A knob's axis label from the parameter registry: its name and its units ([a] for
    lengths in radii), none for dimensionless and named choices."""
    return SPEC[parameter].label()


# ---- the rule ------------------------------------------------------------------------

def describe(base):
    """The base's parameters in words, for captions and tables."""
    return (f"N = {base['N']}, {base['shear_rate']:g} 1/s, phi {base['phi']:g}, a {base['a'] * 1e6:g} um, "
            f"H0 {base['H0'] / 1e3:g} kA/m, k_rep {base['k_rep']:g}, R_c {base['cutoff']:g}a, {base['dipole_model']} "
            f"dipoles ({base['dipole_iterations']} {base['moment_init']} sweep(s)), Q {base['repulsion_Q']}, "
            + (f"far field every {base['far_every']} steps beyond {base['r_split']:g}a, "
               if base["far_every"] > 1 else "")
            + f"dt {base['dt']:g} s, {base['t_end'] * 1e3:g} ms")


def report_inputs(spec):
    """What the report reads of the study's spec (the family's, :mod:`.sensitivity_spec`):
    (subs {part: {"parameter", "N"}}, runs {part: [{"coords", "dt", "steps", "t_end"}]},
    stability settings {setting: its values}, {setting: the dt the study's runs with
    those values use [s]})."""
    subs, runs = {}, {}
    for name, parameter in knob_parameters(spec).items():
        part = spec.parts[name]
        subs[name] = {"parameter": parameter, "N": part.fixed["N"]}
        runs[name] = [{"coords": dict(part.coords[p]), "dt": prm["dt"], "steps": int(round(prm["t_end"] / prm["dt"])),
                       "t_end": prm["t_end"]} for p, prm in part.points.items()]
    search = spec.parts[SEARCH]
    base_cfg = dict(spec.settings["base"])
    base = make_params(base_cfg)
    settings = {p: dict(c) for p, c in search.coords.items()}
    study_dt = {p: aligned_dt(dict(base_cfg, **c), base) for p, c in settings.items()}
    return subs, runs, settings, study_dt


def report(spec, summaries, trials, out, log):
    """Every sub-study's summary.nc (``summaries``: {part: path}) and the stability
    trials (``trials``: one path per setting of the ``stability`` part) -> table.csv/.md,
    exponents.csv/.md, stability.csv (``out``); the figures are drawn from table.csv
    (:func:`figure`)."""
    subs, runs, stab_settings, study_dt = report_inputs(spec)
    cfg = spec.settings
    paper_peak = cfg["paper_peak_stress"]
    where = describe(make_params(cfg["base"]).as_dict())
    rows = table_rows(summaries, subs, runs, base_name=BASE)
    write_csv(out["table"], rows, TABLE_COLUMNS)
    write_text(out["table_md"], render_table(rows, paper_peak, where))
    exps = exponent_rows(rows, cfg["fits"])
    write_csv(out["exponents"], exps, EXPONENT_COLUMNS)
    stab = stability_rows(trials, stab_settings, study_dt)
    write_csv(out["stability"], stab, list(stab[0]))
    write_text(out["exponents_md"], render_exponents(exps, stab, where))
    for r in exps:
        log.info("%s (N = %s): %s ~ ^%.3f +- %.3f", r["parameter"], r["N"], r["quantity"], r["exponent"],
                 r["exponent_stderr"])


INTEGERS = ("N", "seed", "steps")


def read_table(path):
    """table.csv's rows, typed as :func:`table_rows` makes them (a knob's value a number
    where it reads as one)."""
    rows = read_csv(path)
    for r in rows:
        for k, v in r.items():
            if k in INTEGERS:
                r[k] = int(v)
            elif k not in ("knob", "parameter", "value"):
                r[k] = float(v)
        try:
            r["value"] = float(r["value"])
        except ValueError:
            pass
    return rows


def figure(spec, table_path, parameter, out, log):
    """The figure of knob ``parameter`` (:func:`knob_figure`) from table.csv -> ``out`` png, pdf, caption."""
    if parameter not in figure_parameters(spec):
        raise ValueError(f"no knob of the study sweeps {parameter!r} (figures: {', '.join(figure_parameters(spec))})")
    cfg = spec.settings
    where = describe(make_params(cfg["base"]).as_dict())
    knob_figure(read_table(table_path), parameter, cfg["paper_peak_stress"], where, out)
    log.info("figure %s", parameter)
