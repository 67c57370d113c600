"""dm2tools' source against its own rules, read with ``ast`` (no run needed): every module
imports, no import cycle, public APIs of scipy and MDAnalysis only."""

import ast
import importlib
from pathlib import Path

import pytest

import dm2tools

PACKAGE = Path(dm2tools.__file__).resolve().parent


def modules():
    """{module name: source path} of every dm2tools module."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def parsed():
    return {name: ast.parse(path.read_text(), str(path)) for name, path in modules().items()}


def imported_modules(name, tree, known):
    """The dm2tools modules that module ``name`` imports anywhere (top level or inside a
    function: a cycle through a function-level import is still a cycle)."""
    package = name if (PACKAGE.parent / name.replace(".", "/") / "__init__.py").is_file() \
        else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # "from . import figures" imports the module dm2tools.figures
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod
                       for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def import_graph():
    trees = parsed()
    known = set(trees)
    return {name: imported_modules(name, tree, known) for name, tree in trees.items()}


def cycles(graph):
    """The import cycles of ``graph`` ({module: imported modules}), each as a path."""
    found, state, stack = [], {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            # a package's __init__ importing nothing of its modules is not an edge back
            if state.get(nxt) == "open":
                found.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node)
    return found


def test_every_module_imports():
    for name in modules():
        if not name.endswith("__main__"):          # importing it runs the dm2 command
            importlib.import_module(name)


def test_no_import_cycle():
    graph = import_graph()
    assert "dm2tools.cli" in graph and "dm2tools.campaign" in graph["dm2tools.cli"]
    found = cycles(graph)
    assert not found, "import cycles: " + "; ".join(" -> ".join(c) for c in found)


def test_the_cycle_check_finds_a_cycle():
    """The check itself: campaign -> pipeline and a (function-level) pipeline -> campaign
    would be a cycle."""
    graph = import_graph()
    graph["dm2tools.pipeline"] = graph["dm2tools.pipeline"] | {"dm2tools.campaign"}
    assert any("dm2tools.campaign" in c and "dm2tools.pipeline" in c for c in cycles(graph))
    tree = ast.parse("def f():\n    from .cli import main\n")
    assert "dm2tools.cli" in imported_modules("dm2tools.campaign", tree, set(graph))


def mdanalysis_private_attributes():
    """The private attributes MDAnalysis's AnalysisBase keeps on itself (``self._x = ...`` in
    MDAnalysis/analysis/base.py: ``_trajectory``, ``_ts``, ``_frame_index``,
    ``_sliced_trajectory``, ...), read from its source."""
    import MDAnalysis.analysis.base as mda_base

    tree = ast.parse(Path(mda_base.__file__).read_text())
    names = {node.attr for node in ast.walk(tree)
             if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
             and node.value.id == "self" and node.attr.startswith("_")
             and not node.attr.startswith("__")
             and isinstance(node.ctx, ast.Store)}
    assert {"_ts", "_frame_index", "_sliced_trajectory", "_trajectory"} <= names
    return names


def private_api_uses(trees, mda_private):
    """(module, line, what) of every use of a private API of another package: an import of a
    private module or name of scipy or MDAnalysis (``scipy.optimize._minpack``), an attribute
    of MDAnalysis's AnalysisBase state (``x._ts``), a private attribute set on another object
    (``a._ts = ...``, ``traj._cache = ...``)."""
    out = []
    for name, tree in trees.items():
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                mods = ([a.name for a in node.names] if isinstance(node, ast.Import)
                        else [node.module or ""] + [f"{node.module}.{a.name}"
                                                    for a in node.names])
                for mod in mods:
                    parts = mod.split(".")
                    if parts[0] in ("scipy", "MDAnalysis") and any(
                            p.startswith("_") and not p.startswith("__") for p in parts):
                        out.append((name, node.lineno, f"import of {mod}"))
            elif isinstance(node, ast.Attribute):
                if node.attr in mda_private:
                    out.append((name, node.lineno, f"MDAnalysis's private .{node.attr}"))
                elif node.attr == "_minpack":
                    out.append((name, node.lineno, "scipy's private _minpack"))
                owner = node.value
                if (isinstance(node.ctx, ast.Store) and node.attr.startswith("_")
                        and not node.attr.startswith("__")
                        and not (isinstance(owner, ast.Name) and owner.id in ("self", "cls"))):
                    out.append((name, node.lineno, f"sets .{node.attr} on another object"))
            elif isinstance(node, ast.Name) and node.id == "_minpack":
                out.append((name, node.lineno, "scipy's private _minpack"))
    return out


def test_public_apis_of_scipy_and_mdanalysis_only():
    found = private_api_uses(parsed(), mdanalysis_private_attributes())
    assert not found, "\n".join(f"{m}:{line}: {what}" for m, line, what in found)


@pytest.mark.parametrize("source, what", [
    ("from scipy.optimize import _minpack\n", "import of scipy.optimize._minpack"),
    ("import scipy.optimize._minpack as m\n", "import of scipy.optimize._minpack"),
    ("x = scipy.optimize._minpack._lmder\n", "_minpack"),
    ("def f(a, b):\n    a._ts = b._ts\n", "._ts"),
    ("def f(a):\n    return a._frame_index\n", "._frame_index"),
    ("def f(a, t):\n    a._sliced_trajectory = t\n", "._sliced_trajectory"),
    ("def f(traj):\n    traj._dm2_steps = 1\n", "sets ._dm2_steps on another object"),
])
def test_the_private_api_check_finds(source, what):
    found = private_api_uses({"m": ast.parse(source)}, mdanalysis_private_attributes())
    assert any(what in text for _, _, text in found), found
