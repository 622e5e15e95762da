"""Bifurcation diagram of limit cycles: amplitude over speed (:class:`brakectl.LimitCycles`)."""

from __future__ import annotations

import numpy as np

from brakectl.plot.style import get_axes, style


def plot_limit_cycles(cycles, ax=None, *, dof: str | None = None):
    """Amplitude of ``dof`` over the speed: stable cycles solid, unstable dashed, each
    Hopf point (amplitude 0) and fold marked, the amplitudes of cycles with pad lift-off
    shaded (a branch with ``lift_off``); ``dof`` defaults to the DOF with the largest
    amplitude anywhere. Returns the axes."""
    dofs = cycles.dofs
    if dof is None:
        peaks = [max((float(b.amplitude[:, j].max()) for b in cycles.branches if len(b)),
                     default=0.0) for j in range(len(dofs))]
        j = int(np.argmax(peaks))
    elif dof in dofs:
        j = dofs.index(dof)
    else:
        raise ValueError(f"unknown DOF {dof!r}; the DOFs are: {', '.join(dofs)}")
    with style():
        ax = get_axes(ax)
        labelled = set()
        for k, b in enumerate(cycles.branches):
            if not len(b):
                continue
            s = np.concatenate([[b.hopf.speed], b.speed])
            a = np.concatenate([[0.0], b.amplitude[:, j]])
            st = np.concatenate([[b.stable[0]], b.stable])
            # each fold drawn on the curve (between its cycles; index + 1: the Hopf point)
            for f in sorted((f for f in cycles.folds if f.branch == k and f.after >= 0),
                            key=lambda f: -f.after):
                i = f.after + 2
                s = np.insert(s, i, f.speed)
                a = np.insert(a, i, f.amplitude[dofs[j]])
                st = np.insert(st, i, st[i - 1])
            color = f"C{k % 10}"
            start = 0
            for i in range(1, s.size + 1):
                if i == s.size or st[i] != st[start]:
                    stop = min(i + 1, s.size)  # overlap one point: no gap in the curve
                    key = "stable" if st[start] else "unstable"
                    ax.plot(s[start:stop], a[start:stop], color=color,
                            ls="-" if st[start] else "--",
                            label=f"{key} cycles" if key not in labelled and k == 0 else None)
                    labelled.add(key)
                    start = i
        # cycles on which a contact point lifts off (a model with unilateral contact): the
        # amplitudes from the first such cycle up, shaded
        for b in cycles.branches:
            lifted = (np.any(b.lift_off, axis=1) if getattr(b, "lift_off", None) is not None
                      and len(b) else np.zeros(0, bool))
            if np.any(lifted):
                low = (float(cycles.model.lift_off_amplitude(b.hopf)[j])
                       if hasattr(cycles.model, "lift_off_amplitude")
                       else float(b.amplitude[lifted, j].min()))
                ax.axhspan(low,
                           float(b.amplitude[lifted, j].max()), color="0.85", zorder=0,
                           label=None if "lift" in labelled else "pad lift-off")
                labelled.add("lift")
        for h in cycles.hopf:
            ax.plot([h.speed], [0.0], "kx", ms=8,
                    label=None if "hopf" in labelled else "Hopf point")
            labelled.add("hopf")
        for f in cycles.folds:
            ax.plot([f.speed], [f.amplitude[dofs[j]]], "ko", mfc="none", ms=7,
                    label=None if "fold" in labelled else "fold")
            labelled.add("fold")
        ax.set_xlabel("disc speed Ω (rad/s)")
        # the DOF's unit where the model names it (the brake's tilts: rad); a model file's
        # DOFs are in the units its matrices were written in
        units = getattr(cycles.model, "dof_units", None)
        unit = units[j] if units else "model units"
        ax.set_ylabel(f"amplitude of {dofs[j]} ({unit}, half peak-to-peak)")
        if labelled:
            ax.legend()
    return ax
