"""Closed loops: open- against closed-loop pole maps, a squealing brake being quieted."""

from __future__ import annotations

from brakectl.plot.responses import plot_envelope
from brakectl.plot.style import PALETTE, get_axes, style


def plot_quieting(response, ax=None):
    """Disc tilt ``q1`` (µrad, envelope) over time, the applied moments on a second axis,
    and the time the controller switches on.

    Parameters
    ----------
    response : ClosedLoopResponse
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
        The tilt axes (the moments are on its ``twinx``).
    """
    r = response.response
    with style():
        ax = get_axes(ax)
        plot_envelope(r.time, 1e6 * r.state("q1"), ax=ax, color=PALETTE[0], label="tilt $q_1$")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(r"disc tilt $q_1$ (µrad)")
        ax.axvline(response.switch_on, color="0.3", ls=":", lw=1)
        ax.annotate("controller on", (response.switch_on, 0.95), xycoords=("data", "axes fraction"),
                    ha="left", va="top", fontsize="small", xytext=(3, 0),
                    textcoords="offset points")
        twin = ax.twinx()
        for j, name in enumerate(response.actuators):
            plot_envelope(r.time, response.moments[:, j], ax=twin, color=PALETTE[1 + j],
                          label=f"moment {name}", fill=False)
        twin.set_ylabel("applied moment (N m)")
        handles = ax.get_legend_handles_labels()
        more = twin.get_legend_handles_labels()
        ax.legend(handles[0] + more[0], handles[1] + more[1], loc="lower right",
                  fontsize="small")
    return ax


def plot_growth_rates(speeds, curves: dict, ax=None, *, linestyles=None):
    """Largest growth rate over speed of several models (e.g. open and closed loops).

    Parameters
    ----------
    speeds : array_like
        Disc speeds (rad/s).
    curves : dict
        Label -> largest growth rate (1/s) at each speed.
    ax : matplotlib Axes, optional
    linestyles : sequence of str, optional
        One per curve (default solid).

    Returns
    -------
    matplotlib Axes
    """
    with style():
        ax = get_axes(ax)
        styles = linestyles or ["-"] * len(curves)
        for (label, g), ls in zip(curves.items(), styles, strict=True):
            ax.plot(speeds, g, ls=ls, label=label)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_xlabel("disc speed Ω (rad/s)")
        ax.set_ylabel(r"largest growth rate Re $\lambda$ (1/s)")
        ax.legend(loc="best", fontsize="small")
    return ax


def plot_pole_maps(open_map, closed_map, ax=None, *, labels=("open loop", "closed loop")):
    """Largest growth rate over speed of two pole maps on one speed grid (e.g. open and
    closed loop); see :func:`plot_growth_rates`."""
    return plot_growth_rates(open_map.speeds,
                             {labels[0]: open_map.growth_rate.max(axis=1),
                              labels[1]: closed_map.growth_rate.max(axis=1)}, ax=ax)


def plot_performance(perf, ax=None):
    """Loop-at-a-time disk margin (left axis) and RMS applied moment (right) over speed.

    Parameters
    ----------
    perf : LoopPerformance
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
        The margin axes (the moments are on its ``twinx``).
    """
    with style():
        ax = get_axes(ax)
        twin = ax.twinx()
        for i, a in enumerate(perf.actuators):
            ax.plot(perf.speeds, perf.disk_margin[:, i], color=PALETTE[i], label=f"disk margin {a}")
            twin.plot(perf.speeds, perf.rms_moment[:, i], color=PALETTE[i], ls="--",
                      label=f"RMS moment {a}")
        ax.set_xscale("log")
        twin.set_yscale("log")
        ax.set_xlabel("disc speed Ω (rad/s)")
        ax.set_ylabel("disk margin α (loop at a time)")
        twin.set_ylabel("RMS moment (N m)")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = twin.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, loc="best", fontsize="small")
    return ax
