"""The layers of the package (docs/extending.md, "How the package is layered"): a module
imports only from its own layer and the layers below it, and no modules import one
another in a circle. Every import counts, also one inside a function."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

#: bottom to top: the files and folders (under src/) of each layer; a module in a folder
#: named like a layer (spheroid/cli/...) belongs to that layer
LAYERS: dict[str, tuple[str, ...]] = {
    "core": ("spheroid/core/version.py", "spheroid/core/errors.py", "spheroid/core/status.py",
             "spheroid/core/plugins.py", "spheroid/core/schema.py"),
    "model": ("spheroid/model/constitutive.py", "spheroid/model/growth", "spheroid/model/loads.py",
              "spheroid/model/parameters.py", "spheroid/model/units.py",
              "spheroid/model/observables.py"),
    "radial": ("spheroid/radial/solvers", "spheroid/radial/solvers/energy.py",
               "spheroid/radial/solution.py",
               "spheroid/radial/simulate.py", "spheroid/radial/equilibrium.py",
               "spheroid/radial/equilibrium_compressible.py", "spheroid/radial/runner.py"),
    "axisym": ("spheroid/axisym",),
    "io": ("spheroid/io/config.py", "spheroid/io/data"),
    "plotting": ("spheroid/plotting",),
    "sweeps": ("spheroid/sweeps",),
    "calibration": ("spheroid/calibration",
                    "spheroid/calibration/sensitivity.py"),
    "analysis": ("spheroid/analysis/studies.py", "spheroid/analysis/phase.py",
                 "spheroid/analysis/reproduce.py"),
    "cli": ("spheroid/cli", "spheroid/cli/_config_reference.py"),
    "face": ("spheroid/__init__.py", "spheroid/__main__.py"),
}
#: layers side by side: neither imports the other
BESIDE = {frozenset({"radial", "axisym"}), frozenset({"io", "plotting"})}


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted((SRC / "spheroid").rglob("*.py")):
        parts = list(p.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _layer(path: Path) -> str | None:
    """The layer folder a module is in (spheroid/LAYER/...), else its entry in LAYERS."""
    rel = path.relative_to(SRC).as_posix()
    parts = rel.split("/")
    if len(parts) > 2 and parts[1] in LAYERS:
        return parts[1]
    best, where = None, -1
    for layer, places in LAYERS.items():
        for place in places:
            if (rel == place or rel.startswith(place.rstrip("/") + "/")) and len(place) > where:
                best, where = layer, len(place)
    return best


def _imports(modules: dict[str, Path]) -> dict[str, set[str]]:
    graph = {}
    for name, path in modules.items():
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package[:len(package) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in modules]
                deps.update(subs)
                if len(subs) < len(node.names):
                    deps.add(mod)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names)
        graph[name] = {d for d in deps if d in modules and d != name}
    return graph


MODULES = _modules()
GRAPH = _imports(MODULES)


def test_every_module_has_a_layer():
    loose = [str(p.relative_to(SRC)) for p in MODULES.values() if _layer(p) is None]
    assert not loose, f"place these in LAYERS (and docs/extending.md): {loose}"


def _upward(graph: dict[str, set[str]]) -> list[str]:
    order = list(LAYERS)
    bad = []
    for name, deps in graph.items():
        a = _layer(MODULES[name])
        for dep in deps:
            b = _layer(MODULES[dep])
            if a is None or b is None or a == b:
                continue
            if order.index(b) > order.index(a) or frozenset({a, b}) in BESIDE:
                bad.append(f"{name} ({a}) imports {dep} ({b})")
    return sorted(bad)


def test_no_import_runs_up_a_layer():
    bad = _upward(GRAPH)
    assert not bad, "\n".join(bad)


def test_an_upward_import_is_caught():
    graph = {k: set(v) for k, v in GRAPH.items()}
    graph["spheroid.core.status"].add("spheroid.radial.runner")
    assert _upward(graph) == ["spheroid.core.status (core) imports spheroid.radial.runner (radial)"]


def test_no_import_circle():
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles = []

    def visit(v: str) -> None:                  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in GRAPH[v]:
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
                circles.append(sorted(comp))

    for v in GRAPH:
        if v not in index:
            visit(v)
    assert not circles, circles
