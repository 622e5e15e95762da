"""The final certificate of a critical-speed result: crossings must explain the eigenvalues.

The crossings found are checked against unstable-pole counts from an independent eigenvalue
computation (numpy eigenvalues of the state matrix typed from the spec in
``reference_crossings``, not brakectl's), at the range ends and at the Hurwitz polynomial's
touching roots.
A list of crossings that does not explain them is rejected, never returned.
"""

import pytest
from conftest import TABLE1
from reference_crossings import unstable_count

import brakectl
from brakectl.stability.critical_speed import CertificationError, certified_result, critical_speeds


@pytest.fixture
def family():
    return brakectl.brake_family(brakectl.preset("paper"))


def unstable(family, s):
    """Unstable poles of the paper preset (``family``) at ``s``, from the spec's matrices."""
    return unstable_count(TABLE1, "four_contact", s)


def test_missing_crossing_is_rejected(family):
    # 6.658 rad/s lies inside (1, 10): no crossing cannot explain 0 -> 2 unstable poles
    assert (unstable(family, 1.0), unstable(family, 10.0)) == (0, 2)
    with pytest.raises(CertificationError, match="do not account"):
        certified_result(family, [], (1.0, 10.0), "hurwitz")


def test_window_at_a_checkpoint_is_rejected(family):
    # stable at both ends of (1, 5), but a checkpoint at 8 rad/s sees two unstable poles:
    # a pair of crossings there would have been missed
    assert unstable(family, 8.0) == 2
    with pytest.raises(CertificationError, match="unstable window"):
        certified_result(family, [], (1.0, 5.0), "hurwitz", checkpoints=[8.0])


def test_consistent_crossings_pass(family):
    found = critical_speeds(family, (1.0, 10.0))
    again = certified_result(family, list(found.crossings), (1.0, 10.0), "hurwitz",
                             checkpoints=[2.0, 9.0])
    assert [c.speed for c in again.crossings] == [c.speed for c in found.crossings]
    assert again.unstable_poles == (unstable(family, 1.0), unstable(family, 10.0))
