"""The reproduction study's spec (config/reproduction.yaml): do the paper's forces
carry no 1/(4 pi)? A part per grid, each an ordinary study of the main pipeline
(``reproduction/<grid>``: simulate, aggregate, the paper's figures) with
force_convention a sweep dimension (si, docs/MODEL.md, against paper: every
magnetic and contact force x 4 pi).

Every run is ``base``, changed by its grid's ``set``, with its grid's point, the
time step scaled (unless the grid's ``scale_dt`` is false) with the force scale as
the sensitivity study scales it with H0
(:func:`.sensitivity_spec.scaled_parameters`: aligned_dt, n = 13 under the
paper convention, metrics_every x n). A grid with ``min_strain`` runs every
shear rate to at least that strain (t_end = max(base t_end, min_strain /
shear_rate)); with ``continues`` each of its runs continues that grid's run
of the same point (``simcore.run(..., continue_from=...)``, bit-identical to
a run made that long from the start), keeping its snapshot interval: frames
every base t_end and at the end. A run equal to an earlier grid's is that run.
"""

from __future__ import annotations

import dataclasses

from simcore import ConfigError, make_params

from .sensitivity_spec import scaled_parameters
from .spec import StudySpec, share_runs, snapshot_every, sweep_study
from .validate import check_names, check_schema, fail

SOURCE = "config/reproduction.yaml: reproduction"
STUDY_SET = {"snapshot_every": "set by the study (snapshots)"}
# what a continued run may differ in from the run it continues (simcore's run key)
CONTINUED = ("t_end", "checkpoint_every")


def grid_part(name, grid, cfg, base, backend, family="reproduction", source=SOURCE):
    """Grid ``name`` of ``cfg`` (its ``base``, ``scale_dt``, ``snapshots``, ``steady_fraction``,
    ``figures``) as the study ``<family>/<name>``; ``base``: the Params the dt is scaled from."""
    SOURCE = source  # noqa: N806 - the failures name the config they come from
    where = f"grids.{name}"
    check_names(SOURCE, f"{where}.sweep", grid["sweep"], STUDY_SET)
    check_names(SOURCE, f"{where}.set", grid.get("set", {}), STUDY_SET)
    clash = sorted(set(grid.get("set", {})) & set(grid["sweep"]))
    if clash:
        fail(SOURCE, f"{where}.set.{clash[0]}", "is also in the grid's sweep; give it in one of them")
    fixed = {k: v for k, v in dict(cfg["base"], **grid.get("set", {})).items() if k not in grid["sweep"]}
    scale_dt = grid.get("scale_dt", cfg["scale_dt"])
    check = {"sweep": {k: list(v) for k, v in grid["sweep"].items()}, "fixed": fixed,
             "snapshots": cfg["snapshots"], "steady_fraction": cfg["steady_fraction"]}
    check_schema(f"{SOURCE}: {where}", check, "config.schema.yaml")  # the sweep's values typed, as a study's

    def make(point, coords):
        prm = {"backend": backend, **fixed, **coords}  # the profile's backend unless the study names one
        try:
            p = scaled_parameters(prm, make_params(dict(base.as_dict(), **grid.get("set", {}))), scale_dt)
            if grid.get("min_strain"):
                if not p.shear_rate > 0:
                    fail(SOURCE, f"{where}.min_strain", f"needs a shear rate > 0 (run {point})")
                p = make_params(dict(p.as_dict(), t_end=max(p.t_end, grid["min_strain"] / p.shear_rate)))
        except ConfigError as e:
            fail(SOURCE, f"{where} ({e.key})", f"{e} (run {point})")
        return dict(p.as_dict(), snapshot_every=snapshot_every(p, cfg["snapshots"]))

    return sweep_study(f"{family}/{name}", SOURCE, check["sweep"], make, steady_fraction=cfg["steady_fraction"],
                       snapshots=cfg["snapshots"], figures=tuple(cfg["figures"]),
                       priority=int(grid.get("priority", 0)))


def grids_parts(family, source, cfg, backend):
    """{grid: spec} of a config with ``base`` and ``grids`` (the reproduction study's, or the main
    study's with ``grids``), runs shared between grids where their parameters are equal."""
    try:
        base = make_params(cfg["base"])
    except ConfigError as e:
        fail(source, f"base.{e.key}", str(e))
    parts = {name: grid_part(name, grid, cfg, base, backend, family, source) for name, grid in cfg["grids"].items()}
    return share_runs(parts)


def continued(name, part, other, other_name):
    """``part`` whose runs continue ``other``'s run of the same point (where longer)."""
    points, continues = dict(part.points), {}
    for point, prm in part.points.items():
        if point not in other.points:
            fail(SOURCE, f"grids.{name}.continues", f"grid {other_name} has no run {point} to continue")
        old = other.points[point]
        differ = sorted(k for k in prm if k not in CONTINUED + ("snapshot_every",) and prm[k] != old[k])
        if differ:
            fail(SOURCE, f"grids.{name}.continues", f"run {point} differs from grid {other_name}'s in "
                                                    f"{', '.join(differ)}: it cannot continue it")
        if prm["t_end"] < old["t_end"]:
            fail(SOURCE, f"grids.{name}.continues", f"run {point} is shorter than grid {other_name}'s")
        if prm["t_end"] > old["t_end"]:
            # the run key holds snapshot_every: keep the continued run's frames, then every as many steps
            points[point] = dict(prm, snapshot_every=old["snapshot_every"])
            continues[point] = other.run_file(point)
        # else: as long as the run it would continue, so that run itself (share_runs)
    return dataclasses.replace(part, points=points, continues=continues)


def build(cfg, backend):
    check_names(SOURCE, "base", cfg["base"], STUDY_SET)
    try:
        base = make_params(cfg["base"])
    except ConfigError as e:
        fail(SOURCE, f"base.{e.key}", str(e))
    parts = {}
    for name, grid in cfg["grids"].items():
        part = grid_part(name, grid, cfg, base, backend)
        if grid.get("continues"):
            other = grid["continues"]
            if other not in parts:
                fail(SOURCE, f"grids.{name}.continues", f"no grid {other!r} before it (grids: {', '.join(parts)})")
            part = continued(name, part, parts[other], other)
        parts[name] = part
    return StudySpec("reproduction", SOURCE, settings=cfg, parts=share_runs(parts))
