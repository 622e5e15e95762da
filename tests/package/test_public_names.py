"""Every public name of ``brakectl`` is exported once: two modules claiming the same name in
``brakectl/__init__.py``'s table would silently hand users whichever came last."""

import ast
import inspect
import os
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

import brakectl


def test_no_public_name_is_claimed_by_two_modules():
    names = [n for module_names in brakectl._PUBLIC.values() for n in module_names]
    twice = sorted(n for n, c in Counter(names).items() if c > 1)
    assert twice == []


def test_sensitivity_is_the_design_one_and_rank_correlation_the_study_one():
    assert brakectl.sensitivity.__module__ == "brakectl.design.sensitivity"
    assert brakectl.rank_correlation.__module__ == "brakectl.studies.summary"


def test_no_two_classes_of_the_package_share_a_name():
    """A class name says what it is: two modules defining ``Mode`` (a mode of any model at
    one speed, a row of the coupled model's modal table) made the results' reprs and the
    docs ambiguous."""
    root = Path(brakectl.__file__).parent
    where: dict[str, list[str]] = {}
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                where.setdefault(node.name, []).append(str(path.relative_to(root)))
    assert {k: v for k, v in where.items() if len(v) > 1} == {}


def test_the_two_mode_classes_are_what_the_results_hold():
    p = brakectl.preset("paper")
    assert type(brakectl.modes(p, 8.0)[0]) is brakectl.ModeAtSpeed
    assert type(brakectl.modal_table(p, 12.0)[0]) is brakectl.ModalTableRow
    assert not hasattr(brakectl, "Mode")  # no alias left behind


# -- the stub brakectl/__init__.pyi (issue 20, point 4) ----------------------------------------

ROOT = Path(brakectl.__file__).parent
STUB = ROOT / "__init__.pyi"


def _stub_exports(text: str) -> dict[str, str]:
    """``{name: module}`` of every ``from MODULE import NAME as NAME`` of a stub (the form
    that re-exports a name to type checkers; ``import X`` or ``as OTHER`` would not)."""
    out = {}
    for node in ast.parse(text).body:
        if isinstance(node, ast.ImportFrom):
            for a in node.names:
                assert a.asname == a.name, f"stub: {a.name} as {a.asname} is not re-exported"
                out[a.name] = f"{node.module}.{a.name}" if node.module == "brakectl" \
                    else node.module
    return out


def _static_kind(module: str, name: str) -> str:
    """What a type checker sees ``name`` of ``module`` to be, read from the source (``ast``,
    no import): the statement that binds it, followed through ``from X import name``."""
    path = ROOT.parent.joinpath(*module.split(".")).with_suffix(".py")
    if not path.exists():
        path = path.with_suffix("") / "__init__.py"
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ClassDef) and node.name == name:
            return "class"
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name == name:
            return "function"
        if isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == name for t in targets):
                return "constant"
        if isinstance(node, ast.ImportFrom) and any((a.asname or a.name) == name
                                                     for a in node.names):
            original = next(a.name for a in node.names if (a.asname or a.name) == name)
            return _static_kind(node.module, original)
    raise AssertionError(f"{module} binds no {name} at module level")


def _runtime_kind(obj) -> str:
    if inspect.isclass(obj):
        return "class"
    return "function" if callable(obj) else "constant"


def _rooms() -> set[str]:
    """The sub-packages and single modules of ``brakectl/``, from the file system."""
    return ({p.parent.name for p in ROOT.glob("*/__init__.py")}
            | {p.stem for p in ROOT.glob("*.py")} - {"__init__"})


def _check_stub(public: dict, text: str, rooms: set[str]) -> None:
    """The stub ``text`` lists exactly the names of the table ``public``, each from the
    module the table names, and the ``rooms``; an ``AssertionError`` says the line to add,
    remove or change."""
    exports = _stub_exports(text)
    listed_rooms = {name for name, module in exports.items() if module == f"brakectl.{name}"}
    names = {name: module for name, module in exports.items() if name not in listed_rooms}
    where = {name: module for module, ns in public.items() for name in ns}
    missing = sorted(set(where) - set(names))
    assert not missing, "add to brakectl/__init__.pyi: " + "; ".join(
        f"from {where[n]} import {n} as {n}" for n in missing)
    extra = sorted(set(names) - set(where))
    assert not extra, "brakectl/__init__.pyi lists names that _PUBLIC does not, remove: " + \
        "; ".join(f"from {names[n]} import {n} as {n}" for n in extra)
    moved = sorted(n for n in where if names[n] != where[n])
    assert not moved, "brakectl/__init__.pyi: " + "; ".join(
        f"{n} is imported from {names[n]}, _PUBLIC has it in {where[n]}" for n in moved)
    assert listed_rooms == rooms, "brakectl/__init__.pyi: the rooms are " + ", ".join(
        sorted(rooms)) + "; it lists " + ", ".join(sorted(listed_rooms))


def test_the_stub_lists_exactly_the_public_names_and_the_rooms():
    _check_stub(brakectl._PUBLIC, STUB.read_text(encoding="utf-8"), _rooms())


def test_a_name_missing_from_the_stub_or_left_in_it_is_named_with_its_line():
    # planted: the table as another branch may change it (a name added, one removed, one
    # moved), against this stub
    text, rooms = STUB.read_text(encoding="utf-8"), _rooms()
    added = {**brakectl._PUBLIC, "brakectl.models.squeal_index": ("squeal_index",)}
    with pytest.raises(AssertionError, match=re.escape(
            "add to brakectl/__init__.pyi: from brakectl.models.squeal_index import "
            "squeal_index as squeal_index")):
        _check_stub(added, text, rooms)
    removed = {m: tuple(n for n in ns if n != "mac") for m, ns in brakectl._PUBLIC.items()}
    with pytest.raises(AssertionError, match=re.escape(
            "remove: from brakectl.stability.poles.mac import mac as mac")):
        _check_stub(removed, text, rooms)
    moved = {**removed, "brakectl.stability.mac": ("mac",)}
    with pytest.raises(AssertionError, match=re.escape(
            "mac is imported from brakectl.stability.poles.mac, _PUBLIC has it in "
            "brakectl.stability.mac")):
        _check_stub(moved, text, rooms)
    with pytest.raises(AssertionError, match="the rooms are"):
        _check_stub(brakectl._PUBLIC, text, rooms | {"io"})


def test_the_stub_declares_the_version_and_all():
    declared = {node.target.id: ast.unparse(node.annotation)
                for node in ast.parse(STUB.read_text(encoding="utf-8")).body
                if isinstance(node, ast.AnnAssign)}
    assert declared == {"__version__": "str", "__all__": "list[str]"}
    assert isinstance(brakectl.__version__, str) and isinstance(brakectl.__all__, list)


def test_a_type_checker_sees_each_name_as_the_kind_it_is():
    # static (the source the stub points to, as a checker reads it) against runtime
    # (the object `import brakectl` hands out, inspected)
    for name, module in _stub_exports(STUB.read_text(encoding="utf-8")).items():
        if module == f"brakectl.{name}":
            assert inspect.ismodule(getattr(brakectl, name))
            continue
        assert _static_kind(module, name) == _runtime_kind(getattr(brakectl, name)), name


def test_a_wrong_stub_line_is_found():
    # the checks themselves, on planted lines: a name from the wrong module, not re-exported
    wrong = "from brakectl.models.family import critical_speeds as critical_speeds\n"
    with pytest.raises(AssertionError, match="binds no critical_speeds"):
        _static_kind(_stub_exports(wrong)["critical_speeds"], "critical_speeds")
    with pytest.raises(AssertionError, match="not re-exported"):
        _stub_exports("from brakectl.stability.critical_speed import critical_speeds\n")


def test_mypy_sees_every_public_name_with_its_type(tmp_path):
    # the independent reader: a type checker, which cannot follow __getattr__ (it would give
    # `Any` for every name) and reads the stub instead
    pytest.importorskip("mypy")
    exports = _stub_exports(STUB.read_text(encoding="utf-8"))
    names = sorted(exports)
    snippet = tmp_path / "use.py"
    snippet.write_text("import brakectl\n" + "".join(f"reveal_type(brakectl.{n})\n"
                                                     for n in names)
                       + "brakectl.no_such_name\n", encoding="utf-8")
    env = {**os.environ, "MYPYPATH": str(ROOT.parent)}
    done = subprocess.run([sys.executable, "-m", "mypy", "--follow-imports=silent",
                           "--ignore-missing-imports", "--no-error-summary",
                           "--cache-dir", str(tmp_path / "cache"), str(snippet)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, check=False)
    revealed = re.findall(r"use\.py:(\d+): note: Revealed type is \"(.*)\"", done.stdout)
    assert [int(line) for line, _ in revealed] == list(range(2, len(names) + 2)), done.stdout
    for name, (_, kind) in zip(names, revealed, strict=True):
        module = exports[name]
        if module == f"brakectl.{name}":
            assert kind == "types.ModuleType", (name, kind)
        elif inspect.isclass(getattr(brakectl, name)):
            assert f"{module}.{name}" in kind, (name, kind)  # the class: its constructor
        else:
            assert kind.startswith(("def ", "Overload(")), (name, kind)
    last = len(names) + 2
    assert f'use.py:{last}: error: Module has no attribute "no_such_name"' in done.stdout


# From the outside review of issue 8 (formerly tests/test_review_issue8.py):
def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        brakectl.no_such_name  # noqa: B018
    assert not hasattr(brakectl, "_private")
