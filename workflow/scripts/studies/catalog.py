"""Study names -> study specs (:class:`.spec.StudySpec`), each built once from its
validated config.

* The main study (``quick``, ``paper``, or any name a config gives): the config
  Snakemake read (config/config.yaml or ``--configfile``), checked against
  config.schema.yaml; its parameters are :func:`main_spec`'s.
* A side study, a *family* of studies under one name: ``accuracy``,
  ``stability`` (parts ``search``, ``chains``), ``sensitivity`` (a part per
  knob, ``base`` and ``stability``) and ``reproduction`` (a part per grid).
  Its config is config/<family>.yaml, the keys under ``<family>:``, checked
  against workflow/schemas/<family>.schema.yaml and read only when a target
  of that family is asked for (:func:`load_family`); ``sensitivity/H0`` is
  part ``H0`` of family ``sensitivity``.

Every failure raises :class:`.validate.StudyConfigError`, naming the file and the key.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import yaml

from simcore import ConfigError, make_params

from . import validate
from .spec import PAPER_FIGURES, StudySpec, read_only, snapshot_every, sweep_study
from .validate import fail

FAMILIES = ("accuracy", "stability", "sensitivity", "reproduction")


def family_of(name):
    """The family a study name belongs to (``sensitivity/H0`` -> ``sensitivity``), or None."""
    head = name.split("/", 1)[0]
    return head if head in FAMILIES else None


# ---- the main study --------------------------------------------------------------------

def check_main(cfg):
    """The main study config (raw, as Snakemake read it) checked and normalised
    (config.schema.yaml, defaults filled in): a new dict."""
    if not isinstance(cfg, dict):
        raise validate.StudyConfigError("config", "(top level)", "the study config must be a mapping")
    cfg = dict(cfg)
    if "from_datasets" in cfg:
        cfg["from_datasets"] = validate.as_bool(cfg["from_datasets"])
    validate.check_parameter_names("config", cfg)
    cfg = validate.checked("config", cfg, "config.schema.yaml")
    if cfg["study"] in FAMILIES:
        fail("config", "study", f"{cfg['study']!r} is a side study's name (config/{cfg['study']}.yaml); "
                                f"choose another")
    for n in cfg["bench"]["N"] or []:
        try:
            make_params({"N": n})
        except ConfigError as e:
            fail("config", "bench.N", str(e))
    return cfg


def run_parameters(source, point, merged, sweep, snapshots):
    """The complete simcore parameters of one run of a sweep (simcore-validated), a
    failure naming ``sweep.<key>`` or ``fixed.<key>``."""
    try:
        p = make_params(merged)
    except ConfigError as e:
        where = f"sweep.{e.key}" if e.key in sweep else f"fixed.{e.key}"
        fail(source, where, f"{e} (run {point})")
    params = p.as_dict()
    params["snapshot_every"] = snapshot_every(p, snapshots)
    return params


def main_spec(cfg):
    """The main study's spec from its checked config (:func:`check_main`).

    A run's backend is the study's when ``fixed`` or ``sweep`` names one, else
    the top-level ``backend`` (the profile's; auto without one).
    """
    source = "config"
    if cfg.get("grids"):
        return grids_spec(cfg, source)

    def make(point, coords):
        merged = {"backend": cfg["backend"], **cfg["fixed"], **coords}
        return run_parameters(source, point, merged, cfg["sweep"], cfg["snapshots"])

    spec = sweep_study(cfg["study"], source, cfg["sweep"], make, steady_fraction=cfg["steady_fraction"],
                       snapshots=cfg["snapshots"], figures=PAPER_FIGURES)
    bench = dict(cfg["bench"], N=cfg["bench"]["N"] or sorted({p["N"] for p in spec.points.values()}))
    return dataclasses.replace(spec, settings={"bench": bench})


def grids_spec(cfg, source):
    """The main study as grids (``grids``: several sweeps over ``fixed``, each the sub-study
    ``<study>/<grid>``), built as the reproduction study builds its grids: with
    ``scale_dt`` each run's dt is aligned to its force convention from ``fixed``."""
    from .reproduction_spec import grids_parts

    if cfg["sweep"]:
        fail(source, "sweep", "give either a sweep or grids, not both")
    grid_cfg = {"base": cfg["fixed"], "grids": cfg["grids"], "scale_dt": cfg["scale_dt"],
                "snapshots": cfg["snapshots"], "steady_fraction": cfg["steady_fraction"],
                "figures": cfg["figures"] or list(PAPER_FIGURES)}
    parts = grids_parts(cfg["study"], source, grid_cfg, cfg["backend"])
    n_values = sorted({p["N"] for part in parts.values() for p in part.points.values()})
    bench = dict(cfg["bench"], N=cfg["bench"]["N"] or n_values)
    return StudySpec(cfg["study"], source, settings={"bench": bench, "grids": dict(cfg["grids"])}, parts=parts,
                     figures=())


def main_parts(spec):
    """The studies whose runs, datasets and figures the main study makes: its grids, or itself."""
    return list(spec.parts.values()) or [spec]


# ---- the side studies ---------------------------------------------------------------

def config_path(family, root="."):
    return Path(root) / "config" / f"{family}.yaml"


def read_family_config(family, root="."):
    """config/<family>.yaml's keys under ``<family>:``, normalised and checked against its
    schema (defaults filled in), read-only."""
    path = config_path(family, root)
    source = f"config/{family}.yaml"
    try:
        raw = yaml.safe_load(path.read_text())
    except OSError as e:
        fail(source, "(file)", f"cannot read it: {e.strerror}")
    except yaml.YAMLError as e:
        fail(source, "(file)", f"not YAML: {e}")
    if not isinstance(raw, dict) or not isinstance(raw.get(family), dict):
        fail(source, family, f"the {family} study's keys must sit under `{family}:`")
    return read_only(validate.checked(f"{source}: {family}", raw[family], f"{family}.schema.yaml"))


def load_family(family, backend, root="."):
    """The spec of side study ``family`` (its parts included), from its config file.

    ``backend``: the top-level backend of the main config (the profile's), the
    backend of every run whose study config names none.
    """
    cfg = read_family_config(family, root)
    if family == "accuracy":
        from .accuracy_spec import build
    elif family == "stability":
        from .stability_spec import build
    elif family == "sensitivity":
        from .sensitivity_spec import build
    elif family == "reproduction":
        from .reproduction_spec import build
    else:
        raise ValueError(f"no study family {family!r} (families: {', '.join(FAMILIES)})")
    return build(cfg, backend)
