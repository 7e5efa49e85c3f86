"""The packaged command line: `simcore --version`, `simcore params` and the
parameter registry behind it (the table, the generated schema), the console
script and the extras."""

import importlib.metadata
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import simcore
from simcore.model.paramtable import range_text, rows, schema_text
from simcore.model.params import GROUPS, SPEC, ConfigError, parameter_group, make_params

REPO = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())
NUMERIC = [k for k, v in SPEC.items() if not isinstance(v.kind, tuple)]


def simcore_cli(*args):
    return subprocess.run([sys.executable, "-m", "simcore", *args], capture_output=True, text=True, timeout=120)


def test_version():
    res = simcore_cli("--version")
    assert res.returncode == 0 and res.stdout.strip() == f"simcore {simcore.__version__}"
    assert PYPROJECT["project"]["dynamic"] == ["version"]  # from simcore/_version.py
    assert importlib.metadata.version("simcore") == simcore.__version__


def test_console_script_is_the_module_entry_point():
    target = PYPROJECT["project"]["scripts"]["simcore"]
    ep = importlib.metadata.EntryPoint("simcore", target, "console_scripts")
    from simcore.cli import main

    assert ep.load() is main  # what the installed `simcore` wrapper calls with sys.exit(main())
    code = f"import sys; sys.argv = ['simcore', '--version']; from {ep.module} import {ep.attr}; sys.exit({ep.attr}())"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and res.stdout.strip() == f"simcore {simcore.__version__}"


def test_params_lists_every_key():
    res = simcore_cli("params")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].split() == ["key", "default", "units", "group", "allowed", "meaning"]
    listed = {line.split()[0]: line for line in lines[1:len(SPEC) + 1]}
    assert list(listed) == list(SPEC)
    for key, prm in SPEC.items():
        default = prm.default
        assert prm.doc in listed[key] and f" {prm.group} " in listed[key], key
        shown = listed[key].split()[1]
        if isinstance(default, float):
            assert math.isclose(float(shown), default, rel_tol=1e-9), key
        else:
            assert shown == str(default), key
    md = simcore_cli("params", "--markdown").stdout.splitlines()
    assert md[0] == "| key | default | units | group | allowed | meaning |"
    assert sum(line.startswith("| `") for line in md) == len(SPEC)


def test_every_key_has_units_a_group_and_its_values():
    for key, prm in SPEC.items():
        assert prm.name == key and prm.units and prm.group in GROUPS and prm.doc, key
        assert prm.check(prm.default), key  # the default is allowed
        if key in NUMERIC:
            assert prm.ranges, key
        else:
            assert prm.units == "–" and prm.default in prm.kind, key
    assert range_text("dipole_model") == "mutual | fixed"
    assert range_text("N") == "integer in [2, ∞)" and range_text("phi") == "(0, 0.6)"
    assert range_text("repulsion_cutoff") == "{0} ∪ (2, ∞)"
    assert [r[0] for r in rows()] == list(SPEC)
    assert set(parameter_group("physics")) >= {"N", "phi", "H0", "shear_rate", "k_rep", "cutoff", "repulsion_Q"}
    assert sum(len(parameter_group(g)) for g in GROUPS) == len(SPEC)
    assert SPEC["cutoff"].label() == "cutoff [a]" and SPEC["N"].label() == "N"
    assert SPEC["H0"].label() == "H0 [A/m]" and SPEC["dipole_model"].label() == "dipole_model"


def test_the_generated_schema_is_current():
    """workflow/schemas/params.schema.yaml is `simcore params --schema`: regenerate it after a
    change of the registry."""
    committed = (REPO / "workflow" / "schemas" / "params.schema.yaml").read_text()
    assert committed == schema_text(), "run: python -m simcore params --schema > workflow/schemas/params.schema.yaml"
    res = simcore_cli("params", "--schema")
    assert res.returncode == 0 and res.stdout == committed


@pytest.mark.parametrize("key", NUMERIC)
def test_make_params_refuses_just_outside_each_bound(key):
    """At and beside every finite bound of the registry's ranges, make_params refuses exactly
    the values outside them as out of range, naming the key (a value inside may still
    fail a joint condition, such as the box size, but never as out of range)."""
    prm = SPEC[key]
    for lo, lo_in, hi, hi_in in prm.ranges:
        for end, inside in ((lo, lo_in), (hi, hi_in)):
            if not math.isfinite(end):
                continue
            step = 1 if prm.kind == "int" else max(abs(end), 1.0) * 1e-9
            beyond = end - step if end == lo else end + step
            for v, ok in ((end, inside), (beyond, prm.check(beyond))):
                v = int(v) if prm.kind == "int" else float(v)
                try:
                    make_params({key: v})
                    refused = ""
                except ConfigError as e:
                    refused = str(e)
                assert refused.startswith(f"{key}: out of range") == (not ok), (key, v, refused)


def test_a_value_outside_the_range_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match="^phi: out of range"):
        make_params(phi=0.6)
    with pytest.raises(ConfigError, match="^repulsion_cutoff: out of range"):
        make_params(repulsion_cutoff=1.5)


def test_cuda_extra_brings_the_cuda_libraries():
    extra = PYPROJECT["project"]["optional-dependencies"]["cuda"]
    assert any(r.startswith("numba-cuda[cu12]") for r in extra)
    assert 'pip install -e ".[cuda]"' in (REPO / "README.md").read_text()


def test_readme_and_license_fields():
    project = PYPROJECT["project"]
    assert project["readme"] == "README.md" and (REPO / "README.md").exists()
    assert project["license"] == {"text": "MIT"}
    assert (REPO / "LICENSE").read_text().startswith("MIT License")
