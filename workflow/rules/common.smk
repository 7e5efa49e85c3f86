# Config validation (the one validator of every study config), the sweep
# expansion and the lists of targets of the paper study.
#
# Everything here runs when Snakemake reads the workflow, before any job: a
# bad key or value stops the workflow with a message that names it. The
# Snakefile reads every config file before it includes this file; here the
# global config is validated, its numbers normalised, and the result frozen
# into CONFIG, which every rule, function and side-study module reads
# (never `config`: Snakemake puts the raw --configfile values back into it
# at every configfile line).

import copy
import difflib
import functools
import itertools
import math
import re
from pathlib import Path, PurePosixPath

import yaml

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from simcore import SPEC, ConfigError, make_params

# simcore parameters the workflow sets itself, with the key that sets them.
WORKFLOW_SET = {"snapshot_every": "snapshots"}
# Parameters that are always dimensions of the aggregated datasets, because
# the figures are organised by them (length 1 when fixed).
ALWAYS_DIMS = ("N", "shear_rate")
FIGURES = ("fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "profile", "topology", "chain_sizes")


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


# A decimal number as users write it: 50000, 5.0e4, 1e5, 5.0e+4, -1.5E-3, .5
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def spelled_number(text):
    """The number a string spells (an int for digits only), or None.

    YAML 1.1 (PyYAML) reads 5.0e4 and 1e5 (no sign in the exponent) as strings."""
    text = text.strip()
    if not NUMBER.fullmatch(text):
        return None
    return int(text) if text.lstrip("+-").isdigit() else float(text)


def as_number(source, where, value, kind):
    """``value`` as a finite number, or stop, naming the key.

    A string spelled as a decimal number is that number. Where ``kind`` is
    "int", a whole float is that int (N: 1e4); a "float" number stays as
    written (an int is a float's value already, and keeping it keeps rule
    params, and so Snakemake's rerun triggers, as they were)."""
    number = spelled_number(value) if isinstance(value, str) else value
    if isinstance(number, bool) or not isinstance(number, (int, float)):
        fail(source, where, f"must be a number, got {value!r}")
    if not math.isfinite(number):
        fail(source, where, f"must be a finite number, got {value!r}")
    if kind == "int":
        if number != int(number):
            fail(source, where, f"must be an integer, got {value!r}")
        return int(number)
    return number


def parameter_value(source, where, key, value):
    """A value of simcore parameter ``key``: a number where SPEC wants one (an int for
    an int parameter); a choice (dipole_model: mutual) or an unknown key is left to
    later checks."""
    kind = SPEC[key].kind if key in SPEC else None
    return as_number(source, where, value, kind) if kind in ("int", "float") else value


SEP = chr(47)  # the JSON pointer's separator (a literal would read as a path to the linter)


def _resolve(schema, root):
    """Follow ``$ref``s: within ``root`` (``#/...``) or into a sibling schema file
    (``params.schema.yaml#/$defs/N``, the generated parameter definitions)."""
    while isinstance(schema, dict) and "$ref" in schema:
        target, _, path = schema["$ref"].partition("#")
        node = load_schema(target) if target else root
        for part in filter(None, path.split(SEP)):
            node = node[part]
        schema = node
    return schema if isinstance(schema, dict) else {}


def _branches(schema, root):
    """The alternatives of a schema (its oneOf/anyOf branches, or itself), resolved."""
    alternatives = schema.get("oneOf") or schema.get("anyOf") or [schema]
    return [_resolve(s, root) for s in alternatives]


def _types(schema):
    t = schema.get("type", [])
    return set([t] if isinstance(t, str) else t)


def normalise(source, where, value, schema, root, key=None):
    """A copy of ``value`` with every number a number (``as_number``): in a slot the
    schema types as integer or number, as that (anything else refused, naming the
    key); in a slot left open to numbers and strings, as SPEC types simcore
    parameter ``key`` (the nearest mapping key), or, for any other key, a string
    spelled as a number as that number. ``where``: the key path so far, for messages."""
    branches = _branches(_resolve(schema, root), root)
    if isinstance(value, dict):
        for b in branches:
            if "object" in _types(b) or "properties" in b or "additionalProperties" in b:
                props, extra = b.get("properties", {}), b.get("additionalProperties")
                return {k: normalise(source, f"{where}.{k}" if where else str(k), v,
                                     props.get(k, extra if isinstance(extra, dict) else {}), root, k)
                        for k, v in value.items()}
        return copy.deepcopy(value)
    if isinstance(value, list):
        for b in branches:
            if "array" in _types(b) or "items" in b:
                return [normalise(source, f"{where}[{i}]", v, b.get("items", {}), root, key)
                        for i, v in enumerate(value)]
        return copy.deepcopy(value)
    if value is None or any(value == b.get("const") or value in b.get("enum", ()) for b in branches):
        return value
    types = set().union(*(_types(b) for b in branches))
    if "string" in types and types & {"number", "integer"}:  # a simcore parameter's slot
        if key in SPEC:
            return parameter_value(source, where, key, value)
        number = spelled_number(value) if isinstance(value, str) else None
        return value if number is None else number
    if "number" in types:
        return as_number(source, where, value, "float")
    if "integer" in types:
        return as_number(source, where, value, "int")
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
        if section == "sweep":
            for key, value in block.items():
                if not isinstance(value, list) or not value:
                    _fail(f"sweep.{key}", f"a sweep needs a non-empty list of values, got {value!r}")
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
    merged = {"backend": CONFIG["backend"]}
    merged.update(CONFIG["fixed"])
    merged.update(POINTS[point])
    try:
        p = make_params(merged)
    except ConfigError as e:
        where = f"sweep.{e.key}" if e.key in CONFIG["sweep"] else f"fixed.{e.key}"
        _fail(where, f"{e} (run {point})")
    params = p.as_dict()
    snapshots = CONFIG["snapshots"]
    params["snapshot_every"] = p.n_steps if snapshots == "first_last" else int(snapshots)
    return params


def bench_options():
    b = CONFIG["bench"]
    opts = f"--backend {b['backend']} --steps {b['steps']} --repeats {b['repeats']}"
    return opts + (f" --precision {b['precision']}" if b["precision"] else "")


def dataset_dims():
    """Dimensions of the aggregated datasets: the sweep keys, then N and shear_rate if fixed."""
    return list(CONFIG["sweep"]) + [d for d in ALWAYS_DIMS if d not in CONFIG["sweep"]]


def coordinate_attrs():
    return {
        k: {"units": SPEC[k].units, "long_name": SPEC[k].doc}
        for k in dataset_dims()
    }


def fixed_parameters():
    """Parameters that are the same in every run (those not swept), as full values."""
    first = RUN_PARAMETERS[next(iter(POINTS))]
    return {k: v for k, v in first.items() if k not in CONFIG["sweep"]}


def study_N_values():
    return sorted({RUN_PARAMETERS[p]["N"] for p in POINTS})


def bench_N_values():
    return CONFIG["bench"]["N"] or study_N_values()


def final_state_points():
    """The runs Fig. 3 may show, best first: the largest N, the shear rate nearest
    500 1/s, the first of any other value. The first one that did not fail is shown."""
    def key(point):
        prm = RUN_PARAMETERS[point]
        order = [CONFIG["sweep"][k].index(POINTS[point][k]) for k in CONFIG["sweep"]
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
    if fig in ("fig4", "fig6", "fig8", "profile"):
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


# ---- the one normalised, read-only copy of the config ------------------------------

# The side studies: their key in the config -> (config file, schema). The
# Snakefile reads each file; each keeps its keys under its study's name.
SIDE_STUDIES = {
    "accuracy": ("config/accuracy.yaml", "accuracy.schema.yaml"),
    "stability": ("config/stability.yaml", "stability.schema.yaml"),
    "sensitivity": ("config/sensitivity.yaml", "sensitivity.schema.yaml"),
}
SCHEMAS = Path(workflow.basedir) / "workflow" / "schemas"


class ReadOnlyDict(dict):
    """A dict that refuses changes. It copies and pickles (into a rule's script) as a
    plain dict, and its repr is a dict's, so that rule params compare as before."""

    def _refuse(self, *args, **kwargs):
        raise TypeError("CONFIG is read-only (common.smk); change a copy: dict(CONFIG[...])")

    __setitem__ = __delitem__ = __ior__ = clear = pop = popitem = setdefault = update = _refuse

    def __reduce__(self):
        return (dict, (dict(self),))


class ReadOnlyList(list):
    """A list that refuses changes; it copies and pickles as a plain list."""

    def _refuse(self, *args, **kwargs):
        raise TypeError("CONFIG is read-only (common.smk); change a copy: list(CONFIG[...])")

    __setitem__ = __delitem__ = __iadd__ = __imul__ = _refuse
    append = clear = extend = insert = pop = remove = reverse = sort = _refuse

    def __reduce__(self):
        return (list, (list(self),))


def read_only(value):
    if isinstance(value, dict):
        return ReadOnlyDict({k: read_only(v) for k, v in value.items()})
    if isinstance(value, list):
        return ReadOnlyList(read_only(v) for v in value)
    return value


@functools.lru_cache(maxsize=None)
def load_schema(name):
    return yaml.safe_load((SCHEMAS / name).read_text())


def _schema(name):
    return copy.deepcopy(load_schema(name))


def frozen_config(raw):
    """The global config validated, its numbers normalised (``normalise``) and its
    defaults filled in, as one read-only copy; ``raw`` is left as it is.

    The paper study's keys are checked against config.schema.yaml, each side
    study's (under its key) against its own schema, naming file and key."""
    if not isinstance(raw, dict):
        raise WorkflowError("config: the study config must be a mapping")
    cfg = copy.deepcopy(raw)
    if "from_datasets" in cfg:
        cfg["from_datasets"] = _as_bool(cfg["from_datasets"])
    check_parameter_names(cfg)
    schema = _schema("config.schema.yaml")
    cfg = normalise("config", "", cfg, schema, schema)
    check_schema("config", cfg, "../schemas/config.schema.yaml")
    for key, (path, name) in SIDE_STUDIES.items():
        if not isinstance(cfg.get(key), dict):
            fail(path, key, f"the {key} study's keys must sit under `{key}:`")
        source = f"{path}: {key}"
        schema = _schema(name)
        cfg[key] = normalise(source, "", cfg[key], schema, schema)
        check_schema(source, cfg[key], f"../schemas/{name}")
    return read_only(cfg)


def check_config_unchanged(raw):
    """At the end of the Snakefile: ``config`` is what CONFIG was made from."""
    if raw != _RAW_CONFIG:
        raise WorkflowError("config: changed after common.smk froze it into CONFIG; read every "
                            "config file (configfile:) in the Snakefile, before common.smk")


# ---- validate, then expand (all before any job) ----
_RAW_CONFIG = copy.deepcopy(config)
CONFIG = frozen_config(config)
STUDY = CONFIG["study"]
RESULTS = f"results/{STUDY}"
FROM_DATASETS = CONFIG["from_datasets"]
POINTS = expand_sweep(CONFIG)
RUN_PARAMETERS = {point: run_parameters(point) for point in POINTS}
for _n in CONFIG["bench"]["N"] or []:
    try:
        make_params({"N": _n})
    except ConfigError as _e:
        _fail("bench.N", str(_e))

wildcard_constraints:
    point="|".join(re.escape(p) for p in POINTS),
    fig="|".join(FIGURES),
    N=r"\d+",
