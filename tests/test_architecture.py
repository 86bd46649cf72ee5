"""The package's layering (docs/architecture.md), read from the source's imports.

Every import counts: module level, inside functions (lazy imports) and under ``TYPE_CHECKING``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "skyroute"

ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "model": {"errors"},
    "io": {"model", "errors"},
    "viz": {"model", "io", "errors"},
    "flightdata": {"model", "io", "viz", "errors"},
    "planners": {"model", "errors"},
    "simulation": {"planners", "model", "io", "viz", "errors"},
    "service": {"simulation", "planners", "flightdata", "model", "io", "viz", "web", "errors"},
    "web": {"model", "io", "errors"},
    "cli": {
        "service",
        "simulation",
        "planners",
        "flightdata",
        "model",
        "io",
        "viz",
        "web",
        "errors",
    },
}
"""Which layers each layer may import (data flows one way: interfaces -> simulation ->
planners -> model; flight data -> model)."""

MAX_LINES = 550
"""No module grows past this many lines (the aim is about 500)."""

TOO_LONG_FOR_NOW: set[str] = set()
"""Known exceptions (none at present)."""


def module_name(path: Path) -> str:
    parts = ["skyroute", *path.relative_to(PACKAGE).with_suffix("").parts]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports_of(path: Path, known: set[str]) -> set[str]:
    """The skyroute modules ``path`` imports (``from pkg import sub`` resolves to ``pkg.sub``)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("skyroute"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if not node.module.startswith("skyroute"):
                continue
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                out.add(sub if sub in known else node.module)
    return out


def layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


@pytest.fixture(scope="module")
def graph() -> nx.DiGraph:
    mods = modules()
    g = nx.DiGraph()
    g.add_nodes_from(mods)
    for name, path in mods.items():
        for target in imports_of(path, set(mods)):
            if target != name:
                g.add_edge(name, target)
    return g


def test_every_subpackage_has_a_rule(graph: nx.DiGraph) -> None:
    layers = {layer(m) for m in graph if layer(m) is not None}
    assert layers <= set(ALLOWED), f"subpackages without a layering rule: {layers - set(ALLOWED)}"


def test_layers_import_only_what_they_may(graph: nx.DiGraph) -> None:
    bad = []
    for src, dst in graph.edges:
        a, b = layer(src), layer(dst)
        if a is None or b is None or a == b:
            continue
        if b not in ALLOWED[a]:
            bad.append(f"{src} -> {dst}")
    assert not bad, "layering violated:\n" + "\n".join(sorted(bad))


def test_no_import_cycles(graph: nx.DiGraph) -> None:
    cycles = list(nx.simple_cycles(graph))
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles[:10])


def test_model_never_imports_flight_data_statistics(graph: nx.DiGraph) -> None:
    reach = nx.descendants(graph, "skyroute.model")
    assert not {m for m in reach if layer(m) == "flightdata"}


def test_modules_stay_small() -> None:
    long = {
        name: n
        for name, p in modules().items()
        if (n := len(p.read_text().splitlines())) > MAX_LINES and name not in TOO_LONG_FOR_NOW
    }
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_fitted_model_kind_is_registered_by_entry_point() -> None:
    from skyroute.model.energy import energy_model_kinds

    assert "liu-fitted" in energy_model_kinds()
