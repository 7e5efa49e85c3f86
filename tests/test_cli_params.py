"""The packaged command line: `simcore --version`, `simcore params` and its
table checked against the validator, the console script and the extras."""

import importlib.metadata
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import simcore
from simcore.paramtable import RANGES, UNITS, range_text, rows
from simcore.params import SPEC, ConfigError, make_params

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())
NUMERIC = [k for k, v in SPEC.items() if not isinstance(v[1], tuple)]


def simcore_cli(*args):
    return subprocess.run([sys.executable, "-m", "simcore", *args], capture_output=True, text=True, timeout=120)


def test_version():
    res = simcore_cli("--version")
    assert res.returncode == 0 and res.stdout.strip() == f"simcore {simcore.__version__}"
    assert PYPROJECT["project"]["version"] == simcore.__version__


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
    assert lines[0].split() == ["key", "default", "units", "allowed", "meaning"]
    listed = {line.split()[0]: line for line in lines[1:len(SPEC) + 1]}
    assert list(listed) == list(SPEC)
    for key, (default, kind, _, meaning) in SPEC.items():
        assert meaning in listed[key], key
        shown = listed[key].split()[1]
        if isinstance(default, float):
            assert math.isclose(float(shown), default, rel_tol=1e-9), key
        else:
            assert shown == str(default), key
    md = simcore_cli("params", "--markdown").stdout.splitlines()
    assert md[0] == "| key | default | units | allowed | meaning |"
    assert sum(line.startswith("| `") for line in md) == len(SPEC)


def test_every_numeric_key_has_units_and_a_range():
    assert set(UNITS) == set(NUMERIC) and set(RANGES) == set(NUMERIC)
    assert range_text("dipole_model") == "mutual | fixed"
    assert range_text("N") == "integer in [2, ∞)" and range_text("phi") == "(0, 0.6)"
    assert range_text("repulsion_cutoff") == "{0} ∪ (2, ∞)"
    assert [r[0] for r in rows()] == list(SPEC)


def _inside(key, value):
    return any((lo < value or (lo_in and value == lo)) and (value < hi or (hi_in and value == hi))
               for lo, lo_in, hi, hi_in in RANGES[key])


@pytest.mark.parametrize("key", NUMERIC)
def test_range_agrees_with_the_validator(key):
    """The stated range, probed at and beside each end point, against SPEC's check."""
    kind, check = SPEC[key][1], SPEC[key][2]
    probes = set()
    for lo, _, hi, _ in RANGES[key]:
        for end in (lo, hi):
            if math.isfinite(end):
                step = 1 if kind == "int" else max(abs(end), 1.0) * 1e-9
                probes.update((end - step, end, end + step))
        probes.add(lo + 1 if not math.isfinite(hi) else (lo + hi) / 2)
    probes.add(1e12)
    for v in sorted(probes):
        v = int(v) if kind == "int" else float(v)
        assert bool(check(v)) == _inside(key, v), (key, v)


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
