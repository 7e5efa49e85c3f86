"""The import graphs of simcore and of the study code (workflow/scripts/studies): no
cycles, and simcore's backend interface imports no backend.

A static check (the imports read from the source with ast, nothing
imported), so that it sees the imports inside functions too: a cycle hidden
behind a function-level import still ties modules together (the interface
module used to import both backends, which both import it; the paper's
figures and the topology figures used to import each other).
"""

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PACKAGE = REPO / "simcore"
STUDIES = REPO / "workflow" / "scripts" / "studies"


def modules(package=PACKAGE):
    """{dotted name: (path, is_package)} of every module of a package (simcore by default)."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    return out


def _resolve(module, is_pkg, level, name):
    base = module.split(".") if is_pkg else module.split(".")[:-1]
    base = base[: len(base) - (level - 1)] if level > 1 else base
    return ".".join(base + ([name] if name else []))


def import_graph(top_level_only, package=PACKAGE):
    """{module: set of the package's modules it imports}; ``top_level_only``: skip imports
    inside functions and classes (what runs when the module is imported)."""
    mods = modules(package)
    top = package.name
    graph = {}
    for name, (path, is_pkg) in mods.items():
        tree = ast.parse(path.read_text())
        nodes = tree.body if top_level_only else list(ast.walk(tree))
        if top_level_only:  # module level, including if/try blocks
            stack, nodes = list(tree.body), []
            while stack:
                node = stack.pop()
                nodes.append(node)
                if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    stack.extend(ast.iter_child_nodes(node))
        deps = set()
        for node in nodes:
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.split(".")[0] == top)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    target = _resolve(name, is_pkg, node.level, node.module)
                elif (node.module or "").split(".")[0] == top:
                    target = node.module
                else:
                    continue
                for a in node.names:
                    sub = f"{target}.{a.name}"
                    deps.add(sub if sub in mods else target)
        graph[name] = {d for d in deps if d in mods and d != name}
    return graph


def cycles(graph):
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_helpers_find_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [{"a", "b", "c"}]
    assert cycles({"a": {"b"}, "b": set()}) == []
    assert _resolve("simcore.backends.cpu.backend", False, 2, "interface") == "simcore.backends.interface"
    assert _resolve("simcore.backends.cuda", True, 1, "kernels") == "simcore.backends.cuda.kernels"


def test_no_import_cycle_at_import_time():
    assert cycles(import_graph(top_level_only=True)) == []


def test_no_import_cycle_with_every_import():
    # imports inside functions too: a cycle behind a function-level import still ties modules together
    assert cycles(import_graph(top_level_only=False)) == []


def test_the_interface_and_the_registry_are_in_no_cycle():
    graph = import_graph(top_level_only=False)
    assert not any(m.startswith(("simcore.backends.cpu", "simcore.backends.cuda")) for m in graph["simcore.backends.interface"])
    assert graph["simcore.backends.interface"] <= {"simcore.model.params"}
    for comp in cycles(graph):
        assert not comp & {"simcore.backends.interface", "simcore.backends"}, comp
    assert "simcore.backends" not in graph["simcore.backends.cpu.backend"] | graph["simcore.backends.cuda.backend"]


def test_the_study_code_has_no_import_cycle():
    graph = import_graph(top_level_only=False, package=STUDIES)
    assert {"studies.figures", "studies.paper_figures", "studies.topology_figures", "studies.plotkit"} <= set(graph)
    assert cycles(graph) == []
    # the figure registry names both figure modules; they share the plotting kit, not each other
    assert {"studies.paper_figures", "studies.topology_figures"} <= graph["studies.figures"]
    for name in ("studies.paper_figures", "studies.topology_figures"):
        assert "studies.plotkit" in graph[name]
        assert not graph[name] & {"studies.paper_figures", "studies.topology_figures", "studies.figures"}
    # the specs know nothing of plotting or of the studies' computations
    for name in ("studies.spec", "studies.validate", "studies.catalog"):
        assert graph[name] <= {"studies.spec", "studies.validate", "studies.accuracy_spec", "studies.stability_spec",
                               "studies.sensitivity_spec", "studies.reproduction_spec"}, name


def test_the_study_graph_sees_the_old_cycle(tmp_path):
    pkg = tmp_path / "studies"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from .b import g\n")
    (pkg / "b.py").write_text("from .a import f\n")
    assert cycles(import_graph(top_level_only=False, package=pkg)) == [{"studies.a", "studies.b"}]
    assert cycles(import_graph(top_level_only=True, package=pkg)) == []
