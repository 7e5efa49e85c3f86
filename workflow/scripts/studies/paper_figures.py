"""Figures 3-9 of the paper and the profile across the gap, from the aggregated
datasets: each function takes a Dataset and returns (matplotlib figure, caption);
:mod:`.figures` names them and writes PNG, PDF and the caption (.txt).

How dimensions are shown, with no per-study code: N is the colour; shear
rate the x axis (Figs. 4, 6, 8) or chosen (Figs. 5, 7, 9: the study's rate
nearest the paper's, said in the caption); seed gives error bars (mean and
standard deviation over seeds); the first other sweep dimension is the line
style, and every further one adds facets (a panel per combination). The
paper's values (docs MODEL.md, "What the paper reports") are drawn in grey.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from .plotkit import (REF, Layout, describe, join, legend, n_seeds, nearest_rate, outside_legend, over_seeds,  # noqa: E402
                      spread_sentence, steady_sentence, study_sentence, theory)

# The paper's values (Sherman, Paley & Wereley 2011; MODEL.md).
PAPER_L_OVER_L0 = 3.5  # Fig. 4, 5: steady L/L0, flat in shear rate and N
PAPER_C_LOW, PAPER_C_HIGH = 1.15, 1.7  # Fig. 6: steady c/c0 at low and high shear rate
PAPER_C_PLATEAU, PAPER_C_PLATEAU_T, PAPER_C_LATE = 1.2, 0.2e-3, 1.8  # Fig. 7 at 500 1/s
PAPER_STRESS_PEAK, EXPERIMENT_STRESS = 6.0e3, 5.0e3  # Fig. 8 [Pa]
PAPER_CHAIN_TIME = 0.2e-3  # chain formation time at 100 kA/m [s]
TIME_FIGURE_RATE = {"fig5": 200.0, "fig7": 500.0, "fig9": 500.0}  # the paper's shear rates [1/s]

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


# the two shear stresses of Figs. 8 and 9, side by side: (variable, panel title)
STRESSES = (("stress", "top plate: τ = −Σ F_x(top pinned) / h²"),
            ("stress_bulk", "bulk: σ_yx = −Σ y_i F_i,x / (h² (h − 2a))"))
NO_BULK = ("no bulk stress in this dataset\n(written before simcore recorded it;\nrerun the study)")


def stress_axes(lay):
    """A (plate, bulk) pair of panels per facet: (figure, [(ax_plate, ax_bulk), ...])."""
    n = len(lay.facets)
    fig, axes = plt.subplots(n, 2, figsize=(10.4, 3.9 * n), squeeze=False, sharex=True, sharey=True,
                             layout="constrained")
    return fig, [tuple(row) for row in axes]


def no_data(ax, text):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=9, color="0.4")


def stress_sentence():
    return ("Left: the shear stress on the top plate, the model's measurement (MODEL.md); right: the bulk "
            "shear stress of the particles, the Irving-Kirkwood virial σ_yx = −Σ_i y_i F_i,x / (h² (h − 2a)) "
            "of the pair forces (pinned particles included, drag excluded), the stress a rheometer's "
            "torque sees from the particles; the carrier's own η γ̇ comes on top of it (grey, dashed, "
            "on the right). The plate sums only the pinned layer's forces: the imposed flow's drag on "
            "the free particles carries the rest of the load past it.")


def strain_axis(ax, rate):
    """A secondary x axis on top of a time axis [ms]: the nominal strain shear_rate t."""
    if rate > 0:
        sec = ax.secondary_xaxis("top", functions=(lambda t_ms: rate * t_ms * 1e-3, lambda g: g / rate * 1e3))
        sec.set_xlabel("strain γ̇t", fontsize=8)
        sec.tick_params(labelsize=7)


def peak_name(ds, var):
    """The peak a figure draws: the windowed one (largest mean over a strain window) when the
    dataset has it, else the largest sample (datasets aggregated before it existed)."""
    return f"{var}_peak_windowed" if f"{var}_peak_windowed" in ds else f"{var}_peak"


def peak_sentence(ds):
    if "stress_peak_windowed" in ds:
        return ("Peak: the largest mean of each run's stress over a strain window of 0.05 (the largest single "
                "sample grows with noise and run length).")
    return "Peak: the largest stress sample of each run."


def fig8(ds):
    lay = Layout(ds, ds["stress_steady"])
    fig, pairs = stress_axes(lay)
    seeds = n_seeds(ds) > 1
    rate = ds["shear_rate"].values.astype(float)
    fits, lattice_notes, dipole_notes = [], [], []
    for (ax_plate, ax_bulk), facet in zip(pairs, lay.facets):
        drawn_dipole = set()
        where_facet = f" ({lay.title(facet)})" if facet else ""
        for var, title in STRESSES:
            ax = ax_plate if var == "stress" else ax_bulk
            ax.set_title(f"{title}{', ' + lay.title(facet) if facet else ''}", fontsize=9)
            if f"{var}_steady" not in ds:
                no_data(ax, NO_BULK)
                continue
            for sel, style, label in lay.lines(facet):
                peak, peak_sd, _ = over_seeds(ds[peak_name(ds, var)].sel(sel))
                steady, steady_sd, _ = over_seeds(ds[f"{var}_steady"].sel(sel))
                if not seeds:
                    steady_sd = over_seeds(ds[f"{var}_steady_std"].sel(sel))[0]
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
                    fits.append(f"{'plate' if var == 'stress' else 'bulk'}, {label}{where_facet}: "
                                f"τ_y = {tau_y:.3g} Pa, η_eff = {eta_eff:.3g} Pa s")
            if var == "stress_bulk" and "stress_carrier" in ds:
                first_sel = next(lay.lines(facet))[0]
                carrier, _, _ = over_seeds(ds["stress_carrier"].sel(first_sel))
                ax.plot(rate, np.broadcast_to(carrier.values, rate.shape) / 1e3, color="0.45", lw=0.9,
                        linestyle="--", label="carrier η γ̇")
        for sel, style, label in lay.lines(facet):
            th = theory(ds, sel)
            tau_lat, strain, n_chain, tau_pd = th["stress_max"], th["strain_at_max"], th["n"], th["point_dipole_stress"]
            lattice_notes.append(f"{label}{where_facet}: {tau_lat:.4g} Pa at strain {strain:.3g} "
                                 f"({n_chain} spheres per chain)")
            new_dipole = round(tau_pd, 6) not in drawn_dipole
            if new_dipole:
                drawn_dipole.add(round(tau_pd, 6))
                dipole_notes.append(f"{tau_pd:.4g} Pa{where_facet}")
            for ax in (ax_plate, ax_bulk):
                ax.axhline(tau_lat / 1e3, color=style["color"], lw=1.4, linestyle=(0, (1, 1)),
                           label=f"ideal chain lattice, {label}: {tau_lat / 1e3:.3g} kPa" if ax is ax_plate else None)
                if new_dipole:
                    ax.axhline(tau_pd / 1e3, color="0.55", lw=1.2, linestyle=(0, (5, 2, 1, 2)),
                               label=(f"point dipoles, {dipole_formula(ds, sel)} = {tau_pd / 1e3:.3g} kPa"
                                      if ax is ax_plate else None))
        first = ax_plate is pairs[0][0]
        for ax in (ax_plate, ax_bulk):
            ax.axhline(PAPER_STRESS_PEAK / 1e3, linestyle="--",
                       label="paper peak ≈ 6 kPa" if first and ax is ax_plate else None, **REF)
            ax.axhline(EXPERIMENT_STRESS / 1e3, linestyle=":",
                       label="experiments ≈ 5 kPa" if first and ax is ax_plate else None, **REF)
            ax.set_xlabel("shear rate [1/s]")
        ax_plate.set_ylabel("shear stress [kPa]")
    peaks = np.concatenate([np.ravel(ds[v].values) for v in ("stress_peak_windowed", "stress_steady")
                            if v in ds]) if "stress_steady" in ds else np.array([])
    peaks = peaks[np.isfinite(peaks) & (peaks > 0)]
    log_axis = bool(peaks.size and peaks.max() > 20 * peaks.min())  # e.g. both force conventions
    if log_axis:
        for ax in (a for pair in pairs for a in pair):
            ax.set_yscale("log")
    legend([pairs[0][0]])
    if "stress_steady" in ds and "stress_bulk_steady" in ds:
        handles, labels = pairs[0][1].get_legend_handles_labels()
        if handles:
            outside_legend(pairs[0][1], handles, labels)
    bars = ("standard deviation over seeds" if seeds
            else "standard deviation of the stress over the steady window (peak: none)")
    caption = join([
        "Fig. 8: peak (filled, joined) and steady (open) shear stress against shear rate,",
        "with a Bingham fit τ = τ_y + η_eff γ̇ to the steady stress (least squares, numpy polyfit; dash-dot).",
        stress_sentence() if "stress_bulk_steady" in ds else
        "Left: the top-plate shear stress; right: empty, the dataset predates the bulk stress (rerun the study).",
        study_sentence(ds), lay.mapping_sentence(), steady_sentence(ds),
        peak_sentence(ds), f"Error bars: {bars}.", spread_sentence(ds),
        ("Fits: " + "; ".join(fits) + ".") if fits else "No fit: fewer than two shear rates.",
        "Dotted, in each line's colour, in both panels: the yield stress of an ideal lattice of straight "
        "single-width chains of touching spheres spanning the gap, at the study's φ and H0, with converged "
        "mutual moments, the model's dipole and contact forces within R_c, tilted by an affine shear and "
        "maximised over the strain (simcore.measure.analysis.chain_lattice_stress): " + "; ".join(lattice_notes) + ".",
        "Dash-dotted grey: the classical point-dipole scaling τ = (9/8) ζ(3) g_max β² φ μ0 H0² = "
        "1.236 β² φ μ0 H0² (β = χ_eff/3; infinite chains of fixed point dipoles, every pair along the "
        "chain, no repulsion, affine tilt, g = cos⁴θ sinθ (5 cos²θ − 1) maximal at θ = 0.371, strain 0.389): "
        + "; ".join(dipole_notes) + ".",
        convention_sentence(ds),
        "Grey: the paper's peak stress ≈ 6 kPa (dashed) and the experimental yield stress ≈ 5 kPa (dotted).",
        "Logarithmic stress axis: the stresses span more than a factor 20." if log_axis else "",
    ])
    return fig, caption


def conventions(ds):
    """The force conventions of the study's runs (a sweep dimension, a fixed parameter, or the default)."""
    if "force_convention" in ds.dims:
        return [str(v) for v in ds["force_convention"].values]
    return [str(ds.attrs.get("force_convention", "si"))]


def dipole_formula(ds, sel):
    conv = sel.get("force_convention", conventions(ds)[0])
    return "4π × 1.236 β² φ μ0 H0²" if conv == "paper" else "1.236 β² φ μ0 H0²"


def convention_sentence(ds):
    """The caption's note on force_convention paper ("" when every run is si)."""
    if "paper" not in conventions(ds):
        return ""
    return ("force_convention paper (every magnetic and contact force × 4π, docs/MODEL.md): the chain "
            "lattice and the point-dipole scaling of those runs carry the same 4π.")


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
        strain_axis(ax, float(rate))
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
    rate, rate_note = nearest_rate(ds, TIME_FIGURE_RATE["fig9"])
    sub = ds.sel(shear_rate=rate)
    lay = Layout(sub, sub["stress"])
    fig, pairs = stress_axes(lay)
    for (ax_plate, ax_bulk), facet in zip(pairs, lay.facets):
        for var, title in STRESSES:
            ax = ax_plate if var == "stress" else ax_bulk
            ax.set_title(f"{title}{', ' + lay.title(facet) if facet else ''}", fontsize=9)
            ax.axhline(PAPER_STRESS_PEAK / 1e3, linestyle="--",
                       label="paper peak stress ≈ 6 kPa" if ax is pairs[0][0] else None, **REF)
            ax.xaxis.set_major_locator(MaxNLocator(6))
            ax.set_xlabel("time [ms]")
            strain_axis(ax, float(rate))
            if var not in sub:
                no_data(ax, NO_BULK)
                continue
            for sel, style, label in lay.lines(facet):
                mean, sd, _ = over_seeds(sub[var].sel(sel))
                t = mean["time"].values * 1e3
                y = mean.values / 1e3
                ok = np.isfinite(y)
                ax.plot(t[ok], y[ok], label=label, color=style["color"], linestyle=style["linestyle"], lw=1.2)
                if sd is not None:
                    band = sd.values[ok] / 1e3
                    ax.fill_between(t[ok], y[ok] - band, y[ok] + band, color=style["color"], alpha=0.2, lw=0)
            if var == "stress_bulk" and "stress_carrier" in sub:
                carrier = float(np.nanmax(sub["stress_carrier"].values))
                ax.axhline(carrier / 1e3, color="0.45", lw=0.9, linestyle="--", label="carrier η γ̇")
        ax_plate.set_ylabel("shear stress [kPa]")
    legend([pairs[0][0]])
    handles, labels = pairs[0][1].get_legend_handles_labels()
    if handles:
        outside_legend(pairs[0][1], handles, labels)
    caption = join([
        f"Fig. 9: shear stress against time, {rate_note}.",
        stress_sentence() if "stress_bulk" in ds else
        "Left: the top-plate shear stress; right: empty, the dataset predates the bulk stress (rerun the study).",
        study_sentence(ds), lay.mapping_sentence(), spread_sentence(ds),
        "Grey: the paper's peak stress ≈ 6 kPa (dashed).",
    ])
    return fig, caption


def profile(ds):
    """The profile across the gap at each run's final step (summary.nc): mean x-velocity
    and the stress carried across planes of constant y, against y / h."""
    rate, rate_note = nearest_rate(ds, TIME_FIGURE_RATE["fig9"])
    fig, (ax_v, ax_s) = plt.subplots(1, 2, figsize=(10.4, 4.6), sharey=True, layout="constrained")
    if "profile_stress" not in ds:
        for ax in (ax_v, ax_s):
            no_data(ax, "no profile in this dataset\n(written before simcore recorded it;\nrerun the study)")
        return fig, join([
            f"Profile across the gap at the final step, {rate_note}: this dataset predates the profile "
            "(simcore records it in every run file since; rerun the study).", study_sentence(ds)])
    sub = ds.sel(shear_rate=rate)
    lay = Layout(sub, sub["stress_steady"])  # the sweep's dimensions, without gap_bin
    fixed = {d: sub[d].values[0].item() for d in lay.facet_dims}
    notes = []
    for sel, style, label in lay.lines(fixed):
        run = sub.sel(sel)
        h = float(run["h"].values.ravel()[0]) if "h" in run else float(ds.attrs["h"])
        y, _, _ = over_seeds(run["gap_y"])
        yh = y.values / h
        scale = rate * h if rate > 0 else 1.0
        vel, vel_sd, _ = over_seeds(run["profile_velocity_x"])
        sig, sig_sd, _ = over_seeds(run["profile_stress"])
        kw = {"color": style["color"], "linestyle": style["linestyle"], "marker": style["marker"], "ms": 3.5}
        ax_v.errorbar(vel.values / scale, yh, xerr=None if vel_sd is None else vel_sd.values / scale,
                      label=label, lw=1.1, **kw)
        ax_s.errorbar(sig.values / 1e3, yh, xerr=None if sig_sd is None else sig_sd.values / 1e3,
                      label=label, lw=1.1, **kw)
        plate, _, _ = over_seeds(run["stress_steady"])
        ax_s.axvline(float(plate) / 1e3, color=style["color"], lw=0.9, linestyle=(0, (1, 1)))
        mean = float(np.nanmean(sig.values))
        ax_s.axvline(mean / 1e3, color=style["color"], lw=0.9, linestyle="--")
        notes.append(f"{label}: mean over the planes {mean:.4g} Pa (the bulk stress at the final step), "
                     f"steady plate stress {float(plate):.4g} Pa")
    ax_v.plot([0.0, 1.0], [0.0, 1.0], linestyle="--", label="affine shear γ̇ y", **REF)
    ax_v.set_xlabel("mean x-velocity / (γ̇ h)" if rate > 0 else "mean x-velocity [m/s]")
    ax_s.set_xlabel("stress across the plane σ(y0) [kPa]")
    ax_v.set_ylabel("y / h")
    ax_v.set_ylim(0.0, 1.0)
    ax_v.legend(fontsize=7, loc="best")
    fixed_note = ("Shown at " + ", ".join(describe(ds, d, v) for d, v in fixed.items()) + " only.") if fixed else ""
    caption = join([
        f"Profile across the gap at each run's final step, {rate_note}, on 20 equal bins across "
        "[a, h − a] (the range of the particle centres). Left: the mean x-velocity of the particles "
        "whose centre lies in the bin, from the overdamped model at that step (γ̇ y + F_x / C_d free, 0 "
        "bottom-pinned, γ̇ h top-pinned), over γ̇ h; grey dashed: the affine shear of the carrier. "
        "Right: the x-force per area carried across planes y = y0, σ(y0) = −Σ_{y_i > y0} F_i,x / h² "
        "(method of planes from the per-particle pair forces; the pairs above the plane cancel), "
        "averaged over the planes in each bin: just below the top layer it is the plate stress, and "
        "its mean over the gap is the bulk stress σ_yx. In each line's colour, dashed: that mean (the "
        "bulk stress at the final step); dotted: the run's steady top-plate stress.", "; ".join(notes) + ".",
        study_sentence(ds), lay.mapping_sentence().replace(" Panels: " + ", ".join(lay.facet_dims) + ".", ""),
        fixed_note, spread_sentence(ds),
    ])
    return fig, caption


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


FIGURES = {"fig3": fig3, "fig4": fig4, "fig5": fig5, "fig6": fig6, "fig7": fig7, "fig8": fig8, "fig9": fig9,
           "profile": profile}
