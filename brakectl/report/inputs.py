"""What the sections of one report share, each computed once (when first needed).

A section reads its inputs from a :class:`ReportInputs` instead of recomputing them or
passing them on through a mutable dictionary: the critical speeds (per phase angle of the
paper's brake, and at the model's own), the two operating points and the modal table at the
lower one are computed by the first section that asks and then reused by the others.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from brakectl.models.family import SpeedFamily
from brakectl.models.params import Params
from brakectl.report.comparison import ALPHAS
from brakectl.stability.critical_speed import CriticalSpeeds, critical_speeds

if TYPE_CHECKING:
    from brakectl.report.settings import ReportSettings


@dataclass(frozen=True, eq=False)
class ReportInputs:
    """The model, the settings and the analyses more than one section needs.

    Attributes
    ----------
    model : Params or SpeedFamily
    settings : ReportSettings
    set_by_user : tuple of str
        Parameters (or named factors) the user set: their origin is "set by the user".
    """

    model: Params | SpeedFamily
    settings: ReportSettings
    set_by_user: tuple[str, ...] = ()

    @property
    def is_family(self) -> bool:
        return isinstance(self.model, SpeedFamily)

    @cached_property
    def alphas(self) -> list[float | None]:
        """The phase angles studied: the paper's four (four contacts), the parameters' own
        (two contacts: alpha is unused), ``[None]`` for a speed family (no alpha)."""
        if self.is_family:
            return [None]
        if self.model.model == "four_contact":
            return list(ALPHAS)
        return [self.model.brake.alpha]

    @cached_property
    def critical_by_alpha(self) -> dict[float | None, CriticalSpeeds]:
        """:func:`~brakectl.critical_speeds` over the report's range at each of
        :attr:`alphas` (``None``: the family itself)."""
        rng = self.settings.speed_range
        return {a: critical_speeds(self.model if a is None
                                   else self.model.with_value("alpha", a), rng)
                for a in self.alphas}

    @cached_property
    def critical(self) -> CriticalSpeeds:
        """The critical speeds of the model itself (its own alpha)."""
        if self.is_family:
            return self.critical_by_alpha[None]
        return critical_speeds(self.model, self.settings.speed_range)

    @cached_property
    def operating_speeds(self) -> list[float]:
        """The simulated speeds: the critical speed (10 rad/s if there is none above the
        range's lower end) times each of ``settings.operating_points``."""
        crit = self.critical.critical_speed
        base = crit if crit is not None and crit > self.settings.speed_range[0] else 10.0
        return [base * f for f in self.settings.operating_points]

    @cached_property
    def modal(self):
        """The coupled model's :func:`~brakectl.modal_table` at the lower operating point."""
        from brakectl.stability.poles.modal import modal_table

        return modal_table(self.model, self.operating_speeds[0])
