"""Honest dependencies: every third-party package that the code imports is
pinned in environment.txt, and workflow/envs/simcore.yaml pins the same.

Imports are read with ``ast`` from every .py file (and with a line pattern
from Snakefile and the .smk rule files) under simcore/, workflow/, bench/
and tests/; top-level names map to distributions with
``importlib.metadata.packages_distributions()``; the standard library is
``sys.stdlib_module_names``; the project's own modules are the .py files and
packages of the scanned folders.
"""

import ast
import importlib.metadata
import re
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
SCANNED = ("simcore", "workflow", "bench", "tests")
SMK_IMPORT = re.compile(r"^\s*(?:from|import)\s+([A-Za-z_]\w*)", re.M)


def canonical(name: str) -> str:
    """PEP 503 normal form of a distribution name."""
    return re.sub(r"[-_.]+", "-", name).lower()


def requirement_pins(lines) -> dict:
    """{canonical name: 'name==version'} of the pinned requirement lines."""
    pins = {}
    for line in lines:
        line = line.split("#", 1)[0].strip()
        if not line or line.startswith("-"):
            continue
        name = re.split(r"[=<>!~\[; ]", line, maxsplit=1)[0]
        pins[canonical(name)] = line
    return pins


def environment_pins() -> dict:
    return requirement_pins((REPO / "environment.txt").read_text().splitlines())


def imports_of(path: Path) -> set:
    """Top-level names imported by one file (absolute imports only)."""
    text = path.read_text()
    if path.suffix != ".py":
        return set(SMK_IMPORT.findall(text))
    names = set()
    for node in ast.walk(ast.parse(text, str(path))):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def local_modules(root: Path, folders) -> set:
    """Module names the project provides: .py stems and package folders (at any depth)."""
    names = {p.stem for f in folders for p in (root / f).rglob("*.py")}
    names.update(p.parent.name for f in folders for p in (root / f).rglob("__init__.py"))
    return names | set(folders)


def undeclared_imports(root: Path, folders, pins: dict) -> list:
    """(name, distributions, first importer) of every import environment pins do not cover."""
    importers = {}
    for folder in folders:
        for path in sorted((root / folder).rglob("*")):
            if path.suffix in (".py", ".smk") and "__pycache__" not in path.parts:
                for name in imports_of(path):
                    importers.setdefault(name, path.relative_to(root))
    if (root / "Snakefile").exists():
        for name in imports_of(root / "Snakefile"):
            importers.setdefault(name, Path("Snakefile"))
    local = local_modules(root, folders)
    dists = importlib.metadata.packages_distributions()
    bad = []
    for name, where in sorted(importers.items()):
        if name in sys.stdlib_module_names or name in local or name == "__future__":
            continue
        owners = dists.get(name, [])
        if not any(canonical(d) in pins for d in owners):
            bad.append((name, owners, str(where)))
    return bad


def test_every_third_party_import_is_pinned():
    bad = undeclared_imports(REPO, SCANNED, environment_pins())
    assert not bad, "imported but not in environment.txt: " + "; ".join(
        f"{name} (distribution {owners or 'not installed'}, imported by {where})" for name, owners, where in bad)


def test_the_checker_finds_an_undeclared_import(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "mod.py").write_text(
        "import os\nimport numpy as np\nfrom yaml import safe_load\nimport pandas\nfrom . import sibling\n"
        "import no_such_package_anywhere\nimport mod\n")
    (tmp_path / "pkg" / "rules.smk").write_text("from scipy.spatial import cKDTree\n")
    pins = requirement_pins(["numpy==2.4.6", "PyYAML==6.0.3  # comment", "-e ."])
    bad = undeclared_imports(tmp_path, ("pkg",), pins)
    assert [(name, where) for name, _, where in bad] == [
        ("no_such_package_anywhere", "pkg/mod.py"), ("pandas", "pkg/mod.py"), ("scipy", "pkg/rules.smk")]
    assert bad[1][1] == ["pandas"] and bad[0][1] == []


def test_every_pin_is_installed_at_its_version():
    for name, line in environment_pins().items():
        want = line.split("==", 1)[1]
        assert importlib.metadata.version(name) == want, line


def test_conda_env_mirrors_environment_txt():
    env = yaml.safe_load((REPO / "workflow" / "envs" / "simcore.yaml").read_text())
    pip = next(d["pip"] for d in env["dependencies"] if isinstance(d, dict))
    assert [p for p in pip if p.startswith("-")] == [], "simcore is installed by the post-deploy script"
    assert requirement_pins(pip) == environment_pins()
    assert "python=3.11" in env["dependencies"]
    deploy = (REPO / "workflow" / "envs" / "simcore.post-deploy.sh").read_text()
    assert "pip install --no-deps -e ." in deploy


# ---- simcore knows nothing of the workflow that drives it ------------------------------------

WORKFLOW_PATH = re.compile(r"""(?<![\w.])(config|results|workflow)/|join\(\s*["'](config|results|workflow)["']""")


def workflow_mentions(root: Path) -> list:
    """(file, line number, line) of every path into config/, results/ or workflow/ in a .py file under root."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for k, line in enumerate(path.read_text().splitlines(), 1):
            if WORKFLOW_PATH.search(line):
                found.append((str(path.relative_to(root.parent)), k, line.strip()))
    return found


def imports_outside(root: Path, folders) -> list:
    """(file, module) of every import under root of a module that lives in one of ``folders``."""
    theirs = local_modules(REPO, folders) - local_modules(REPO, ("simcore",))
    bad = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            bad += [(str(path.relative_to(root.parent)), n) for n in names if n.split(".")[0] in theirs]
    return bad


def test_simcore_mentions_no_workflow_path():
    found = workflow_mentions(REPO / "simcore")
    assert not found, "simcore names paths of the workflow: " + "; ".join(f"{f}:{k}: {line}" for f, k, line in found)


def test_simcore_imports_nothing_of_bench_or_workflow():
    bad = imports_outside(REPO / "simcore", ("bench", "workflow"))
    assert not bad, "simcore imports from bench/ or workflow/: " + "; ".join(f"{f}: {m}" for f, m in bad)


def test_the_workflow_scans_find_what_they_look_for(tmp_path):
    pkg = tmp_path / "simcore"
    pkg.mkdir()
    (pkg / "a.py").write_text('"""Reads results/quick/summary.nc."""\nPATH = os.path.join("config", "x.yaml")\n'
                              'ok = "my_results/ and run.results/ and resultsfile"\n')
    (pkg / "b.py").write_text("import gpu_check\nfrom studies.common import write_text\nimport numpy\n"
                              "from .testing import TOL\n")
    assert [(f, k) for f, k, _ in workflow_mentions(pkg)] == [("simcore/a.py", 1), ("simcore/a.py", 2)]
    assert imports_outside(pkg, ("bench", "workflow")) == [("simcore/b.py", "gpu_check"),
                                                           ("simcore/b.py", "studies.common")]
