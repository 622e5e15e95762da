"""The certified engines behind one interface, chosen from a table (as ``scipy.integrate``'s
``solve_ivp`` picks its method by name).

Each engine of :data:`ENGINES` says whether it can run a :class:`Problem` (``refusal``: the
one-line reason it cannot), whether ``method="auto"`` picks it (``auto``), and runs it
(``run``: the crossings, each a :class:`~brakectl.stability.crossing_record.Crossing`, and
the unstable counts at the ends):

============  ==========================================================================
``hurwitz``   the exact Hurwitz count of a 2-DOF quadratic model, in the speed or in any
              parameter (the pencil of a :class:`~brakectl.models.sweep.Sweep`)
              (:mod:`brakectl.stability.engines.hurwitz_crossings`)
``reduced``   a large quadratic model on its modal basis, checked and repaired on the full
              model (:mod:`brakectl.stability.engines.reduced_scan`); auto above
              :data:`REDUCE_ABOVE_DOF` DOFs with a cutoff below which lie fewer than
              :data:`REDUCE_BELOW_SHARE` of the modes (a quarter,
              :data:`REDUCE_BELOW_SHARE_DENSE_BASIS`, when the basis would be scanned
              densely and the whole model by the block scan)
``block``     the certified block scan of a large family: one eigen-decomposition reused
              over long intervals, only the near-axis modes re-diagonalised
              (:mod:`brakectl.stability.engines.block_scan`); auto above
              :data:`~brakectl.stability.engines.block_scan.BLOCK_ABOVE_STATES` states
              (after ``reduced``: without a cutoff, or with one that keeps most modes)
``scan``      the certified interval scan of any family
              (:mod:`brakectl.stability.engines.interval_certificate`), the fallback
============  ==========================================================================

:func:`choose` is the one dispatcher of :func:`brakectl.critical_speeds` and
:func:`brakectl.critical_values`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from brakectl.models.family import SpeedFamily
from brakectl.models.state_family import StateFamily
from brakectl.models.sweep import Sweep
from brakectl.stability.certification import CertificationError
from brakectl.stability.crossing_record import Crossing
from brakectl.stability.engines.crossing import is_complex
from brakectl.stability.engines.divergence import unstable_count

REDUCE_ABOVE_DOF = 150
"""``method="auto"`` takes the reduced path above this size when a band or cutoff is given
(the dense scan of the 100-DOF ``disk_brake100`` takes about 1 s; of 400 DOF about a
minute)."""
REDUCE_BELOW_SHARE = 0.5
"""... and only when fewer than this share of the model's undamped modes lie below the
cutoff (:func:`brakectl.models.reduction.modes_below`, no eigen-decomposition), where the
same engine would scan the reduced model (``reduced_scan.inner_scan``) and the whole one
(both the block scan, above ``BLOCK_ABOVE_STATES`` states, or both the dense interval scan):
half the modes make its eigen-decompositions 8 times cheaper, which pays for the path's one
or two scans of the basis and its factorisations of the full model (docs/stability.md, "When
`auto` reduces": 500 DOF, 244 modes, 4.9 against 13.2 CPU s)."""
REDUCE_BELOW_SHARE_DENSE_BASIS = 0.25
"""The share instead when the basis would be scanned densely (at most ``BLOCK_ABOVE_STATES``
reduced states) but the whole model by the block scan: the dense scan costs about 17 times
the block scan of a family of the same size, so the reduction pays at a quarter of the modes
and not at half (250 DOF, half the modes: 5.4 against 2.7 CPU s for the block scan of the
whole model; 500 DOF, 22 %: 6.1 against 12.6)."""


@dataclass(frozen=True, eq=False)
class Problem:
    """What an engine runs on: a family in one variable ``s`` over ``[lo, hi]``.

    For a speed sweep ``family`` is the model's speed family and ``s`` the speed; for a
    sweep in another parameter ``sweep`` is set (its family, or its 2-DOF pencil, in the
    engine variable; ``family`` then ``None`` for a pencil without one, e.g. ``alpha``) and
    the engines return crossings in the parameter's values. ``cutoff_hz``: the reduced
    path's modal cutoff, if any.
    """

    family: SpeedFamily | StateFamily | None
    lo: float
    hi: float
    cutoff_hz: float | None = None
    sweep: Sweep | None = None

    @classmethod
    def of_sweep(cls, sw: Sweep) -> Problem:
        a, b = sw.variable_range
        return cls(None if sw.pieces is not None else sw.family, a, b, sweep=sw)


@dataclass(frozen=True)
class Run:
    """An engine's answer: the crossings, the unstable counts at the range ends (``None``:
    to be counted on the family), the speeds where the count is to be checked as well (the
    Hurwitz polynomial's touching roots), and the reduced path's scan (``details``)."""

    crossings: tuple[Crossing, ...]
    ends: tuple[int, int] | None
    checkpoints: tuple[float, ...] = ()
    details: object = None


def _real_only(method: str, problem: Problem) -> str | None:
    if problem.family is not None and is_complex(problem.family):
        return (f"method={method!r} needs real matrices; a model with complex ones "
                "(hysteretic damping) is certified by method='scan'")
    return None


class HurwitzEngine:
    """The exact Hurwitz count of a 2-DOF quadratic model
    (:mod:`~brakectl.stability.engines.hurwitz_crossings`)."""

    name = "hurwitz"

    def refusal(self, problem: Problem) -> str | None:
        return _real_only(self.name, problem)

    def auto(self, problem: Problem) -> bool:
        if problem.sweep is not None:
            return problem.sweep.pieces is not None
        fam = problem.family
        return isinstance(fam, SpeedFamily) and not fam.is_complex and fam.n == 2

    def run(self, problem: Problem) -> Run:
        from brakectl.stability.engines.hurwitz_crossings import hurwitz_crossings, pencil_crossings

        if problem.sweep is not None:
            crossings, ends = pencil_crossings(problem.sweep)
            return Run(tuple(crossings), ends)
        if isinstance(problem.family, StateFamily):
            raise ValueError("the Hurwitz count needs a 2-DOF quadratic model; use "
                             "method='scan' for a first-order family")
        crossings, touches = hurwitz_crossings(problem.family, problem.lo, problem.hi)
        return Run(tuple(crossings), None, tuple(touches))


class ScanEngine:
    """The certified interval scan of any family
    (:mod:`~brakectl.stability.engines.interval_certificate`)."""

    name = "scan"

    def refusal(self, problem: Problem) -> str | None:
        return None

    def auto(self, problem: Problem) -> bool:
        return True

    def run(self, problem: Problem) -> Run:
        from brakectl.stability.engines.interval_certificate import scan_crossings

        if problem.sweep is not None:
            return _scan_sweep(problem.sweep, scan_crossings)
        crossings, ends = scan_crossings(problem.family, problem.lo, problem.hi)
        return Run(tuple(crossings), ends)


def _states(family) -> int:
    """State dimension of a family (``2 n`` for a quadratic one)."""
    return family.A0.shape[0] if isinstance(family, StateFamily) else 2 * family.n


class BlockEngine:
    """The certified block scan of a large family
    (:mod:`~brakectl.stability.engines.block_scan`)."""

    name = "block"

    def refusal(self, problem: Problem) -> str | None:
        if problem.sweep is not None and problem.family is None:
            return ("method='block' needs the sweep's family in one variable; this sweep is "
                    "a 2-DOF pencil (method='hurwitz')")
        return None

    def auto(self, problem: Problem) -> bool:
        from brakectl.stability.engines.block_scan import BLOCK_ABOVE_STATES

        fam = problem.family
        return fam is not None and _states(fam) > BLOCK_ABOVE_STATES

    def run(self, problem: Problem) -> Run:
        from brakectl.stability.engines.block_scan import block_scan_crossings

        if problem.sweep is not None:
            return _scan_sweep(problem.sweep, block_scan_crossings)
        crossings, ends = block_scan_crossings(problem.family, problem.lo, problem.hi)
        return Run(tuple(crossings), ends)


class ReducedEngine:
    """A large quadratic model on its modal basis, checked on the full model
    (:mod:`~brakectl.stability.engines.reduced_scan`)."""

    name = "reduced"

    def refusal(self, problem: Problem) -> str | None:
        return _real_only(self.name, problem)

    def auto(self, problem: Problem) -> bool:
        from brakectl.models.reduction import modes_below
        from brakectl.stability.engines.block_scan import BLOCK_ABOVE_STATES

        fam = problem.family
        if not (problem.sweep is None and isinstance(fam, SpeedFamily) and not fam.is_complex
                and fam.n > REDUCE_ABOVE_DOF and problem.cutoff_hz is not None):
            return False
        # the basis is of (sym K0, M) whatever the speed (reduced_scan, step 1), so K0 counts
        kept = modes_below(fam, problem.cutoff_hz)
        dense_basis = 2 * kept <= BLOCK_ABOVE_STATES < 2 * fam.n
        return kept < (REDUCE_BELOW_SHARE_DENSE_BASIS if dense_basis
                       else REDUCE_BELOW_SHARE) * fam.n

    def run(self, problem: Problem) -> Run:
        if not isinstance(problem.family, SpeedFamily):
            raise ValueError("method='reduced' needs a quadratic model (a SpeedFamily); a "
                             "first-order family is scanned whole (method='scan')")
        if problem.cutoff_hz is None:
            raise ValueError("method='reduced' needs a cutoff_hz (the highest undamped mode "
                             "kept) or a frequency_band (the cutoff is then twice its upper "
                             "end)")
        from brakectl.stability.engines.reduced_scan import reduced_scan

        scan = reduced_scan(problem.family, problem.lo, problem.hi, problem.cutoff_hz)
        return Run(scan.crossings, scan.ends, details=scan)


ENGINES = {e.name: e for e in (HurwitzEngine(), ScanEngine(), ReducedEngine(), BlockEngine())}
"""The engines by the name ``method=`` takes."""
AUTO_ORDER = ("hurwitz", "reduced", "block", "scan")
"""``method="auto"``: the first engine of these whose ``auto`` accepts the problem."""


def choose(method: str, problem: Problem, exclude: tuple[str, ...] = ()):
    """The engine ``method`` names (``"auto"``: by :data:`AUTO_ORDER`, without the engines
    ``exclude`` names), or a one-line ``ValueError``: an unknown method, or one that cannot
    run this problem."""
    if method == "auto":
        return next(ENGINES[k] for k in AUTO_ORDER
                    if k not in exclude and ENGINES[k].auto(problem))
    if method not in ENGINES:
        raise ValueError(f"method must be 'auto', 'hurwitz', 'scan' or a large-model engine "
                         f"('reduced', 'block'), got {method!r}")
    engine = ENGINES[method]
    reason = engine.refusal(problem)
    if reason is not None:
        raise ValueError(reason)
    return engine


def account(family, crossings, lo: float, hi: float, ends=None, checkpoints=(),
            unit: str = "rad/s") -> tuple[list[Crossing], tuple[int, int]]:
    """The crossings sorted, checked to account for the unstable poles.

    The net count of crossings (:attr:`~brakectl.stability.crossing_record.Crossing.signed_poles`)
    must turn the unstable-pole count at ``lo`` into the one at ``hi`` (``ends``, default
    counted on ``family``), and give the count of the eigenvalues at every speed of
    ``checkpoints`` (e.g. the Hurwitz polynomial's touching roots, where two crossings could
    hide); else a :class:`CertificationError`.
    """
    crossings = sorted(crossings, key=lambda c: c.value)
    if ends is None:
        ends = (unstable_count(family, lo), unstable_count(family, hi))
    if ends[0] + sum(c.signed_poles for c in crossings) != ends[1]:
        raise CertificationError(
            f"crossings found ({len(crossings)}) do not account for the unstable poles at the "
            f"range ends ({ends[0]} at {lo:g}, {ends[1]} at {hi:g} {unit})"
        )
    for s in checkpoints:
        expected = ends[0] + sum(c.signed_poles for c in crossings if c.value < s)
        if unstable_count(family, s) != expected:
            raise CertificationError(
                f"near {s:.10g} rad/s the Hurwitz determinant only touches zero but the "
                "eigenvalues show an unstable window there: two crossings closer together "
                "than double precision resolves"
            )
    return crossings, tuple(int(e) for e in ends)


def _cleared(fam: SpeedFamily | StateFamily, a: float, b: float, rtol: float) -> bool:
    """``|A(s) v| <= 2 |[A0; A1/a; b A2; b^2 A3] v|`` on ``[a, b]``: a smallest singular value
    of ``A(s)`` at one ``s`` (the middle or an end) above ``4 rtol`` times the stack's
    Frobenius norm (``>=`` its largest singular value) leaves no vector the full rigid-body
    test would count. A quadratic family has a pole at 0 where ``K(s)`` is singular: the
    same test on ``K(s)`` and its terms ``Km1/a, K0, b K1, b^2 K2``."""
    if isinstance(fam, SpeedFamily):
        d = fam.dense()
        terms, at = (d.Km1 / a, d.K0, b * d.K1, b * b * d.K2), fam.stiffness
    else:
        terms, at = (fam.A0, fam.A1 / a, b * fam.A2, b * b * fam.A3), fam.state_matrix
    stack = math.sqrt(sum(np.linalg.norm(X) ** 2 for X in terms))
    return any(np.linalg.svd(at(x), compute_uv=False)[-1] > 4 * rtol * stack
               for x in (0.5 * (a + b), b, a))


def _balanced(fam: StateFamily, s: float) -> StateFamily:
    """``fam`` under the diagonal similarity ``D^-1 (.) D`` that balances ``A(s)`` (LAPACK's
    ``gebal``, scaling only; ``D`` holds powers of 2, so the scaling is exact). The null
    vectors of every term map by ``D^-1``, so the rigid-body test counts the same ones, but
    its tolerance relative to the largest singular value no longer mistakes the identity
    block of a model whose ``M^-1 K`` is ``(2 pi 5 kHz)^2`` for a null space (the 400-DOF
    in-band family's friction sweep: "400 rigid-body modes")."""
    import scipy.linalg

    _, (d, _) = scipy.linalg.matrix_balance(fam.state_matrix(s), permute=False, separate=True)
    ratio = d[None, :] / d[:, None]
    return StateFamily(*(X * ratio for X in fam.terms), states=fam.states)


def _scan_sweep(sw: Sweep, scan) -> Run:
    """The certified scan of the first-order family of a sweep in ``s``, mapped back to values.

    ``scan(family, lo, hi) -> (crossings, ends)``: the engine's certified scan
    (:func:`~brakectl.stability.engines.interval_certificate.scan_crossings` or one with its
    contract; the distributed scan passes its own).

    As :func:`brakectl.critical_speeds` with ``method="scan"``, except the rigid-body test:
    a vector in the null space of ``A(s)`` at every ``s`` is in that of
    ``A`` at the middle of the range (or an end), so one SVD there (instead of that of the
    stacked terms, :func:`~brakectl.stability.engines.preconditions.rigid_body_modes`) clears the
    model when that matrix is well away from singular (:func:`_cleared`); only otherwise the
    full test runs. Both run on the balanced family (:func:`_balanced`) of a first-order
    family, on the stiffness of a quadratic one (the exact family of a named factor,
    :attr:`brakectl.models.sweep.Sweep.exact`).
    """
    from brakectl.stability.engines.preconditions import RIGID_RTOL, check_no_rigid_body
    from brakectl.stability.engines.sweep_ends import check_not_at_ends, end_counts

    end_counts(sw)  # no pole on the axis at an end (the scan's counts there are its own)
    fam = sw.family
    a, b = sw.variable_range
    where = (f"{sw.name} swept as the variable s = ({sw.name} + {sw.shift:g}) / {sw.scale:g} "
             "(its values shown as rad/s): ")
    # a quadratic family's test is on K(s) alone, with no identity block to balance against
    balanced = fam if isinstance(fam, SpeedFamily) else _balanced(fam, 0.5 * (a + b))
    if not _cleared(balanced, a, b, RIGID_RTOL):
        check_no_rigid_body(balanced, a, b, where=where)
    try:
        crossings, ends = scan(fam, a, b)
        crossings, ends = account(fam, crossings, a, b, ends=ends)
    except np.linalg.LinAlgError as exc:
        raise CertificationError(f"{where}a linear-algebra step failed ({exc})") from None
    except CertificationError as exc:
        raise CertificationError(f"{where}{exc}") from None
    crossings = [replace(c, value=float(sw.value_of(c.value)), speed=sw.speed,
                         growth_slope=c.growth_slope / sw.scale, name=sw.name, unit=sw.unit,
                         bracket=None if c.bracket is None else
                         tuple(float(sw.value_of(x)) for x in c.bracket))
                 for c in crossings]
    check_not_at_ends(sw, crossings)
    return Run(tuple(crossings), ends)
