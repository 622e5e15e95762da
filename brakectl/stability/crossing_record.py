"""The crossing record: one eigenvalue through the imaginary axis, from solver to result.

Every stage that finds a crossing hands on the same frozen :class:`Crossing`: the CasADi
solver (:func:`brakectl.stability.engines.crossing.solve_crossing`) creates it with the swept value,
``omega``, the mode shape and its residual; the certified scan adds its bracket and the
growth slope, the reduced path the full model's backward error, the engine the direction
(each by :func:`dataclasses.replace`); :class:`~brakectl.CriticalSpeeds` and
:class:`~brakectl.CriticalValues` hold it as it is.

One record serves a speed sweep and a sweep of any other parameter at a fixed speed by
two real fields: ``value`` is the swept parameter's value (named ``name``, in ``unit``),
``speed`` the disc speed at the crossing. In a speed sweep (:func:`brakectl.critical_speeds`,
``name == "speed"``) the two are the same number; in a sweep of ``mu``, a factor or a gain
(:func:`brakectl.critical_values`) ``speed`` is the fixed speed of the sweep, ``None`` for a
model that does not depend on the speed.

Examples
--------
>>> import brakectl
>>> c = brakectl.critical_speeds(brakectl.preset("paper"))[0]
>>> c.name, round(c.value, 3), c.value == c.speed, c.direction
('speed', 6.658, True, 'destabilising')
>>> v = brakectl.critical_values(brakectl.preset("paper"), "mu", (0.0, 1.0), speed=7.0)[0]
>>> v.name, round(v.value, 4), v.speed
('mu', 0.39, 7.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

DESTABILISING = "destabilising"
STABILISING = "stabilising"


@dataclass(frozen=True)
class Crossing:
    """An eigenvalue crossing the imaginary axis as the swept parameter rises.

    Attributes
    ----------
    value : float
        The swept parameter's value at the crossing (its unit; rad/s for the speed).
    direction : {"destabilising", "stabilising"}
        Whether the eigenvalue moves into (``destabilising``) or out of the right
        half-plane as the value rises (``""`` until an engine has decided it).
    frequency_hz : float
        Frequency of the crossing mode ``|omega| / 2 pi`` (Hz); 0 for a divergence.
    growth_slope : float
        ``d Re(lambda) / d value`` at the crossing (1/s per unit of the parameter; NaN
        until an engine has computed it).
    mode_shape : ndarray, complex, optional
        Right eigenvector ``v`` of the crossing mode (unit length; of the DOFs for a
        quadratic model, of the states for a first-order one); ``None`` where no stage
        computed it (a divergence, or the 2-DOF Hurwitz count in a parameter).
    poles : int
        How many poles cross: 2 for a pair ``+-i omega``, 1 for a real pole through 0 (a
        divergence) or a pole of a complex model (no mirror image), 2 (or more) for poles
        through the origin together. Default: from the frequency.
    speed : float or None
        The disc speed at the crossing (rad/s): ``value`` itself in a speed sweep, the
        fixed speed of a sweep in another parameter, ``None`` for a speed-independent model.
    name, unit : str
        The swept parameter and its unit (``"speed"``, ``"rad/s"`` for a speed sweep).
    omega : float
        ``lambda = i omega`` at the crossing (rad/s): ``>= 0`` for a real model, signed for
        a complex one (which half of the axis).
    bracket : (float, float) or None
        The interval of the swept value in which the crossing is proven unique (the
        scan's), else ``None``.
    residual : float or None
        The solver's scaled residual ``|Q(i omega) v| / (scale |v|)``.
    backward_error : float or None
        The full model's backward error of a crossing found on a reduced model (the
        reduced path), else ``None``.
    """

    value: float
    direction: str = ""
    frequency_hz: float = -1.0
    growth_slope: float = math.nan
    mode_shape: np.ndarray | None = field(default=None, repr=False, compare=False)
    poles: int = 0
    speed: float | None = None
    name: str = field(default="speed", compare=False)
    unit: str = field(default="rad/s", compare=False)
    omega: float = field(default=math.nan, repr=False, compare=False)
    bracket: tuple[float, float] | None = field(default=None, repr=False, compare=False)
    residual: float | None = field(default=None, repr=False, compare=False)
    backward_error: float | None = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.frequency_hz < 0 and not math.isnan(self.omega):
            object.__setattr__(self, "frequency_hz", abs(self.omega) / (2 * math.pi))
        elif math.isnan(self.omega) and self.frequency_hz >= 0:
            object.__setattr__(self, "omega", 2 * math.pi * self.frequency_hz)
        if self.speed is None and self.name == "speed":
            object.__setattr__(self, "speed", self.value)
        if not self.poles:
            object.__setattr__(self, "poles", 2 if self.frequency_hz > 0 else 1)

    @property
    def signed_poles(self) -> int:
        """Change of the unstable-pole count at the crossing: its poles, signed by direction."""
        return self.poles * (1 if self.direction == DESTABILISING else -1)

    def directed(self, slope: float) -> Crossing:
        """This crossing with ``growth_slope = slope`` and the direction its sign gives."""
        from dataclasses import replace

        return replace(self, growth_slope=slope,
                       direction=DESTABILISING if slope > 0 else STABILISING)

    def to_dict(self) -> dict:
        """A speed crossing: ``{"speed", "direction", "frequency_hz", "poles"}``; a crossing
        in another parameter: ``{"value", "direction", "frequency_hz", "poles"}`` (the forms
        of :meth:`CriticalSpeeds.to_dict` and :meth:`CriticalValues.to_dict`); a complex
        model's single pole also ``"omega"`` (rad/s, signed: which half of the axis)."""
        key = "speed" if self.name == "speed" else "value"
        out = {key: self.value, "direction": self.direction,
               "frequency_hz": self.frequency_hz, "poles": self.poles}
        if self.frequency_hz > 0 and self.poles == 1 and not math.isnan(self.omega):
            out["omega"] = self.omega
        return out

    @property
    def what_crosses(self) -> str:
        """``"1741 Hz"``; ``"191.9 Hz, one pole at -i omega"`` for a complex model's pole
        (which half of the axis); at 0 Hz how many poles pass through the origin."""
        if self.frequency_hz > 0 and self.poles == 1:  # a complex model's: no mirror image
            how = f"{self.frequency_hz:.6g} Hz, one pole"
            if not math.isnan(self.omega):  # which half of the axis: the sign of omega
                how += f" at {'-' if self.omega < 0 else '+'}i omega"
            return how
        if self.frequency_hz > 0:
            return f"{self.frequency_hz:.6g} Hz"
        if self.poles == 1:
            return "0 Hz: a real pole through the origin"
        return f"0 Hz: {self.poles} poles through the origin together"

    @property
    def summary(self) -> str:
        """``"destabilising at 6.658 rad/s (1741 Hz)"``, ``"stabilising at mu = 0.39 (1741
        Hz)"`` (:attr:`what_crosses` in the brackets)."""
        how = self.what_crosses
        if self.name == "speed":
            return f"{self.direction} at {self.value:.10g} rad/s ({how})"
        unit = "" if self.unit == "-" else f" {self.unit}"
        return f"{self.direction} at {self.name} = {self.value:.10g}{unit} ({how})"


def first_instability(lo: float, unstable_at_lo: int, crossings) -> float | None:
    """The lowest value of a sweep at which the model is unstable: ``lo`` when it is unstable
    there, else the first destabilising crossing's value (``None``: stable throughout). The
    critical speed of :class:`~brakectl.CriticalSpeeds` and the critical value of
    :class:`~brakectl.CriticalValues`."""
    if unstable_at_lo > 0:
        return float(lo)
    first = [c.value for c in crossings if c.direction == DESTABILISING]
    return first[0] if first else None


def speed_independent_summary(unstable_poles: int) -> str:
    """The summary of a speed sweep of a model that does not depend on the speed."""
    from brakectl.results import count

    state = (f"unstable at every speed ({count(unstable_poles, 'unstable pole')})"
             if unstable_poles else "stable at every speed")
    return f"the model does not depend on the speed: {state}"
