"""The stability study's spec (config/stability.yaml, docs/stability.md): the dt
searches, one per setting (part ``stability/search``: a point per combination of
``settings``, e.g. ``precision~float64/dipoles~mutual3/k_rep~20/shear_rate~500``,
its parameters those of the first trial), and the short chain-forming runs that
the spectral measurement reads (part ``stability/chains``, a point per state,
``state~n1380_g500``), made by the simulate rule.
"""

from __future__ import annotations

import itertools

from simcore import ConfigError, make_params

from .spec import StudySpec, point_name
from .validate import check_names, fail

SOURCE = "config/stability.yaml: stability"
# simcore parameters the study sets itself, per trial
STUDY_SET = {k: "set by the study for every run" for k in ("dt", "t_end", "metrics_every", "snapshot_every",
                                                          "checkpoint_every")}


def check(cfg):
    """The checks beyond the schema: parameter names, one place for each parameter."""
    check_names(SOURCE, "base", cfg["base"], STUDY_SET)
    for axis, values in cfg["settings"].items():
        if isinstance(values, dict):
            for name, preset in values.items():
                check_names(SOURCE, f"settings.{axis}.{name}", preset, STUDY_SET)
                clash = set(preset) & set(cfg["base"])
                if clash:
                    fail(SOURCE, f"base.{sorted(clash)[0]}", f"is also set by settings.{axis}.{name}; give it in one place")
        else:
            check_names(SOURCE, "settings", {axis: values}, STUDY_SET)
            if axis in cfg["base"]:
                fail(SOURCE, f"base.{axis}", "is also in settings; give it in one of them")
    s = cfg["search"]
    if not s["dt_min"] <= s["dt_start"] <= s["dt_max"]:
        fail(SOURCE, "search.dt_start", "must lie in [dt_min, dt_max]")


def search_part(cfg, name="stability/search", base=None):
    """A point per setting; its parameters: the base with the setting's values at the
    first trial's dt and t_end (the search sets dt per trial)."""
    axes = cfg["settings"]
    base = cfg["base"] if base is None else base
    unit = cfg["search"].get("dt_unit") or 1.0
    points, coords = {}, {}
    for combo in itertools.product(*(list(v) for v in axes.values())):
        c = dict(zip(axes, combo))
        point = point_name(c)
        prm = dict(base, dt=cfg["search"]["dt_start"] * unit, t_end=cfg["search"]["t_end"])
        for axis, value in c.items():
            prm.update(axes[axis][value] if isinstance(axes[axis], dict) else {axis: value})
        try:
            points[point] = make_params(prm).as_dict()
        except ConfigError as e:
            fail(SOURCE, f"settings ({point})", str(e))
        coords[point] = c
    return StudySpec(name, SOURCE, points=points, coords=coords,
                     sweep={k: list(v) for k, v in axes.items()}, settings={"search": cfg["search"], "settings": axes})


def schemes_part(cfg):
    """The map of the time schemes (``schemes:``): a search per setting, over multiples of the
    quick study's time step (``search.dt_unit``)."""
    sc = cfg["schemes"]
    return search_part({"settings": sc["settings"], "search": sc["search"]}, "stability/schemes",
                       dict(cfg["base"], **sc["fixed"]))


def chains_part(cfg):
    """The chain-forming runs: the paper's physics, float64, k = 20; 40 samples, first and last frame."""
    sp = cfg["spectral"]
    points, coords = {}, {}
    for state, c in sp["chain_states"].items():
        prm = dict(cfg["base"], dipole_model="mutual", dipole_iterations=3, moment_init="cold", k_rep=20.0,
                   precision="float64", N=c["N"], shear_rate=c["shear_rate"], dt=sp["dt"], t_end=sp["t_end"],
                   checkpoint_every=cfg.get("checkpoint_every", 0))
        try:
            p = make_params(prm)
        except ConfigError as e:
            fail(SOURCE, f"spectral.chain_states.{state}", str(e))
        name = point_name({"state": state})
        points[name] = dict(p.as_dict(), metrics_every=max(1, p.n_steps // 40), snapshot_every=p.n_steps)
        coords[name] = {"state": state}
    return StudySpec("stability/chains", SOURCE, points=points, coords=coords)


def build(cfg, backend=None):
    """The study's spec; ``backend`` is unused: the study names its own (cpu)."""
    check(cfg)
    parts = {"search": search_part(cfg), "chains": chains_part(cfg)}
    if "schemes" in cfg:
        parts["schemes"] = schemes_part(cfg)
    return StudySpec("stability", SOURCE, settings=cfg, parts=parts)
