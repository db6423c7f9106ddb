"""The package's layout: no import cycle among its modules' top-level imports.

A cycle (a imports b at module level, b imports a, directly or through others) makes the
import order matter and hides which concept builds on which. Imports inside functions are
deliberate late bindings and are not counted; neither is a module importing its own parent
package (which is initialising then, the normal case of ``from . import x``).
"""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "pkm_ked"


def _modules() -> dict[str, Path]:
    out = {}
    for f in PKG.rglob("*.py"):
        parts = list(f.relative_to(PKG.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports at its top level."""
    mods = _modules()
    graph = {}
    for mod, path in mods.items():
        deps: set[str] = set()
        here = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name in mods)
            elif isinstance(node, ast.ImportFrom):
                base = here[:len(here) - node.level + 1] if node.level else []
                name = ".".join(base + ([node.module] if node.module else []))
                subs = [f"{name}.{a.name}" for a in node.names if f"{name}.{a.name}" in mods]
                if name in mods and len(subs) < len(node.names):
                    deps.add(name)
                deps.update(subs)
        graph[mod] = {d for d in deps if d != mod and not (mod + ".").startswith(d + ".")}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out = []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_graph_sees_relative_imports():
    g = import_graph()
    assert "pkm_ked.topology.schema_types" in g["pkm_ked.topology.schema"]
    assert "pkm_ked.errors" in g["pkm_ked.topology.schema_types"]


def test_no_import_cycle_in_the_package():
    assert cycles(import_graph()) == []
