"""The stability study's config (config/stability.yaml): validation and the settings.

Used by workflow/rules/stability.smk when Snakemake reads the workflow, before
any job: a bad key or value raises WorkflowError naming it, e.g.
``config/stability.yaml: settings.k_rp: not a simcore parameter (did you mean k_rep?)``.
"""

from __future__ import annotations

import itertools
import posixpath
from pathlib import Path

from accuracy_config import Checker
from simcore.params import ConfigError, make_params

SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "stability.schema.yaml"
# simcore parameters the study sets itself, per trial
STUDY_SET = ("dt", "t_end", "metrics_every", "snapshot_every", "checkpoint_every")
FIGURES = ("map", "spectral")


def value_text(value):
    """Directory form of a value: 500.0 -> 500, float32 -> float32."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def load(path="config/stability.yaml"):
    """The validated config, with ``_settings`` {directory: parameters} and ``_chains``."""
    chk = Checker(path)
    cfg = chk.read(SCHEMA)
    chk.names("base", cfg["base"], STUDY_SET)
    for axis, values in cfg["settings"].items():
        if isinstance(values, dict):
            for name, preset in values.items():
                chk.names(f"settings.{axis}.{name}", preset, STUDY_SET)
                clash = set(preset) & set(cfg["base"])
                if clash:
                    chk.fail(f"base.{sorted(clash)[0]}", f"is also set by settings.{axis}.{name}; give it in one place")
        else:
            chk.names("settings", {axis: values}, STUDY_SET)
            if axis in cfg["base"]:
                chk.fail(f"base.{axis}", "is also in settings; give it in one of them")
    s = cfg["search"]
    if not s["dt_min"] <= s["dt_start"] <= s["dt_max"]:
        chk.fail("search.dt_start", "must lie in [dt_min, dt_max]")
    cfg["_settings"] = settings(cfg, chk)
    cfg["_chains"] = chain_runs(cfg, chk)
    return cfg


def settings(cfg, chk):
    """{directory: {"point": axis -> value, "params": complete parameters}}.

    A directory is e.g. precision~float64/dipoles~mutual3/k_rep~20/shear_rate~500;
    dt and t_end are those of the first trial: the search sets dt per trial.
    """
    out = {}
    axes = cfg["settings"]
    for combo in itertools.product(*(list(v) for v in axes.values())):
        point = dict(zip(axes, combo))
        name = posixpath.join(*(f"{k}~{value_text(v)}" for k, v in point.items()))
        prm = dict(cfg["base"], dt=cfg["search"]["dt_start"], t_end=cfg["search"]["t_end"])
        for axis, value in point.items():
            prm.update(axes[axis][value] if isinstance(axes[axis], dict) else {axis: value})
        try:
            out[name] = {"point": point, "params": make_params(prm).as_dict()}
        except ConfigError as e:
            chk.fail(f"settings ({name})", str(e))
    return out


def chain_runs(cfg, chk):
    """{state: parameters} of the chain-forming runs: the paper's physics, float64, k = 20."""
    out = {}
    sp = cfg["spectral"]
    for name, c in sp["chain_states"].items():
        prm = dict(cfg["base"], dipole_model="mutual", dipole_iterations=3, moment_init="cold", k_rep=20.0,
                   precision="float64", N=c["N"],
                   shear_rate=c["shear_rate"], dt=sp["dt"], t_end=sp["t_end"])
        try:
            p = make_params(prm)
        except ConfigError as e:
            chk.fail(f"spectral.chain_states.{name}", str(e))
        prm = p.as_dict()
        prm.update(metrics_every=max(1, p.n_steps // 40), snapshot_every=p.n_steps)
        out[name] = prm
    return out
