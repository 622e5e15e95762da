"""Critical friction as stability charts (issue 18, point 9).

1. **The paper brake** (``paper`` preset, four contacts) for the four phase angles of the
   paper (alpha = pi/6, pi/4, pi/3, pi/2; model spec, Fig. 11): the chart in disc speed
   0.1..20 rad/s x friction coefficient mu 0..2 (its physical range). Each chart's one
   curve is at once "critical speed over mu" (the paper's Fig. 10) and "critical mu over
   speed"; the regions carry their unstable-pole counts.
   Also Fig. 11's question as one chart: alpha 0..pi x speed 0.1..1e4 rad/s (log axis).
2. **A Hoffmann-type 2-DOF mode-coupling model** (Hoffmann, Fischer, Allgaier & Gaul 2002,
   Mech. Res. Commun. 29:197-205: a mass pressed on a moving belt, two inclined springs,
   a contact spring, the friction force proportional to the normal force): built here in
   code with our own numbers (m = 1 kg, k1 = 1e6 N/m at 30 deg, k2 = 5e5 N/m at 150 deg,
   contact stiffness k3 = 1e6 N/m), dampers c_x = 1 N s/m (tangential) and c_y (normal).
   Chart: friction 0..1 x c_y 0.05..5 N s/m. The undamped critical friction, where the two
   eigenfrequencies merge, is the closed form ``mu_0 = (k12 + (k11 - k22)^2 / (4 k12)) / k3``
   (k22 with the contact spring); the damped one is the zero of the Hurwitz determinant,
   linear in mu (written out in ``tests/stability/test_chart.py``); both are printed beside the
   chart's curve.

Writes to ``analyses/out/``: ``fig_critical_friction_paper.png`` (four panels),
``fig_critical_friction_paper.csv`` (alpha, curve, speed, mu, frequency),
``fig_critical_friction_alpha.png`` and ``.csv``, ``fig_critical_friction_hoffmann.png``,
``fig_critical_friction_hoffmann.csv`` and
``fig_critical_friction.txt`` (the numbers quoted in analyses/README.md).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot

OUT = Path(__file__).resolve().parent / "out"
ALPHAS = {"π/6": math.pi / 6, "π/4": math.pi / 4, "π/3": math.pi / 3, "π/2": math.pi / 2}
SPEED = ("speed", 0.1, 20.0)
MU = ("mu", 0.0, 2.0)
ALPHA = ("alpha", 0.0, math.pi)
SPEED_WIDE = ("speed", 0.1, 1e4)
SPEEDS_QUOTED = (5.0, 6.0, 7.0, 8.0)
"""Speeds (rad/s) at which the critical friction is quoted."""
HOFFMANN = {"m": 1.0, "k1": 1e6, "k2": 5e5, "k3": 1e6, "alpha1_deg": 30.0,
            "alpha2_deg": 150.0, "c_x": 1.0}
FRICTION = ("friction", 0.0, 1.0)
C_Y = ("c_y", 0.05, 5.0)


def hoffmann_model(h=HOFFMANN):
    """The Hoffmann-type model as a speed-independent family with the named factors
    ``friction`` (the friction coefficient) and ``c_y`` (normal damper, N s/m), and its
    stiffness entries ``(k11, k12, k22, k3)``."""
    a1, a2 = math.radians(h["alpha1_deg"]), math.radians(h["alpha2_deg"])
    k1, k2, k3 = h["k1"], h["k2"], h["k3"]
    k11 = k1 * math.cos(a1) ** 2 + k2 * math.cos(a2) ** 2
    k12 = k1 * math.cos(a1) * math.sin(a1) + k2 * math.cos(a2) * math.sin(a2)
    k22 = k1 * math.sin(a1) ** 2 + k2 * math.sin(a2) ** 2 + k3
    fam = brakectl.SpeedFamily.from_terms(
        {"M": h["m"] * np.eye(2), "K0": np.array([[k11, k12], [k12, k22]]),
         "C0": np.diag([h["c_x"], 0.0])},
        factors={"friction": {"K0": np.array([[0.0, -k3], [0.0, 0.0]])},
                 "c_y": {"C0": np.diag([0.0, 1.0])}},
        parameters={"friction": 0.3, "c_y": 1.0}, dofs=("x", "y"), name="hoffmann")
    return fam, (k11, k12, k22, k3)


def undamped_critical_friction(k, m=1.0) -> float:
    """Where the two frequencies of the undamped model merge (discriminant zero)."""
    k11, k12, k22, k3 = k
    return (k12 + (k11 - k22) ** 2 / (4 * k12)) / k3


def damped_critical_friction(cx, cy, k, m=1.0) -> float:
    """Zero of the Hurwitz determinant ``a3 a2 a1 - a4 a1^2 - a0 a3^2`` (linear in mu)."""
    k11, k12, k22, k3 = k
    a4, a3 = m * m, m * (cx + cy)
    a2 = m * (k11 + k22) + cx * cy
    a1 = cx * k22 + cy * k11
    a00 = k11 * k22 - k12**2
    return (a3 * a2 * a1 - a4 * a1**2 - a00 * a3**2) / (a3**2 * k12 * k3)


def _critical_mu(chart, speed):
    """The curve's friction values at one speed (interpolated along the polyline)."""
    out = []
    for c in chart.curves:
        x, y = c.x, c.y
        for i in np.flatnonzero((x[:-1] - speed) * (x[1:] - speed) <= 0):
            if x[i + 1] != x[i]:
                out.append(y[i] + (speed - x[i]) * (y[i + 1] - y[i]) / (x[i + 1] - x[i]))
    return sorted(set(out))


def paper_charts(lines):
    charts, times = {}, {}
    base = brakectl.preset("paper")
    for label, a in ALPHAS.items():
        t = time.perf_counter()
        charts[label] = brakectl.stability_chart(base.with_value("alpha", a), SPEED, MU)
        times[label] = time.perf_counter() - t
        lines.append(f"alpha = {label}: {charts[label].summary} ({times[label]:.2f} s)")
        for s in SPEEDS_QUOTED:
            mus = _critical_mu(charts[label], s)
            ends = [charts[label].unstable_poles(s, m) for m in MU[1:]]
            lines.append(f"  speed {s:g} rad/s: critical mu "
                         + (", ".join(f"{m:.4f}" for m in mus) if mus else "none in 0..2")
                         + f" (unstable poles {ends[0]} at mu = {MU[1]:g}, {ends[1]} at "
                         f"mu = {MU[2]:g})")
    cols = min(2, len(charts))
    rows = math.ceil(len(charts) / cols)
    fig, axes = plot.subplots(rows, cols, figsize=(plot.A4_WIDTH, 0.4 * rows * plot.A4_WIDTH),
                              sharex=True, sharey=True, squeeze=False)
    for ax, (label, ch) in zip(axes.ravel(), charts.items(), strict=True):
        ch.plot(ax=ax)
        ax.set_title(f"α = {label}: {ch.curves[0].frequency_hz.mean():.0f} Hz mode",
                     fontsize=8)
    fig.suptitle("Critical friction over disc speed, paper brake (four contacts): shaded "
                 "unstable, numbers = unstable poles", fontsize=9)
    plot.save(fig, str(OUT / "fig_critical_friction_paper"))
    with open(OUT / "fig_critical_friction_paper.csv", "w") as fh:
        fh.write("alpha_rad,curve,speed_rad_s,mu,frequency_hz\n")
        for label, ch in charts.items():
            for i, c in enumerate(ch.curves):
                for x, y, f in zip(c.x, c.y, c.frequency_hz, strict=True):
                    fh.write(f"{ALPHAS[label]!r},{i},{x!r},{y!r},{f!r}\n")
    return charts, times


def alpha_chart(lines):
    """Fig. 11's question as a chart: alpha 0..pi x speed 0.1..1e4 rad/s (log), mu = 0.3."""
    t = time.perf_counter()
    ch = brakectl.stability_chart(brakectl.preset("paper"), ALPHA, SPEED_WIDE, log=("speed",))
    dt = time.perf_counter() - t
    lines.append(f"alpha x speed (mu = 0.3): {ch.summary} ({dt:.2f} s)")
    for c in ch.curves:
        i = int(np.argmin(c.y))
        lines.append(f"  curve {c.frequency_hz.min():.5g}..{c.frequency_hz.max():.5g} Hz: lowest "
                     f"speed {c.y[i]:.5g} rad/s at alpha = {math.degrees(c.x[i]):.2f} deg; "
                     f"at alpha = 0: {c.y[int(np.argmin(c.x))]:.6g} rad/s")
    fig, ax = plot.subplots(figsize=(plot.A4_WIDTH, 0.62 * plot.A4_WIDTH))
    ch.plot(ax=ax)
    with plot.style():
        plot.degree_ticks(ax, step=30, minor=10)
        ax.set_xlabel("phase angle α between the two contacts of a pad (°)")
        ax.set_title("Fig. 11 as a chart: critical and re-stabilising speeds over α "
                     "(paper preset, μ = 0.3)", fontsize=9)
    plot.save(fig, str(OUT / "fig_critical_friction_alpha"))
    ch.to_csv(OUT / "fig_critical_friction_alpha.csv")
    return ch


def hoffmann_chart(lines):
    fam, k = hoffmann_model()
    cx = HOFFMANN["c_x"]
    t = time.perf_counter()
    ch = brakectl.stability_chart(fam, FRICTION, C_Y)
    dt = time.perf_counter() - t
    mu0 = undamped_critical_friction(k)
    closed = np.array([damped_critical_friction(cx, cy, k) for cy in ch.curves[0].y])
    err = float(np.max(np.abs(ch.curves[0].x - closed)))
    lines.append(f"Hoffmann-type model: {ch.summary} ({dt:.2f} s)")
    lines.append(f"  undamped critical friction (frequencies merge): {mu0:.6f}")
    for cy in (0.05, 0.2, 0.5, cx, 2.0, 5.0):
        lines.append(f"  c_y = {cy:g} N s/m (c_x = {cx:g}): critical friction "
                     f"{damped_critical_friction(cx, cy, k):.6f} (Hurwitz closed form)")
    for r in (0.0, 1.0, math.inf):
        lim = (damped_critical_friction(1e-9, 0.0, k) if r == 0 else
               damped_critical_friction(1e-9, 1e-9, k) if r == 1 else
               damped_critical_friction(0.0, 1e-9, k))
        lines.append(f"  vanishing damping with c_y / c_x = {r:g}: critical friction {lim:.6f}")
    lines.append(f"  chart curve vs the closed form: largest difference {err:.2e}")
    i = int(np.argmax(ch.curves[0].x))
    lines.append(f"  largest critical friction on the curve {ch.curves[0].x[i]:.6f} at c_y = "
                 f"{ch.curves[0].y[i]:.4g} N s/m (a fold of c_y over friction)")
    fig, ax = plot.subplots(figsize=(plot.A4_WIDTH, 0.62 * plot.A4_WIDTH))
    ch.plot(ax=ax)
    with plot.style():
        ax.axvline(mu0, color="0.3", ls="--", lw=0.9)
        ax.annotate(f"undamped: μ = {mu0:.4f}", (mu0, C_Y[2]), xytext=(4, -12),
                    textcoords="offset points", fontsize=7)
        ax.axhline(cx, color="0.5", ls=":", lw=0.8)
        ax.annotate("c_y = c_x", (FRICTION[2], cx), xytext=(-4, 3), textcoords="offset points",
                    ha="right", fontsize=7)
        ax.set_xlabel("friction coefficient μ")
        ax.set_ylabel("normal damping c_y (N s/m), c_x = 1 N s/m")
        ax.set_title("Hoffmann-type mode-coupling model: critical friction over damping",
                     fontsize=9)
    plot.save(fig, str(OUT / "fig_critical_friction_hoffmann"))
    ch.to_csv(OUT / "fig_critical_friction_hoffmann.csv")
    return ch


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    lines = []
    paper_charts(lines)
    alpha_chart(lines)
    hoffmann_chart(lines)
    text = "\n".join(lines)
    (OUT / "fig_critical_friction.txt").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
