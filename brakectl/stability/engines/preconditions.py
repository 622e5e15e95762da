"""What every certified engine checks of a model before it counts crossings: that it is damped,
and that it has no rigid-body (free) mode.

A model without damping (every damping term skew) has its poles on the imaginary axis over
whole intervals; a free mode keeps a pole at 0 at every speed. Either way an unstable-pole
count would be decided by rounding, so :func:`check_damped` and :func:`check_no_rigid_body`
refuse the model with a one-line reason naming what to change. The engines
(:mod:`brakectl.stability.engines.table`) and the reduced path run them.
"""

from __future__ import annotations

import numpy as np

from brakectl.models.family import DAMPING, SpeedFamily
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily
from brakectl.results import count
from brakectl.stability.certification import CertificationError

SKEW_RTOL = 1e-10
"""A damping matrix with ``|X + X^T| <= SKEW_RTOL max |X|`` is skew (gyroscopic): it adds no
damping (the tolerance of :func:`~brakectl.models.family.check_gyroscopic`)."""


def _damps(X) -> bool:
    """True when ``X`` is not skew-symmetric (to :data:`SKEW_RTOL`): it damps."""
    size = abs(X).max() if X.shape[0] else 0.0
    if not size > 0:
        return False
    return bool(abs(X + X.T).max() > SKEW_RTOL * size)


def check_damped(family: SpeedFamily, where: str = "", model=None) -> None:
    """``CertificationError`` for a model without damping: every damping term (``C1``,
    ``C0``, ``G``, ``C2``, at the current factor values) skew-symmetric.

    With a skew (gyroscopic) damping alone the characteristic polynomial is even in
    ``lambda``: the poles are symmetric about the imaginary axis, so the model is at best
    marginally stable, its poles on the axis over whole speed intervals, and no crossing
    is isolated -- a count would be decided by rounding. The advice names what gives this
    model damping: the paper's fields for a ``Params`` ``model``, else the family's named
    factors that scale a non-skew damping term, or its matrices ``C0``, ``C1``.
    """
    if not any(_damps(getattr(family, k)) for k in DAMPING):
        raise CertificationError(
            f"{where}the model has no damping (C0 = C1 = 0, every damping term skew): it is "
            "at best marginally stable, with poles on the imaginary axis over whole speed "
            f"intervals, so no crossing is isolated; {_damping_advice(family, model)}")


RIGID_RTOL = 1e-9
"""A common null vector of the stiffness terms within this (relative to the largest singular
value of the stacked terms, see :func:`check_no_rigid_body`) is a rigid-body mode: entries
written with 9 significant digits (an FE export) leave a true null vector about this far from
exact, and a mode that much stiffer has its pole decided by the data, not by rounding."""


RIGID_DENSE_MAX_DOF = 2000
"""Up to this size :func:`critical_speeds` looks for a rigid-body mode on the full model (a
dense SVD of a 2n x n matrix); above it only the reduced path runs, and it checks its
modal basis, which holds every 0 Hz undamped mode
(:func:`~brakectl.stability.engines.reduced_scan.reduced_scan`)."""


def rigid_body_modes(family: SpeedFamily | StateFamily, lo: float, hi: float) -> int:
    """Number of modes whose pole stays at 0 at every speed of ``[lo, hi]`` (rad/s).

    ``lambda = 0`` is a pole at speed ``s`` iff ``K(s) = Km1/s + K0 + s K1 + s^2 K2`` is
    singular (a first-order family: ``A(s)``). A vector ``v`` (or a left one ``w``) with
    ``K_k v = 0`` for every stiffness term keeps it there at every speed: the dimension of
    the common null space, from the singular values of ``[Km1/lo; K0; hi K1; hi^2 K2]`` (its
    columns for a left null vector) below :data:`RIGID_RTOL` times the largest. Scaling by
    the range's speeds makes the test bound ``|K(s) v|`` over the whole range; a first-order
    family stacks ``A0, A1/lo, hi A2, hi^2 A3``.
    """
    if isinstance(family, StateFamily):
        terms = [family.A0, family.A1 / lo, hi * family.A2, hi**2 * family.A3]
    else:
        d = family.dense()
        terms = [np.asarray(d.K0), hi**2 * np.asarray(d.K2)]
        terms += [c * np.asarray(X) for c, X in ((1 / lo, d.Km1), (hi, d.K1)) if np.any(X)]
    n = terms[0].shape[0]
    out = 0
    for stacked in (np.vstack(terms), np.hstack(terms)):  # right and left null vectors
        sv = np.linalg.svd(stacked, compute_uv=False)
        if not sv[0] > 0:
            return n  # no stiffness at all: every mode is free
        out = max(out, int(np.sum(sv <= RIGID_RTOL * sv[0])))
    return out


def check_no_rigid_body(family: SpeedFamily | StateFamily, lo: float, hi: float,
                        where: str = "") -> None:
    """``CertificationError`` for a model with a rigid-body (free) mode in ``[lo, hi]``.

    Such a mode (:func:`rigid_body_modes`) puts a pole at exactly 0 at every speed, so the
    model is at best marginally stable and any unstable-pole count would be decided by the
    rounding of that pole (``Re ~ +-1e-16``). Refused rather than deflated: see
    ``docs/stability.md`` (Limits).
    """
    r = rigid_body_modes(family, lo, hi)
    if not r:
        return
    if isinstance(family, StateFamily):
        what = "A0..A3 share a null vector"
    else:
        names = ["K0", *(k for k in ("Km1", "K1") if np.any(getattr(family.dense(), k))), "K2"]
        what = f"{', '.join(names[:-1])} and {names[-1]} share a null vector"
    if r > 1:
        what = what.replace("a null vector", f"{r} null vectors")
    raise CertificationError(
        f"{where}the model has {count(r, 'rigid-body mode')} ({what}): a pole stays at 0 at "
        "every speed, so stability is marginal at best; constrain the free DOF or remove the "
        "mode")


def _damping_advice(family: SpeedFamily, model) -> str:
    """How to give an undamped ``model`` (its ``family``) damping, in its own terms."""
    if isinstance(model, Params):
        return "give it damping (d, d_t) or friction (mu and N0 > 0)"
    scaling = []
    for f, terms in family.factors.items():
        damped = [k for k in ("C0", "C1", "G", "C2") if k in terms and _damps(terms[k])]
        if damped:
            scaling.append(f"{f} = {family.parameters[f]:g} (scales {', '.join(damped)})")
    if scaling:
        return (f"its damping comes from the named factor{'s' if len(scaling) > 1 else ''} "
                f"{'; '.join(scaling)}: give {'one' if len(scaling) > 1 else 'it'} a nonzero "
                "value")
    return ("give it a damping matrix C0 or a friction-direction damping C1 (in a model "
            "file: C0 or C1 in [matrices])")
