"""The accuracy study's config (config/accuracy.yaml): validation and the run list.

Used by workflow/rules/accuracy.smk when Snakemake reads the workflow, before
any job: a bad key or value raises WorkflowError naming it, e.g.
``config/accuracy.yaml: variants.dt_x2.set.dtt: not a simcore parameter (did you mean dt?)``.
"""

from __future__ import annotations

import difflib
from pathlib import Path

import jsonschema
import yaml
from snakemake.exceptions import WorkflowError

from simcore.params import SPEC, ConfigError, make_params

SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "accuracy.schema.yaml"
# simcore parameters the study sets itself, per run
STUDY_SET = ("N", "shear_rate", "t_end", "metrics_every", "snapshot_every", "checkpoint_every")
FIGURES = ("pareto", "timeseries", "trajectory", "solvers")


class Checker:
    def __init__(self, path):
        self.path = path

    def fail(self, where, message):
        raise WorkflowError(f"{self.path}: {where}: {message}")

    def read(self, schema_path):
        """The YAML mapping at the checker's path, validated against ``schema_path``."""
        with open(self.path) as fh:
            cfg = yaml.safe_load(fh)
        if not isinstance(cfg, dict):
            self.fail("(top level)", "must be a mapping")
        self.schema(cfg, schema_path)
        return cfg

    def schema(self, cfg, schema_path):
        schema = yaml.safe_load(Path(schema_path).read_text())
        validator = jsonschema.validators.validator_for(schema)(schema)
        errors = sorted(validator.iter_errors(cfg), key=lambda e: list(map(str, e.absolute_path)))
        if errors:
            e = errors[0]
            self.fail(".".join(str(p) for p in e.absolute_path) or "(top level)", e.message)

    def names(self, where, block, study_set):
        for key in block:
            if key in study_set:
                self.fail(f"{where}.{key}", "set by the study for every run")
            if key not in SPEC:
                close = difflib.get_close_matches(str(key), list(SPEC), n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                self.fail(f"{where}.{key}", f"not a simcore parameter{hint}")


def _multiple(big, small, tol=1e-9):
    q = big / small
    return abs(q - round(q)) <= tol * max(q, 1.0) and round(q) >= 1


def load(path="config/accuracy.yaml"):
    """The validated config mapping."""
    chk = Checker(path)
    cfg = chk.read(SCHEMA)
    chk.names("paper", cfg["paper"], STUDY_SET)
    for name, v in cfg["variants"].items():
        chk.names(f"variants.{name}.set", v["set"], STUDY_SET)
        for case in v["runs"]:
            if case not in cfg["cases"]:
                chk.fail(f"variants.{name}.runs.{case}", f"no such case (cases: {', '.join(cfg['cases'])})")
    chk.names("solvers.converged", cfg["solvers"]["converged"], STUDY_SET)
    for name, s in cfg["solvers"]["settings"].items():
        chk.names(f"solvers.settings.{name}", s, STUDY_SET)
    for key in ("reference_variant", "cutoff_reference", "chaos_variant"):
        if cfg[key] not in cfg["variants"]:
            chk.fail(key, f"no such variant: {cfg[key]!r}")
    for key in ("seed_variants", "figure_variants"):
        for i, name in enumerate(cfg[key]):
            if name not in cfg["variants"]:
                chk.fail(f"{key}[{i}]", f"no such variant: {name!r}")
    for case, c in cfg["cases"].items():
        for name in (cfg["reference_variant"], "paper"):
            if cfg["variants"].get(name, {}).get("runs", {}).get(case) != c["span"]:
                chk.fail(f"variants.{name}.runs.{case}", f"the {name} run of every case must have the case's span ({c['span']})")
    for case in cfg["timing"]["states"]:
        if case not in cfg["cases"]:
            chk.fail(f"timing.states.{case}", "no such case")
    for name, s in cfg["solvers"]["states"].items():
        if s["case"] not in cfg["cases"]:
            chk.fail(f"solvers.states.{name}.case", f"no such case: {s['case']!r}")
    if cfg["trajectory_time"] > cfg["spans"]["short"] * (1 + 1e-12):
        chk.fail("trajectory_time", f"{cfg['trajectory_time']} s is beyond spans.short = {cfg['spans']['short']} s")
    cfg["_runs"] = {(case, variant): run_parameters(cfg, chk, case, variant)
                    for variant, v in cfg["variants"].items() for case in v["runs"]}
    cfg["_solver_params"] = solver_parameters(cfg, chk)
    return cfg


def run_parameters(cfg, chk, case, variant):
    """The complete simcore configuration of one run (simcore-validated)."""
    v = cfg["variants"][variant]
    c = cfg["cases"][case]
    merged = dict(cfg["paper"])
    merged.update(v["set"])
    merged.update(N=c["N"], shear_rate=c["shear_rate"], t_end=cfg["spans"][v["runs"][case]], checkpoint_every=0)
    where = f"variants.{variant} (case {case})"
    try:
        p = make_params(merged)
    except ConfigError as e:
        chk.fail(where, str(e))
    every = cfg["sample_every"]
    if p.dt <= every * (1 + 1e-12):
        if not _multiple(every, p.dt):
            chk.fail(f"{where}: dt", f"dt={p.dt} s does not divide sample_every={every} s")
        steps = int(round(every / p.dt))
    else:
        if not _multiple(p.dt, every):
            chk.fail(f"{where}: dt", f"dt={p.dt} s is not a multiple of sample_every={every} s")
        steps = 1
    if not _multiple(p.t_end, max(p.dt, every)):
        chk.fail(f"{where}: spans", f"the span {p.t_end} s is not a multiple of {max(p.dt, every)} s")
    params = p.as_dict()
    params.update(metrics_every=steps, snapshot_every=steps)
    return params


def solver_parameters(cfg, chk):
    """{state: {setting: complete parameters}}, the converged settings included."""
    out = {}
    for state, s in cfg["solvers"]["states"].items():
        case = cfg["cases"][s["case"]]
        base = dict(cfg["paper"], N=case["N"], shear_rate=case["shear_rate"])
        settings = dict(cfg["solvers"]["settings"], converged=cfg["solvers"]["converged"])
        out[state] = {}
        for name, changes in settings.items():
            try:
                out[state][name] = make_params(dict(base, **changes)).as_dict()
            except ConfigError as e:
                chk.fail(f"solvers.settings.{name}", str(e))
    return out


def run_file(results, case, variant):
    return f"{results}/runs/{case}/{variant}/run.nc"


def run_table(cfg):
    """One row per run: case, variant, group, span and its complete parameters."""
    return [
        {"case": case, "variant": variant, "group": cfg["variants"][variant]["group"],
         "span": cfg["variants"][variant]["runs"][case], "params": prm}
        for (case, variant), prm in cfg["_runs"].items()
    ]


def timing_jobs(cfg):
    """(case of the timed state, variant, parameters) for every variant at every timed N."""
    jobs = []
    for case in cfg["timing"]["states"]:
        n = cfg["cases"][case]["N"]
        for variant, v in cfg["variants"].items():
            here = [c for c in v["runs"] if cfg["cases"][c]["N"] == n]
            if not here or v["group"] == "seed":
                continue  # seeds cost what the paper's settings cost
            prm = dict(cfg["_runs"][(here[0], variant)], shear_rate=cfg["cases"][case]["shear_rate"])
            jobs.append({"case": case, "variant": variant, "params": prm})
    return jobs


def figure_inputs(results, fig):
    """The one table or dataset a figure reads."""
    if fig == "solvers":
        return {"solvers": f"{results}/solvers.csv"}
    if fig == "pareto":
        return {"table": f"{results}/table.csv"}
    return {"collected": f"{results}/accuracy.nc"}
