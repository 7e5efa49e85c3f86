"""The plotting kit of the study figures: the layout of a figure's dimensions, line
styles, the sentences captions share, the reference lines of an ideal chain
lattice, and writing a figure (PNG, PDF, caption).

How dimensions are shown, with no per-study code: N is the colour; shear
rate the x axis or chosen (the study's rate nearest the paper's, said in the
caption); seed gives error bars (mean and standard deviation over seeds); the
first other sweep dimension is the line style, and every further one adds
facets (a panel per combination).
"""

import functools
import itertools
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import atomic_output, write_text  # noqa: E402

RESERVED = ("N", "shear_rate", "seed", "time")
LINESTYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
REF = {"color": "0.35", "lw": 1.2}


def describe(ds, dim, value):
    """``H0 = 50000 A/m``: a coordinate value with its units."""
    units = ds[dim].attrs.get("units", "1")
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{dim} = {text}" + (f" {units}" if units not in ("1", "", "–", "-") else "")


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
        outside_legend(axes[0], handles, labels)


def outside_legend(ax, handles, labels):
    """The legend below the axes, where it covers no data (the figure is saved with
    bbox_inches="tight", which keeps it)."""
    ax.legend(handles, labels, fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.2),
              ncol=1, frameon=False)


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
    from simcore.measure.analysis import chain_lattice_stress, point_dipole_stress

    cfg = dict(items)
    lattice = chain_lattice_stress(cfg)
    lattice["point_dipole_stress"] = point_dipole_stress(cfg)
    return lattice


def theory(ds, sel):
    """The ideal chain lattice of a line (:func:`simcore.measure.analysis.chain_lattice_stress`'s dict)
    with ``point_dipole_stress`` [Pa] added."""
    return _theory(tuple(sorted(theory_config(ds, sel).items())))


def first_of_facets(ds, lay):
    """Fix the facet dimensions at their first value: (selection, caption sentence)."""
    fixed = {d: ds[d].values[0].item() for d in lay.facet_dims}
    if not fixed:
        return {}, ""
    return fixed, "Shown at " + ", ".join(describe(ds, d, v) for d, v in fixed.items()) + " only."


# No creation date in a figure file (matplotlib writes one into every PDF): a redraw of
# unchanged data gives the same bytes, so an unchanged figure never shows as modified.
FIXED_METADATA = {"png": {}, "pdf": {"CreationDate": None}}


def label_cells(ax, grid, text, fontsize):
    """Write ``text(i, j, value)`` on every finite cell of the heat map ``grid`` (rows, cols)
    drawn on ``ax``: white on the cells below the grid's geometric mid-value, black above."""
    mid = np.sqrt(np.nanmin(grid) * np.nanmax(grid))
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, text(i, j, grid[i, j]), ha="center", va="center", fontsize=fontsize,
                        color="w" if grid[i, j] < mid else "k")


def save_figure(fig, out, caption, **savefig):
    """Write ``fig`` to ``out["png"]`` (150 dpi) and ``out["pdf"]``, ``caption`` to
    ``out["caption"]``, atomically, and close the figure. ``savefig``: extra
    arguments of matplotlib's savefig (e.g. bbox_inches="tight")."""
    for key in ("png", "pdf"):
        with atomic_output(out[key]) as tmp:
            fig.savefig(tmp, format=key, dpi=150, metadata=FIXED_METADATA[key], **savefig)
    plt.close(fig)
    write_text(out["caption"], caption.strip() + "\n")
