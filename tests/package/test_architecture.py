"""The package keeps the map of docs/architecture.md: every import statement of brakectl,
read with ``ast`` (not by importing anything), against the rooms table of that page.

The reference is the page itself: its table says which room may import which, and that a
room imports only from rooms above it. A new folder under ``brakectl/`` needs a row there.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "brakectl"
DOC = ROOT / "docs" / "architecture.md"

PLOT_MODULE_LINES = 500
"""Longest module of the plot package (issue 8, item 1: "no module over about 500 lines")."""


def _table() -> list[tuple[str, set[str] | None]]:
    """``(room, allowed rooms)`` in the order of the page; ``None``: may import everything."""
    rows = re.findall(r"^\| `brakectl/([\w.]+?)/?` \|[^|]*\|([^|]*)\|", DOC.read_text(), re.M)
    assert rows, f"no rooms table found in {DOC}"
    rooms = [r.removesuffix(".py") for r, _ in rows]
    table = []
    for room, (_, allowed) in zip(rooms, rows, strict=True):
        if allowed.strip().startswith("everything"):
            table.append((room, None))
        else:
            table.append((room, {w for w in re.findall(r"`(\w+)`", allowed) if w in rooms}))
    return table


TABLE = _table()
ROOMS = [room for room, _ in TABLE]
SHARED = {r.removesuffix(".py") for r in re.findall(r"^\| `brakectl/(\w+\.py)` \|",
                                                    DOC.read_text(), re.M)}
"""The single modules at the end of the table (progress, results): shared by every room."""


def _room(module: str) -> str:
    """``brakectl.stability.boundary`` -> ``stability``; ``brakectl`` -> ``brakectl``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        name = ".".join(rel.parts).removesuffix(".__init__")
        yield name, path


def _imports(name: str, path: Path):
    """``(imported module, imported names, lazy)`` of every import statement; ``lazy``:
    inside a function (runs when called, not when the module is imported)."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]

    def visit(node, lazy):
        for child in ast.iter_child_nodes(node):
            inner = lazy or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef |
                                       ast.Lambda)
            if isinstance(child, ast.Import):
                for a in child.names:
                    yield a.name, (), inner
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - child.level + 1]
                    mod = ".".join(base + ([child.module] if child.module else []))
                else:
                    mod = child.module
                yield mod, tuple(a.name for a in child.names), inner
            yield from visit(child, inner)

    yield from visit(tree, False)


IMPORTS = {name: list(_imports(name, path)) for name, path in _modules()}


def test_the_table_runs_one_way():
    # the page's own rule: every room it may import is listed above it
    for i, (room, allowed) in enumerate(TABLE):
        if allowed is not None:
            assert allowed <= set(ROOMS[:i]), (
                f"docs/architecture.md: {room} may import {sorted(allowed - set(ROOMS[:i]))}, "
                "listed below it")


def test_every_room_has_a_row():
    folders = {p.parent.name for p in PACKAGE.glob("*/*.py")}
    singles = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}
    missing = sorted((folders | singles) - set(ROOMS))
    assert not missing, f"add a row for {missing} to docs/architecture.md"


@pytest.mark.parametrize("room", [r for r, allowed in TABLE if allowed is not None])
def test_imports_follow_the_table(room):
    allowed = dict(TABLE)[room] | SHARED | {room}
    wrong = []
    for name, imports in IMPORTS.items():
        if _room(name) != room:
            continue
        for mod, names, lazy in imports:
            if mod != "brakectl" and not mod.startswith("brakectl."):
                continue
            target = _room(mod)
            if target in allowed or (target == "plot" and lazy):
                continue  # a result's .plot() imports its plot function when called
            if mod == "brakectl" and names == ("__version__",):
                continue
            wrong.append(f"{name} imports {mod}{' (in a function)' if lazy else ''}")
    assert not wrong, f"{room} may import {sorted(dict(TABLE)[room])} only: {wrong}"


def test_matplotlib_only_in_the_plot_package():
    users = sorted(name for name, imports in IMPORTS.items()
                   if any(mod.split(".")[0] == "matplotlib" for mod, _, _ in imports)
                   and _room(name) != "plot")
    assert users == []


def test_compute_rooms_import_plot_only_when_plotting():
    # import brakectl.stability.poles.pole_map must not load matplotlib: plot/ is imported at
    # module level only by the rooms the table allows (report)
    for name, imports in IMPORTS.items():
        room = _room(name)
        allowed = dict(TABLE).get(room)
        if allowed is None or room == "plot" or "plot" in allowed:
            continue
        top = [mod for mod, _, lazy in imports if not lazy and mod.startswith("brakectl.plot")]
        assert not top, f"{name} imports {top} at module level"


def test_plot_modules_stay_small():
    sizes = {p.name: len(p.read_text().splitlines()) for p in (PACKAGE / "plot").glob("*.py")}
    assert max(sizes.values()) <= PLOT_MODULE_LINES, sizes


def _room_circles() -> list[list[str]]:
    """Every circle of imports (at module level or in a function) between modules of one room,
    as the modules on it: found as the strongly connected components of the room's graph."""
    modules = set(IMPORTS)
    edges: dict[str, set[str]] = {}
    for name, imports in IMPORTS.items():
        out = set()
        for mod, names, _ in imports:
            targets = [f"{mod}.{n}" for n in names if f"{mod}.{n}" in modules] or [mod]
            out.update(t for t in targets if t in modules and t != name
                       and _room(t) == _room(name) and t.count(".") >= 2)
        edges[name] = out
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles = []

    def connect(v):  # Tarjan's algorithm
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in edges[v]:
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(edges):
        if v not in index and v.count(".") >= 2:
            connect(v)
    return circles


def test_no_circle_inside_a_room():
    # issue 18, point 6: each room's front door sits above its engines, so no two modules of
    # a room import each other, even in a function (a circle hides which one is the engine)
    assert _room_circles() == []


def test_a_planted_circle_is_found(monkeypatch):
    # the check itself, on a circle planted between two modules of one room
    a, b = "brakectl.stability.range", "brakectl.stability.certification"
    monkeypatch.setitem(IMPORTS, a, IMPORTS[a] + [(b, (), True)])
    monkeypatch.setitem(IMPORTS, b, IMPORTS[b] + [(a, (), True)])
    assert sorted([a, b]) in _room_circles()


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _defined_private(path: Path) -> set[str]:
    """The ``_private`` names a module defines: functions, classes, methods, assignments."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            out.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                for leaf in ast.walk(t):
                    if isinstance(leaf, ast.Name):
                        out.add(leaf.id)
                    elif isinstance(leaf, ast.Attribute) and isinstance(leaf.value, ast.Name) \
                            and leaf.value.id in ("self", "cls"):
                        out.add(leaf.attr)  # self._base = ...
    return {n for n in out if _private(n)}


PRIVATE = {name: _defined_private(path) for name, path in _modules()}
"""The ``_private`` names each module of brakectl defines."""


def _private_uses(path: Path, package: str | None):
    """``(imported module or None, name)`` of every ``_private`` name a file takes from
    brakectl: imported by name, or read as ``something._name`` (not ``self``/``cls``)."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod == "brakectl" or mod.startswith("brakectl."):
                for a in node.names:
                    if _private(a.name):
                        yield mod, a.name
        elif isinstance(node, ast.Attribute) and _private(node.attr) and not (
                isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
            yield None, node.attr


def _crossings(files) -> list[str]:
    """Each use of a ``_private`` name of one room in a module of another (or in a file
    outside the package, room ``None``); an attribute counts when its name is defined in
    some other room and nowhere in the user's own room (``family._factor_free()``)."""
    by_room: dict[str, set[str]] = {}
    for name, names in PRIVATE.items():
        by_room.setdefault(_room(name), set()).update(names)
    everywhere = set().union(*by_room.values())
    wrong = []
    for name, path in files:
        room = _room(name) if name.startswith("brakectl") else None
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for mod, attr in _private_uses(path, package):
            if mod is not None:
                if _room(mod) != room:
                    wrong.append(f"{name} imports {attr} from {mod}")
            elif attr in everywhere and attr not in by_room.get(room, set()):
                wrong.append(f"{name} reads .{attr} (a private name of another room)")
    return sorted(set(wrong))


def _analyses():
    for path in sorted((ROOT / "analyses").glob("*.py")):
        yield f"analyses.{path.stem}", path


def test_no_private_name_crosses_a_room():
    # issue 20, point 4: what one room uses of another is public (and so documented)
    assert _crossings(_modules()) == []


def test_analyses_use_public_names_only():
    # issue 20, point 4: the analyses are examples of the API; they use none of its _names
    assert _crossings(_analyses()) == []


def test_a_planted_private_use_is_found(tmp_path):
    # the check itself, on a file that does both things the rule forbids
    planted = tmp_path / "planted.py"
    planted.write_text("from brakectl.dynamics.simulation import _tilt_step\n"
                       "def f(family):\n    return family._check_factor('mu')\n")
    assert _crossings([("analyses.planted", planted)]) == [
        "analyses.planted imports _tilt_step from brakectl.dynamics.simulation",
        "analyses.planted reads ._check_factor (a private name of another room)"]
