"""Figures of the accuracy study: PNG, PDF and a caption (.txt) each.

* pareto (table.csv): error against cost, one point per variant, the paper's
  settings marked; cost = wall seconds per paper time step (5e-8 s) of
  simulated time, so that a larger dt is cheaper at equal simulated time.
* timeseries (accuracy.nc): c/c0, L/L0 and stress against time: reference,
  paper, seed spread and a few variants.
* trajectory (accuracy.nc): mean |r - r_ref| / a against time, per group,
  with the perturbed-initial-state run as the chaos floor.
* solvers (solvers.csv): moment and force error against products and time
  per evaluation, per state.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from .accuracy_table import settings  # noqa: E402
from .common import numbers, read_csv  # noqa: E402
from .plotkit import save_figure  # noqa: E402

GROUP_COLOURS = {
    "paper": "k", "reference": "0.5", "seed": "0.6", "chaos": "0.6", "time step": "C0",
    "time step, converged dipoles": "C9", "dipoles": "C1", "dipole solver": "C4", "cutoff": "C2",
    "precision": "C5", "skip work": "C6", "combined": "C3", "multirate": "C8",
}
LABELS = {"c_over_c0": "c/c0", "L_over_L0": "L/L0", "stress": "stress [Pa]"}


def save(fig, out, caption):
    fig.tight_layout()
    save_figure(fig, out, caption, bbox_inches="tight")


def fnum(x):
    return isinstance(x, float) and np.isfinite(x)


def pareto(inputs, prm, out):
    rows = numbers(read_csv(inputs["table"]))
    long_cases = [c for c, cc in prm.cases.items() if cc["span"] == "long"]
    short_cases = [c for c, cc in prm.cases.items() if cc["span"] == "short"]
    fig, axes = plt.subplots(2, 2, figsize=(14, 11))
    axes = axes.ravel()
    for r in rows:  # the worst steady error in units of the seed spread of its metric and case
        r["worst_over_spread"] = max((abs(q[f"err_{m}"]) / q[f"spread_{m}"] for q in rows
                                      if q["variant"] == r["variant"] and q["case"] in long_cases
                                      for m in ("c", "L", "stress") if fnum(q[f"err_{m}"]) and fnum(q[f"spread_{m}"])),
                                     default=float("nan"))
    panels = [
        (axes[0], long_cases, "trajectory_error",
         f"(a) N = 1380: trajectory error at {1e6 * prm.spans['short']:g} us (worst of 0 and 500 1/s)",
         "mean |r - r_ref| / a"),
        (axes[1], long_cases, "worst_err", "(b) N = 1380: worst steady error (c/c0, L/L0, stress; 0 and 500 1/s)",
         "max |X - X_ref| / X_ref"),
        (axes[2], long_cases, "worst_over_spread", "(c) N = 1380: worst steady error / seed spread of its metric",
         "max |X - X_ref| / (1 sigma over 3 seeds)"),
        (axes[3], short_cases, "trajectory_error", f"(d) N = 10480, 500 1/s: trajectory error at {1e6 * prm.spans['short']:g} us",
         "mean |r - r_ref| / a"),
    ]
    unstable = sorted({f"{r['variant']} ({r['case']})" for r in rows if r["status"] != "ok"})
    for ax, cases, key, title, ylabel in panels:
        by_variant = {}
        for r in rows:
            if r["case"] in cases and r["group"] not in ("seed", "reference") and r["status"] == "ok" and fnum(r[key]):
                v = by_variant.setdefault(r["variant"], dict(r))
                v[key] = max(v[key], r[key])
        for name, r in by_variant.items():
            if not fnum(r["seconds_per_paper_step"]) or r[key] <= 0:
                continue
            paper = name == "paper"
            ax.scatter(r["seconds_per_paper_step"], r[key], s=140 if paper else 36, marker="*" if paper else "o",
                       color=GROUP_COLOURS.get(r["group"], "C7"), zorder=3, edgecolor="k" if paper else "none")
            ax.annotate(name, (r["seconds_per_paper_step"], r[key]), fontsize=6.5, xytext=(3, 2),
                        textcoords="offset points")
        refs = [r for r in rows if r["case"] in cases and r["variant"] == prm.reference and fnum(r["seconds_per_paper_step"])]
        if refs:
            ax.axvline(refs[0]["seconds_per_paper_step"], color="0.5", ls="--", lw=1)
            ax.text(refs[0]["seconds_per_paper_step"], 0.02, " reference", transform=ax.get_xaxis_transform(),
                    fontsize=7, color="0.4")
        papers = [r for r in rows if r["case"] in cases and r["variant"] == "paper" and fnum(r["seconds_per_paper_step"])]
        if papers:
            ax.axvline(papers[0]["seconds_per_paper_step"] / 10, color="C3", ls=":", lw=1)
            ax.text(papers[0]["seconds_per_paper_step"] / 10, 0.95, "10x cheaper ", transform=ax.get_xaxis_transform(),
                    fontsize=7, color="C3", ha="right")
        if key in ("worst_err", "worst_over_spread"):
            level, text = (0.01, " 1%") if key == "worst_err" else (1.0, " one seed spread")
            ax.axhline(level, color="C3", ls=":", lw=1)
            ax.text(ax.get_xlim()[0], level, text, fontsize=7, color="C3", va="bottom")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall s per 5e-8 s of simulated time (one thread)")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=9)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=g) for g, c in GROUP_COLOURS.items()
               if g not in ("seed", "reference") and any(r["group"] == g for r in rows)]
    handles.append(plt.Line2D([], [], marker="*", ls="", color="k", ms=12, label="paper's settings"))
    fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=8, bbox_to_anchor=(0.5, -0.04))
    machine = rows[0]["machine"] if rows else "?"
    caption = f"""
Accuracy study, error against cost. One point per variant (the paper's
settings changed in one or more ways); the star is the paper's settings
(float64, dt = 5e-8 s, 3 cold Jacobi sweeps, R_c = 8a). Cost: median wall
seconds per step on one thread of {machine}, on a chained state, times
5e-8 s / dt, i.e. the wall time per 5e-8 s of simulated time; the dotted
red line is 10x cheaper than the paper's settings, the dashed grey line the
reference (dt = 1.25e-8 s, CG to 1e-10, float64). (a) short-time
trajectory error (mean particle displacement from the reference, over a)
at t = {prm.spans['short']:g} s, worst of the N = 1380 cases at 0 and 500
1/s; (b) the largest relative error of the steady c/c0, L/L0 (both shear
rates) and stress (500 1/s), means over the last quarter of a 0.192 ms
window, long runs only (cutoff and float32 variants: 500 1/s only), the
dotted line at 1%; (c) the same errors, each over the seed spread (1 sigma
over 3 seeds at the paper's settings) of its metric and case, worst of
them, the dotted line at one spread; (d) as (a) at N = 10480, 500 1/s
(short window only). Errors of zero are not drawn. Timing noise on this
shared machine is about +-10% (the paper's settings timed twice, as paper
and as perturbed, differ by that much).
Cuts: window 0.192 ms instead of 0.5 ms; N = 10480 only at 500 1/s and over
{prm.spans['short']:g} s; some variants run short only (table.md).
Unstable (no error drawn): {', '.join(unstable) if unstable else 'none'}.
"""
    save(fig, out, caption)


def timeseries(inputs, prm, out):
    ds = xr.open_dataset(inputs["collected"])
    long_cases = [c for c, cc in prm.cases.items() if cc["span"] == "long"]
    metrics = ["c_over_c0", "L_over_L0", "stress"]
    fig, axes = plt.subplots(len(metrics), len(long_cases), figsize=(6 * len(long_cases), 9), squeeze=False)
    t_ms = ds["time"].values * 1e3
    for j, case in enumerate(long_cases):
        sub = ds.sel(case=case)
        for i, m in enumerate(metrics):
            ax = axes[i, j]
            if m == "stress" and prm.cases[case]["shear_rate"] == 0:
                ax.set_axis_off()
                continue
            seeds = np.array([sub[m].sel(variant=v).values for v in prm.seed_variants])
            ok = np.isfinite(seeds).all(axis=0)
            ax.fill_between(t_ms[ok], seeds[:, ok].min(axis=0), seeds[:, ok].max(axis=0), color="0.85",
                            label="3 seeds (paper's settings), range")
            ax.plot(t_ms, sub[m].sel(variant=prm.reference), color="k", lw=1.8, label="reference")
            ax.plot(t_ms, sub[m].sel(variant="paper"), color="C0", lw=1.2, label="paper's settings")
            for k, v in enumerate(prm.figure_variants):
                y = sub[m].sel(variant=v).values
                okv = np.isfinite(y)
                if okv.any():
                    ax.plot(t_ms[okv], y[okv], lw=0.9, ls="--", color=f"C{k + 1}", label=v)
            ax.set_xlabel("t [ms]")
            ax.set_ylabel(LABELS[m])
            ax.set_title(f"{case}: N = {prm.cases[case]['N']}, {prm.cases[case]['shear_rate']:g} 1/s", fontsize=9)
    axes[0, 0].legend(fontsize=7)
    caption = f"""
Accuracy study, time series at N = 1380 (columns: 0 and 500 1/s): c/c0,
L/L0 and the top-plate stress (500 1/s only) of the reference (float64, dt =
1.25e-8 s, CG to 1e-10), the paper's settings, the range of 3 seeds at the
paper's settings (grey: the noise floor of a single run), and the variants
{', '.join(prm.figure_variants)}. Samples every 1.6e-6 s (every step for
dt > 1.6e-6 s). Window 0.192 ms (cut from 0.5 ms).
"""
    save(fig, out, caption)


def trajectory(inputs, prm, out):
    ds = xr.open_dataset(inputs["collected"])
    case = next(c for c, cc in prm.cases.items() if cc["span"] == "long" and cc["shear_rate"] > 0)
    sub = ds.sel(case=case)
    groups = [g for g in dict.fromkeys(sub["group"].values.tolist()) if g not in ("seed", "reference", "paper", "chaos")]
    ncol = 3
    nrow = -(-len(groups) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 3.8 * nrow), squeeze=False)
    t_us = ds["frame_time"].values * 1e6
    chaos = sub["chaos_separation"].values
    paper = sub["trajectory_error"].sel(variant="paper").values
    for ax, g in zip(axes.flat, groups):
        key = "trajectory_error_cutref" if g == "cutoff" else "trajectory_error"
        for k, v in enumerate(sub["variant"].values[sub["group"].values == g]):
            y = sub[key].sel(variant=v).values
            ok = np.isfinite(y) & (y > 0)
            if ok.any():
                ax.plot(t_us[ok], y[ok], marker="o", ms=3, lw=1, color=f"C{k}", label=v)
        if g != "cutoff":
            ok = np.isfinite(paper) & (paper > 0)
            ax.plot(t_us[ok], paper[ok], color="k", lw=1.5, label="paper's settings")
        ok = np.isfinite(chaos) & (chaos > 0)
        ax.plot(t_us[ok], chaos[ok], color="0.6", lw=1.5, ls=":", label="paper's, perturbed by 1e-6 a, vs unperturbed")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(g + (f" (against {ds.attrs['cutoff_reference']})" if g == "cutoff" else ""), fontsize=9)
        ax.set_xlabel("t [us]")
        ax.set_ylabel("mean |r - r_ref| / a")
        ax.legend(fontsize=6)
    for ax in list(axes.flat)[len(groups):]:
        ax.set_axis_off()
    caption = f"""
Accuracy study, short-time trajectory error at N = 1380, {prm.cases[case]['shear_rate']:g} 1/s:
mean particle displacement from the reference (from the same initial state)
over a, against time, per group of variants (cutoff: against cut10, the
largest cutoff, at the paper's other settings). Black: the paper's settings;
dotted grey: the separation of two runs at the paper's settings whose initial
states differ by 1e-6 a (rms): its slow growth shows that chaos does not
separate runs on this time scale. Snapshots every 1.6e-6 s.
"""
    save(fig, out, caption)


def solvers(inputs, prm, out):
    rows = [r for r in numbers(read_csv(inputs["solvers"])) if r["status"] == "ok"]
    states = list(dict.fromkeys(r["state"] for r in rows))
    fig, axes = plt.subplots(2, len(states), figsize=(5.2 * len(states), 8), squeeze=False)
    families = {
        "Jacobi, fixed sweeps": lambda r: r["dipole_solver"] == "jacobi" and r["dipole_tolerance"] == 0 and r["dipole_model"] == "mutual",
        "Jacobi to a tolerance": lambda r: r["dipole_solver"] == "jacobi" and r["dipole_tolerance"] > 0,
        "CG to a tolerance": lambda r: r["dipole_solver"] == "cg",
    }
    for j, state in enumerate(states):
        sub = [r for r in rows if r["state"] == state]
        for i, (xkey, xlabel) in enumerate((("products_per_evaluation", "products per evaluation"),
                                            ("seconds_per_evaluation", "seconds per evaluation (one thread)"))):
            ax = axes[i, j]
            for k, (name, sel) in enumerate(families.items()):
                pts = sorted((r[xkey], r["moment_error_rms"], r["force_error_rms"], r["setting"]) for r in sub if sel(r))
                if not pts:
                    continue
                x = np.array([p[0] for p in pts])
                ax.plot(x, [p[1] for p in pts], marker="o", color=f"C{k}", label=f"{name}: moments")
                ax.plot(x, [p[2] for p in pts], marker="s", ls="--", color=f"C{k}", alpha=0.6, label=f"{name}: forces")
                for p in pts:
                    ax.annotate(p[3], (p[0], p[1]), fontsize=6, xytext=(3, 2), textcoords="offset points")
            paper = [r for r in sub if r["setting"] == "jacobi3"]
            if paper:
                ax.scatter(paper[0][xkey], paper[0]["moment_error_rms"], marker="*", s=160, color="k", zorder=4,
                           label="paper (3 sweeps)")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel("rms error / rms converged")
            ax.set_title(f"{state}: rho(C_p T) = {sub[0]['spectral_radius']:.3f}", fontsize=9)
    axes[0, 0].legend(fontsize=6)
    caption = """
Mutual-dipole solvers on fixed states at N = 1380 (the random initial state
and the final frames, at 0.192 ms, of the paper's runs at 0 and 500 1/s):
the rms error of the moments (circles) and pair forces (squares) of one
force evaluation from the cold start C_p H0 y, against the moments
converged by CG to 1e-12, over the rms converged value; against the
matrix-vector products per evaluation (top) and the wall time of one
evaluation on one thread, geometry and forces included (bottom). The star is
the paper's 3 sweeps. rho(C_p T) is the spectral radius of the Jacobi
iteration matrix of the state.
"""
    save(fig, out, caption)


FIGURES = {"pareto": pareto, "timeseries": timeseries, "trajectory": trajectory, "solvers": solvers}


def figure(name, spec, inputs, out):
    """Figure ``name`` of the study from ``inputs`` (the table, dataset or CSV it reads) -> ``out``;
    ``spec``: the study's (:func:`.accuracy_table.settings`)."""
    FIGURES[name](inputs, settings(spec), out)
