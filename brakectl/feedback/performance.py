"""Actuator effort and stability margins of a closed loop across speed.

**Effort.** A white-noise disturbance moment ``w_j`` of intensity ``W`` (N^2 m^2 s: two-sided
PSD, ``E[w(t) w(t')] = W delta(t - t')``) acts at each actuated input, independently; the
RMS of the moment the controller then applies at actuator ``i`` is
``sqrt(W) ||T_{w -> u_i}||_2``, the H2 norm of the closed loop from the disturbances to
that moment (``control.norm(sys, 2)``, a Lyapunov equation). Infinite where the closed loop
is unstable.

**Margins.** Loop at a time: the loop is broken at actuator ``i`` with the other loops
closed, ``L_i = [L (I + E_i L)^-1]_ii`` (``E_i`` the identity without entry ``i``, ``L`` the
loop transfer of :meth:`ClosedLoop.loop_transfer`). ``control.disk_margins`` (skew 0, the
balanced disk) of ``L_i`` on a frequency grid refined around every pole gives the disk
margin and its gain (dB) and phase (deg) margins; ``control.stability_margins`` the classical
gain and phase margins from the crossovers. (MIMO disk margins need slycot, not installed:
the loop-at-a-time margins are reported instead.) Where the closed loop is unstable the
margins are NaN; where the open loop is unstable (the brake above its critical speed) the
crossover margins are not the Nyquist margins, and the disk margin is the one to read.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.feedback.closed_loop import ClosedLoop
from brakectl.models.family import check_speed
from brakectl.results import finite_or_none, write_csv


@dataclass(frozen=True, eq=False)
class LoopPerformance:
    """Effort and margins of a closed loop at each speed.

    Attributes
    ----------
    speeds : ndarray (k,)
    actuators : tuple of str
    stable : ndarray (k,) of bool
        Closed loop stable at the speed.
    rms_moment : ndarray (k, m)
        RMS applied moment per actuator (N m) for the disturbance ``intensity``.
    disk_margin, disk_gain_margin_db, disk_phase_margin_deg : ndarray (k, m)
        Loop-at-a-time disk margin (balanced), its gain (dB) and phase (deg) margins.
    gain_margin_db, phase_margin_deg : ndarray (k, m)
        Loop-at-a-time crossover margins (``control.stability_margins``).
    intensity : float
        Intensity of each white-noise disturbance moment (N^2 m^2 s).
    model : ClosedLoop
        The closed loop that was analysed.
    """

    speeds: np.ndarray
    actuators: tuple[str, ...]
    stable: np.ndarray
    rms_moment: np.ndarray
    disk_margin: np.ndarray
    disk_gain_margin_db: np.ndarray
    disk_phase_margin_deg: np.ndarray
    gain_margin_db: np.ndarray
    phase_margin_deg: np.ndarray
    intensity: float
    model: ClosedLoop

    def __repr__(self) -> str:
        return (f"LoopPerformance({self.speeds.size} speeds {self.speeds[0]:g}.."
                f"{self.speeds[-1]:g} rad/s, actuators={self.actuators})")

    COLUMNS = ("rms_moment_n_m", "disk_margin", "disk_gain_margin_db",
               "disk_phase_margin_deg", "gain_margin_db", "phase_margin_deg")
    """The per-actuator columns of :meth:`to_csv`, in the order of :meth:`_arrays`."""

    def _arrays(self) -> tuple[np.ndarray, ...]:
        return (self.rms_moment, self.disk_margin, self.disk_gain_margin_db,
                self.disk_phase_margin_deg, self.gain_margin_db, self.phase_margin_deg)

    def to_dict(self) -> dict:
        """JSON-ready: ``{"speeds", "actuators", "stable", "intensity", "rms_moment_n_m",
        "disk_margin", ...}`` (:attr:`COLUMNS`, each a list of rows, one per speed, one entry
        per actuator); an infinite or undefined value (an unstable loop's RMS moment, a
        margin without crossover) is ``null``."""
        return {"speeds": self.speeds.tolist(), "actuators": list(self.actuators),
                "stable": [bool(x) for x in self.stable], "intensity": self.intensity,
                **{k: [[finite_or_none(x) for x in row] for row in a.tolist()]
                   for k, a in zip(self.COLUMNS, self._arrays(), strict=True)}}

    def to_csv(self, path: str | Path) -> None:
        """One row per (speed, actuator): ``speed_rad_s, actuator, stable`` (1/0) and
        :attr:`COLUMNS` (``inf`` where infinite, empty where undefined)."""
        arrays = self._arrays()
        write_csv(path, ["speed_rad_s", "actuator", "stable", *self.COLUMNS],
                  ([s, a, bool(self.stable[k]), *(x[k, i] for x in arrays)]
                   for k, s in enumerate(self.speeds) for i, a in enumerate(self.actuators)))

    def plot(self, ax=None):
        """Disk margin and RMS moment over speed (see :func:`brakectl.plot.feedback`)."""
        from brakectl.plot.feedback import plot_performance

        return plot_performance(self, ax=ax)


def _frequencies(*pole_sets) -> np.ndarray:
    """A log grid 10..1e6 rad/s refined around every lightly damped pole."""
    parts = [np.geomspace(10.0, 1e6, 1500)]
    for poles in pole_sets:
        for p in poles:
            w, d = abs(p.imag), abs(p.real)
            if w > 0:
                width = 20 * d + 1e-3 * w
                parts.append(np.linspace(max(w - width, 1.0), w + width, 401))
    return np.unique(np.concatenate(parts))


def loop_performance(loop: ClosedLoop, speeds, *, intensity: float = 1.0) -> LoopPerformance:
    """RMS actuator moment and loop-at-a-time margins of ``loop`` at each speed.

    Parameters
    ----------
    loop : ClosedLoop
    speeds : array_like
        Disc speeds (rad/s > 0).
    intensity : float
        Intensity ``W`` (N^2 m^2 s, > 0) of each white-noise disturbance moment.

    Returns
    -------
    LoopPerformance

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> loop = brakectl.closed_loop(brakectl.preset("paper"), 5.0 * np.eye(2),
    ...                             sensors=("q1_dot", "q2_dot"))
    >>> perf = brakectl.loop_performance(loop, [50.0])
    >>> bool(perf.stable[0]), perf.rms_moment.shape
    (True, (1, 2))
    """
    import control as ct

    s = np.atleast_1d(check_speed(speeds)).astype(float)
    intensity = float(intensity)
    if not np.isfinite(intensity) or intensity <= 0:
        raise ValueError(f"intensity = {intensity!r} must be a finite number > 0 (N^2 m^2 s)")
    acts = loop.actuators
    m = len(acts)
    shape = (s.size, m)
    out = {k: np.full(shape, np.nan) for k in ("rms", "dm", "dgm", "dpm", "gm", "pm")}
    stable = np.zeros(s.size, dtype=bool)
    for k, speed in enumerate(s):
        cl_poles = loop.poles(speed)
        stable[k] = bool(np.all(cl_poles.real < 0))
        if not stable[k]:
            out["rms"][k] = np.inf
            continue
        sys = loop.system(speed)
        for i, a in enumerate(acts):
            out["rms"][k, i] = np.sqrt(intensity) * float(ct.norm(sys[[a], :], 2))
        L = loop.loop_transfer(speed)
        omega = _frequencies(cl_poles, loop.plant.family.poles(speed))
        for i in range(m):
            E = np.eye(m)
            E[i, i] = 0.0
            Li = ct.feedback(L, ct.ss([], [], [], E))[i, i] if m > 1 else L
            dm, dgm, dpm = ct.disk_margins(Li, omega, skew=0.0)
            gm, pm, *_ = ct.stability_margins(Li)
            out["dm"][k, i], out["dgm"][k, i], out["dpm"][k, i] = dm, dgm, dpm
            out["gm"][k, i] = 20 * np.log10(gm) if np.isfinite(gm) and gm > 0 else np.inf
            out["pm"][k, i] = pm
    return LoopPerformance(speeds=s, actuators=tuple(acts), stable=stable,
                           rms_moment=out["rms"], disk_margin=out["dm"],
                           disk_gain_margin_db=out["dgm"], disk_phase_margin_deg=out["dpm"],
                           gain_margin_db=out["gm"], phase_margin_deg=out["pm"],
                           intensity=intensity, model=loop)
