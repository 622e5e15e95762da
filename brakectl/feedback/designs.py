"""Standard controller designs for the paper brake, with python-control.

- :func:`lqr_gain`: ``control.lqr`` state feedback ``M = -K x`` at one speed, with the
  energy weight ``Q = diag(k_t, k_t, I_D1, I_D2)`` (twice the tilts' potential and kinetic
  energy) and ``R = r I``;
- :func:`observer_controller`: that state feedback acting on a Kalman estimate
  (``control.lqe``) from one sensor: ``xh' = (A - B K - L C) xh + L y``, ``u = -K xh`` —
  a controller in the negative-feedback convention with input ``sensor`` and outputs
  ``M1, M2``, for :func:`brakectl.closed_loop`.

Both are designed for the brake at one speed; used at other speeds the model they hold is
wrong, which :func:`brakectl.critical_speeds` of the closed loop then shows.

Examples
--------
>>> import brakectl
>>> from brakectl.feedback.designs import lqr_gain
>>> lqr_gain(brakectl.preset("paper"), 100.0, r=1e-2).shape
(2, 4)
"""

from __future__ import annotations

import numpy as np

from brakectl.feedback.closed_loop import brake_plant
from brakectl.models.params import Params


def lqr_gain(params: Params, speed: float, *, r: float = 1e-2) -> np.ndarray:
    """LQR gain ``K`` (2 x 4, N m per rad and per rad/s) of the brake at ``speed``.

    ``Q = diag(k_t, k_t, I_D1, I_D2)``, ``R = r I`` (``r`` in J/(N m)^2, > 0).
    """
    import control as ct

    if not np.isfinite(r) or r <= 0:
        raise ValueError(f"r = {r!r} must be a finite number > 0")
    b = params.brake
    plant = brake_plant(params)
    A = plant.family.state_matrix(speed)
    Q = np.diag([b.k_t, b.k_t, b.I_D1, b.I_D2])
    K, _, _ = ct.lqr(A, plant.B, Q, r * np.eye(2))
    return np.asarray(K)


def observer_controller(params: Params, speed: float, K, sensor: str, *,
                        process_noise: float, sensor_noise: float, rim_angle: float = 0.0):
    """State feedback ``K`` on a Kalman estimate from the single output ``sensor``.

    Parameters
    ----------
    params : Params
    speed : float
        Design speed (rad/s): the observer holds the brake model of this speed.
    K : array_like (2, 4)
        State-feedback gain, ``M = -K x``.
    sensor : str
        One brake output (``q1``, ``q2``, ``q1_dot``, ``q2_dot``, ``w_rim``, ``w_rim_dot``).
    process_noise : float
        Intensity (N^2 m^2 s) of independent white-noise moments on ``M1`` and ``M2``.
    sensor_noise : float
        Intensity of the sensor's white noise (its unit squared times s).
    rim_angle : float
        Angle of the rim sensor (rad), as in :func:`brakectl.closed_loop`.

    Returns
    -------
    control.StateSpace
        Input ``sensor``, outputs ``M1, M2``, states ``xh_q1 ...`` (the estimate).
    """
    import control as ct

    plant = brake_plant(params, rim_angle=rim_angle)
    if sensor not in plant.outputs:
        raise ValueError(f"unknown sensor {sensor!r}; the brake's outputs are: "
                         f"{', '.join(plant.outputs)}")
    A = plant.family.state_matrix(speed)
    B = plant.B
    C = plant.C[[plant.outputs.index(sensor)]]
    K = np.asarray(K, dtype=float)
    L, _, _ = ct.lqe(A, B, C, process_noise * np.eye(2), sensor_noise * np.eye(1))
    L = np.asarray(L)
    return ct.ss(A - B @ K - L @ C, L, K, np.zeros((2, 1)), inputs=[sensor],
                 outputs=["M1", "M2"], states=[f"xh_{x}" for x in plant.family.states],
                 name="observer_controller")
