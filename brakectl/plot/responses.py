"""Time responses, spectra and the mesh stiffness of the coupled brake-gear model."""

from __future__ import annotations

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

from brakectl.plot.style import A4_WIDTH, PALETTE, get_axes, style

RESPONSE_PANELS = (("theta_M_dot",), ("q3_dot",), ("theta_P_dot", "theta_R_dot"), ("y1", "y2"),
                   ("q1",))
"""Rows of the response figure: motor, disc (paper Fig. 14), pinion and wheel (Fig. 15),
bearings (Fig. 16), disc tilt (where squeal shows)."""


SIGNAL_NAMES = {
    "theta_M_dot": r"motor $\dot\theta_M$", "q3_dot": r"disc $\dot q_3$",
    "theta_P_dot": r"pinion $\dot\theta_P$", "theta_R_dot": r"wheel $\dot\theta_R$",
    "y1": r"bearing $y_1$", "y2": r"bearing $y_2$", "q1": r"disc tilt $q_1$",
    "q2": r"disc tilt $q_2$",
}
"""Plot labels of the coupled model's signals (others are shown by their name)."""


_DISPLAY = {"m": (1e6, "µm"), "rad": (1e6, "µrad")}
"""Units shown in the response figure: displacements in µm, tilts in µrad."""


def _is_tilt(name):
    return name.removesuffix("_dot") in ("q1", "q2")


def _deviation(result, name):
    """Signal ``name`` about the static equilibrium (coordinates) or as it is (velocities)."""
    from brakectl.models.coupled import DOFS, static_equilibrium

    x = result.signal(name)
    if name in DOFS:
        x = x - static_equilibrium(result.model)[DOFS.index(name)]
    return x


def plot_envelope(t, x, ax=None, *, bins=500, color=None, label=None, fill=True):
    """Signal ``x(t)`` as the band between its minimum and maximum over ``bins`` equal
    stretches of time (a plain line when there are few samples per stretch).

    ``fill=False`` draws only the band's two edges (for a second signal on the same axes).

    Returns
    -------
    matplotlib artist or list of them
        The band (``PolyCollection``), its two edge lines, or the plain line.
    """
    t, x = np.asarray(t), np.asarray(x)
    with style():
        ax = get_axes(ax)
        if x.size < 4 * bins:
            return ax.plot(t, x, color=color, lw=0.8, label=label)[0]
        start = np.linspace(0, x.size, bins + 1).astype(int)
        lo, hi = np.minimum.reduceat(x, start[:-1]), np.maximum.reduceat(x, start[:-1])
        edges = np.append(t[start[:-1]], t[-1])
        lo, hi = np.append(lo, lo[-1]), np.append(hi, hi[-1])
        if not fill:
            return [ax.step(edges, y, where="post", color=color, lw=0.7,
                            label=label if y is hi else None)[0] for y in (hi, lo)]
        return ax.fill_between(edges, lo, hi, step="post", color=color, alpha=0.55, lw=0,
                               label=label)


def mark_mesh_orders(ax, f_mesh, orders, *, fmin=0.0, fmax=np.inf, color="0.3"):
    """Ticks on top of a spectrum's frame at the mesh harmonics ``n f_mesh``, labelled
    ``f_m`` for the mesh frequency and with the order ``n`` for the others.

    Returns
    -------
    matplotlib SecondaryAxis
        The top axis carrying the ticks.
    """
    from matplotlib.ticker import NullLocator

    f = [n * f_mesh for n in orders if fmin <= n * f_mesh <= fmax]
    top = ax.secondary_xaxis("top")
    top.xaxis.set_minor_locator(NullLocator())
    top.set_xticks(f, ["$f_m$" if n == 1 else f"{n}" for n in orders
                       if fmin <= n * f_mesh <= fmax])
    top.tick_params(axis="x", direction="in", length=4, width=1.0, pad=1.5, labelsize=6,
                    color=color, labelcolor=color)
    return top


def label_peaks(ax, freqs, amps, f_mesh=None, *, scale=1.0, fmax=None, tol_hz=0.0,
                color="k", side=None):
    """Mark peaks and label each with its frequency (and mesh order ``n f_m`` when it is
    within ``tol_hz`` of a harmonic).

    ``side`` puts the labels ``"left"`` or ``"right"`` of their peaks; default: right,
    except near the right end of a logarithmic axis.

    Returns
    -------
    list of matplotlib Text
    """
    texts = []
    right = fmax if fmax is not None else ax.get_xlim()[1]
    for f, a in zip(freqs, amps, strict=True):
        text = f"{f:.0f} Hz"
        if f_mesh:
            n = round(f / f_mesh)
            if n >= 1 and abs(f - n * f_mesh) <= tol_hz:
                text = f"${n if n > 1 else ''}f_m$\n{f:.0f} Hz"
        ax.plot(f, a * scale, "o", ms=3, mfc="none", mec=color, mew=0.8)
        near_right = (side == "left" if side is not None else
                      np.log(right / f) < 0.25 * np.log(right / ax.get_xlim()[0]))
        texts.append(ax.annotate(text, (f, a * scale), xytext=(-4 if near_right else 4, 2),
                                 textcoords="offset points", fontsize=6, color=color,
                                 ha="right" if near_right else "left", va="bottom",
                                 bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none",
                                           alpha=0.8)))
    return texts


def _declutter(fig, groups, step=7.0):
    """In each group of annotation texts, move texts down (``step`` points at a time)
    until none overlaps an earlier one of its group; needs a renderer (Agg), otherwise
    leaves them as they are. The figure is laid out once for all groups."""
    root = fig.get_figure(root=True)
    if not hasattr(root.canvas, "get_renderer"):
        return
    root.draw_without_rendering()
    renderer = root.canvas.get_renderer()
    pad = 6.0 * root.dpi / 72  # keep 6 points between labels
    for texts in groups:
        placed = []
        for text in texts:
            for _ in range(8):
                box = text.get_window_extent(renderer).padded(pad)
                if not any(box.overlaps(other) for other in placed):
                    break
                x, y = text.xyann
                text.xyann = (x, y - step)
            placed.append(text.get_window_extent(renderer))


def plot_response_report(result, fig=None, *, panels=RESPONSE_PANELS, titles=None,
                         squeal_hz=None, harmonics=3, spectrum_start=0.0, frange=(10.0, None),
                         zoom_periods=2.0, peaks=2):
    """Coupled time response, one row per group of signals: the whole run (envelope),
    a zoom at its end and the amplitude spectrum.

    Coordinates are shown about the static equilibrium, displacements in µm and tilts in
    µrad. The zoom shows the last ``zoom_periods`` mesh periods, with the two-pair
    (``k_max``) parts shaded; where the row's largest spectral peak would give more than
    30 cycles there (the tilts at 1.7 kHz) it shows the last 8 of its cycles instead. The
    spectra (from ``spectrum_start`` on, log-log) carry ticks at the first ``harmonics``
    mesh harmonics and labels at the row's ``peaks`` largest peaks; the squeal frequency
    is marked only on the brake-tilt rows, the only place it can appear (the tilts do not
    act back on the drivetrain).

    Parameters
    ----------
    result : SimulationResult
    fig : matplotlib Figure or SubFigure, optional
    panels : sequence of tuple of str
        Signals drawn together in one row (state or output names of the result).
    titles : sequence of str, optional
        Row titles; default: the signals' names (:data:`SIGNAL_NAMES`).
    squeal_hz : float, optional
        Frequency (Hz) of the brake's growing pole, marked on the tilt spectra.
    harmonics : int
        Number of mesh harmonics ticked on the spectra (1, 2, ...).
    spectrum_start : float
        Start (s) of the stretch the spectra are taken over (after the start-up transient).
    frange : (float, float or None)
        Frequency range (Hz) of the spectra and of the labelled peaks; None: Nyquist.
    zoom_periods : float
        Length of the zoom in mesh periods.
    peaks : int
        Peaks labelled per spectrum.

    Returns
    -------
    ndarray of Axes, shape (len(panels), 3)
        Per row: whole run, zoom, spectrum.
    """
    mesh = result.mesh
    f_mesh = mesh.frequency_hz
    t = result.time
    fmin, fmax = frange[0], frange[1] or 0.5 / (t[1] - t[0])
    with style(), mpl.rc_context({"axes.titlesize": 8, "axes.labelsize": 7.5,
                                  "xtick.labelsize": 7, "ytick.labelsize": 7,
                                  "legend.fontsize": 7}):
        if fig is None:
            fig = plt.figure(figsize=(A4_WIDTH, 1.6 * len(panels) + 0.4), layout="constrained")
        rows = fig.subfigures(len(panels), 1)
        rows = np.atleast_1d(rows)
        axes = np.empty((len(panels), 3), dtype=object)
        labels = []
        # envelope stretches of one mesh period: the band shows the amplitude over time
        bins = int(np.clip(round((t[-1] - t[0]) / mesh.period), 20, 500))
        for r, (row, names) in enumerate(zip(rows, panels, strict=True)):
            ax_t, ax_z, ax_f = row.subplots(1, 3, width_ratios=(1.0, 1.0, 1.15))
            axes[r] = ax_t, ax_z, ax_f
            spectra = [result.spectrum(n, start=spectrum_start) for n in names]
            scale, unit = _DISPLAY.get(spectra[0].unit, (1.0, spectra[0].unit))
            # zoom window: the last zoom_periods mesh periods, or 8 cycles of a fast row
            f_dom = spectra[0].peaks(1, fmin, fmax)[0]
            length = zoom_periods * mesh.period
            if f_dom.size and f_dom[0] * length > 30:
                length = 8.0 / f_dom[0]
            t0 = max(t[-1] - length, t[0])
            inside = t >= t0
            for i, (name, sp) in enumerate(zip(names, spectra, strict=True)):
                colour = PALETTE[i % len(PALETTE)]
                label = SIGNAL_NAMES.get(name, name)
                x = _deviation(result, name) * scale
                plot_envelope(t, x, ax=ax_t, bins=bins, color=colour, label=label,
                              fill=i == 0)
                ax_z.plot((t[inside] - t0) * 1e3, x[inside], color=colour, lw=0.8, label=label)
                keep = (sp.frequency_hz >= fmin) & (sp.frequency_hz <= fmax)
                ax_f.loglog(sp.frequency_hz[keep], sp.amplitude[keep] * scale, color=colour,
                            lw=0.7, label=label)
            ax_t.axvspan(t0, t[-1], color=PALETTE[4], alpha=0.5, lw=0, zorder=0)
            ax_t.plot(0.5 * (t0 + t[-1]), 1.0, "v", color=PALETTE[4], ms=5, clip_on=False,
                      transform=mpl.transforms.blended_transform_factory(ax_t.transData,
                                                                         ax_t.transAxes))
            # two-pair (k_max) parts of the mesh wave inside the zoom
            by_mesh = length == zoom_periods * mesh.period
            sw = np.concatenate([[t0], mesh.switching_times(t[-1], t0), [t[-1]]])
            for a, b in zip(sw[:-1], sw[1:], strict=True):
                if by_mesh and mesh.k(0.5 * (a + b)) == mesh.k_max != mesh.k_min:
                    ax_z.axvspan((a - t0) * 1e3, (b - t0) * 1e3, color="0.88", lw=0,
                                 zorder=0)
            ax_z.set_xlim(0, (t[-1] - t0) * 1e3)
            ax_t.set_xlim(t[0], t[-1])
            ax_t.set_ylabel(unit)
            ax_z.set_xlabel(f"t − {t0:.4g} s (ms)" + ("" if by_mesh else
                                                        f": last 8 cycles ({f_dom[0]:.0f} Hz)"))
            if r == len(panels) - 1:
                ax_t.set_xlabel("time t (s)")
                ax_f.set_xlabel("frequency (Hz)")
            ax_f.set_ylabel(f"amplitude ({unit})")
            # spectrum: range, mesh ticks, labelled peaks, squeal only on tilt rows
            top = max(float(sp.peaks(1, fmin, fmax)[1].max(initial=0)) for sp in spectra)
            top = top * scale or 1.0
            ax_f.set_xlim(fmin, fmax)
            ax_f.set_ylim(top * 1e-7, top * 1e3)
            tilt = any(_is_tilt(n) for n in names)
            if not tilt:  # the tilts carry no mesh harmonics worth marking
                mark_mesh_orders(ax_f, f_mesh, range(1, harmonics + 1), fmin=fmin, fmax=fmax)
            # the largest peaks of the row, at least a quarter decade apart
            best = []
            for a, f, i in sorted(((a, f, i) for i, sp in enumerate(spectra)
                                   for f, a in zip(*sp.peaks(20, fmin, fmax), strict=True)),
                                  reverse=True):
                if len(best) < peaks and all(abs(np.log10(f / g)) > 0.25 for _, g, _ in best):
                    best.append((a, f, i))
            df = spectra[0].frequency_hz[1]
            # a label goes left of its peak when another labelled peak is close on the right
            texts = [text for a, f, i in best
                     for text in label_peaks(
                         ax_f, [f], [a], None if tilt else f_mesh, scale=scale, fmax=fmax,
                         tol_hz=1.5 * df, color=PALETTE[i % len(PALETTE)],
                         side="left" if any(1 < g / f < 10 ** 0.45 for _, g, _ in best)
                         else None)]
            labels.append(texts)
            if squeal_hz is not None and tilt:
                ax_f.axvline(squeal_hz, color=PALETTE[1], ls="--", lw=0.8, zorder=0)
                at = [tx for tx, (_, f, _) in zip(texts, best, strict=True)
                      if abs(f - squeal_hz) <= 2 * df]
                if at:  # the peak is the squeal: say so on its label
                    at[0].set_text(f"squeal {squeal_hz:.0f} Hz")
                    at[0].set_color(PALETTE[1])
                else:
                    ax_f.text(squeal_hz, 0.97, f"squeal {squeal_hz:.0f} Hz ", color=PALETTE[1],
                              fontsize=6, ha="right", va="top",
                              transform=mpl.transforms.blended_transform_factory(
                                  ax_f.transData, ax_f.transAxes))
            ax_f.grid(True, which="major", alpha=0.3)
            if r == 0:  # column headers
                ax_t.set_title("whole run (envelope; orange: zoom)", loc="left", fontsize=7)
                ax_z.set_title(f"zoom, last {zoom_periods:g} mesh periods (grey: $k_{{max}}$)",
                               loc="left", fontsize=7)
                ax_f.set_title(f"amplitude spectrum from t = {spectrum_start:g} s", loc="left",
                               fontsize=7)
            title = (titles[r] if titles is not None
                     else " and ".join(SIGNAL_NAMES.get(n, n) for n in names))
            row.suptitle(title, x=0.005, ha="left", fontsize=8.5, fontweight="bold")
            if len(names) > 1:
                row.legend(*ax_z.get_legend_handles_labels(), loc="outside upper right",
                           ncols=len(names), frameon=False, handlelength=1.5,
                           columnspacing=1.0)
        _declutter(fig, labels)
    return axes


def plot_mesh_stiffness(mesh, ax=None, *, periods=3.0, n=4000):
    """The rectangular mesh-stiffness wave k(t) over ``periods`` mesh periods (paper Fig. 13).

    Parameters
    ----------
    mesh : MeshStiffness
    ax : matplotlib Axes, optional
    periods : float
        Length of the plotted interval in mesh periods.
    n : int
        Samples of the curve (the jumps are drawn vertical).
    """
    with style():
        ax = get_axes(ax)
        t_end = periods * mesh.period
        t = np.union1d(np.linspace(0.0, t_end, n), mesh.switching_times(t_end))
        # sample just before each switch too, so each jump is a vertical edge
        t = np.union1d(t, mesh.switching_times(t_end) - 1e-12 * t_end)
        ax.plot(t * 1e3, mesh.k(t) / 1e6, color=PALETTE[0], label="k(t)")
        ax.axhline(mesh.k_mean / 1e6, color=PALETTE[1], ls="--", lw=1.0,
                   label=f"mean {mesh.k_mean / 1e6:.0f} MN/m")
        ax.set_xlabel("time t (ms)")
        ax.set_ylabel("mesh stiffness (MN/m)")
        span = mesh.k_max - mesh.k_min
        ax.set_ylim((mesh.k_min - 0.25 * span - 1) / 1e6, (mesh.k_max + 0.6 * span + 1) / 1e6)
        ax.set_title(f"speed {mesh.speed:g} rad/s: period {mesh.period * 1e3:.3g} ms, "
                     f"mesh frequency {mesh.frequency_hz:.1f} Hz")
        ax.legend(loc="upper center", ncol=2)
    return ax


def plot_spectrum(spectrum, ax=None, *, label=None, color=None, fmax=None, log=True):
    """Amplitude spectrum (:class:`~brakectl.dynamics.simulation.Spectrum`) over frequency (Hz)."""
    with style():
        ax = get_axes(ax)
        f, a = spectrum.frequency_hz[1:], spectrum.amplitude[1:]
        (ax.semilogy if log else ax.plot)(f, a, color=color, lw=0.9,
                                          label=label or spectrum.signal)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(f"amplitude ({spectrum.unit})")
        if fmax is not None:
            ax.set_xlim(0, fmax)
    return ax


def plot_response(result, names=("theta_M_dot", "q3_dot", "q1"), ax=None, *, kinds=None):
    """Time signals of a response, one line per name and one axes per kind of signal.

    ``kinds`` maps each name to the label of its axes (e.g. ``"displacement (rad)"``,
    ``"velocity (rad/s)"``; each result's ``plot`` passes its own; default: one axes
    ``"signal"``), so that a velocity does not flatten a displacement on a shared axis. One
    kind: one axes (``ax`` if given), returned; several: a column of axes sharing the time
    axis, in the order the kinds first appear (``ax``: as many axes), returned as an
    array."""
    names = tuple(names)
    if kinds is None:
        kinds = dict.fromkeys(names, "signal")
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(kinds[name], []).append(name)
    with style():
        if len(groups) == 1:
            axes = [get_axes(ax)]
        elif ax is not None:
            axes = list(np.ravel(ax))
            if len(axes) != len(groups):
                raise ValueError(f"the signals are of {len(groups)} kinds (one axes each: "
                                 f"{', '.join(groups)}); pass {len(groups)} axes or ax=None")
        else:
            fig, axs = plt.subplots(len(groups), 1, sharex=True,
                                    figsize=(mpl.rcParams["figure.figsize"][0],
                                             1.2 + 1.5 * len(groups)))
            axes = list(np.ravel(axs))
        i = 0
        for a, (label, members) in zip(axes, groups.items(), strict=True):
            for name in members:
                a.plot(result.time, result.signal(name), color=PALETTE[i % len(PALETTE)],
                       lw=0.9, label=name)
                i += 1
            a.set_ylabel(label)
            a.legend(loc="upper right")
        axes[-1].set_xlabel("time t (s)")
    return axes[0] if len(axes) == 1 else np.array(axes, dtype=object)

