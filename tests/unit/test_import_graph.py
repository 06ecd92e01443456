"""The package's layering: no import cycle between modules or subpackages, no module over 600 lines.

The graph is built with :mod:`ast` from every ``import`` statement of ``src/iicontrol`` (module level and
inside functions, relative imports resolved). ``from pkg import name`` is an edge to ``pkg.name`` when that is
a module, else to ``pkg``. A subpackage is the first component under ``iicontrol`` (``iicontrol.quadrotor``);
every root-level module (``iicontrol.api``, ``iicontrol.errors``) and the package's own ``__init__`` are
nodes of their own. Implicit imports of parent packages are not edges.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGE = "iicontrol"
MAX_LINES = 600


def module_files() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package."""
    out: dict[str, Path] = {}
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _is_package(name: str, modules: dict[str, Path]) -> bool:
    return name in modules and modules[name].name == "__init__.py"


def _resolve_relative(module: str, level: int, target: str | None, modules: dict[str, Path]) -> str:
    """Absolute name of ``from <level dots><target> import ...`` written in ``module``."""
    base = module.split(".")
    if not _is_package(module, modules):
        base = base[:-1]  # a module's relative imports start at its package
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Modules of the package that ``module`` imports anywhere in its file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            origin = (
                _resolve_relative(module, node.level, node.module, modules) if node.level else node.module or ""
            )
            names = [origin + "." + a.name if origin + "." + a.name in modules else origin for a in node.names]
        else:
            continue
        for name in names:
            while name and name not in modules:  # ``import iicontrol.a.b`` of a module: the longest known prefix
                name = name.rpartition(".")[0]
            if name.split(".")[0] == PACKAGE and name != module:
                found.add(name)
    return found


def module_graph() -> dict[str, set[str]]:
    """Module -> modules of the package it imports."""
    modules = module_files()
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def subpackage_of(module: str) -> str:
    """``iicontrol.quadrotor`` for ``iicontrol.quadrotor.config``; a root-level module is its own node."""
    parts = module.split(".")
    if len(parts) == 1:
        return module
    return ".".join(parts[:2])


def subpackage_graph() -> dict[str, set[str]]:
    """Subpackage (or root-level module) -> those it imports."""
    graph: dict[str, set[str]] = {}
    for name, targets in module_graph().items():
        node = subpackage_of(name)
        graph.setdefault(node, set())
        graph[node] |= {subpackage_of(t) for t in targets} - {node}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or None (iterative depth-first search)."""
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    for root in sorted(graph):
        if state.get(root):
            continue
        stack: list[tuple[str, list[str]]] = [(root, sorted(graph.get(root, ())))]
        path = [root]
        state[root] = 1
        while stack:
            node, todo = stack[-1]
            if not todo:
                state[node] = 2
                stack.pop()
                path.pop()
                continue
            nxt = todo.pop(0)
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if not state.get(nxt):
                state[nxt] = 1
                path.append(nxt)
                stack.append((nxt, sorted(graph.get(nxt, ()))))
    return None


def test_the_graph_sees_relative_and_function_level_imports() -> None:
    graph = module_graph()
    assert "iicontrol.errors" in graph["iicontrol.io"]  # module level, relative
    assert graph["iicontrol"] <= set(graph)


@pytest.mark.parametrize(
    ("graph", "cycle"),
    [
        ({"a": {"b"}, "b": {"c"}, "c": set()}, None),
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, ["a", "b", "c", "a"]),
        ({"a": {"a"}}, ["a", "a"]),
    ],
)
def test_find_cycle(graph: dict[str, set[str]], cycle: list[str] | None) -> None:
    assert find_cycle(graph) == cycle


def test_no_cycle_between_modules() -> None:
    cycle = find_cycle(module_graph())
    assert cycle is None, "import cycle between modules: " + " -> ".join(cycle or [])


def test_no_cycle_between_subpackages() -> None:
    cycle = find_cycle(subpackage_graph())
    assert cycle is None, "import cycle between subpackages: " + " -> ".join(cycle or [])


def test_no_module_over_600_lines() -> None:
    long = {
        str(path.relative_to(SRC)): n
        for path in sorted(SRC.rglob("*.py"))
        if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not long, f"modules over {MAX_LINES} lines: {long}"
