# Config validation (the one validator of every study config), the sweep
# expansion and the lists of targets of the paper study.
#
# Everything here runs when Snakemake reads the workflow, before any job: a
# bad key or value stops the workflow with a message that names it.

import difflib
import itertools
import re
from pathlib import PurePosixPath

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from simcore import SPEC, ConfigError, make_params

# simcore parameters the workflow sets itself, with the key that sets them.
WORKFLOW_SET = {"snapshot_every": "snapshots"}
# Parameters that are always dimensions of the aggregated datasets, because
# the figures are organised by them (length 1 when fixed).
ALWAYS_DIMS = ("N", "shear_rate")
FIGURES = ("fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "topology", "chain_sizes")


# ---- the one validator of every study config ------------------------------------
# (the paper study below; accuracy.smk and stability.smk call the same functions)


def fail(source, where, message):
    """Stop the workflow: ``<source>: <where>: <message>``, naming the config file and key."""
    raise WorkflowError(f"{source}: {where}: {message}")


def did_you_mean(key, known):
    close = difflib.get_close_matches(str(key), list(known), n=1)
    return f" (did you mean {close[0]}?)" if close else ""


def check_names(source, where, block, set_elsewhere):
    """Every key of ``block`` is a simcore parameter; ``set_elsewhere``: {key: what sets it}."""
    for key in block:
        if key in set_elsewhere:
            fail(source, f"{where}.{key}", set_elsewhere[key])
        if key not in SPEC:
            fail(source, f"{where}.{key}", f"not a simcore parameter{did_you_mean(key, SPEC)}; known: {', '.join(SPEC)}")


def check_schema(source, cfg, schema):
    """Validate ``cfg`` against ``schema`` (a path relative to workflow/rules/, defaults filled
    in), naming the offending key."""
    import jsonschema

    try:
        validate(cfg, schema)
    except WorkflowError as e:
        cause = e.__context__  # snakemake raises from inside `except ValidationError`
        if not isinstance(cause, jsonschema.ValidationError):
            raise
        where = ".".join(str(p) for p in cause.absolute_path) or "(top level)"
        fail(source, where, cause.message)  # e.g. "fixed.H0: -5 is less than or equal to the minimum of 0"


def _fail(where, message):
    fail("config", where, message)


def _as_number(where, key, value):
    """YAML 1.1 reads 1.0e5 (no exponent sign) as a string: accept it as a number."""
    kind = SPEC[key].kind
    if kind in ("int", "float") and isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            _fail(where, f"must be a number, got {value!r}")
    return value


def _as_bool(value):
    # `--config from_datasets=true` arrives as a string.
    if isinstance(value, str) and value.lower() in ("true", "false", "yes", "no", "1", "0"):
        return value.lower() in ("true", "yes", "1")
    return value


def check_parameter_names(cfg):
    """Sweep and fixed keys must be simcore parameters, not set by the workflow, not both."""
    set_elsewhere = {k: f"set by the workflow; use the top-level `{v}` key" for k, v in WORKFLOW_SET.items()}
    for section in ("sweep", "fixed"):
        block = cfg.get(section)
        if block is None:
            continue
        if not isinstance(block, dict):
            _fail(section, f"must be a mapping of simcore parameters, got {block!r}")
        check_names("config", section, block, set_elsewhere)
        for key, value in block.items():
            where = f"{section}.{key}"
            if section == "sweep":
                if not isinstance(value, list) or not value:
                    _fail(where, f"a sweep needs a non-empty list of values, got {value!r}")
                block[key] = [_as_number(f"{where}[{i}]", key, v) for i, v in enumerate(value)]
            else:
                block[key] = _as_number(where, key, value)
    both = set(cfg.get("sweep") or {}) & set(cfg.get("fixed") or {})
    if both:
        key = sorted(both)[0]
        _fail(f"fixed.{key}", "is also swept; give it in sweep or in fixed, not both")


def format_value(value):
    """Directory form of a parameter value: 500.0 -> 500, 5e-08 -> 5e-08, contact -> contact."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return repr(value)
    return str(value)


def _typed(key, value):
    kind = SPEC[key].kind
    if kind == "int":
        return int(value)
    if kind == "float":
        return float(value)
    return value


def expand_sweep(cfg):
    """{point: {parameter: value}}: the Cartesian product of the sweep, in its key order.

    A point is the run's directory below runs/, e.g. ``N~10480/shear_rate~500``.
    """
    sweep = cfg["sweep"]
    points = {}
    for combo in itertools.product(*sweep.values()):
        coords = {k: _typed(k, v) for k, v in zip(sweep, combo)}
        parts = [f"{k}~{format_value(v)}" for k, v in coords.items()]
        name = PurePosixPath(*parts).as_posix() if parts else "single"
        if name in points:
            _fail(f"sweep.{list(sweep)[0]}", f"two runs share the directory {name}")
        points[name] = coords
    return points


def run_parameters(point):
    """The complete simcore configuration of one run (every parameter, simcore-validated).

    The backend is the study's when it names one, else the top-level `backend`
    (set by the profile; auto without one)."""
    merged = {"backend": config["backend"]}
    merged.update(config["fixed"])
    merged.update(POINTS[point])
    try:
        p = make_params(merged)
    except ConfigError as e:
        where = f"sweep.{e.key}" if e.key in config["sweep"] else f"fixed.{e.key}"
        _fail(where, f"{e} (run {point})")
    params = p.as_dict()
    snapshots = config["snapshots"]
    params["snapshot_every"] = p.n_steps if snapshots == "first_last" else int(snapshots)
    return params


def bench_options():
    b = config["bench"]
    opts = f"--backend {b['backend']} --steps {b['steps']} --repeats {b['repeats']}"
    return opts + (f" --precision {b['precision']}" if b["precision"] else "")


def dataset_dims():
    """Dimensions of the aggregated datasets: the sweep keys, then N and shear_rate if fixed."""
    return list(config["sweep"]) + [d for d in ALWAYS_DIMS if d not in config["sweep"]]


def coordinate_attrs():
    return {
        k: {"units": SPEC[k].units, "long_name": SPEC[k].doc}
        for k in dataset_dims()
    }


def fixed_parameters():
    """Parameters that are the same in every run (those not swept), as full values."""
    first = RUN_PARAMETERS[next(iter(POINTS))]
    return {k: v for k, v in first.items() if k not in config["sweep"]}


def study_N_values():
    return sorted({RUN_PARAMETERS[p]["N"] for p in POINTS})


def bench_N_values():
    return config["bench"]["N"] or study_N_values()


def final_state_points():
    """The runs Fig. 3 may show, best first: the largest N, the shear rate nearest
    500 1/s, the first of any other value. The first one that did not fail is shown."""
    def key(point):
        prm = RUN_PARAMETERS[point]
        order = [config["sweep"][k].index(POINTS[point][k]) for k in config["sweep"]
                 if k not in ALWAYS_DIMS]
        return (-prm["N"], abs(prm["shear_rate"] - 500.0), prm["shear_rate"], order)

    return sorted(POINTS, key=key)


def run_file(point):
    return f"{RESULTS}/runs/{point}/run.nc"


def trajectory_file(point):
    return f"{RESULTS}/runs/{point}/trajectory.nc"


def trajectory_files():
    """One AMBER trajectory per run (every run keeps snapshots: `snapshots` is never 0)."""
    return [trajectory_file(point) for point in POINTS]


def figure_files():
    return [f"{RESULTS}/figures/{fig}.{ext}" for fig in FIGURES for ext in ("png", "pdf", "txt")]


def table_files():
    return [f"{RESULTS}/table1.csv", f"{RESULTS}/table1.md"]


def figure_inputs(fig):
    """The one aggregated dataset a figure reads."""
    if fig == "fig3":
        return {"final_state": f"{RESULTS}/final_state.nc"}
    if fig in ("fig4", "fig6", "fig8"):
        return {"summary": f"{RESULTS}/summary.nc"}
    return {"timeseries": f"{RESULTS}/timeseries.nc"}


def failed_points():
    """["point: step S, particle P: reason", ...] for every run file of the study on
    disk that is a failure record (a run that stopped with a model error)."""
    import os

    import netCDF4

    out = []
    for point in POINTS:
        path = run_file(point)
        if os.path.exists(path):
            with netCDF4.Dataset(path) as nc:
                if int(getattr(nc, "failed", 0)):
                    out.append(f"{point}: step {nc.error_step}, particle {nc.error_particle}: {nc.error}")
    return out


def warn_failed_points():
    """At the end of a successful run: name every failed study point, loudly, on stderr."""
    import sys

    failed = [] if FROM_DATASETS else failed_points()
    if failed:
        bar = "=" * 72
        print(f"{bar}\nWARNING: {len(failed)} of {len(POINTS)} runs of study {STUDY} FAILED (model error);"
              f"\nthey are NaN in the datasets (`failed` = 1) and left out of the figures:", file=sys.stderr)
        for line in failed:
            print(f"  {line}", file=sys.stderr)
        print(f"logs: {RESULTS}/logs/simulate/; rerun a point after changing the config "
              f"(docs/pipeline.md, \"When something fails\")\n{bar}", file=sys.stderr)


def dataset_files():
    return [f"{RESULTS}/timeseries.nc", f"{RESULTS}/summary.nc", f"{RESULTS}/final_state.nc"]


# ---- validate, then expand (all before any job) ----
if not isinstance(config, dict):
    raise WorkflowError("config: the study config must be a mapping")
if "from_datasets" in config:
    config["from_datasets"] = _as_bool(config["from_datasets"])
check_parameter_names(config)
check_schema("config", config, "../schemas/config.schema.yaml")

STUDY = config["study"]
RESULTS = f"results/{STUDY}"
FROM_DATASETS = config["from_datasets"]
POINTS = expand_sweep(config)
RUN_PARAMETERS = {point: run_parameters(point) for point in POINTS}
for _n in config["bench"]["N"] or []:
    try:
        make_params({"N": _n})
    except ConfigError as _e:
        _fail("bench.N", str(_e))

wildcard_constraints:
    point="|".join(re.escape(p) for p in POINTS),
    fig="|".join(FIGURES),
    N=r"\d+",
