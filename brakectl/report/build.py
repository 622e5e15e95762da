"""Engineering report of one brake design: ``report.html`` and ``report.pdf``.

Each section is produced by its own small function (``SECTIONS``) from the model (the
paper's brake parameters or any speed family, e.g. a model file) and
:class:`ReportSettings`; sections that need the paper's brake (the coupled brake-gear
model, its time responses, the paper's claims) say so for a speed family, and the stability
sections vary its named factors instead of the brake's fields. Each figure is drawn once
and kept as SVG (inlined in the HTML page) and as vector PDF (placed on the A4 pages by
:mod:`brakectl.report.pdf`), so both files say the same.

The files are written atomically: everything is built in a temporary folder inside
the output folder, which is renamed to ``report`` only when complete (a previous
report is replaced in one step), so a half-written report never looks complete. A
folder that already holds other files (``brakectl report --out .``) is the user's: only
``report.html`` and ``report.pdf`` are renamed into it and nothing else is touched.

Examples
--------
>>> import brakectl, tempfile
>>> out = brakectl.build_report(brakectl.preset("paper"), tempfile.mkdtemp() + "/report",
...                             settings=brakectl.ReportSettings.quick())  # doctest: +SKIP
>>> sorted(p.name for p in out.iterdir())  # doctest: +SKIP
['report.html', 'report.pdf']
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import os
import shutil
import tempfile
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.dynamics.simulation import simulate
from brakectl.models.contract import parameter_unit
from brakectl.models.family import MATRICES, SpeedFamily, is_sparse
from brakectl.models.params import DERIVED_DAMPING, Params
from brakectl.plot.boundaries import plot_boundaries
from brakectl.plot.poles import plot_campbell, plot_root_loci
from brakectl.plot.responses import plot_response_report
from brakectl.plot.vector import figure_svg_pdf
from brakectl.progress import progress as progress_bar
from brakectl.report.comparison import ALPHAS, paper_comparison
from brakectl.report.document import Document, Figure, Note, Paragraph, Section, Table, to_html
from brakectl.report.pdf import to_pdf
from brakectl.results import count
from brakectl.stability.boundary import stability_boundary
from brakectl.stability.critical_speed import critical_speeds
from brakectl.stability.poles.modal import modal_table
from brakectl.stability.poles.modes import modes
from brakectl.stability.poles.pole_map import pole_map
from brakectl.stability.stability_map import stability_map

ALPHA_NAMES = {ALPHAS[0]: "π/6", ALPHAS[1]: "π/4", ALPHAS[2]: "π/3", ALPHAS[3]: "π/2"}
BOUNDARY_VALUES = {  # parameter -> (lo, hi, log): the ranges of Figs. 7-10
    "k": (1e5, 1e8, True),
    "d": (0.0, 60.0, False),
    "d_t": (0.0, 2.0, False),
    "mu": (0.05, 0.8, False),
}


@dataclass(frozen=True)
class ReportSettings:
    """Grids and durations of the analyses in a report.

    Attributes
    ----------
    speed_range : (float, float)
        Speeds searched for crossings (rad/s).
    locus_speeds : (float, float, int)
        Root locus: lowest and highest speed (rad/s), number of speeds (geometric).
    map_speeds : (float, float, int)
        Stability map: speeds (rad/s), geometric.
    map_mu : (float, float, int)
        Stability map: friction coefficients, linear.
    boundary_points : int
        Values per boundary curve.
    duration : float
        Simulated time of each time response (s).
    operating_points : (float, float)
        The two simulated speeds as multiples of the critical speed (below, above).
    """

    speed_range: tuple[float, float] = (0.01, 1e4)
    locus_speeds: tuple[float, float, int] = (0.5, 50.0, 300)
    map_speeds: tuple[float, float, int] = (1.0, 30.0, 240)
    map_mu: tuple[float, float, int] = (0.05, 0.8, 151)
    boundary_points: int = 31
    duration: float = 0.2
    operating_points: tuple[float, float] = (0.5, 2.0)

    def __post_init__(self):
        if not 0 < self.speed_range[0] < self.speed_range[1]:
            raise ValueError(f"speed_range must be 0 < lo < hi, got {self.speed_range}")
        if self.duration <= 0:
            raise ValueError(f"duration must be > 0 s, got {self.duration}")
        if self.boundary_points < 2:
            raise ValueError(f"boundary_points must be >= 2, got {self.boundary_points}")

    @classmethod
    def quick(cls) -> ReportSettings:
        """Coarser grids and shorter simulations (tests, previews)."""
        return cls(locus_speeds=(0.5, 50.0, 120), map_speeds=(1.0, 30.0, 100),
                   map_mu=(0.05, 0.8, 61), boundary_points=11, duration=0.05)


def _figure(draw: Callable, width: float, height: float, caption: str) -> Figure:
    svg, pdf = figure_svg_pdf(draw, width, height)
    return Figure(svg=svg, pdf=pdf, width=width, height=height, caption=caption)


def _alpha_text(a: float) -> str:
    name = next((v for k, v in ALPHA_NAMES.items() if math.isclose(k, a)), None)
    return f"{name} ({math.degrees(a):.4g}°)" if name else f"{a:.6g} rad ({math.degrees(a):.4g}°)"


def _alphas(params: Params) -> list[float]:
    """The alphas studied: the paper's four (four contacts), or the params' own (unused)."""
    return list(ALPHAS) if params.model == "four_contact" else [params.brake.alpha]


def _origin(origin: str) -> str:
    if origin in ("paper", "set by the user"):
        return origin
    if origin.startswith("assumption"):
        return origin
    if origin.startswith("source"):
        return f"cited {origin}"
    return f"cited source: {origin}"


def _value_text(value: float, unit: str) -> str:
    text = f"{value:.6g}"
    return f"{text} ({math.degrees(value):.4g}°)" if unit == "rad" else text


def _not_applicable(key: str, title: str, what: str) -> Section:
    return Section(key, title, [Note(f"Does not apply to this model: {what} needs the paper's "
                                     "brake parameters (--params or --preset).")])


def _factor_values(family: SpeedFamily, name: str, count: int) -> np.ndarray:
    """``count`` values of factor ``name`` from half to one and a half times its value."""
    v = family.value(name)
    return np.linspace(0.5 * v, 1.5 * v, count) if v != 0 else np.linspace(-1.0, 1.0, count)


_FAMILY_MAP = (60, 21)
"""Largest (speeds, values) grid of a speed family's stability map (each point is one dense
eigenvalue problem of size 2n)."""


def _structure(a) -> str:
    d = a.toarray() if is_sparse(a) else a
    size = np.abs(d).max()
    if size == 0:
        return "zero"
    if np.abs(d - d.T).max() <= 1e-12 * size:
        return "symmetric"
    if np.abs(d + d.T).max() <= 1e-12 * size:
        return "skew-symmetric"
    return "general"


# --- sections ------------------------------------------------------------------------------

def section_parameters(params: Params | SpeedFamily, settings: ReportSettings,
                       ctx: dict) -> Section:
    """Every parameter with value, unit, meaning and origin (paper, cited source, assumption);
    for a speed family its size, matrices and named factors."""
    if isinstance(params, SpeedFamily):
        fam = params
        mats = tuple((k, _structure(getattr(fam, k)), "sparse" if is_sparse(getattr(fam, k))
                      else "dense", f"{float(np.abs(getattr(fam, k)).max()):.4g}")
                     for k in MATRICES)
        blocks = [Paragraph(f"Model {fam.name or 'from a model file'}: {fam.n} degrees of "
                            "freedom, λ² M + λ (C1/Ω + C0 + Ω G + Ω² C2) + Km1/Ω + K0 + Ω K1 + "
                            "Ω² K2 in the disc speed Ω."),
                  Table(("matrix", "structure", "storage", "largest |entry|"), mats,
                        "Matrices of the speed family.")]
        if fam.parameters:
            user = ctx.get("set_by_user", ())
            blocks.append(Table(
                ("factor", "value", "multiplies", "origin"),
                tuple((f, f"{v:.6g}", ", ".join(fam.factors[f]),
                       "set by the user" if f in user else "model file")
                      for f, v in fam.parameters.items()),
                "Named factors of the model file (dimensionless multipliers)."))
        return Section("parameters", "Model", blocks)
    rows = []
    for table, obj in params.tables.items():
        for f in dataclasses.fields(obj):
            md = f.metadata
            # a value that differs from the built-in one was set by the user: its
            # published source no longer applies
            # (or named in ``set_by_user``, e.g. by ``--set``, even if set to that value)
            named = f.name in ctx.get("set_by_user", ())
            origin = ("set by the user" if named
                      else obj.damping_origin(f.name) if f.name in DERIVED_DAMPING
                      else "set by the user" if getattr(obj, f.name) != f.default
                      else md.get("origin", "paper"))
            rows.append((f"{table}.{f.name}", _value_text(params.value(f.name), md["unit"]),
                         md["unit"], md["doc"], _origin(origin)))
    n = {k: sum(r[4].startswith(k) for r in rows)
         for k in ("paper", "cited", "assumption", "set by the user")}
    user = f", {n['set by the user']} set by the user" if n["set by the user"] else ""
    return Section("parameters", "Parameters", [
        Paragraph(f"Brake model: {params.model.replace('_', '-')}. All values in SI units "
                  f"(angles in rad). Of {len(rows)} parameters, {n['paper']} come from the "
                  f"paper, {n['cited']} from a cited source, {n['assumption']} are "
                  f"assumptions of this project{user}. The bearing and mesh damping "
                  "coefficients C_y1, C_y2, c_m are derived from their damping ratios "
                  "unless set."),
        Table(("parameter", "value", "unit", "meaning", "origin"), tuple(rows),
              "Parameters of this report."),
    ])


def section_critical_speeds(params: Params | SpeedFamily, settings: ReportSettings,
                            ctx: dict) -> Section:
    """Every crossing in the speed range for each phase angle alpha (a family: its own)."""
    lo, hi = settings.speed_range
    rows, results = [], {}
    family = isinstance(params, SpeedFamily)
    for a in [None] if family else _alphas(params):
        cs = critical_speeds(params if family else params.with_value("alpha", a),
                             settings.speed_range)
        results[a] = cs
        label = "—" if family else _alpha_text(a)
        if cs.lower_end:  # the first row: the critical speed is the range's lower end
            rows.append((label, f"{lo:.10g}", "unstable at the range's lower end", "—",
                         f"{count(cs.unstable_poles[0], 'unstable pole')} at {lo:g} rad/s: the "
                         "critical speed is the range's lower end"))
        if not cs.crossings:
            rows.append((label, "—", "none", "—", cs.summary))
        for c in cs.crossings:
            rows.append((label, f"{c.speed:.10g}", c.direction,
                         f"{c.frequency_hz:.6g}",
                         f"{count(cs.unstable_poles[1], 'unstable pole')} at {hi:g} rad/s"))
    ctx["critical_speeds"] = results
    header = ("alpha", "speed (rad/s)", "direction", "frequency (Hz)", "remark")
    if family:
        header, rows = header[1:], [r[1:] for r in rows]
    return Section("critical-speeds", "Critical speeds" if family else
                   "Critical speeds per phase angle", [
        Paragraph(f"Every speed in {lo:g}..{hi:g} rad/s at which an eigenvalue crosses the "
                  "imaginary axis, with its direction and the frequency of the crossing mode. "
                  "Each crossing is certified (Hurwitz count of a 2-DOF model or the "
                  "certified eigenvalue scan of a larger one, CasADi Newton solve, sign "
                  "check on both sides)."),
        Table(header, tuple(rows),
              "Crossings of the model's eigenvalues through the imaginary axis."),
    ])


def section_root_locus(params: Params | SpeedFamily, settings: ReportSettings,
                       ctx: dict) -> Section:
    """Root locus over speed, one panel per alpha (paper Fig. 6-a); for a speed family over
    the report's speed range, with a Campbell diagram of its least stable modes."""
    if isinstance(params, SpeedFamily):
        lo, hi = settings.speed_range
        pm = pole_map(params, np.geomspace(lo, hi, settings.locus_speeds[2]))
        cs = ctx.get("critical_speeds", {}).get(None)
        return Section("root-locus", "Root locus and Campbell diagram over speed", [
            Paragraph(f"Poles of the model for disc speeds {lo:g}..{hi:g} rad/s; a branch "
                      "entering Re(λ) > 0 is a squeal mode."),
            _figure(lambda f: pm.plot(ax=f.subplots()), 6.3, 4.2,
                    "Root locus over speed (upper half-plane; colour: speed)."),
            _figure(lambda f: plot_campbell(pm, fig=f, crossings=cs), 6.3, 5.0,
                    "Frequency and growth rate of the eight least stable modes over speed "
                    "(circles: certified crossings)."),
        ])
    lo, hi, n = settings.locus_speeds
    speeds = np.geomspace(lo, hi, n)
    alphas = _alphas(params)
    maps = [pole_map(params.with_value("alpha", a), speeds) for a in alphas]
    titles = [f"α = {_alpha_text(a)}" for a in alphas]
    height = 5.2 if len(maps) > 2 else 2.9
    fig = _figure(lambda f: plot_root_loci(maps, titles, fig=f), 6.3, height,
                  f"Root locus of the brake's poles for disc speeds {lo:g}..{hi:g} rad/s "
                  "(upper half-plane; colour: speed; arrows: increasing speed; circles: "
                  "crossings into the right half-plane).")
    return Section("root-locus", "Root locus over speed", [
        Paragraph("Poles of the brake as the disc speed rises; a branch entering Re(λ) > 0 "
                  "is a squeal mode."), fig])


def _stability_changes(result) -> list[float]:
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


def _boundary_deviation(sm, boundary) -> tuple[float | None, int]:
    """Largest distance (relative) of a point where the boundary changes the model's
    stability (:func:`_stability_changes`) from the map's zero contour at that value
    (``None``: no such point in the map's speeds), and the number of other crossings in
    the map's speeds (modes crossing inside the unstable region)."""
    zc = dict(zip(sm.values.tolist(), sm.zero_crossings(), strict=True))
    worst, inside = None, 0
    for v, r in zip(boundary.values, boundary.results, strict=True):
        z = zc.get(float(v))
        changes = _stability_changes(r)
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


def _switches_text(boundary) -> str:
    """The branch switches of ``boundary`` in words ('' without one)."""
    parts = [f"at {boundary.name} = {s.value:.4g} from the {s.from_hz:.4g} Hz mode to the "
             f"{s.to_hz:.4g} Hz mode" for s in boundary.switches]
    if not parts:
        return ""
    return (" The critical speed moves to another mode (a branch switch, marked by a "
            f"cross) {'; '.join(parts)}; each curve follows one mode.")


def section_stability_map(params: Params | SpeedFamily, settings: ReportSettings,
                          ctx: dict) -> Section:
    """Growth rate over speed x mu (a family: its first named factor) with the certified
    boundary on it."""
    title = "Stability map (speed x friction)"
    if isinstance(params, SpeedFamily):
        if not params.parameters:
            return Section("stability-map", "Stability map", [Note(
                "Does not apply to this model: it has no named factor to vary (give one "
                "in the [parameters] table of its model file).")])
        name = next(iter(params.parameters))
        s_lo, s_hi = settings.speed_range
        ns = min(settings.map_speeds[2], _FAMILY_MAP[0])
        nm = min(settings.map_mu[2], _FAMILY_MAP[1])
        values = _factor_values(params, name, nm)
        m_lo, m_hi = values[0], values[-1]
        title = f"Stability map (speed x {name})"
    else:
        name = "mu"
        s_lo, s_hi, ns = settings.map_speeds
        m_lo, m_hi, nm = settings.map_mu
        values = np.linspace(m_lo, m_hi, nm)
    sm = stability_map(params, name, values, np.geomspace(s_lo, s_hi, ns), progress=False)
    blocks = [Paragraph(f"Growth rate max Re(λ) of the least stable mode on a {nm} x {ns} grid "
                        f"({name} {m_lo:g}..{m_hi:g}, speed {s_lo:g}..{s_hi:g} rad/s); red: "
                        "squeal. The black line is the zero contour of the map.")]
    every = max(1, nm // 25) if isinstance(params, Params) else max(1, nm // 5)
    boundary = stability_boundary(params, name, sm.values[::every],
                                  settings.speed_range, progress=False)
    dev, inside = _boundary_deviation(sm, boundary)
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
        f"{name}) is drawn on top. {where}{_switches_text(boundary)}"))
    blocks.append(_figure(lambda f: sm.plot(ax=f.subplots(), boundary=boundary), 6.3, 3.9,
                          f"Stability map over {name} and disc speed."))
    return Section("stability-map", title, blocks)


def section_boundaries(params: Params | SpeedFamily, settings: ReportSettings,
                       ctx: dict) -> Section:
    """Critical speed against k, d, d_t and mu (paper Figs. 7-10) for each alpha; for a
    speed family against each named factor."""
    title = "Stability boundaries"
    if isinstance(params, SpeedFamily):
        if not params.parameters:
            return Section("boundaries", title, [Note(
                "Does not apply to this model: it has no named factor to vary.")])
        curves = {f: {"model": stability_boundary(
            params, f, _factor_values(params, f, settings.boundary_points),
            settings.speed_range, progress=False)} for f in params.parameters}
        return Section("boundaries", title, [
            Paragraph("Critical speed(s) against each named factor of the model, from half to "
                      "one and a half times its value. Where a curve stops, there is no "
                      "crossing in range." + _lower_end_text(curves)),
            _figure(lambda f: plot_boundaries(curves, fig=f), 6.3,
                    2.9 if len(curves) <= 2 else 5.2,
                    "Critical speed against the named factors of the model."),
        ])
    curves = {}
    for name, (lo, hi, log) in BOUNDARY_VALUES.items():
        n = settings.boundary_points
        values = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
        curves[name] = {f"α = {_alpha_text(a)}": stability_boundary(
            params.with_value("alpha", a), name, values, settings.speed_range,
            progress=False) for a in _alphas(params)}
    ranges = "; ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi, _) in BOUNDARY_VALUES.items())
    return Section("boundaries", title, [
        Paragraph(f"Critical speed(s) against one parameter at a time, one curve per alpha "
                  f"(ranges: {ranges}). Where a curve stops, there is no crossing in range."
                  + _lower_end_text(curves)),
        _figure(lambda f: plot_boundaries(curves, fig=f), 6.3, 5.2,
                "Critical speed against contact stiffness k, contact damping d, rotational "
                "damping d_t and friction coefficient mu (paper Figs. 7-10)."),
    ])


def _lower_end_text(curves) -> str:
    """A sentence naming the values at which a boundary is unstable at the range's lower
    end (triangles in the figure), or ``""``."""
    low = [f"{name} = {v:.4g}" for name, by_label in curves.items() for b in by_label.values()
           for v, r in zip(b.values, b.results, strict=True) if r.unstable_poles[0]]
    if not low:
        return ""
    more = f" and {len(low) - 6} more" if len(low) > 6 else ""
    return (" The model is unstable at the range's lower end, its critical speed there "
            f"(triangles), at {', '.join(low[:6])}{more}.")


def _operating_speeds(params: Params, settings: ReportSettings, ctx: dict) -> list[float]:
    cs = critical_speeds(params, settings.speed_range)
    crit = cs.critical_speed
    ctx["critical_speed"] = crit
    base = crit if crit is not None and crit > settings.speed_range[0] else 10.0
    return [base * f for f in settings.operating_points]


def section_sensitivity(params: Params | SpeedFamily, settings: ReportSettings,
                        ctx: dict) -> Section:
    """Elasticities of the lowest crossing speed with respect to every brake parameter."""
    from brakectl.design.sensitivity import sensitivity
    from brakectl.plot.design import plot_sensitivity

    sens = sensitivity(params, settings.speed_range)
    if not len(sens):
        return Section("sensitivity", "Sensitivity of the critical speed", [
            Paragraph(f"No crossing in {settings.speed_range[0]:g}..{settings.speed_range[1]:g}"
                      " rad/s: there is no crossing speed to differentiate.")])
    c = sens[0]
    rows = tuple((k, _value_text(sens.values[k], parameter_unit(params, k)),
                  f"{c.gradient[k]:.6g}", f"{c.elasticity[k]:.4g}",
                  f"{c.frequency_gradient[k]:.6g}") for k in c.ranked())
    fig = _figure(lambda f: plot_sensitivity(sens, ax=f.subplots()), 6.3, 3.4,
                  f"Elasticities (p / Ω) dΩ/dp of the {c.direction} crossing at "
                  f"{c.speed:.6g} rad/s: per cent change of the crossing speed per per cent "
                  "change of each parameter.")
    cs = (ctx.get("critical_speeds", {}).get(None) if isinstance(params, SpeedFamily)
          else critical_speeds(params, settings.speed_range))
    if cs is not None and cs.lower_end:  # said first: the end is the critical speed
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


def section_modal_table(params: Params | SpeedFamily, settings: ReportSettings,
                        ctx: dict) -> Section:
    """Modes of the coupled brake-gear model at the lower operating point; for a speed
    family its least stable modes at the critical speed (or mid-range)."""
    if isinstance(params, SpeedFamily):
        return _family_modes(params, settings, ctx)
    title = "Modes of the coupled system"
    speed = _operating_speeds(params, settings, ctx)[0]
    t = modal_table(params, speed)
    ctx["modal_frequencies_hz"] = t.frequency_hz
    rows = tuple(
        (str(i + 1), f"{f:.5g}", "—" if math.isnan(z) else f"{z:.4g}", d,
         f"{100 * t.energy_share[i].max():.0f} %")
        for i, (f, z, d) in enumerate(zip(t.frequency_hz, t.damping_ratio, t.dominant_dof,
                                          strict=True)))
    return Section("modal-table", title, [
        Paragraph(f"The coupled model linearised at the mean mesh stiffness k = {t.k:.4g} N/m "
                  f"and disc speed {speed:.4g} rad/s. A negative damping ratio is a growing "
                  "(squeal) mode; the rigid-body mode of the free drivetrain has none."),
        Table(("mode", "frequency (Hz)", "damping ratio", "dominant DOF", "energy share"),
              rows, "Modal table of the coupled system (the paper's Table 4)."),
    ])


_MODES_LISTED = 12


def _family_modes(family: SpeedFamily, settings: ReportSettings, ctx: dict) -> Section:
    lo, hi = settings.speed_range
    cs = ctx.get("critical_speeds", {}).get(None)
    crit = cs.critical_speed if cs is not None else None
    if crit is not None and crit > lo:
        speed, where = min(1.05 * crit, hi), "just above the critical speed"
    else:
        speed, where = math.sqrt(lo * hi), "the geometric middle of the range"
    m = modes(family, speed)
    rows = tuple((f"{x.frequency_hz:.5g}", f"{x.growth_rate:.4g}",
                  "—" if math.isnan(x.damping_ratio) else f"{x.damping_ratio:.4g}",
                  ", ".join(f"{d} {100 * sh:.0f} %" for d, sh in x.participating[:4]))
                 for x in m.least_stable(_MODES_LISTED))
    return Section("modal-table", "Least stable modes", [
        Paragraph(f"The {min(_MODES_LISTED, len(m))} least stable of the model's {len(m)} "
                  f"modes at {speed:.6g} rad/s ({where}); {len(m.unstable)} grow. The DOFs "
                  "taking part are those with at least 5 % of the mode (share of "
                  "M_ii |φ_i|²)."),
        Table(("frequency (Hz)", "growth rate (1/s)", "damping ratio", "DOFs taking part"),
              rows, "Least stable modes of the model."),
    ])


def section_time_responses(params: Params | SpeedFamily, settings: ReportSettings,
                           ctx: dict) -> Section:
    """Time responses and spectra below and above the critical speed."""
    title = "Time responses and spectra"
    if isinstance(params, SpeedFamily):
        return _not_applicable("time-responses", title,
                               "the coupled brake-gear simulation")
    blocks = [Paragraph(f"Coupled model from the static equilibrium with a small disc tilt, "
                        f"{settings.duration:g} s of simulated time at two operating points.")]
    crossing = critical_speeds(params, settings.speed_range).crossings
    squeal_hz = crossing[0].frequency_hz if crossing else None
    for speed, where in zip(_operating_speeds(params, settings, ctx), ("below", "above"),
                            strict=True):
        result = simulate(params, speed, settings.duration, progress=False)
        blocks.append(_figure(lambda f, r=result: plot_response_report(
                                  r, fig=f, squeal_hz=squeal_hz,
                                  spectrum_start=0.5 * settings.duration),
                              6.3, 8.2,
                              f"Speed {speed:.4g} rad/s ({where} the critical speed): time "
                              "signals and amplitude spectra."))
    return Section("time-responses", title, blocks)


def section_comparison(params: Params | SpeedFamily, settings: ReportSettings,
                       ctx: dict) -> Section:
    """The paper's claims recomputed for these parameters."""
    if isinstance(params, SpeedFamily):
        return _not_applicable("comparison", "Paper versus model",
                               "recomputing the paper's claims")
    rows = paper_comparison(params, settings.speed_range, ctx.get("modal_frequencies_hz"))
    return Section("comparison", "Paper versus model", [
        Paragraph("Each claim the paper makes about the brake's stability, recomputed for the "
                  "parameters of this report (analyses/README.md of the source repository "
                  "discusses the same claims for the paper preset, with the figures)."),
        Table(("source", "paper", "this model", "verdict"),
              tuple((r.source, r.claim, r.model, r.verdict) for r in rows),
              "Paper versus model."),
    ])


def section_floquet(params: Params | SpeedFamily, settings: ReportSettings,
                    ctx: dict) -> Section:
    """Floquet stability of the time-periodic coupled model: tongues and the brake tilt."""
    if isinstance(params, SpeedFamily):
        return _not_applicable("floquet", "Floquet stability of the periodic coupled model",
                               "the periodic brake-gear model")
    from brakectl.dynamics.floquet_chart import floquet_chart, tilt_exponent
    from brakectl.models.brake import brake_family
    from brakectl.plot.floquet import plot_floquet_chart

    chart = floquet_chart(params, np.geomspace(0.1, 3000.0, 2000))
    rows = tuple((t.label, f"{t.speed_lo:.5g} – {t.speed_hi:.5g}", f"{t.peak_exponent:.4g}",
                  f"{t.ratio:.4f}") for t in chart)
    family = brake_family(params)
    tilt_rows = tuple(
        (f"{s:.4g}", f"{tilt_exponent(params, s):.7g}", f"{family.poles(s).real.max():.7g}")
        for s in _operating_speeds(params, settings, ctx))
    freqs = ", ".join(f"{f:.4g}" for f in chart.mode_frequencies_hz)
    blocks = [
        Paragraph("The mesh stiffness switches twice per mesh period, so the coupled model is "
                  "a linear time-periodic system about its periodic steady state; its "
                  "stability is decided by the Floquet multipliers (eigenvalues of the "
                  "monodromy matrix), not by poles. Drivetrain modes at the mean stiffness: "
                  f"{freqs} Hz. Each speed interval where the drivetrain's largest Floquet "
                  "exponent is positive is a parametric resonance of the mesh stiffness "
                  "(mesh frequency 2 f_i / j or (f_i + f_k) / j)."),
        _figure(lambda f: plot_floquet_chart(chart, ax=f.add_subplot()), 6.3, 3.4,
                "Largest drivetrain Floquet exponent over 2000 speeds, tongues labelled."),
    ]
    if rows:
        blocks.append(Table(("resonance", "unstable speeds (rad/s)", "peak exponent (1/s)",
                             "ratio at peak"), rows,
                            "Instability tongues of the drivetrain (ratio: resonance over "
                            "mesh frequency at the tongue's peak)."))
    else:
        blocks.append(Paragraph("No drivetrain tongue between 0.1 and 3000 rad/s."))
    blocks.append(Table(("speed (rad/s)", "tilt Floquet exponent (1/s)",
                         "brake alone max Re λ (1/s)"), tilt_rows,
                        "The brake tilt inside the coupled model (disc speed W = Ω + q3' "
                        "along the periodic orbit) against the brake alone."))
    return Section("floquet", "Floquet stability of the periodic coupled model", blocks)


SECTIONS = (
    section_parameters,
    section_critical_speeds,
    section_root_locus,
    section_stability_map,
    section_boundaries,
    section_sensitivity,
    section_modal_table,
    section_time_responses,
    section_floquet,
    section_comparison,
)
"""The report's sections, in order; each takes ``(model, settings, ctx)``."""


def report_document(params: Params | SpeedFamily, settings: ReportSettings | None = None,
                    source: str = "", study=None, *, progress: bool | None = None,
                    set_by_user: tuple[str, ...] = ()) -> Document:
    """Compute every section of the report of ``params`` (parameters or a speed family).

    Parameters
    ----------
    params : Params or SpeedFamily
    settings : ReportSettings, optional
    source : str
        Where the parameters came from (shown under the title).
    study : str, Path or xarray.Dataset, optional
        A study (:func:`brakectl.study`) or its netCDF file: adds the section on squeal
        propensity under scatter (:func:`brakectl.report.study.section_study`).
    progress : bool, optional
        Show a progress bar over the sections; default: only when stderr is a terminal.
    set_by_user : tuple of str
        Names of parameters (or named factors) the user set for this report (``brakectl
        report --set``): their origin is "set by the user".

    Returns
    -------
    Document
    """
    from brakectl import __version__

    settings = settings or ReportSettings()
    study_ds, study_source = _study(study, params)
    ctx: dict = {"set_by_user": tuple(set_by_user)}
    sections = [fn(params, settings, ctx)
                for fn in progress_bar(SECTIONS, desc="report", unit="section", show=progress)]
    if study_ds is not None:
        from brakectl.report.study import section_study

        sections.append(section_study(study_ds, study_source))
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d")
    if isinstance(params, SpeedFamily):
        subtitle = f"Model: {source or params.name or 'speed family'}."
    else:
        subtitle = f"Parameters: {source or params.model}."
    subtitle += f" brakectl {__version__}, built {date}."
    return Document("Disc-brake squeal report", subtitle, sections)


def _study(study, params):
    """``(dataset, source)`` of a study given as a dataset or a file, checked to be of the
    report's model (read before any work; a study without a model fingerprint: a warning)."""
    if study is None:
        return None, ""
    from brakectl.report.study import UncheckedStudyWarning, check_study_model, load_study

    ds, source = (load_study(study), str(study)) if isinstance(study, (str, Path)) else (study, "")
    note = check_study_model(ds, params, source)
    if note:
        warnings.warn(note, UncheckedStudyWarning, stacklevel=3)
    return ds, source


_REPORT_FILES = ("report.html", "report.pdf")


def _check_writable(out_dir: Path) -> None:
    """The parent of the report folder: it must exist (never created silently)."""
    if not out_dir.exists():
        raise ValueError(f"cannot write the report: folder {str(out_dir)!r} does not exist")
    if not out_dir.is_dir():
        raise ValueError(f"cannot write the report: {str(out_dir)!r} is a file")
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write the report: folder {str(out_dir)!r} is not writable")


def build_report(params: Params | SpeedFamily, folder: str | Path, *,
                 settings: ReportSettings | None = None,
                 source: str = "", study=None, progress: bool | None = None,
                 set_by_user: tuple[str, ...] = ()) -> Path:
    """Write ``<folder>/report.html`` and ``<folder>/report.pdf``; returns the folder.

    Parameters
    ----------
    params : Params or SpeedFamily
        The paper's brake, or any speed family (e.g. :func:`brakectl.load_model`): then the
        sections that need the paper's brake say that they do not apply.
    folder : str or Path
        The report folder (as ``brakectl report --out DIR``). Created if missing; its
        parent must exist. Other files in it are kept.
    settings : ReportSettings, optional
        Grids and durations; :meth:`ReportSettings.quick` for a fast preview.
    source : str
        Where the parameters came from (shown under the title).
    study : str, Path or xarray.Dataset, optional
        A study or its netCDF file: the report gets a section on squeal propensity.
    progress : bool, optional
        Show a progress bar; default: only when stderr is a terminal.
    set_by_user : tuple of str
        Names of parameters (or named factors) the user set: their origin is "set by the
        user" (as for every value that differs from the built-in one).

    Returns
    -------
    Path
        The report folder.

    Raises
    ------
    ValueError
        If the parent of ``folder`` does not exist or cannot be written, or ``folder`` is
        a file.
    """
    target = Path(folder).resolve()
    out_dir, name = target.parent, target.name
    _check_writable(out_dir)
    if target.exists() and not target.is_dir():
        raise ValueError(f"report folder {str(target)!r} is a file")
    doc = report_document(params, settings, source, study=study, progress=progress,
                          set_by_user=set_by_user)
    # a folder that holds anything but a previous report belongs to the user (e.g. --out .):
    # then only the two files are renamed into it, one by one, and nothing else is touched
    into = target.is_dir() and any(p.name not in _REPORT_FILES for p in target.iterdir())
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=target if into else out_dir))
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        (tmp / "report.html").write_text(to_html(doc), encoding="utf-8")
        (tmp / "report.pdf").write_bytes(to_pdf(doc))
        if into:
            for f in _REPORT_FILES:
                os.replace(tmp / f, target / f)
            tmp.rmdir()
        elif target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{name}-old-", dir=out_dir))
            os.rename(target, old / name)
            os.rename(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target
