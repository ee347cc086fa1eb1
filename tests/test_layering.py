"""The package's layout as docs/architecture.md draws it: every import, at module level
or inside a function, points to a lower layer or stays in its own package, and no two
modules import each other, directly or round a circle."""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "w2s_drake"

# Lowest first. A package may import packages of lower layers only; packages of one
# layer are independent of each other. docs/architecture.md says what each holds.
LAYERS = [
    {"w2s_drake", "fileio", "executor"},
    {"robot"},
    {"scenes", "perception"},
    {"station"},
    {"planning", "datasets"},
    {"learning"},
    {"skills"},
    {"oracles"},
    {"affordance"},
    {"optimisation", "baselines"},
    {"pipeline"},
    {"evaluation"},
    {"api"},
    {"cli"},
]
# The one import that points up: the package root re-exports the public API lazily,
# inside its module __getattr__ (PEP 562), so importing the package imports nothing
# heavy; test_the_lazy_reexport_is_the_only_upward_edge keeps it inside a function.
LAZY = {"w2s_drake": {"w2s_drake.api"}}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def all_modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports_of(path: Path, modules: set[str]) -> set[str]:
    """The project modules that ``path`` imports anywhere in its code."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                raise AssertionError(f"{path}: relative import; write it absolute")
            base = node.module or ""
            # `from pkg import module` imports the submodule, else the module itself.
            names = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                for a in node.names
            ]
        else:
            continue
        out.update(n for n in names if n in modules)
    return out


def package_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def layer_of(package: str) -> int:
    for i, layer in enumerate(LAYERS):
        if package in layer:
            return i
    raise AssertionError(
        f"package {package!r} is in no layer: add it to LAYERS and docs/architecture.md"
    )


def upward_edges(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for module, deps in graph.items():
        a = package_of(module)
        for dep in deps:
            b = package_of(dep)
            if a != b and layer_of(b) >= layer_of(a):
                bad.append(f"{module} -> {dep}")
    return sorted(bad)


def cycle(graph: dict[str, set[str]]) -> list[str] | None:
    try:
        tuple(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as e:
        return list(e.args[1])
    return None


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    modules = all_modules()
    names = set(modules)
    return {
        m: imports_of(p, names) - {m} - LAZY.get(m, set()) for m, p in modules.items()
    }


def test_the_lazy_reexport_is_the_only_upward_edge():
    root = PACKAGE / "__init__.py"
    module_level = set()
    for node in ast.parse(root.read_text()).body:  # top-level statements only
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            module_level |= imports_of_node(node)
    assert not module_level & LAZY["w2s_drake"]
    assert imports_of(root, set(all_modules())) == LAZY["w2s_drake"]


def imports_of_node(node) -> set[str]:
    if isinstance(node, ast.Import):
        return {a.name for a in node.names}
    return {f"{node.module}.{a.name}" for a in node.names} | {node.module or ""}


def test_every_package_has_a_layer(graph):
    for module in graph:
        layer_of(package_of(module))


def test_imports_point_down(graph):
    assert upward_edges(graph) == []


def test_no_import_cycle(graph):
    assert cycle(graph) is None


def test_the_checks_catch_an_upward_edge_and_a_cycle():
    up = {"w2s_drake.scenes.spec": {"w2s_drake.station.station"}}
    assert upward_edges(up) == ["w2s_drake.scenes.spec -> w2s_drake.station.station"]
    sideways = {"w2s_drake.planning.x": {"w2s_drake.datasets.y"}}
    assert upward_edges(sideways) == ["w2s_drake.planning.x -> w2s_drake.datasets.y"]
    circle = {"a": {"b"}, "b": {"c"}, "c": {"a"}}
    assert set(cycle(circle)) == {"a", "b", "c"}
    assert cycle({"a": {"b"}, "b": set()}) is None
