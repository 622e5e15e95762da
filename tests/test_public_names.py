"""Every public name of ``brakectl`` is exported once: two modules claiming the same name in
``brakectl/__init__.py``'s table would silently hand users whichever came last."""

from collections import Counter

import brakectl


def test_no_public_name_is_claimed_by_two_modules():
    names = [n for module_names in brakectl._PUBLIC.values() for n in module_names]
    twice = sorted(n for n, c in Counter(names).items() if c > 1)
    assert twice == []


def test_sensitivity_is_the_design_one_and_rank_correlation_the_study_one():
    assert brakectl.sensitivity.__module__ == "brakectl.design.sensitivity"
    assert brakectl.rank_correlation.__module__ == "brakectl.studies.summary"
