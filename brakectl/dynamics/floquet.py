"""Floquet analysis of a periodic system: the front door :func:`floquet`.

It takes a :class:`~brakectl.dynamics.periodic.PeriodicSystem` (its multipliers from
:mod:`brakectl.dynamics.floquet_spectrum`) or the coupled brake-gear model's ``Params`` (its
periodic orbit and linearisation from :mod:`brakectl.dynamics.coupled_floquet`); both
engines sit below this module, so neither imports the other's front door (docs/floquet.md).
"""

from __future__ import annotations

from brakectl.dynamics.floquet_spectrum import FloquetResult, spectrum


def floquet(model, speed: float | None = None) -> FloquetResult:
    """Floquet multipliers, exponents and the stability verdict of a periodic system.

    Parameters
    ----------
    model : PeriodicSystem or Params
        A :class:`~brakectl.dynamics.periodic.PeriodicSystem`, or the parameters of the
        coupled brake-gear model (then ``speed`` is required): its periodic steady state at
        ``speed`` is found by shooting and linearised along the orbit
        (:func:`brakectl.dynamics.coupled_floquet.coupled_floquet`).
    speed : float, optional
        Disc speed (rad/s > 0), for the coupled model only.

    Returns
    -------
    FloquetResult

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> from brakectl.dynamics.periodic import PeriodicSystem
    >>> sys = PeriodicSystem.piecewise([(0.5, np.zeros((1, 1))), (0.5, -np.eye(1))])
    >>> brakectl.floquet(sys).growth_rates.round(12).tolist()
    [-0.5]
    """
    from brakectl.dynamics.periodic import PeriodicSystem
    from brakectl.models.params import Params

    if isinstance(model, PeriodicSystem):
        if speed is not None:
            raise ValueError("speed is for the coupled model; a PeriodicSystem has its own A(t)")
        m, V, neutral, errors = spectrum(model.factors(), model.period,
                                         model.sample_matrices())
        return FloquetResult(model=model, period=model.period, multipliers=m, modes=V,
                             neutral=neutral, errors=errors)
    if isinstance(model, Params):
        if speed is None:
            raise ValueError("floquet(params, speed): the coupled model needs a speed (rad/s)")
        from brakectl.dynamics.coupled_floquet import coupled_floquet

        return coupled_floquet(model, speed)
    raise ValueError(f"floquet: cannot analyse a {type(model).__name__}; give a "
                     "PeriodicSystem or the Params of the coupled brake-gear model")
