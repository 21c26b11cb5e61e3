"""The package's layout: layers imported downward only, no import circle, modules of readable size.

The import graph is read from the source with :mod:`ast` (every ``import`` and ``from ...
import``, also inside functions; only those under ``if TYPE_CHECKING:`` are left out, since they
never run), so a lazy import inside a function counts like one at the top of a module.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "ecoacc"
MAX_MODULE_LINES = 600  # [lines] longer modules must say why in their docstring ("Size: ...")

# The paper's block diagram as layers, lowest first. A module may import its own package and the
# packages of lower layers only; the packages of one layer are independent rooms.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("ecoacc", "ecoacc.errors", "ecoacc.units", "ecoacc.choices", "ecoacc.io", "ecoacc.jit_cache",
     "ecoacc.progress", "ecoacc.blas_threads"),
    ("ecoacc.config",),
    ("ecoacc.models",),
    ("ecoacc.fuel", "ecoacc.plotting", "ecoacc.evaluation", "ecoacc.v2i"),
    ("ecoacc.planning", "ecoacc.control"),
    ("ecoacc.envs",),
    ("ecoacc.history",),
    ("ecoacc.sim",),
    ("ecoacc.baselines",),
    ("ecoacc.experiments",),
    ("ecoacc.reliability",),
    ("ecoacc.sil",),
    ("ecoacc.cli",),
    ("ecoacc.__main__",),
)


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _resolve(name: str) -> str | None:
    """The ecoacc module ``name`` refers to (a module, or the module defining a name)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imports(module: str) -> set[str]:
    tree = ast.parse(MODULES[module].read_text("utf-8"))
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    out: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "ecoacc":
                    out.add(_resolve(alias.name))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + [base]).strip(".")
            if base.split(".")[0] == "ecoacc":
                for alias in node.names:
                    out.add(_resolve(f"{base}.{alias.name}") or _resolve(base))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    out.discard(None)
    out.discard(module)
    return out


GRAPH = {m: _imports(m) for m in MODULES}


def _package(module: str) -> str:
    for layer in LAYERS:
        for pkg in layer:
            if module == pkg and pkg == "ecoacc":
                return pkg
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else module


def _rank(pkg: str) -> int:
    for i, layer in enumerate(LAYERS):
        if pkg in layer:
            return i
    raise AssertionError(f"package {pkg} is in no layer of test_architecture.LAYERS")


def _cycles() -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in GRAPH[v]:
            if w not in index:
                strong(w)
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

    for v in sorted(GRAPH):
        if v not in index:
            strong(v)
    return out


def test_the_graph_is_read():
    """The walker sees the imports it must see (guards the test itself)."""
    assert "ecoacc.control.mpc" in GRAPH["ecoacc.control.controller"]
    assert "ecoacc.envs.sumo.env" in GRAPH["ecoacc.envs.factory"]  # a lazy import in a function
    assert "ecoacc.planning.dp" not in GRAPH["ecoacc.plotting.timespace"]  # TYPE_CHECKING only
    assert len(MODULES) > 50


def test_no_import_circle():
    assert _cycles() == []


def test_layers_are_imported_downward_only():
    bad = []
    for module, targets in sorted(GRAPH.items()):
        own = _package(module)
        for target in sorted(targets):
            pkg = _package(target)
            if pkg != own and _rank(pkg) >= _rank(own):
                bad.append(f"{module} -> {target}")
    assert bad == [], "imports against the layering:\n" + "\n".join(bad)


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def test_no_reach_into_other_modules_private_names():
    """Neither ``from ecoacc.x import _name`` nor ``x._name`` on an imported ecoacc module."""
    bad = []
    for module, path in sorted(MODULES.items()):
        tree = ast.parse(path.read_text("utf-8"))
        module_aliases: set[str] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("ecoacc"):
                for alias in node.names:
                    if _private(alias.name):
                        bad.append(f"{module}: from {node.module} import {alias.name}")
                    if f"{node.module}.{alias.name}" in MODULES:
                        module_aliases.add(alias.asname or alias.name)
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in MODULES and alias.asname:
                        module_aliases.add(alias.asname)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in module_aliases and _private(node.attr)):
                bad.append(f"{module}: {node.value.id}.{node.attr}")
    assert bad == [], "\n".join(bad)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_size(module):
    path = MODULES[module]
    lines = len(path.read_text("utf-8").splitlines())
    if lines > MAX_MODULE_LINES:
        doc = ast.get_docstring(ast.parse(path.read_text("utf-8"))) or ""
        assert "Size:" in doc, f"{module} has {lines} lines (> {MAX_MODULE_LINES}) and no 'Size:' reason"
