"""The sensitivity study's spec (config/sensitivity.yaml, docs/sensitivity.md): a part
per knob around the paper's point, each an ordinary study of the main pipeline
(``sensitivity/<knob>``: the knob and the seed swept), the seed spread at the base
(``sensitivity/base``), and the largest stable dt of the base per repulsion_Q
(``sensitivity/stability``, a search part).

A run's time step is ``simcore.model.timescales.aligned_dt(run, base)`` (when
``scale_dt``), with metrics_every scaled so that every run samples at the
base's times (:func:`scaled_parameters`, which the reproduction study
shares). A run whose complete parameters equal an earlier part's (the base
values of every knob) is that run: made once, in the first part that has it.
"""

from __future__ import annotations

import itertools

from simcore import ConfigError, make_params
from simcore.model.timescales import aligned_dt

from .spec import StudySpec, expand_sweep, point_name, share_runs, snapshot_every
from .validate import check_names, check_schema, fail, parameter_value

SOURCE = "config/sensitivity.yaml: sensitivity"
# simcore parameters the study sets itself, per run
STUDY_SET = {"seed": "set by the study (base_seeds, knobs.<name>.seeds)",
             "snapshot_every": "set by the study (snapshots)"}
BASE = "base"
SEARCH = "stability"  # the part of the dt searches
RESERVED = (BASE, SEARCH)


def scaled_parameters(prm, base, scale_dt):
    """Params of ``prm`` {parameter: value}; with ``scale_dt``, dt = aligned_dt(run, base)
    (base dt / n, n = ceil(tau_c(base) / tau_c(run))) and metrics_every = n x the
    base's, so that the run samples at the base's times. Raises ConfigError."""
    p = make_params(prm)
    if scale_dt:
        base = base if hasattr(base, "dt") else make_params(base)
        dt = aligned_dt(p, base)
        every = base.metrics_every * int(round(base.dt / dt))
        p = make_params(dict(prm, dt=dt, metrics_every=every))
    return p


def substudies(cfg):
    """{name: ordinary study config}: the base (sweep: seed) and one per knob (sweep: knob,
    seed), each checked against config.schema.yaml."""
    out = {BASE: {"sweep": {"seed": list(cfg["base_seeds"])}, "fixed": dict(cfg["base"])}}
    for name, knob in cfg["knobs"].items():
        if name in RESERVED:
            fail(SOURCE, f"knobs.{name}", f"{name!r} is the name of the study's "
                                          f"{'seed sub-study' if name == BASE else 'dt searches'}")
        parameter = knob.get("parameter", name)
        where = f"knobs.{name}"
        check_names(SOURCE, where, {parameter: None}, STUDY_SET)
        check_names(SOURCE, f"{where}.set", knob.get("set", {}), STUDY_SET)
        if parameter in knob.get("set", {}):
            fail(SOURCE, f"{where}.set.{parameter}", "is the knob itself; give its values in `values`")
        fixed = dict(cfg["base"], **knob.get("set", {}))
        fixed.pop(parameter, None)
        values = [parameter_value(SOURCE, f"{where}.values[{i}]", parameter, v)
                  for i, v in enumerate(knob["values"])]
        out[name] = {"sweep": {parameter: values, "seed": list(knob["seeds"])}, "fixed": fixed}
    for name, sub in out.items():
        check = dict(sub, snapshots=cfg["snapshots"], steady_fraction=cfg["steady_fraction"])
        check_schema(f"{SOURCE}: knobs.{name}" if name != BASE else SOURCE, check, "config.schema.yaml")
    return out


def knob_part(name, sub, cfg, backend):
    """The spec of sub-study ``name``: every run's complete parameters (dt scaled)."""
    base = make_params(cfg["base"])
    points, coords = {}, {}
    for point, c in expand_sweep(SOURCE, sub["sweep"]).items():
        prm = {"backend": backend, **sub["fixed"], **c}  # the profile's backend unless the study names one
        try:
            p = scaled_parameters(prm, base, cfg["scale_dt"])
        except ConfigError as e:
            fail(SOURCE, f"knobs.{name} ({e.key})", str(e))
        points[point] = dict(p.as_dict(), snapshot_every=snapshot_every(p, cfg["snapshots"]))
        coords[point] = c
    return StudySpec(f"sensitivity/{name}", SOURCE, points=points, coords=coords, sweep=sub["sweep"],
                     steady_fraction=cfg["steady_fraction"], snapshots=cfg["snapshots"])


def search_part(cfg, backend):
    """The dt searches of the base, one per combination of ``stability.settings``."""
    axes = cfg["stability"]["settings"]
    check_names(SOURCE, "stability.settings", axes, STUDY_SET)
    search = cfg["stability"]["search"]
    points, coords = {}, {}
    for combo in itertools.product(*axes.values()):
        c = dict(zip(axes, combo))
        name = point_name(c)
        prm = {"backend": backend, **cfg["base"], "dt": search["dt_start"], "t_end": search["t_end"], **c}
        try:
            points[name] = dict(make_params(prm).as_dict(), seed=cfg["base_seeds"][0])
        except ConfigError as e:
            fail(SOURCE, f"stability.settings ({name})", str(e))
        coords[name] = c
    return StudySpec(f"sensitivity/{SEARCH}", SOURCE, points=points, coords=coords, sweep=dict(axes),
                     settings={"search": search})


def build(cfg, backend):
    check_names(SOURCE, "base", cfg["base"], STUDY_SET)
    try:
        make_params(cfg["base"])
    except ConfigError as e:
        fail(SOURCE, f"base.{e.key}", str(e))
    for i, name in enumerate(cfg["fits"]):
        if name not in cfg["knobs"]:
            fail(SOURCE, f"fits[{i}]", f"no such knob: {name!r}")
    parts = share_runs({name: knob_part(name, sub, cfg, backend) for name, sub in substudies(cfg).items()})
    parts[SEARCH] = search_part(cfg, backend)
    return StudySpec("sensitivity", SOURCE, settings=cfg, parts=parts)


def knob_parameters(spec):
    """The parameter of each knob part (its sweep's first key; seed for the base)."""
    return {name: next(iter(part.sweep)) for name, part in spec.parts.items() if name != SEARCH}


def figure_parameters(spec):
    """One figure per knob parameter, with every sub-study of that parameter."""
    return list(dict.fromkeys(p for name, p in knob_parameters(spec).items() if name != BASE))
