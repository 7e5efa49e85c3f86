"""The contact-graph topology figures, from timeseries.nc: ``topology`` (the topology
over time beside the stress) and ``chain_sizes`` (the chain size distribution of the
first and last snapshots).

Dimensions as in the paper's figures (:mod:`.plotkit`): N is the colour, the first other sweep
dimension the line style, seeds give bands; dimensions beyond that are shown
at their first value (the caption says so). The time figure is at the
study's shear rate nearest 500 1/s.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from simcore.measure import analysis  # noqa: E402

from .plotkit import (LINESTYLES, Layout, describe, first_of_facets, join, nearest_rate, over_seeds,  # noqa: E402
                      spread_sentence, study_sentence, theory, theory_config)

TOPOLOGY_RATE = 500.0  # [1/s], as Fig. 9


def _params(ds, sel):
    from simcore import make_params

    return make_params(theory_config(ds, sel))


def window_words(fraction, units_of_strain):
    """The steady window in words: whole units of strain, or the last fraction of each run."""
    if units_of_strain:
        return f"the last {units_of_strain} unit{'s' if units_of_strain > 1 else ''} of strain of each run"
    return "last half of each run" if fraction == 0.5 else f"last {100 * fraction:.0f}% of each run"


def topology(ds):
    """Stress, load paths, force per load path over F0, loops and branch points per particle,
    and the largest chain's share, against time."""
    rate, rate_note = nearest_rate(ds, TOPOLOGY_RATE)
    sub = ds.sel(shear_rate=rate)
    lay = Layout(sub, sub["stress"])
    fixed, fixed_note = first_of_facets(sub, lay)
    rows = [
        ("shear stress τ [kPa]", lambda d, p: d["stress"] / 1e3),
        ("load paths", lambda d, p: d["n_load_paths"]),
        ("τ h² / load paths / F0", lambda d, p: d["stress"] * p.h**2 / d["n_load_paths"].where(d["n_load_paths"] > 0) / p.F0),
        ("per particle: cycle rank (solid),\nbranch points (dotted)", lambda d, p: d["cycle_rank"] / p.N),
        ("largest chain / N", lambda d, p: d["largest_chain_fraction"]),
    ]
    fig, axes = plt.subplots(len(rows), 1, figsize=(6.4, 2.0 * len(rows)), sharex=True, layout="constrained")
    per_path, lattice_notes = [], []
    fraction = float(ds.attrs.get("steady_fraction", 0.5))
    for sel, style, label in lay.lines(fixed):
        run = sub.sel(sel)
        p = _params(ds, sel)
        for ax, (ylabel, value) in zip(axes, rows):
            mean, sd, _ = over_seeds(value(run, p))
            t = mean["time"].values * 1e3
            y = mean.values.astype(float)
            ok = np.isfinite(y)
            ax.plot(t[ok], y[ok], color=style["color"], linestyle=style["linestyle"], lw=1.1, label=label)
            if sd is not None:
                s = sd.values[ok]
                ax.fill_between(t[ok], y[ok] - s, y[ok] + s, color=style["color"], alpha=0.2, lw=0)
            ax.set_ylabel(ylabel, fontsize=8)
        lattice = theory(ds, sel)
        axes[1].axhline(lattice["chains_per_area"] * p.h**2, color=style["color"], lw=1.0, linestyle=(0, (1, 1)))
        axes[2].axhline(lattice["force_per_chain"] / p.F0, color=style["color"], lw=1.0, linestyle=(0, (1, 1)))
        lattice_notes.append(f"{label}: {lattice['chains_per_area'] * p.h**2:.3g} chains carrying "
                             f"{lattice['force_per_chain'] / p.F0:.3g} F0 each at its yield")
        branch, _, _ = over_seeds(run["n_branch_points"] / p.N)
        axes[3].plot(branch["time"].values * 1e3, branch.values, color=style["color"], linestyle=":", lw=1.1)
        # the steady window's force per path, for the caption (the summary's window: simcore.measure.analysis)
        mask, units_of_strain = analysis.strain_window_mask(run["time"].values, rate, fraction)
        window = run.isel(time=np.flatnonzero(mask))
        paths = window["n_load_paths"].where(window["n_load_paths"] > 0)
        f_path, _, _ = over_seeds((window["stress"] * p.h**2 / paths).mean("time"))
        n_paths, _, _ = over_seeds(window["n_load_paths"].mean("time"))
        per_path.append(f"{label}: {float(n_paths):.3g} paths, {float(f_path) / p.F0:.3g} F0 per path")
    for ax in axes:
        ax.yaxis.set_major_locator(MaxNLocator(5))
    axes[2].axhline(1.0, linestyle="--", color="0.35", lw=1.0, label="F0")
    axes[-1].xaxis.set_major_locator(MaxNLocator(6))
    axes[-1].set_xlabel("time [ms]")
    axes[0].legend(fontsize=7, loc="best")
    p0 = _params(ds, {})
    caption = join([
        f"The contact graph's topology against time, {rate_note}, beside the top-plate shear stress τ.",
        study_sentence(ds), "Colour: N." + (f" Line style: {lay.style_dim}." if lay.style_dim else ""),
        fixed_note, spread_sentence(ds),
        "Contacts: pairs closer than contact·a, the pairs c counts.",
        "Load paths: the largest number of edge-disjoint contact paths from the top- to the bottom-pinned "
        "particles (a max flow with capacity 1 per contact).",
        "Third panel: the plate force τ h² shared by the load paths, in units of F0 = 3 μ0 m0²/(4π (2a)⁴) "
        f"= {p0.F0:.4g} N, the force scale of docs/MODEL.md (two touching isolated spheres along the "
        "field attract with 2 F0; dashed: 1).",
        "Cycle rank: contacts − particles in chains + chains, the independent loops; branch points: "
        "particles with 3 or more contacts; both per particle.",
        "Largest chain: its particles over N.",
        "Dotted, in each line's colour (second and third panel): the ideal chain lattice of Fig. 8 "
        "(straight chains of touching spheres at the study's φ and H0, mutual moments, affine tilt) "
        "over the same plate area h²: " + "; ".join(lattice_notes) + ".",
        f"Steady window ({window_words(fraction, units_of_strain)}): " + "; ".join(per_path) + ".",
    ])
    return fig, caption


def chain_sizes(ds):
    """The share of the particles in chains of each size (logarithmic bins), first and last snapshot."""
    lay = Layout(ds, ds["chain_particles"].isel(shear_rate=0, frame_time=0, chain_size=0))
    fixed, fixed_note = first_of_facets(ds, lay)
    Ns = ds["N"].values.tolist()
    cols = min(2, len(Ns))
    fig, axes = plt.subplots(math.ceil(len(Ns) / cols), cols, figsize=(5.2 * cols, 3.8 * math.ceil(len(Ns) / cols)),
                             squeeze=False, sharey=True, layout="constrained")
    for ax in axes.flat[len(Ns):]:
        ax.set_visible(False)
    rates = ds["shear_rate"].values.tolist()
    cmap = plt.get_cmap("plasma")
    lower = ds["chain_size"].values
    centre = lower * np.sqrt(2.0)  # geometric centre of [2^k, 2^(k+1))
    notes = []
    for ax, n in zip(axes.flat, Ns):
        styles = lay.styles if lay.style_dim else [None]
        for k, s in enumerate(styles):
            sel = dict(fixed, N=n)
            if lay.style_dim:
                sel[lay.style_dim] = s
            for i, rate in enumerate(rates):
                run = ds.sel(dict(sel, shear_rate=rate))
                frames = run["frame_time"].values
                share, _, _ = over_seeds(run["chain_particles"] / n)
                ok = np.isfinite(share.values).all(axis=-1)
                if not ok.any():
                    continue
                last = int(np.nonzero(ok)[0][-1])
                colour = cmap(0.85 * i / max(len(rates) - 1, 1))
                extra = ", " + describe(ds, lay.style_dim, s) if lay.style_dim else ""
                y = share.values[last]
                ax.plot(centre[y > 0], y[y > 0], marker="o", ms=3, color=colour,
                        linestyle=LINESTYLES[k % len(LINESTYLES)],
                        label=f"{rate:g} 1/s, t = {frames[last] * 1e3:.3g} ms{extra}")
                if i == 0:
                    first = int(np.nonzero(ok)[0][0])
                    y0 = share.values[first]
                    ax.plot(centre[y0 > 0], y0[y0 > 0], marker="s", ms=3, color="0.5",
                            linestyle=LINESTYLES[k % len(LINESTYLES)], lw=0.9,
                            label=f"t = {frames[first] * 1e3:.3g} ms (initial state){extra}")
                top_bin = int(lower[np.nonzero(y > 0)[0][-1]])
                notes.append(f"N = {n}, {rate:g} 1/s{extra}: {100 * y[y > 0][-1]:.3g} % of the particles "
                             f"in the bin {top_bin}-{2 * top_bin - 1}")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("chain size [particles] (bins 2^k ... 2^(k+1) − 1)")
        ax.set_ylabel("share of the particles")
        ax.set_title(f"N = {n}", fontsize=9)
        ax.legend(fontsize=6, loc="best")
    caption = join([
        "Chain size distribution: the share of the N particles in components of the contact graph "
        "(pairs closer than contact·a) whose size falls in each logarithmic bin [2^k, 2^(k+1)), "
        "drawn at the bin's geometric centre; the first bin holds the particles in no chain.",
        "Colour: shear rate, at the run's last snapshot; grey: the first snapshot (the initial state, "
        "the same at every shear rate). Panels: N.",
        (f"Line style: {lay.style_dim}." if lay.style_dim else ""), fixed_note,
        "Empty bins are skipped (the line joins the bins that hold particles)." + (" The largest bin at the last snapshot: " + "; ".join(notes) + "." if notes else ""),
        study_sentence(ds),
    ])
    return fig, caption


FIGURES = {"topology": topology, "chain_sizes": chain_sizes}
