"""The reproduction study's verdict: do the paper's forces carry no 1/(4 pi)?

A placeholder of the verdict, with its interface: :func:`report` reads every
grid's datasets and writes REPRODUCTION.md and verdict.csv. It lists what it
read; the comparison with the paper's values is to come.
"""

import xarray as xr

from .common import write_csv, write_text

COLUMNS = ("grid", "runs", "dims", "force_conventions")


def report(grids, out, log):
    """``grids``: {grid: {"summary": path, "timeseries": path}} -> ``out["md"]``
    (REPRODUCTION.md) and ``out["csv"]`` (verdict.csv), one row per grid."""
    rows = []
    for grid, paths in grids.items():
        with xr.open_dataset(paths["summary"], engine="netcdf4") as ds:
            conventions = [str(v) for v in ds["force_convention"].values] if "force_convention" in ds.dims else []
            rows.append({"grid": grid, "runs": int(ds.attrs.get("runs", 0)),
                         "dims": " ".join(f"{d}={n}" for d, n in ds.sizes.items()),
                         "force_conventions": " ".join(conventions)})
        log.info("%s: %s", grid, rows[-1])
    write_csv(out["csv"], rows, COLUMNS)
    lines = ["# Reproduction: the force convention", "",
             "The grids read (the verdict itself is not written yet):", "",
             "| grid | runs | dims | force conventions |", "| --- | ---: | --- | --- |"]
    lines += [f"| {r['grid']} | {r['runs']} | {r['dims']} | {r['force_conventions']} |" for r in rows]
    write_text(out["md"], "\n".join(lines) + "\n")
