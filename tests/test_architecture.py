"""The package's floors (docs/architecture.md): no import circle, no upward import, report/ and search/ apart.

Every import of ``placement`` is read with :mod:`ast`, at module level and inside
functions alike (a lazy import is still an arrow).  ``PLACEMENT_ROOT`` points the
test at another checkout (e.g. the commit before the package was layered).
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

ROOT = Path(os.environ.get("PLACEMENT_ROOT", Path(__file__).resolve().parents[1]))

#: The floors, bottom first.  A module may import modules on its own floor or below;
#: its floor is that of the longest prefix naming it (``placement.evaluate`` covers a
#: module and a package alike).  A new module must be given a floor here.
FLOORS: tuple[tuple[str, ...], ...] = (
    # vocabulary and leaves: import nothing of the package
    ("placement.errors", "placement.names", "placement.lifeline", "placement.columns", "placement.pareto", "placement.seeds", "placement.optuna_compat", "placement.tire.belt", "placement.tire.contact"),
    # parts that know only the vocabulary
    (
        "placement.sensors",
        "placement.measurable",
        "placement.folds",
        "placement.features",
        "placement.designs",
        "placement.estimator",
        "placement.metrics",
        "placement.importing",
        "placement.outputs",
        "placement.storage",
        "placement.fitting",
        "placement.tire.geometry",
        "placement.sensitivity.distributions",
    ),
    ("placement.paper", "placement.data", "placement.power", "placement.tire.responses", "placement.sensitivity.mdrm"),
    # the data sources and the indices
    ("placement.tire", "placement.sensitivity", "placement.timeseries"),
    ("placement.robustness",),
    ("placement.config",),
    # the inner loop, and the runs a study needs
    ("placement.evaluate", "placement.runs"),
    # the outer loop and the reports: siblings, floor by floor
    ("placement.search.space", "placement.report.tables", "placement.report.sensitivity", "placement.report.signals"),
    ("placement.search.moves", "placement.report.summary", "placement.report.figures", "placement.report.early"),
    ("placement.search.samplers.greedy", "placement.report.writer", "placement.report"),
    ("placement.search.samplers.local",),
    ("placement.search.samplers",),
    ("placement.search.objective",),
    ("placement.search.study",),
    ("placement.search.engine",),
    ("placement.search.workers",),
    ("placement.search.session",),
    ("placement.search",),
    # the one place that knows the order, then the command line
    ("placement.pipeline",),
    ("placement.cli",),
    ("placement.run", "placement.__main__"),
)

#: Rooms that never import each other.
SIBLINGS: tuple[tuple[str, str], ...] = (("placement.report", "placement.search"),)


def _modules(root: Path) -> dict[str, tuple[Path, bool]]:
    """Module name → (file, is a package) of every module under ``root/placement``."""
    out = {}
    for f in sorted((root / "placement").rglob("*.py")):
        parts = list(f.relative_to(root).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        out[".".join(parts)] = (f, is_pkg)
    return out


def _targets(node: ast.Import | ast.ImportFrom, module: str, is_pkg: bool, modules: dict[str, tuple[Path, bool]]) -> list[str]:
    """The package modules one import statement names (``from . import x`` names ``x`` when it is a module)."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        if node.level:
            base = module.split(".") if is_pkg else module.split(".")[:-1]
            base = base[: len(base) - (node.level - 1)]
            target = ".".join(base + ([node.module] if node.module else []))
        else:
            target = node.module or ""
        names = [f"{target}.{a.name}" if f"{target}.{a.name}" in modules else target for a in node.names]
    out = []
    for name in names:
        while name not in modules and "." in name:
            name = name.rsplit(".", 1)[0]
        if name in modules and name.startswith("placement") and name != module:
            out.append(name)
    return out


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module → the package modules it imports anywhere in its file (the root package ``placement`` left out)."""
    modules = _modules(root)
    graph: dict[str, set[str]] = {m: set() for m in modules if m != "placement"}
    for module, (path, is_pkg) in modules.items():
        if module == "placement":
            continue
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[module].update(t for t in _targets(node, module, is_pkg, modules) if t != "placement")
    return graph


def floor_of(module: str) -> int | None:
    """The floor of ``module`` (its longest matching prefix), None when no floor names it."""
    best: tuple[int, int] | None = None
    for i, floor in enumerate(FLOORS):
        for prefix in floor:
            if (module == prefix or module.startswith(prefix + ".")) and (best is None or len(prefix) > best[0]):
                best = (len(prefix), i)
    return None if best is None else best[1]


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``graph``: its strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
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
            visit(v)
    return found


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(ROOT)


def test_the_graph_sees_module_and_function_level_imports() -> None:
    here = import_graph(Path(__file__).resolve().parents[1])
    assert "placement.search.engine" in here["placement.search.session"]  # module level
    assert "placement.report.writer" in here["placement.pipeline"]  # inside run_study


def test_no_import_circle(graph: dict[str, set[str]]) -> None:
    assert circles(graph) == []


def test_every_module_has_a_floor(graph: dict[str, set[str]]) -> None:
    assert [m for m in sorted(graph) if floor_of(m) is None] == []


def test_no_module_imports_a_higher_floor(graph: dict[str, set[str]]) -> None:
    upward = [
        f"{m} (floor {floor_of(m)}) imports {t} (floor {floor_of(t)})"
        for m in sorted(graph)
        for t in sorted(graph[m])
        if floor_of(m) is not None and floor_of(t) is not None and floor_of(t) > floor_of(m)
    ]
    assert upward == []


def test_report_and_search_never_import_each_other(graph: dict[str, set[str]]) -> None:
    def inside(module: str, room: str) -> bool:
        return module == room or module.startswith(room + ".")

    crossing = [
        f"{m} imports {t}"
        for a, b in SIBLINGS
        for m in sorted(graph)
        for t in sorted(graph[m])
        if (inside(m, a) and inside(t, b)) or (inside(m, b) and inside(t, a))
    ]
    assert crossing == []


def test_the_check_finds_a_circle_and_an_upward_import() -> None:
    """The checks themselves: a made-up circle is found, and a bottom module importing the top is upward."""
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert floor_of("placement.columns") < floor_of("placement.run")
    assert floor_of("placement.evaluate.settings") == floor_of("placement.evaluate")
    assert floor_of("placement.search.samplers.local") > floor_of("placement.search.moves")
