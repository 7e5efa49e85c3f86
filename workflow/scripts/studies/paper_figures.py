"""Figures 3-9 of the paper from the aggregated datasets: PNG, PDF and a caption (.txt).

How dimensions are shown, with no per-study code: N is the colour; shear
rate the x axis (Figs. 4, 6, 8) or chosen (Figs. 5, 7, 9: the study's rate
nearest the paper's, said in the caption); seed gives error bars (mean and
standard deviation over seeds); the first other sweep dimension is the line
style, and every further one adds facets (a panel per combination). The
paper's values (docs MODEL.md, "What the paper reports") are drawn in grey.
"""

import functools
import itertools
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from .common import save_figure  # noqa: E402

# The paper's values (Sherman, Paley & Wereley 2011; MODEL.md).
PAPER_L_OVER_L0 = 3.5  # Fig. 4, 5: steady L/L0, flat in shear rate and N
PAPER_C_LOW, PAPER_C_HIGH = 1.15, 1.7  # Fig. 6: steady c/c0 at low and high shear rate
PAPER_C_PLATEAU, PAPER_C_PLATEAU_T, PAPER_C_LATE = 1.2, 0.2e-3, 1.8  # Fig. 7 at 500 1/s
PAPER_STRESS_PEAK, EXPERIMENT_STRESS = 6.0e3, 5.0e3  # Fig. 8 [Pa]
PAPER_CHAIN_TIME = 0.2e-3  # chain formation time at 100 kA/m [s]
TIME_FIGURE_RATE = {"fig5": 200.0, "fig7": 500.0, "fig9": 500.0}  # the paper's shear rates [1/s]

RESERVED = ("N", "shear_rate", "seed", "time")
LINESTYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
REF = {"color": "0.35", "lw": 1.2}


def describe(ds, dim, value):
    """``H0 = 50000 A/m``: a coordinate value with its units."""
    units = ds[dim].attrs.get("units", "1")
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{dim} = {text}" + (f" {units}" if units not in ("1", "") else "")


class Layout:
    """Colour per N, line style per first extra dimension, a panel per combination of the rest."""

    def __init__(self, ds, da):
        self.ds = ds
        extras = [d for d in da.dims if d not in RESERVED]
        self.style_dim = extras[0] if extras else None
        self.facet_dims = extras[1:]
        self.facets = [dict(zip(self.facet_dims, combo))
                       for combo in itertools.product(*(ds[d].values.tolist() for d in self.facet_dims))]
        self.N = ds["N"].values.tolist()
        self.styles = ds[self.style_dim].values.tolist() if self.style_dim else [None]
        cmap = plt.get_cmap("viridis")
        self.colours = {n: ("C0" if len(self.N) == 1 else cmap(0.85 * i / (len(self.N) - 1)))
                        for i, n in enumerate(self.N)}

    def figure(self):
        n = len(self.facets)
        cols = min(3, n)
        rows = math.ceil(n / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.9 * rows), squeeze=False,
                                 sharex=True, sharey=True, layout="constrained")
        for ax in axes.flat[n:]:
            ax.set_visible(False)
        return fig, list(axes.flat[:n])

    def title(self, facet):
        return ", ".join(describe(self.ds, d, v) for d, v in facet.items())

    def lines(self, facet):
        for n in self.N:
            for k, s in enumerate(self.styles):
                sel = dict(facet, N=n)
                label = f"N = {n}"
                if self.style_dim is not None:
                    sel[self.style_dim] = s
                    label += ", " + describe(self.ds, self.style_dim, s)
                yield sel, {"color": self.colours[n], "linestyle": LINESTYLES[k % len(LINESTYLES)],
                            "marker": MARKERS[k % len(MARKERS)]}, label

    def mapping_sentence(self):
        parts = ["Colour: N."]
        if self.style_dim:
            parts.append(f"Line style: {self.style_dim}.")
        if self.facet_dims:
            parts.append(f"Panels: {', '.join(self.facet_dims)}.")
        return " ".join(parts)


def over_seeds(da):
    """(mean, spread, number of seeds): mean and std (ddof=1) over the seed dimension."""
    if "seed" not in da.dims:
        return da, None, 1
    n = da.sizes["seed"]
    if n == 1:
        return da.isel(seed=0), None, 1
    return da.mean("seed"), da.std("seed", ddof=1), n


def n_seeds(ds):
    return ds.sizes.get("seed", 1)


def spread_sentence(ds):
    if n_seeds(ds) > 1:
        return (f"Points and lines: mean over {n_seeds(ds)} seeds; error bars and bands: "
                "standard deviation over seeds.")
    return ""


def nearest_rate(ds, target):
    rates = ds["shear_rate"].values
    rate = float(rates[np.argmin(np.abs(rates - target))])
    if math.isclose(rate, target):
        return rate, f"at the paper's shear rate of {target:g} 1/s"
    return rate, (f"at a shear rate of {rate:g} 1/s: the study has no {target:g} 1/s (the paper's rate), "
                  f"so the nearest shear rate it has is shown")


def study_sentence(ds):
    dims = ", ".join(f"{d} ({ds.sizes[d]})" for d in ds.attrs.get("dims", "").split() if d in ds.sizes)
    return f"Study `{ds.attrs.get('study', '?')}`: {ds.attrs.get('runs', '?')} runs over {dims}."


def steady_sentence(ds):
    f = float(ds.attrs.get("steady_fraction", float("nan")))
    text = f"Steady values: the mean over the last {100 * f:.0f}% of each run's simulated time"
    if "t_end" in ds.attrs:
        text += f" (t_end = {1e3 * float(ds.attrs['t_end']):g} ms)"
    return text + "."


def failed_sentence(ds):
    """The caption's note on the study's failed runs, which the figure leaves out ("" when none)."""
    if "failed" in ds and int(ds["failed"].sum()):
        dims = ds["failed"].dims
        items = []
        for idx in np.argwhere(ds["failed"].values == 1):
            where = ", ".join(describe(ds, d, ds[d].values[i].item()) for d, i in zip(dims, idx))
            items.append(f"{where} ({ds['error'].values[tuple(idx)]})")
        return (f"Left out: {len(items)} failed run{'s' if len(items) > 1 else ''} (NaN in the datasets, "
                f"`failed` = 1): " + "; ".join(items) + ".")
    if ds.attrs.get("skipped_failed_runs"):
        return f"Not shown, failed: {ds.attrs['skipped_failed_runs']} (chosen before this run)."
    return ""


def join(sentences):
    return " ".join(s for s in sentences if s)


def legend(axes):
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        axes[0].legend(handles, labels, fontsize=7, loc="best")


# ---- the figures: each returns (matplotlib figure, caption text) ----

def fig_steady(ds, var, ylabel, refs, what):
    da = ds[f"{var}_steady"]
    lay = Layout(ds, da)
    fig, axes = lay.figure()
    seeds = n_seeds(ds) > 1
    for ax, facet in zip(axes, lay.facets):
        for sel, style, label in lay.lines(facet):
            mean, sd, _ = over_seeds(da.sel(sel))
            err = sd if seeds else over_seeds(ds[f"{var}_steady_std"].sel(sel))[0]
            ax.errorbar(ds["shear_rate"].values, mean.values, yerr=err.values, capsize=3,
                        label=label, **style)
        for y, text, ls in refs:
            ax.axhline(y, linestyle=ls, label=text if ax is axes[0] else None, **REF)
        ax.set_xlabel("shear rate [1/s]")
        ax.set_ylabel(ylabel)
        if facet:
            ax.set_title(lay.title(facet), fontsize=9)
    legend(axes)
    bars = ("standard deviation over seeds" if seeds
            else "standard deviation over the steady window (temporal spread)")
    caption = join([
        f"{what} against shear rate.", study_sentence(ds), lay.mapping_sentence(),
        steady_sentence(ds), f"Error bars: {bars}.", spread_sentence(ds),
        "Grey: the paper's values: " + "; ".join(t for _, t, _ in refs) + ".",
    ])
    return fig, caption


def fig4(ds):
    return fig_steady(ds, "L_over_L0", "steady L / L0", [(PAPER_L_OVER_L0, "paper L/L0 ≈ 3.5", "--")],
                      "Fig. 4: steady mean chain length L/L0")


def fig6(ds):
    refs = [(PAPER_C_LOW, "paper c/c0 ≈ 1.15 at low shear rate", "--"),
            (PAPER_C_HIGH, "paper c/c0 ≈ 1.7 at high shear rate", ":")]
    return fig_steady(ds, "c_over_c0", "steady c / c0", refs, "Fig. 6: steady connectivity c/c0")


def bingham_fit(rate, stress):
    """tau = tau_y + eta_eff * rate by least squares (numpy polyfit); (tau_y, eta_eff) or None."""
    ok = np.isfinite(stress)
    if ok.sum() < 2 or np.unique(rate[ok]).size < 2:
        return None
    eta_eff, tau_y = np.polyfit(rate[ok], stress[ok], 1)
    return float(tau_y), float(eta_eff)


def theory_config(ds, sel):
    """The run parameters of one line of a figure: the dataset's fixed parameters, then its
    coordinates that are simcore parameters (N, H0, phi, ...)."""
    from simcore import SPEC

    def plain(v):
        return v.item() if hasattr(v, "item") else v

    cfg = {k: plain(ds.attrs[k]) for k in SPEC if k in ds.attrs}
    cfg.update({k: plain(v) for k, v in sel.items() if k in SPEC})
    return cfg


@functools.lru_cache(maxsize=None)
def _theory(items):
    from simcore.analysis import chain_lattice_stress, point_dipole_stress

    cfg = dict(items)
    lattice = chain_lattice_stress(cfg)
    lattice["point_dipole_stress"] = point_dipole_stress(cfg)
    return lattice


def theory(ds, sel):
    """The ideal chain lattice of a line (:func:`simcore.analysis.chain_lattice_stress`'s dict)
    with ``point_dipole_stress`` [Pa] added."""
    return _theory(tuple(sorted(theory_config(ds, sel).items())))


def fig8(ds):
    lay = Layout(ds, ds["stress_steady"])
    fig, axes = lay.figure()
    seeds = n_seeds(ds) > 1
    rate = ds["shear_rate"].values.astype(float)
    fits, lattice_notes, dipole_notes = [], [], []
    for ax, facet in zip(axes, lay.facets):
        drawn_dipole = set()
        for sel, style, label in lay.lines(facet):
            peak, peak_sd, _ = over_seeds(ds["stress_peak"].sel(sel))
            steady, steady_sd, _ = over_seeds(ds["stress_steady"].sel(sel))
            if not seeds:
                steady_sd = over_seeds(ds["stress_steady_std"].sel(sel))[0]
            ax.errorbar(rate, peak.values / 1e3, yerr=None if peak_sd is None else peak_sd.values / 1e3,
                        capsize=3, label=f"peak, {label}", **style)
            ax.errorbar(rate, steady.values / 1e3, yerr=steady_sd.values / 1e3, capsize=3,
                        markerfacecolor="none", label=f"steady, {label}",
                        **dict(style, linestyle="none"))
            fit = bingham_fit(rate, steady.values)
            if fit:
                tau_y, eta_eff = fit
                xs = np.linspace(0.0, rate.max(), 50)
                ax.plot(xs, (tau_y + eta_eff * xs) / 1e3, color=style["color"], lw=0.9, linestyle="-.",
                        label=f"Bingham fit, {label}: τ_y = {tau_y:.3g} Pa, η_eff = {eta_eff:.3g} Pa s")
                fits.append(f"{label}{' (' + lay.title(facet) + ')' if facet else ''}: "
                            f"τ_y = {tau_y:.3g} Pa, η_eff = {eta_eff:.3g} Pa s")
            th = theory(ds, sel)
            tau_lat, strain, n_chain, tau_pd = th["stress_max"], th["strain_at_max"], th["n"], th["point_dipole_stress"]
            where = f"{label}{' (' + lay.title(facet) + ')' if facet else ''}"
            ax.axhline(tau_lat / 1e3, color=style["color"], lw=1.4, linestyle=(0, (1, 1)),
                       label=f"ideal chain lattice, {label}: {tau_lat / 1e3:.3g} kPa")
            lattice_notes.append(f"{where}: {tau_lat:.4g} Pa at strain {strain:.3g} ({n_chain} spheres per chain)")
            if round(tau_pd, 6) not in drawn_dipole:
                drawn_dipole.add(round(tau_pd, 6))
                ax.axhline(tau_pd / 1e3, color="0.55", lw=1.2, linestyle=(0, (5, 2, 1, 2)),
                           label=f"point dipoles, 1.236 β² φ μ0 H0² = {tau_pd / 1e3:.3g} kPa")
                dipole_notes.append(f"{tau_pd:.4g} Pa{' (' + lay.title(facet) + ')' if facet else ''}")
        ax.axhline(PAPER_STRESS_PEAK / 1e3, linestyle="--", label="paper peak ≈ 6 kPa" if ax is axes[0] else None, **REF)
        ax.axhline(EXPERIMENT_STRESS / 1e3, linestyle=":", label="experiments ≈ 5 kPa" if ax is axes[0] else None, **REF)
        ax.set_xlabel("shear rate [1/s]")
        ax.set_ylabel("shear stress [kPa]")
        if facet:
            ax.set_title(lay.title(facet), fontsize=9)
    legend(axes)
    bars = ("standard deviation over seeds" if seeds
            else "standard deviation of the stress over the steady window (peak: none)")
    caption = join([
        "Fig. 8: peak (filled, joined) and steady (open) top-plate shear stress against shear rate,",
        "with a Bingham fit τ = τ_y + η_eff γ̇ to the steady stress (least squares, numpy polyfit; dash-dot).",
        study_sentence(ds), lay.mapping_sentence(), steady_sentence(ds),
        "Peak: the largest stress sample of each run.", f"Error bars: {bars}.", spread_sentence(ds),
        ("Fits: " + "; ".join(fits) + ".") if fits else "No fit: fewer than two shear rates.",
        "Dotted, in each line's colour: the yield stress of an ideal lattice of straight single-width "
        "chains of touching spheres spanning the gap, at the study's φ and H0, with converged mutual "
        "moments, the model's dipole and contact forces within R_c, tilted by an affine shear and "
        "maximised over the strain (simcore.analysis.chain_lattice_stress): " + "; ".join(lattice_notes) + ".",
        "Dash-dotted grey: the classical point-dipole scaling τ = (9/8) ζ(3) g_max β² φ μ0 H0² = "
        "1.236 β² φ μ0 H0² (β = χ_eff/3; infinite chains of fixed point dipoles, every pair along the "
        "chain, no repulsion, affine tilt, g = cos⁴θ sinθ (5 cos²θ − 1) maximal at θ = 0.371, strain 0.389): "
        + "; ".join(dipole_notes) + ".",
        "Grey: the paper's peak stress ≈ 6 kPa (dashed) and the experimental yield stress ≈ 5 kPa (dotted).",
    ])
    return fig, caption


def fig_time(ds, fig_name, var, scale, ylabel, refs, what, extra=None):
    rate, rate_note = nearest_rate(ds, TIME_FIGURE_RATE[fig_name])
    da = ds[var].sel(shear_rate=rate)
    lay = Layout(ds, da)
    fig, axes = lay.figure()
    for ax, facet in zip(axes, lay.facets):
        for sel, style, label in lay.lines(facet):
            mean, sd, _ = over_seeds(da.sel(sel))
            t = mean["time"].values * 1e3
            y = mean.values / scale
            ok = np.isfinite(y)
            ax.plot(t[ok], y[ok], label=label, color=style["color"], linestyle=style["linestyle"], lw=1.2)
            if sd is not None:
                s = sd.values[ok] / scale
                ax.fill_between(t[ok], y[ok] - s, y[ok] + s, color=style["color"], alpha=0.2, lw=0)
        for y, text, ls in refs:
            ax.axhline(y, linestyle=ls, label=text if ax is axes[0] else None, **REF)
        if extra:
            extra(ax, ax is axes[0])
        ax.xaxis.set_major_locator(MaxNLocator(6))
        ax.set_xlabel("time [ms]")
        ax.set_ylabel(ylabel)
        if facet:
            ax.set_title(lay.title(facet), fontsize=9)
    legend(axes)
    caption = join([
        f"{what} against time, {rate_note}.", study_sentence(ds), lay.mapping_sentence(),
        spread_sentence(ds), "Grey: the paper's values: " + "; ".join(t for _, t, _ in refs) + ".",
    ])
    return fig, caption


def _chain_time(ax, first):
    ax.axvline(PAPER_CHAIN_TIME * 1e3, linestyle=":", label="paper chain formation ≈ 0.2 ms" if first else None, **REF)


def fig5(ds):
    fig, caption = fig_time(ds, "fig5", "L_over_L0", 1.0, "L / L0",
                            [(PAPER_L_OVER_L0, "paper steady L/L0 ≈ 3.5", "--")],
                            "Fig. 5: mean chain length L/L0", extra=_chain_time)
    return fig, caption + " Dotted: the paper's chain formation time ≈ 0.2 ms."


def fig7(ds):
    def plateau(ax, first):
        ax.plot([PAPER_C_PLATEAU_T * 1e3], [PAPER_C_PLATEAU], marker="*", markersize=12, linestyle="none",
                label="paper plateau c/c0 ≈ 1.2 at 0.2 ms" if first else None, **REF)

    return fig_time(ds, "fig7", "c_over_c0", 1.0, "c / c0",
                    [(PAPER_C_LATE, "paper slow rise toward c/c0 ≈ 1.8", "--")],
                    "Fig. 7: connectivity c/c0", extra=plateau)


def fig9(ds):
    return fig_time(ds, "fig9", "stress", 1e3, "shear stress [kPa]",
                    [(PAPER_STRESS_PEAK / 1e3, "paper peak stress ≈ 6 kPa", "--")],
                    "Fig. 9: top-plate shear stress")


def fig3(ds):
    """A slab through the middle of the box (normal to z), particles coloured by chain."""
    h, a = float(ds.attrs["h"]), float(ds.attrs["a"])
    pos = ds["position"].values.astype(np.float64)
    chain = ds["chain_label"].values
    spanning = ds["chain_spanning"].values.astype(bool)
    half = 2.0 * a  # a slab two diameters thick
    z0 = 0.5 * h
    inside = np.abs(pos[:, 2] - z0) < half
    x, y, c = pos[inside, 0] * 1e6, pos[inside, 1] * 1e6, chain[inside]
    in_span = np.zeros(c.shape, bool)
    in_span[c >= 0] = spanning[c[c >= 0]]
    palette = plt.get_cmap("tab20")
    colours = np.empty((len(c), 4))
    colours[:] = (0.82, 0.82, 0.82, 1.0)  # in no chain
    other = (c >= 0) & ~in_span
    colours[other] = palette((c[other] % 10) * 2 + 1)  # light half of tab20
    span_ids = np.unique(c[in_span])
    span_palette = plt.get_cmap("tab10")
    for k, cid in enumerate(span_ids):
        colours[c == cid] = span_palette(k % 10)
    size = 6.0 if h < 150e-6 else 9.0  # inches: particles of ~10 px and more at 150 dpi
    fig, ax = plt.subplots(figsize=(size + 1.6, size), layout="constrained")
    d = 2 * a * 1e6
    for mask, edge, lw in ((~in_span, "none", 0.0), (in_span, "black", 0.5)):
        if mask.any():
            ax.add_collection(EllipseCollection(
                np.full(mask.sum(), d), np.full(mask.sum(), d), np.zeros(mask.sum()), units="xy",
                offsets=np.column_stack([x[mask], y[mask]]), offset_transform=ax.transData,
                facecolors=colours[mask], edgecolors=edge, linewidths=lw))
    ax.legend(handles=[
        Patch(facecolor=span_palette(0), edgecolor="black", label="spanning chain"),
        Patch(facecolor=palette(1), label="other chain"),
        Patch(facecolor=(0.82, 0.82, 0.82), label="in no chain"),
    ], fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.set_xlim(0, h * 1e6)
    ax.set_ylim(0, h * 1e6)
    ax.set_aspect("equal")
    ax.set_xlabel("x (shear direction) [µm]")
    ax.set_ylabel("y (field direction) [µm]")
    ax.set_title(f"N = {int(ds.attrs['N'])}, shear rate {float(ds.attrs['shear_rate']):g} 1/s, "
                 f"t = {float(ds.attrs['frame_time']) * 1e3:.3g} ms", fontsize=9)
    caption = (
        f"Fig. 3: the final state of run `{ds.attrs['point']}` (the study's largest N; shear rate "
        f"nearest 500 1/s), a slab {2 * half * 1e6:.1f} µm thick (two particle diameters) through the "
        f"middle of the box, |z - h/2| < 2a, with h = {h * 1e6:.1f} µm; {int(inside.sum())} of "
        f"{len(pos)} particles, drawn to scale. Colours: chains (connected components of particles "
        f"closer than {float(ds.attrs['contact']):g}a, labelled with networkx on this frame); grey: "
        f"particles in no chain. Outlined in black, strong colours: spanning chains (holding a top- "
        f"and a bottom-pinned particle). In the whole box: {int(ds.attrs['n_chains'])} chains, "
        f"{int(ds.attrs['n_spanning'])} spanning, largest {int(ds.attrs['largest_chain'])} particles, "
        f"L/L0 = {float(ds.attrs['L_over_L0']):.3g}, c/c0 = {float(ds.attrs['c_over_c0']):.3g}. "
        "The paper's Fig. 3 is a screenshot of a 10^6-particle run and gives no numbers."
    )
    return fig, caption


FIGURES = {"fig3": fig3, "fig4": fig4, "fig5": fig5, "fig6": fig6, "fig7": fig7, "fig8": fig8, "fig9": fig9}


def figure(name, path, out, log):
    """Figure ``name`` (fig3 ... fig9, or topology and chain_sizes of :mod:`.topology_figures`)
    from the dataset at ``path`` -> ``out`` png, pdf, caption."""
    from .topology_figures import FIGURES as TOPOLOGY_FIGURES

    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds.load()
    log.info("%s from %s: dims %s", name, path, dict(ds.sizes))
    fig, caption = {**FIGURES, **TOPOLOGY_FIGURES}[name](ds)
    save_figure(fig, out, join([caption, failed_sentence(ds)]))
