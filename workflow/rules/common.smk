# The main study's config, validated and frozen into CONFIG; the study loader
# (`study(name)`: a study's spec, each side study's config read on first use);
# the wildcard constraints and the main study's targets.
#
# The main study's config (config/config.yaml, or --configfile) is validated
# here, when Snakemake reads the workflow: a bad key or value stops the
# workflow with a message that names it. A side study's config
# (config/accuracy.yaml, stability.yaml, sensitivity.yaml, reproduction.yaml)
# is read and validated only when a job of that study is in the DAG: the rules
# reach a study's spec through `study()` in input functions and params, which
# Snakemake evaluates only for the jobs it needs (docs/pipeline.md, "Studies").

import copy
import functools
import os
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError

from simcore import SPEC

# The study code (workflow/scripts/studies) builds each study's spec for the rules and
# is the package the scripts run: Snakemake puts the scripts' folder on their path,
# not on the workflow's.
sys.path.insert(0, str(Path(workflow.basedir) / "workflow" / "scripts"))

from studies import catalog  # noqa: E402
from studies.spec import FIGURE_READS, PAPER_FIGURES, POINT_PATTERN, read_only, study_pattern  # noqa: E402
from studies.validate import StudyConfigError  # noqa: E402


def check_config_unchanged(raw):
    """At the end of the Snakefile: ``config`` is what CONFIG was made from."""
    if raw != _RAW_CONFIG:
        raise WorkflowError("config: changed after common.smk froze it into CONFIG; read every "
                            "config file (configfile:) in the Snakefile, before common.smk")


def frozen_config(raw):
    """The main study's config validated, its numbers normalised and its defaults filled
    in, as one read-only copy; ``raw`` is left as it is."""
    try:
        return read_only(catalog.check_main(copy.deepcopy(raw)))
    except StudyConfigError as e:
        raise WorkflowError(str(e)) from None


# ---- the studies: the main one, and the side studies on first use ----------------------

_LOADED = {}  # name -> spec of every study loaded so far (the DAG's, at the end)


@functools.lru_cache(maxsize=None)
def family(name):
    """The spec of the main study (``name`` = CONFIG's study) or of side study ``name``
    (read from config/<name>.yaml and validated here, on first use)."""
    try:
        if name == STUDY:
            return catalog.main_spec(CONFIG)
        return catalog.load_family(name, CONFIG["backend"])
    except StudyConfigError as e:
        raise WorkflowError(str(e)) from None


def study(name):
    """The spec of study ``name``: ``quick``, ``accuracy``, ``sensitivity/H0`` (part H0 of
    the sensitivity study)."""
    if name in _LOADED:
        return _LOADED[name]
    if name == STUDY:
        spec = family(name)
    elif name.startswith(f"{STUDY}/"):  # a grid of the main study
        try:
            spec = family(STUDY).part(name[len(STUDY) + 1:])
        except StudyConfigError as e:
            raise WorkflowError(str(e)) from None
    elif catalog.family_of(name) is None:
        raise WorkflowError(f"no study {name!r}: the main study is {STUDY!r} (config), the side "
                            f"studies {', '.join(catalog.FAMILIES)}")
    else:
        head, _, rest = name.partition("/")
        spec = family(head)
        try:
            for part in filter(None, rest.split("/")):
                spec = spec.part(part)
        except StudyConfigError as e:
            raise WorkflowError(str(e)) from None
    _LOADED[name] = spec
    return spec


def trajectory_files():
    """One AMBER trajectory per run the main study makes (every run keeps snapshots:
    `snapshots` is never 0), over its grids when it has them."""
    return [f"{part.results}/runs/{point}/trajectory.nc" for part in catalog.main_parts(MAIN)
            for point in part.own_points()]


def figure_files(spec=None, figures=None):
    """Every file of the paper's figures a study draws (the main study's, every grid of it, by default)."""
    if spec is None:
        return [f for part in catalog.main_parts(MAIN) for f in figure_files(part, figures)]
    return [f"{spec.results}/figures/{fig}.{ext}" for fig in (figures or spec.figures) for ext in ("png", "pdf", "txt")]


def main_verdict_files():
    """The main study's REPRODUCTION.md and verdict.csv, when its grids sweep both force conventions."""
    grids = MAIN.settings.get("grids") or {}
    conventions = {c for g in grids.values() for c in g["sweep"].get("force_convention", [])}
    return [f"{RESULTS}/REPRODUCTION.md", f"{RESULTS}/verdict.csv"] if {"si", "paper"} <= conventions else []


def table_files():
    return [f"{RESULTS}/table1.csv", f"{RESULTS}/table1.md"]


def figure_input(wildcards):
    """The one aggregated dataset a figure reads."""
    name = FIGURE_READS.get(wildcards.fig, "timeseries")
    return {name: f"results/{wildcards.study}/{name}.nc"}


def failed_points(spec):
    """["point: step S, particle P: reason", ...] for every run file of a study on disk that
    is a failure record (a run that stopped with a model error)."""
    import netCDF4

    out = []
    for point in spec.own_points():
        path = spec.run_file(point)
        if os.path.exists(path):
            with netCDF4.Dataset(path) as nc:
                if int(getattr(nc, "failed", 0)):
                    out.append(f"{point}: step {nc.error_step}, particle {nc.error_particle}: {nc.error}")
    return out


def warn_failed_points():
    """At the end of a successful run: name every failed point of every study it touched,
    loudly, on stderr."""
    if FROM_DATASETS:
        return
    for name, spec in _LOADED.items():
        failed = failed_points(spec)
        if not failed:
            continue
        bar = "=" * 72
        print(f"{bar}\nWARNING: {len(failed)} of {len(spec.points)} runs of study {name} FAILED (model error);"
              f"\nthey are NaN in the datasets (`failed` = 1) and left out of the figures:", file=sys.stderr)
        for line in failed:
            print(f"  {line}", file=sys.stderr)
        print(f"logs: {spec.results}/logs/simulate/; rerun a point after changing the config "
              f"(docs/pipeline.md, \"When something fails\")\n{bar}", file=sys.stderr)


# ---- the inputs and targets of the rules that need a study's spec ----

def continued_run(wildcards):
    """{"continues": the run file this run continues}, or nothing."""
    path = study(wildcards.study).continues.get(wildcards.point)
    return {"continues": path} if path else {}


def final_state_runs(spec):
    """The run files Fig. 3 may show, best first."""
    return [spec.run_file(p) for p in spec.final_state_points()]


def bench_options():
    b = MAIN.settings["bench"]
    opts = f"--backend {b['backend']} --steps {b['steps']} --repeats {b['repeats']}"
    return opts + (f" --precision {b['precision']}" if b["precision"] else "")


def accuracy_file(case, variant):
    from studies.accuracy_spec import point

    return study("accuracy").run_file(point(case, variant))


def accuracy_figure_input(wildcards):
    """The one table or dataset a figure reads."""
    if wildcards.accfig == "solvers":
        return {"solvers": "results/accuracy/solvers.csv"}
    if wildcards.accfig == "pareto":
        return {"table": "results/accuracy/table.csv"}
    return {"collected": "results/accuracy/accuracy.nc"}


SENS_SUMMARY = ("table.csv", "table.md", "exponents.csv", "exponents.md", "stability.csv")


def sensitivity_parts():
    """The sub-studies whose summaries the report reads (the search part apart)."""
    from studies.sensitivity_spec import knob_parameters

    return list(knob_parameters(study("sensitivity")))


def sensitivity_targets(wildcards):
    from studies.sensitivity_spec import figure_parameters

    spec = study("sensitivity")
    figures = [f"results/sensitivity/figures/{k}.{ext}" for k in figure_parameters(spec) for ext in ("png", "pdf", "txt")]
    return ([f"results/sensitivity/{part}/summary.nc" for part in sensitivity_parts()]
            + [f"results/sensitivity/{name}" for name in SENS_SUMMARY] + figures)


def reproduction_grids():
    return list(study("reproduction").parts)


def reproduction_roles():
    """{grid: role} of the reproduction grids (config `role`; extension for a grid with
    `min_strain`, else claims): how the verdict reads each."""
    return {g: grid.get("role") or ("extension" if grid.get("min_strain") else "claims")
            for g, grid in study("reproduction").settings["grids"].items()}


def reproduction_extensions():
    """The grids reported beside the verdict's claims (every role but claims)."""
    return [g for g, role in reproduction_roles().items() if role != "claims"]


def reproduction_targets(wildcards):
    spec = study("reproduction")
    files = ["results/reproduction/REPRODUCTION.md", "results/reproduction/verdict.csv"]
    for grid in spec.parts.values():  # in the config's order: the longest grid last
        files += figure_files(grid)
    return files


# ---- validate the main study, then expand it (all before any job) ----
_RAW_CONFIG = copy.deepcopy(config)
CONFIG = frozen_config(config)
STUDY = CONFIG["study"]
RESULTS = f"results/{STUDY}"
FROM_DATASETS = CONFIG["from_datasets"]
MAIN = study(STUDY)

# A study's name holds no "~" and every component of a point is key~value, so
# results/<study>/runs/<point>/run.nc splits one way. Studies: the main one and
# the side studies' (their names start with the side study's).
wildcard_constraints:
    study=study_pattern(STUDY, catalog.FAMILIES),
    point=POINT_PATTERN,
    fig="|".join(PAPER_FIGURES),
    N=r"\d+",
