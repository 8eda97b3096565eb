"""The project's import graph: no cycle, and no function-level import of a project module.

The graph holds every ``import`` and ``from … import`` of the packages :data:`PACKAGES`,
module level and inside functions alike (a function-level import hides a cycle from
Python but not from this walk); imports under ``if TYPE_CHECKING:`` are left out, as are
edges to a module's own ancestor packages (Python imports those first anyway).

:data:`NO_LOCAL_IMPORTS` lists the packages whose functions import no project module;
widening the rule to another package is one entry more in that tuple. A lazy import kept
for the CLI's start-up time is named, with its reason, in :data:`KEPT_LAZY`.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("nlgpc", "experiments")
"""The project's packages: every module of them is a node of the graph."""

NO_LOCAL_IMPORTS = ("nlgpc", "experiments")
"""Packages (dotted prefixes) whose modules import project modules at module level only."""

KEPT_LAZY: dict[tuple[str, str], str] = {
    ("experiments.app.run", "experiments.app.plot"): "matplotlib (~0.5 s) only with plot=true",
    ("experiments.app.callbacks", "experiments.app.plot"): "matplotlib only with plot=true",
}
"""Function-level project imports allowed in :data:`NO_LOCAL_IMPORTS`, with why."""


@dataclass(frozen=True)
class Edge:
    """One import of module ``source`` of project module ``target``."""

    source: str
    target: str
    local: bool  # inside a function


def modules(root: Path = ROOT, packages: tuple[str, ...] = PACKAGES) -> dict[str, Path]:
    """Every module of ``packages`` by dotted name (a package by its own name)."""
    out = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _targets(name: str, is_package: bool, node: ast.Import | ast.ImportFrom) -> list[str]:
    """The dotted names ``node`` imports (a ``from`` import: the module, or its members)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = node.module or ""
    if node.level:
        parts = name.split(".") if is_package else name.split(".")[:-1]
        parts = parts[: len(parts) - node.level + 1]
        base = ".".join([*parts, *([node.module] if node.module else [])])
    return [base, *(f"{base}.{a.name}" for a in node.names)]


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(x) for stmt in node.body for x in ast.walk(stmt)}
    return skip


def edges(mods: dict[str, Path]) -> list[Edge]:
    """Every import of a project module by a project module (TYPE_CHECKING left out)."""
    out = []
    for name, path in mods.items():
        tree = ast.parse(path.read_text())
        skip = _type_checking_nodes(tree)
        funcs = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)]
        inside = {id(x) for f in funcs for x in ast.walk(f)}
        for node in ast.walk(tree):
            if not isinstance(node, ast.Import | ast.ImportFrom) or id(node) in skip:
                continue
            found = set()
            for target in _targets(name, path.name == "__init__.py", node):
                while target and target not in mods and "." in target:
                    target = target.rpartition(".")[0]
                if target in mods and target != name and not name.startswith(target + "."):
                    found.add(target)
            out += [Edge(name, t, id(node) in inside) for t in sorted(found)]
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        found.append(sorted(comp))
    return found


@pytest.fixture(scope="module")
def graph_edges() -> list[Edge]:
    return edges(modules())


def test_no_import_cycle(graph_edges: list[Edge]) -> None:
    graph: dict[str, set[str]] = {m: set() for m in modules()}
    for e in graph_edges:
        graph[e.source].add(e.target)
    assert cycles(graph) == []


def test_no_function_level_project_import(graph_edges: list[Edge]) -> None:
    def ruled(module: str) -> bool:
        return any(module == p or module.startswith(p + ".") for p in NO_LOCAL_IMPORTS)

    local = {(e.source, e.target) for e in graph_edges if e.local and ruled(e.source)}
    assert sorted(local - set(KEPT_LAZY)) == []
    assert set(KEPT_LAZY) <= local, "a kept lazy import is gone: drop it from KEPT_LAZY"


def test_the_walk_sees_cycles_local_and_type_checking_imports(tmp_path: Path) -> None:
    """A cycle through a function-level relative import is found; TYPE_CHECKING is not."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("def f():\n    from .a import x\n")
    (pkg / "c.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.a import y\n"
    )
    mods = modules(tmp_path, ("pkg",))
    found = edges(mods)
    assert Edge("pkg.b", "pkg.a", local=True) in found
    assert not any(e.source == "pkg.c" for e in found)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for e in found:
        graph[e.source].add(e.target)
    assert cycles(graph) == [["pkg.a", "pkg.b"]]
