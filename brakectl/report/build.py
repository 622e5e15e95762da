"""Engineering report of one brake design: ``report.html`` and ``report.pdf``.

Each section is produced by its own small function (``SECTIONS``) from the parameters
and :class:`ReportSettings`; each figure is drawn once and kept as SVG (inlined in the
HTML page) and as vector PDF (placed on the A4 pages by :mod:`brakectl.report.pdf`), so
both files say the same.

The files are written atomically: everything is built in a temporary folder inside
the output folder, which is renamed to ``report`` only when complete (a previous
report is replaced in one step), so a half-written report never looks complete. A
folder that already holds other files (``brakectl report --out .``) is the user's: only
``report.html`` and ``report.pdf`` are renamed into it and nothing else is touched.

Examples
--------
>>> import brakectl, tempfile
>>> out = brakectl.build_report(brakectl.preset("paper"), tempfile.mkdtemp(),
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
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.dynamics.simulation import simulate
from brakectl.models.params import Params
from brakectl.plot.boundaries import plot_boundaries
from brakectl.plot.poles import plot_root_loci
from brakectl.plot.responses import plot_response_report
from brakectl.plot.vector import figure_svg_pdf
from brakectl.progress import progress
from brakectl.report.comparison import ALPHAS, paper_comparison
from brakectl.report.document import Document, Figure, Paragraph, Section, Table, to_html
from brakectl.report.pdf import to_pdf
from brakectl.stability.boundary import stability_boundary
from brakectl.stability.critical_speed import critical_speeds
from brakectl.stability.modal import modal_table
from brakectl.stability.pole_map import pole_map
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
    if origin == "paper":
        return "paper"
    if origin.startswith("assumption"):
        return origin
    if origin.startswith("source"):
        return f"cited {origin}"
    return f"cited source: {origin}"


def _value_text(value: float, unit: str) -> str:
    text = f"{value:.6g}"
    return f"{text} ({math.degrees(value):.4g}°)" if unit == "rad" else text


# --- sections ------------------------------------------------------------------------------

def section_parameters(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """Every parameter with value, unit, meaning and origin (paper, cited source, assumption)."""
    rows = []
    for table, obj in params.tables.items():
        for f in dataclasses.fields(obj):
            md = f.metadata
            rows.append((f"{table}.{f.name}", _value_text(getattr(obj, f.name), md["unit"]),
                         md["unit"], md["doc"], _origin(md.get("origin", "paper"))))
    n = {k: sum(r[4].startswith(k) for r in rows) for k in ("paper", "cited", "assumption")}
    return Section("parameters", "Parameters", [
        Paragraph(f"Brake model: {params.model.replace('_', '-')}. All values in SI units "
                  f"(angles in rad). Of {len(rows)} parameters, {n['paper']} come from the "
                  f"paper, {n['cited']} from a cited source and {n['assumption']} are "
                  "assumptions of this project."),
        Table(("parameter", "value", "unit", "meaning", "origin"), tuple(rows),
              "Parameters of this report."),
    ])


def section_critical_speeds(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """Every crossing in the speed range for each phase angle alpha."""
    lo, hi = settings.speed_range
    rows, results = [], {}
    for a in _alphas(params):
        cs = critical_speeds(params.with_value("alpha", a), settings.speed_range)
        results[a] = cs
        if not cs.crossings:
            rows.append((_alpha_text(a), "—", "none", "—", cs.summary))
        for c in cs.crossings:
            rows.append((_alpha_text(a), f"{c.speed:.10g}", c.direction,
                         f"{c.frequency_hz:.6g}", f"{cs.unstable_poles[1]} unstable poles at "
                         f"{hi:g} rad/s"))
    ctx["critical_speeds"] = results
    return Section("critical-speeds", "Critical speeds per phase angle", [
        Paragraph(f"Every speed in {lo:g}..{hi:g} rad/s at which an eigenvalue crosses the "
                  "imaginary axis, with its direction and the frequency of the crossing mode. "
                  "Each crossing is certified (Hurwitz count of the 2-DOF brake, CasADi "
                  "Newton solve, sign check on both sides)."),
        Table(("alpha", "speed (rad/s)", "direction", "frequency (Hz)", "remark"),
              tuple(rows), "Crossings of the brake's eigenvalues through the imaginary axis."),
    ])


def section_root_locus(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """Root locus over speed, one panel per alpha (paper Fig. 6-a)."""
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


def _boundary_deviation(sm, boundary) -> float:
    """Largest distance (relative) of a boundary point from the map's zero contour."""
    zc = dict(zip(sm.values.tolist(), sm.zero_crossings(), strict=True))
    worst = 0.0
    for j in range(boundary.n_branches):
        vals, speeds = boundary.branch(j)
        for v, s in zip(vals, speeds, strict=True):
            z = zc.get(float(v))
            if z is None or len(z) == 0 or not sm.speeds[0] <= s <= sm.speeds[-1]:
                continue
            worst = max(worst, float(np.min(np.abs(z - s)) / s))
    return worst


def section_stability_map(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """Growth rate over speed x mu with the certified boundary on it."""
    s_lo, s_hi, ns = settings.map_speeds
    m_lo, m_hi, nm = settings.map_mu
    sm = stability_map(params, np.geomspace(s_lo, s_hi, ns), "mu", np.linspace(m_lo, m_hi, nm))
    blocks = [Paragraph(f"Growth rate max Re(λ) of the least stable mode on a {nm} x {ns} grid "
                        f"(mu {m_lo:g}..{m_hi:g}, speed {s_lo:g}..{s_hi:g} rad/s); red: squeal. "
                        "The black line is the zero contour of the map.")]
    boundary = stability_boundary(params, "mu", sm.values[:: max(1, nm // 25)],
                                  settings.speed_range, show_progress=False)
    dev = _boundary_deviation(sm, boundary)
    step = 100 * (np.log(s_hi / s_lo) / (ns - 1))
    blocks.append(Paragraph(
        "The certified stability boundary (critical speeds solved and verified at each "
        f"mu) is drawn on top: it lies on the zero contour of the map within {100 * dev:.3f} "
        f"% of the speed (the map's speed step is {step:.2f} %)."))
    blocks.append(_figure(lambda f: sm.plot(ax=f.subplots(), boundary=boundary), 6.3, 3.9,
                          "Stability map over friction coefficient and disc speed."))
    return Section("stability-map", "Stability map (speed x friction)", blocks)


def section_boundaries(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """Critical speed against k, d, d_t and mu (paper Figs. 7-10) for each alpha."""
    title = "Stability boundaries"
    curves = {}
    for name, (lo, hi, log) in BOUNDARY_VALUES.items():
        n = settings.boundary_points
        values = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
        curves[name] = {f"α = {_alpha_text(a)}": stability_boundary(
            params.with_value("alpha", a), name, values, settings.speed_range,
            show_progress=False) for a in _alphas(params)}
    ranges = "; ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi, _) in BOUNDARY_VALUES.items())
    return Section("boundaries", title, [
        Paragraph(f"Critical speed(s) against one parameter at a time, one curve per alpha "
                  f"(ranges: {ranges}). Where a curve stops, there is no crossing in range."),
        _figure(lambda f: plot_boundaries(curves, fig=f), 6.3, 5.2,
                "Critical speed against contact stiffness k, contact damping d, rotational "
                "damping d_t and friction coefficient mu (paper Figs. 7-10)."),
    ])


def _operating_speeds(params: Params, settings: ReportSettings, ctx: dict) -> list[float]:
    cs = critical_speeds(params, settings.speed_range)
    crit = cs.critical_speed
    ctx["critical_speed"] = crit
    base = crit if crit is not None and crit > settings.speed_range[0] else 10.0
    return [base * f for f in settings.operating_points]


def section_modal_table(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """Modes of the coupled brake-gear model at the lower operating point."""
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


def section_time_responses(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """Time responses and spectra below and above the critical speed."""
    title = "Time responses and spectra"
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


def section_comparison(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """The paper's claims recomputed for these parameters."""
    rows = paper_comparison(params, settings.speed_range, ctx.get("modal_frequencies_hz"))
    return Section("comparison", "Paper versus model", [
        Paragraph("Each claim the paper makes about the brake's stability, recomputed for the "
                  "parameters of this report (analyses/README.md of the source repository "
                  "discusses the same claims for the paper preset, with the figures)."),
        Table(("source", "paper", "this model", "verdict"),
              tuple((r.source, r.claim, r.model, r.verdict) for r in rows),
              "Paper versus model."),
    ])


def section_floquet(params: Params, settings: ReportSettings, ctx: dict) -> Section:
    """Floquet stability of the time-periodic coupled model: tongues and the brake tilt."""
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
    section_modal_table,
    section_time_responses,
    section_floquet,
    section_comparison,
)
"""The report's sections, in order; each takes ``(params, settings, ctx)``."""


def report_document(params: Params, settings: ReportSettings | None = None,
                    source: str = "") -> Document:
    """Compute every section of the report of ``params``.

    Parameters
    ----------
    params : Params
    settings : ReportSettings, optional
    source : str
        Where the parameters came from (shown under the title).

    Returns
    -------
    Document
    """
    from brakectl import __version__

    settings = settings or ReportSettings()
    ctx: dict = {}
    sections = [fn(params, settings, ctx)
                for fn in progress(SECTIONS, desc="report", unit="section")]
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d")
    subtitle = (f"Parameters: {source or params.model}. brakectl {__version__}, built {date}.")
    return Document("Disc-brake squeal report", subtitle, sections)


_REPORT_FILES = ("report.html", "report.pdf")


def _check_writable(out_dir: Path) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"output folder {str(out_dir)!r} is a file")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"output folder {str(out_dir)!r} cannot be created: "
                         f"{exc.strerror}") from None
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise ValueError(f"output folder {str(out_dir)!r} is not writable")


def build_report(params: Params, out_dir: str | Path, *, settings: ReportSettings | None = None,
                 source: str = "", name: str = "report") -> Path:
    """Write ``<out_dir>/<name>/report.html`` and ``report.pdf``; returns that folder.

    Parameters
    ----------
    params : Params
    out_dir : str or Path
        Created if missing. The report goes to its sub-folder ``name``.
    settings : ReportSettings, optional
        Grids and durations; :meth:`ReportSettings.quick` for a fast preview.
    source : str
        Where the parameters came from (shown under the title).
    name : str
        Name of the report folder.

    Returns
    -------
    Path
        The report folder.

    Raises
    ------
    ValueError
        If ``out_dir`` cannot be created or written, or ``out_dir / name`` is a file.
    """
    out_dir = Path(out_dir)
    _check_writable(out_dir)
    target = out_dir / name
    if target.exists() and not target.is_dir():
        raise ValueError(f"report folder {str(target)!r} is a file")
    doc = report_document(params, settings, source)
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
