"""No import circles in krlopt/ and fleet/: an AST walk of every module's imports.

Module-level imports (``TYPE_CHECKING`` blocks included: a reader follows them as arrows too)
and imports inside functions are checked separately, so a failure says which kind closes the
circle. Only imports between the project's own modules count.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("krlopt", "fleet")


def project_modules() -> dict[str, Path]:
    """Dotted module name -> file, for every .py of the packages (``pkg.__init__`` as ``pkg``)."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if "_data" in path.relative_to(ROOT).parts:
                continue
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The project module ``name`` loads: itself, else its longest dotted prefix that is one."""
    while name:
        if name in modules:
            return name
        name = name.rpartition(".")[0]
    return None


def _targets(node: ast.Import | ast.ImportFrom, module: str, is_package: bool, modules) -> set[str]:
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        base = node.module or ""
        if node.level:
            anchor = module.split(".")
            anchor = anchor if is_package else anchor[:-1]
            anchor = anchor[: len(anchor) - (node.level - 1)]
            base = ".".join(anchor + ([base] if base else []))
        # `from pkg import name`: name is a submodule or a name of pkg itself
        names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                 for alias in node.names]
    return {t for t in (_resolve(n, modules) for n in names) if t and t != module}


def import_graph(level: str) -> dict[str, set[str]]:
    """module -> the project modules it imports at ``level`` ("module" or "function")."""
    modules = project_modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        is_package = path.name == "__init__.py"

        def visit(node, in_function: bool, module=module, is_package=is_package):
            for child in ast.iter_child_nodes(node):
                inside = in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
                if isinstance(child, ast.Import | ast.ImportFrom) and in_function == (level == "function"):
                    graph[module] |= _targets(child, module, is_package, modules)
                visit(child, inside)

        visit(tree, False)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def strongconnect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            strongconnect(v)
    return found


def _describe(found: list[list[str]], graph) -> str:
    lines = []
    for component in found:
        members = set(component)
        ties = [f"{a} -> {b}" for a in component for b in sorted(graph[a] & members)]
        lines.append(" <-> ".join(component) + ": " + "; ".join(ties))
    return "\n".join(lines)


def test_the_walk_sees_known_imports():
    """The graph is not empty by mistake: edges the code is known to have are found."""
    module_level = import_graph("module")
    assert "fleet.units" in module_level["fleet.grid"]
    assert "krlopt.robot.chain" in module_level["krlopt.robot.urdf"]
    assert "krlopt.robot.frames" in module_level["krlopt.robot.chain"]
    assert "krlopt.robot.urdf" in import_graph("function")["krlopt.robot.description"]


def test_circles_are_found():
    """The detector itself: a three-module ring and a two-module pair, not a chain."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"e"}, "e": {"d"}, "f": {"a"}}
    assert circles(graph) == [["a", "b", "c"], ["d", "e"]]


@pytest.mark.parametrize("level", ["module", "function"])
def test_no_import_circle(level):
    graph = import_graph(level)
    if level == "function":  # a function's import runs after every module it names is loaded
        module_level = import_graph("module")
        graph = {m: graph[m] | module_level[m] for m in graph}
    found = circles(graph)
    assert not found, f"import circles ({level}-level imports):\n" + _describe(found, graph)
