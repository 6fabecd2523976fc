"""The architecture rules of the project, checked on the source with ``ast``.

* No import cycle between nuslice modules, counting imports inside functions too.
* Imports point down the layer order only (``LAYERS``): a module may import its own
  layer and the layers below it, never one above.
* A function-local import is for a heavy optional third-party dependency only
  (``LAZY_OK``): never a nuslice module (that would hide a cycle or an upward import)
  and never numpy or the standard library.
* No function over 80 lines of code (its docstring aside), no module over 500 lines.

The figures are the same as ``python3 ../shared/tools/architecture.py`` prints.
"""

from __future__ import annotations

import ast
import sys
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
ROOT = SRC / "nuslice"

#: The layers, lowest first; a module's layer is its first package name below ``nuslice``.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("tolerances", "errors", "defaults", "parallel"),
    ("geometry",),
    ("directions", "limits"),
    ("slicing",),
    ("strategies",),
    ("paths",),
    ("io", "examples"),  # the built-in example parts are an input source, like a mesh file
    ("metrics",),
    ("decompose",),  # split planes found by measuring slicings (the metrics judge them)
    ("viz",),
    ("api", ""),  # "" is the package itself (nuslice/__init__.py), the public facade
    ("cli", "__main__"),
)
RANK = {name: i for i, names in enumerate(LAYERS) for name in names}

#: Third-party packages a function may import lazily (heavy, optional, or slow to import).
LAZY_OK = {"matplotlib", "plotly", "OCP", "rhino3dm", "trimesh", "scipy", "shapely", "manifold3d", "rich", "lxml", "networkx", "mpl_toolkits"}  # mpl_toolkits: matplotlib's 3-D axes

MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 500


def _modules() -> dict[str, Path]:
    mods = {}
    for p in sorted(ROOT.rglob("*.py")):
        name = ".".join(p.relative_to(SRC).with_suffix("").parts)
        mods[name.removesuffix(".__init__")] = p
    return mods


MODULES = _modules()


def _targets(module: str, node: ast.AST) -> list[str]:
    """The nuslice modules an import statement loads (``from . import x`` may load submodule ``x``)."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        if node.level:
            pkg = module.split(".")
            if MODULES[module].name != "__init__.py":
                pkg = pkg[:-1]
            pkg = pkg[: len(pkg) - (node.level - 1)]
            base = ".".join(pkg + ([node.module] if node.module else []))
        else:
            base = node.module or ""
        names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
    out = []
    for name in names:
        while name and name not in MODULES:
            name = name.rpartition(".")[0]
        if name and name != module:
            out.append(name)
    return out


def _scan():
    """``(graph, local_imports, long_functions)`` of the source tree."""
    graph: dict[str, set[str]] = defaultdict(set)
    local: list[str] = []
    long_functions: list[str] = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        top = {id(n) for n in tree.body} | {id(n) for s in tree.body if isinstance(s, (ast.If, ast.Try)) for n in ast.walk(s)}
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                targets = _targets(module, node)
                graph[module].update(targets)
                if id(node) not in top:
                    first = (node.names[0].name if isinstance(node, ast.Import) else node.module or "").split(".")[0]
                    if targets or getattr(node, "level", 0) or first not in LAZY_OK:
                        local.append(f"{path.relative_to(SRC)}:{node.lineno} {ast.unparse(node)}")
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                body = node.body
                if len(body) > 1 and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
                    body = body[1:]  # the docstring is not code
                n = node.end_lineno - body[0].lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long_functions.append(f"{path.relative_to(SRC)}:{node.lineno} {node.name} ({n} lines)")
    return graph, local, long_functions


GRAPH, LOCAL, LONG_FUNCTIONS = _scan()


def _cycles(graph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10_000))
    try:
        for v in sorted(MODULES):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return out


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_the_graph_is_not_empty():
    # the scan sees the modules and their imports (a broken scan would pass everything)
    assert len(MODULES) > 40
    assert "nuslice.geometry.mesh" in GRAPH["nuslice.slicing.engine"]
    assert "nuslice.slicing.result" in GRAPH["nuslice.io.layers_file"]


def test_every_package_has_a_layer():
    unknown = sorted({_layer(m) for m in MODULES} - set(RANK))
    assert not unknown, f"give these packages a place in LAYERS: {unknown}"


def test_no_import_cycles():
    cycles = _cycles(GRAPH)
    assert not cycles, "import cycles: " + " | ".join(" -> ".join(c) for c in cycles)


def test_imports_point_down_the_layers():
    up = [
        f"{m} ({_layer(m) or 'nuslice'}) imports {t} ({_layer(t) or 'nuslice'})"
        for m, targets in sorted(GRAPH.items())
        for t in sorted(targets)
        if RANK[_layer(t)] > RANK[_layer(m)]
    ]
    assert not up, "imports pointing up the layer order:\n" + "\n".join(up)


def test_local_imports_only_for_heavy_optional_dependencies():
    assert not LOCAL, "function-local imports (allowed only for " + ", ".join(sorted(LAZY_OK)) + "):\n" + "\n".join(LOCAL)


def test_no_long_functions():
    assert not LONG_FUNCTIONS, "functions over 80 lines of code:\n" + "\n".join(LONG_FUNCTIONS)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_long_modules(module):
    n = len(MODULES[module].read_text(encoding="utf-8").splitlines())
    assert n <= MAX_MODULE_LINES, f"{MODULES[module].relative_to(SRC)} has {n} lines (at most {MAX_MODULE_LINES}): split it by job"


def test_the_checks_catch_what_they_must():
    # the cycle finder and the layer rule on a made-up graph
    g = {m: set() for m in MODULES}
    g["nuslice.geometry.mesh"] = {"nuslice.viz.view3d"}
    g["nuslice.viz.view3d"] = {"nuslice.geometry.mesh"}
    assert _cycles(g) == [["nuslice.geometry.mesh", "nuslice.viz.view3d"]]
    assert RANK[_layer("nuslice.viz.view3d")] > RANK[_layer("nuslice.geometry.mesh")]
