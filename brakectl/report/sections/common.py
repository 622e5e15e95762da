"""Pieces shared by the sections of every model kind: figures, number formats, the notes
and sentences both kinds write, and the sections that read the same for both (sensitivity)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from brakectl.models.contract import parameter_unit
from brakectl.plot.vector import figure_svg_pdf
from brakectl.report.comparison import ALPHAS
from brakectl.report.document import Figure, Note, Paragraph, Section, Table
from brakectl.stability.boundary import stability_boundary
from brakectl.stability.stability_map import stability_map

ALPHA_NAMES = {ALPHAS[0]: "π/6", ALPHAS[1]: "π/4", ALPHAS[2]: "π/3", ALPHAS[3]: "π/2"}


def figure(draw: Callable, width: float, height: float, caption: str) -> Figure:
    """A figure drawn once, kept as SVG (the HTML page) and vector PDF (the A4 pages)."""
    svg, pdf = figure_svg_pdf(draw, width, height)
    return Figure(svg=svg, pdf=pdf, width=width, height=height, caption=caption)


def alpha_text(a: float) -> str:
    name = next((v for k, v in ALPHA_NAMES.items() if math.isclose(k, a)), None)
    return f"{name} ({math.degrees(a):.4g}°)" if name else f"{a:.6g} rad ({math.degrees(a):.4g}°)"


def value_text(value: float, unit: str) -> str:
    text = f"{value:.6g}"
    return f"{text} ({math.degrees(value):.4g}°)" if unit == "rad" else text


def not_applicable(key: str, title: str, what: str) -> Section:
    return Section(key, title, [Note(f"Does not apply to this model: {what} needs the paper's "
                                     "brake parameters (--params or --preset).")])


def lower_end_text(curves) -> str:
    """A sentence naming the values at which a boundary is unstable at the range's lower
    end (triangles in the figure), or ``""``."""
    low = [f"{name} = {v:.4g}" for name, by_label in curves.items() for b in by_label.values()
           for v, r in zip(b.values, b.results, strict=True) if r.unstable_poles[0]]
    if not low:
        return ""
    more = f" and {len(low) - 6} more" if len(low) > 6 else ""
    return (" The model is unstable at the range's lower end, its critical speed there "
            f"(triangles), at {', '.join(low[:6])}{more}.")


# --- critical speeds -------------------------------------------------------------------------

def critical_speed_rows(inputs, label: Callable) -> list[tuple]:
    """Rows ``(alpha label, speed, direction, frequency, remark)`` of every crossing at each
    studied alpha; the range's lower end first where the model is unstable there."""
    from brakectl.results import count

    lo, hi = inputs.settings.speed_range
    rows = []
    for a, cs in inputs.critical_by_alpha.items():
        if cs.lower_end:  # the first row: the critical speed is the range's lower end
            rows.append((label(a), f"{lo:.10g}", "unstable at the range's lower end", "—",
                         f"{count(cs.unstable_poles[0], 'unstable pole')} at {lo:g} rad/s: the "
                         "critical speed is the range's lower end"))
        if not cs.crossings:
            rows.append((label(a), "—", "none", "—", cs.summary))
        for c in cs.crossings:
            rows.append((label(a), f"{c.speed:.10g}", c.direction, f"{c.frequency_hz:.6g}",
                         f"{count(cs.unstable_poles[1], 'unstable pole')} at {hi:g} rad/s"))
    return rows


def critical_paragraph(inputs) -> Paragraph:
    lo, hi = inputs.settings.speed_range
    return Paragraph(f"Every speed in {lo:g}..{hi:g} rad/s at which an eigenvalue crosses the "
                     "imaginary axis, with its direction and the frequency of the crossing mode. "
                     "Each crossing is certified (Hurwitz count of a 2-DOF model or the "
                     "certified eigenvalue scan of a larger one, CasADi Newton solve, sign "
                     "check on both sides).")


# --- stability map ---------------------------------------------------------------------------

def stability_changes(result) -> list[float]:
    """Speeds of the crossings at which the model's stability changes: its unstable count
    goes from zero to more (the critical speed) or back to zero. These, and only these, lie
    on the zero contour of a growth-rate map (the largest real part of all poles); a mode
    that crosses while another is already unstable does not reach the contour."""
    n = result.unstable_poles[0]
    out = []
    for c in result.crossings:
        step = (1 if c.frequency_hz == 0 else 2) * (1 if c.direction == "destabilising" else -1)
        new = max(n + step, 0)
        if (n == 0) != (new == 0):
            out.append(c.speed)
        n = new
    return out


def boundary_deviation(sm, boundary) -> tuple[float | None, int]:
    """Largest distance (relative) of a point where the boundary changes the model's
    stability (:func:`stability_changes`) from the map's zero contour at that value
    (``None``: no such point in the map's speeds), and the number of other crossings in
    the map's speeds (modes crossing inside the unstable region)."""
    zc = dict(zip(sm.values.tolist(), sm.zero_crossings(), strict=True))
    worst, inside = None, 0
    for v, r in zip(boundary.values, boundary.results, strict=True):
        z = zc.get(float(v))
        changes = stability_changes(r)
        for c in r.crossings:
            if z is None or not sm.speeds[0] <= c.speed <= sm.speeds[-1]:
                continue
            if c.speed not in changes:
                inside += 1
            elif len(z):
                worst = max(worst or 0.0, float(np.min(np.abs(z - c.speed)) / c.speed))
            else:
                worst = math.inf  # a change of stability the map does not show
    return worst, inside


def switches_text(boundary) -> str:
    """The branch switches of ``boundary`` in words ('' without one)."""
    parts = [f"at {boundary.name} = {s.value:.4g} from the {s.from_hz:.4g} Hz mode to the "
             f"{s.to_hz:.4g} Hz mode" for s in boundary.switches]
    if not parts:
        return ""
    return (" The critical speed moves to another mode (a branch switch, marked by a "
            f"cross) {'; '.join(parts)}; each curve follows one mode.")


def stability_map_section(inputs, title: str, name: str, values, speeds: tuple, every: int
                          ) -> Section:
    """The growth-rate map over ``name`` x speed (``speeds``: lo, hi, count, geometric) with
    the certified boundary at every ``every``-th value drawn on it."""
    s_lo, s_hi, ns = speeds
    nm, m_lo, m_hi = len(values), values[0], values[-1]
    model, settings = inputs.model, inputs.settings
    sm = stability_map(model, name, values, np.geomspace(s_lo, s_hi, ns), progress=False)
    blocks = [Paragraph(f"Growth rate max Re(λ) of the least stable mode on a {nm} x {ns} grid "
                        f"({name} {m_lo:g}..{m_hi:g}, speed {s_lo:g}..{s_hi:g} rad/s); red: "
                        "squeal. The black line is the zero contour of the map.")]
    boundary = stability_boundary(model, name, sm.values[::every], settings.speed_range,
                                  progress=False)
    dev, inside = boundary_deviation(sm, boundary)
    step = 100 * (np.log(s_hi / s_lo) / (ns - 1))
    where = (f"Where it changes the model's stability (the critical speed, or a return to "
             f"stability) it lies on the zero contour of the map within {100 * dev:.3f} % of "
             f"the speed (the map's speed step is {step:.2f} %)." if dev is not None and
             math.isfinite(dev) else "None of its changes of stability lies in the map's "
             "speeds." if dev is None else "The map's grid misses a change of stability "
             "that the certified boundary finds.")
    if inside:
        where += (f" {inside} crossing{'s' if inside != 1 else ''} of modes that cross while "
                  "another is already unstable lie inside the red region, off the contour "
                  "(the map shows the least stable mode only).")
    blocks.append(Paragraph(
        "The certified stability boundary (crossing speeds solved and verified at each "
        f"{name}) is drawn on top. {where}{switches_text(boundary)}"))
    blocks.append(figure(lambda f: sm.plot(ax=f.subplots(), boundary=boundary), 6.3, 3.9,
                         f"Stability map over {name} and disc speed."))
    return Section("stability-map", title, blocks)


# --- sensitivity (the same for every kind) -------------------------------------------------

def section_sensitivity(inputs) -> Section:
    """Elasticities of the lowest crossing speed with respect to every parameter."""
    from brakectl.design.sensitivity import sensitivity
    from brakectl.plot.design import plot_sensitivity

    model, settings = inputs.model, inputs.settings
    sens = sensitivity(model, settings.speed_range)
    if not len(sens):
        return Section("sensitivity", "Sensitivity of the critical speed", [
            Paragraph(f"No crossing in {settings.speed_range[0]:g}..{settings.speed_range[1]:g}"
                      " rad/s: there is no crossing speed to differentiate.")])
    c = sens[0]
    rows = tuple((k, value_text(sens.values[k], parameter_unit(model, k)),
                  f"{c.gradient[k]:.6g}", f"{c.elasticity[k]:.4g}",
                  f"{c.frequency_gradient[k]:.6g}") for k in c.ranked())
    fig = figure(lambda f: plot_sensitivity(sens, ax=f.subplots()), 6.3, 3.4,
                 f"Elasticities (p / Ω) dΩ/dp of the {c.direction} crossing at "
                 f"{c.speed:.6g} rad/s: per cent change of the crossing speed per per cent "
                 "change of each parameter.")
    cs = inputs.critical
    if cs.lower_end:  # said first: the end is the critical speed
        what = (f"The model is {cs.lower_end}: that end is its critical speed, which has no "
                f"derivative. The parameter on top of the chart, {c.ranked()[0]}, moves the "
                f"lowest crossing above it ({c.direction}) most per per cent.")
    else:
        what = (f"The parameter on top of the chart, {c.ranked()[0]}, changes the critical "
                "speed most per per cent.")
    return Section("sensitivity", "Sensitivity of the critical speed", [
        Paragraph("Derivatives of the lowest crossing speed with respect to every brake "
                  "parameter, by implicit differentiation of the crossing equations (exact "
                  f"CasADi Jacobians, no finite differences). {what}"),
        fig,
        Table(("parameter", "value", "dΩ/dp (rad/s per unit)", "elasticity",
               "df/dp (Hz per unit)"), rows, "Sensitivities of the lowest crossing."),
    ])
