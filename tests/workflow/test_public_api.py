"""The workflow reaches simcore only through its public modules (workflow/scripts/studies/__init__.py):
an edit inside simcore's subpackages cannot break a study unless it changes one of these."""

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PUBLIC = {"simcore", "simcore.bench", "simcore.measure.analysis", "simcore.model.timescales",
          "simcore.runs.resources"}


def imported_modules(path):
    """The simcore modules a workflow file imports: [(line, dotted name)]. ``from simcore.measure
    import analysis`` imports simcore.measure.analysis; ``from simcore.files.io import cf_ready``,
    simcore.files.io."""
    text = path.read_text()
    found = []
    if path.suffix == ".py":
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                found += [(node.lineno, a.name) for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                subs = [f"{node.module}.{a.name}" for a in node.names]
                if node.module not in PUBLIC and all(m in PUBLIC for m in subs):
                    found += [(node.lineno, m) for m in subs]
                else:
                    found.append((node.lineno, node.module))
    else:  # a rule file: its Python lines
        pattern = re.compile(r"^\s*(?:from\s+(simcore[\w.]*)\s+import|import\s+(simcore[\w.]*))", re.M)
        found = [(text[:m.start()].count("\n") + 1, m.group(1) or m.group(2)) for m in pattern.finditer(text)]
    return sorted((n, m) for n, m in found if m == "simcore" or m.startswith("simcore."))


def test_the_workflow_imports_only_simcore_public_modules():
    files = sorted((REPO / "workflow").rglob("*.py")) + sorted((REPO / "workflow").rglob("*.smk"))
    files.append(REPO / "Snakefile")
    found = [(path, line, name) for path in files for line, name in imported_modules(path)]
    bad = [f"{path.relative_to(REPO)}:{line}: {name}" for path, line, name in found if name not in PUBLIC]
    assert not bad, "internal simcore modules imported by the workflow:\n" + "\n".join(bad)
    names = {name for _, _, name in found}
    assert {"simcore", "simcore.measure.analysis", "simcore.runs.resources"} <= names  # the scan sees them


def test_the_scan_finds_an_internal_import(tmp_path):
    py = tmp_path / "mod.py"
    py.write_text("import simcore\nfrom simcore.files.io import cf_ready\nfrom simcore.measure import analysis\n")
    smk = tmp_path / "rules.smk"
    smk.write_text("rule x:\n    run:\n        pass\nfrom simcore.backends.cpu import kernels\n")
    assert imported_modules(py) == [(1, "simcore"), (2, "simcore.files.io"), (3, "simcore.measure.analysis")]
    assert imported_modules(smk) == [(4, "simcore.backends.cpu")]
