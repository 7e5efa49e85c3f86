"""Aggregate the finished runs of a study: the largest sub-grid of its sweep whose runs all exist.

    cd workflow/scripts && python finished_aggregate.py reproduction/n10480 OUT_DIR [--root ../..]

For a long study that is still running (the reproduction study's grids take hours): the
aggregate rule needs every run, this takes the runs on disk. It drops values of the
swept dimensions, fewest runs lost first, until every remaining point has its run file,
then writes OUT_DIR/summary.nc and OUT_DIR/timeseries.nc (studies.runs.aggregate, as
the rule does) and prints which values it kept. The datasets' ``partial_of`` attribute
names the full sweep when runs are missing (with every run there the datasets are the
aggregate rule's). Exits 1 when no run of the study has finished.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import os
import sys
from pathlib import Path

import xarray as xr

from simcore import write_atomic
from studies import catalog
from studies.common import setup_log
from studies.runs import aggregate


def spec_of(name, root):
    family, _, part = name.partition("/")
    spec = catalog.load_family(family, "auto", root=root)
    return spec.part(part) if part else spec


def largest_complete(spec, exists):
    """{dim: kept values}: the sub-grid of the sweep with the most points whose runs all exist."""
    dims = list(spec.sweep)
    best, best_n = None, 0
    subsets = [[list(c) for r in range(len(v), 0, -1) for c in itertools.combinations(v, r)]
               for v in (spec.sweep[d] for d in dims)]
    for choice in itertools.product(*subsets):
        n = 1
        for values in choice:
            n *= len(values)
        if n <= best_n:
            continue
        keep = dict(zip(dims, choice))
        points = [p for p, c in spec.coords.items() if all(c[d] in keep[d] for d in dims)]
        if len(points) == n and all(exists(spec.run_file(p)) for p in points):
            best, best_n = keep, n
    return best


def mark_partial(paths, full):
    """Name the full sweep ``full`` in the ``partial_of`` attribute of each dataset file, in place."""
    for path in paths:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        ds.attrs["partial_of"] = full
        write_atomic(ds, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("study")
    ap.add_argument("out")
    ap.add_argument("--root", default="../..", help="the repository root (default ../..)")
    a = ap.parse_args(argv)
    root = Path(a.root)
    spec = spec_of(a.study, str(root))
    keep = largest_complete(spec, lambda f: (root / f).exists())
    if keep is None:
        print(f"{a.study}: no run has finished", file=sys.stderr)
        return 1
    points = [p for p, c in spec.coords.items() if all(c[d] in keep[d] for d in spec.sweep)]
    sub = dataclasses.replace(spec, points={p: spec.points[p] for p in points},
                              coords={p: spec.coords[p] for p in points}, sweep=keep)
    os.makedirs(a.out, exist_ok=True)
    out = {"timeseries": os.path.join(a.out, "timeseries.nc"), "summary": os.path.join(a.out, "summary.nc")}
    aggregate(sub, [str(root / sub.run_file(p)) for p in points], out, setup_log(None, "finished_aggregate"))
    if len(points) < len(spec.points):  # every run there: the datasets are the aggregate rule's
        full = "; ".join(f"{d}: {list(v)}" for d, v in spec.sweep.items())
        mark_partial(out.values(), f"{a.study} ({full})")
    print(f"{a.study}: {len(points)} of {len(spec.points)} runs; kept "
          + "; ".join(f"{d}: {v}" for d, v in keep.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
