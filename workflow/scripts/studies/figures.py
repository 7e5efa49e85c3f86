"""The figure registry: the paper's figures by name, each from the one dataset it reads.

A figure function takes the Dataset and returns (matplotlib figure, caption);
:func:`figure` reads the dataset, draws it and writes PNG, PDF and the caption
(.txt), adding the note on the study's failed runs. The figures: Figs. 3-9 and
the profile across the gap (:mod:`.paper_figures`), the topology over time and
the chain size distribution (:mod:`.topology_figures`).
"""

import xarray as xr

from . import paper_figures, topology_figures
from .plotkit import failed_sentence, join, save_figure
from .spec import FIGURE_READS, PAPER_FIGURES

FIGURES = {**paper_figures.FIGURES, **topology_figures.FIGURES}  # in the order of PAPER_FIGURES


def dataset_of(name):
    """The dataset figure ``name`` reads: final_state, summary or timeseries."""
    if name not in PAPER_FIGURES:
        raise KeyError(f"no figure {name!r} (figures: {', '.join(PAPER_FIGURES)})")
    return FIGURE_READS.get(name, "timeseries")


def figure(name, path, out, log):
    """Figure ``name`` from the dataset at ``path`` -> ``out`` png, pdf, caption."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds.load()
    log.info("%s from %s: dims %s", name, path, dict(ds.sizes))
    fig, caption = FIGURES[name](ds)
    save_figure(fig, out, join([caption, failed_sentence(ds)]), bbox_inches="tight")
