"""Every public name of ``brakectl`` is exported once: two modules claiming the same name in
``brakectl/__init__.py``'s table would silently hand users whichever came last."""

import ast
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


# From the outside review of issue 8 (formerly tests/test_review_issue8.py):
def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        brakectl.no_such_name  # noqa: B018
    assert not hasattr(brakectl, "_private")
