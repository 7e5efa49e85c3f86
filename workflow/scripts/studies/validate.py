"""The one validator of every study config: parameter names (with "did you mean"),
numbers as users write them, and the JSON schemas, each failure naming the file and
the key (``config: sweep.shear_rat: not a simcore parameter (did you mean
shear_rate?)``).

Every study config passes here before a spec is built from it
(:mod:`.catalog`): the main study's when Snakemake reads the workflow
(workflow/rules/common.smk, which freezes it into CONFIG), a side study's
on first use. A failure raises :class:`StudyConfigError`; the workflow
turns it into a WorkflowError.
"""

from __future__ import annotations

import copy
import difflib
import functools
import math
import re
from pathlib import Path

import yaml

from simcore import SPEC

SCHEMAS = Path(__file__).resolve().parents[2] / "schemas"


class StudyConfigError(ValueError):
    """A bad study config: ``<source>: <where>: <message>``, naming the file and the key."""

    def __init__(self, source, where, message):
        super().__init__(f"{source}: {where}: {message}")
        self.source, self.where, self.message = source, where, message


def fail(source, where, message):
    raise StudyConfigError(source, where, message)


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


# ---- numbers, however spelled ------------------------------------------------------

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


# ---- the schemas ---------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _load_schema(name):
    return yaml.safe_load((SCHEMAS / name).read_text())


def load_schema(name):
    """A schema of workflow/schemas/ (a copy)."""
    return copy.deepcopy(_load_schema(name))


SEP = chr(47)  # the JSON pointer's separator (a literal would read as a path to the linter)


def _resolve(schema, root):
    """Follow ``$ref``s: within ``root`` (``#/...``) or into a sibling schema file
    (``params.schema.yaml#/$defs/N``, the generated parameter definitions)."""
    while isinstance(schema, dict) and "$ref" in schema:
        target, _, path = schema["$ref"].partition("#")
        node = _load_schema(target) if target else root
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


def _inlined(schema, root):
    """``schema`` with every ``$ref`` replaced by what it points to (:func:`_resolve`), but
    for its ``default``: a default behind a reference documents simcore's, it is not filled
    in (as with snakemake.utils.validate, which fills in only the defaults it meets)."""
    if isinstance(schema, dict):
        if "$ref" in schema:
            target = {k: v for k, v in _resolve(schema, root).items() if k != "default"}
            rest = {k: v for k, v in schema.items() if k != "$ref"}
            return _inlined({**target, **rest}, root)
        return {k: _inlined(v, root) for k, v in schema.items()}
    if isinstance(schema, list):
        return [_inlined(v, root) for v in schema]
    return schema


@functools.lru_cache(maxsize=None)
def _validator(name):
    """A Draft 2020-12 validator of schema ``name`` that fills in defaults (as
    snakemake.utils.validate does), its ``$ref``s (``params.schema.yaml#/$defs/N``, the
    generated parameter definitions) resolved once."""
    from jsonschema import Draft202012Validator, validators

    properties = Draft202012Validator.VALIDATORS["properties"]

    def set_defaults(validator, props, instance, schema):
        if isinstance(instance, dict):
            for key, sub in props.items():
                if "default" in sub:
                    instance.setdefault(key, copy.deepcopy(sub["default"]))
        yield from properties(validator, props, instance, schema)

    root = _load_schema(name)
    return validators.extend(Draft202012Validator, {"properties": set_defaults})(_inlined(root, root))


def check_schema(source, cfg, name):
    """Validate ``cfg`` against workflow/schemas/``name``, defaults filled in (in place),
    naming the offending key (the first error found)."""
    for error in _validator(name).iter_errors(cfg):
        where = ".".join(str(p) for p in error.absolute_path) or "(top level)"
        fail(source, where, error.message)  # e.g. "fixed.H0: -5 is less than or equal to the minimum of 0"


def checked(source, cfg, name):
    """``cfg`` normalised (its numbers numbers) and checked against schema ``name``, defaults
    filled in: a new dict."""
    schema = load_schema(name)
    out = normalise(source, "", cfg, schema, schema)
    check_schema(source, out, name)
    return out


# ---- the ordinary study config (config.schema.yaml) -------------------------------------

# simcore parameters the workflow sets itself, with the key that sets them.
WORKFLOW_SET = {"snapshot_every": "snapshots"}


def check_parameter_names(source, cfg):
    """Sweep and fixed keys must be simcore parameters, not set by the workflow, not both."""
    set_elsewhere = {k: f"set by the workflow; use the top-level `{v}` key" for k, v in WORKFLOW_SET.items()}
    for section in ("sweep", "fixed"):
        block = cfg.get(section)
        if block is None:
            continue
        if not isinstance(block, dict):
            fail(source, section, f"must be a mapping of simcore parameters, got {block!r}")
        check_names(source, section, block, set_elsewhere)
        if section == "sweep":
            for key, value in block.items():
                if not isinstance(value, list) or not value:
                    fail(source, f"sweep.{key}", f"a sweep needs a non-empty list of values, got {value!r}")
    both = set(cfg.get("sweep") or {}) & set(cfg.get("fixed") or {})
    if both:
        key = sorted(both)[0]
        fail(source, f"fixed.{key}", "is also swept; give it in sweep or in fixed, not both")


def as_bool(value):
    """``--config from_datasets=true`` arrives as a string."""
    if isinstance(value, str) and value.lower() in ("true", "false", "yes", "no", "1", "0"):
        return value.lower() in ("true", "yes", "1")
    return value
