"""The report's sections for a speed family (a model file, :class:`~brakectl.SpeedFamily`):
its size, matrices and named factors, the stability studies over the factors instead of the
brake's fields, its least stable modes, and a note for each section that needs the paper's
brake (the coupled brake-gear model, its time responses, the paper's claims).

Each section is a function of the shared :class:`~brakectl.report.inputs.ReportInputs`
and returns its :class:`~brakectl.report.document.Section`; :data:`SECTIONS` is the order.
"""

from __future__ import annotations

import math

import numpy as np

from brakectl.models.family import MATRICES, SpeedFamily, is_sparse
from brakectl.plot.boundaries import plot_boundaries
from brakectl.plot.poles import plot_campbell
from brakectl.report.document import Note, Paragraph, Section, Table
from brakectl.report.sections.common import (
    critical_paragraph,
    critical_speed_rows,
    figure,
    lower_end_text,
    not_applicable,
    section_sensitivity,
    stability_map_section,
)
from brakectl.stability.boundary import stability_boundary
from brakectl.stability.poles.modes import modes
from brakectl.stability.poles.pole_map import pole_map

MAP_GRID = (60, 21)
"""Largest (speeds, values) grid of a speed family's stability map (each point is one dense
eigenvalue problem of size 2n)."""

MODES_LISTED = 12


def factor_values(family: SpeedFamily, name: str, count: int) -> np.ndarray:
    """``count`` values of factor ``name`` from half to one and a half times its value."""
    v = family.value(name)
    return np.linspace(0.5 * v, 1.5 * v, count) if v != 0 else np.linspace(-1.0, 1.0, count)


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


def section_parameters(inputs) -> Section:
    """The family's size, matrices and named factors."""
    fam = inputs.model
    mats = tuple((k, _structure(getattr(fam, k)), "sparse" if is_sparse(getattr(fam, k))
                  else "dense", f"{float(np.abs(getattr(fam, k)).max()):.4g}")
                 for k in MATRICES)
    blocks = [Paragraph(f"Model {fam.name or 'from a model file'}: {fam.n} degrees of "
                        "freedom, λ² M + λ (C1/Ω + C0 + Ω G + Ω² C2) + Km1/Ω + K0 + Ω K1 + "
                        "Ω² K2 in the disc speed Ω."),
              Table(("matrix", "structure", "storage", "largest |entry|"), mats,
                    "Matrices of the speed family.")]
    if fam.parameters:
        blocks.append(Table(
            ("factor", "value", "multiplies", "origin"),
            tuple((f, f"{v:.6g}", ", ".join(fam.factors[f]),
                   "set by the user" if f in inputs.set_by_user else "model file")
                  for f, v in fam.parameters.items()),
            "Named factors of the model file (dimensionless multipliers)."))
    return Section("parameters", "Model", blocks)


def section_critical_speeds(inputs) -> Section:
    """Every crossing in the speed range."""
    rows = [r[1:] for r in critical_speed_rows(inputs, lambda a: "—")]
    return Section("critical-speeds", "Critical speeds", [
        critical_paragraph(inputs),
        Table(("speed (rad/s)", "direction", "frequency (Hz)", "remark"), tuple(rows),
              "Crossings of the model's eigenvalues through the imaginary axis."),
    ])


def section_root_locus(inputs) -> Section:
    """Root locus over the report's speed range, with a Campbell diagram of the least
    stable modes."""
    lo, hi = inputs.settings.speed_range
    pm = pole_map(inputs.model, np.geomspace(lo, hi, inputs.settings.locus_speeds[2]))
    cs = inputs.critical
    return Section("root-locus", "Root locus and Campbell diagram over speed", [
        Paragraph(f"Poles of the model for disc speeds {lo:g}..{hi:g} rad/s; a branch "
                  "entering Re(λ) > 0 is a squeal mode."),
        figure(lambda f: pm.plot(ax=f.subplots()), 6.3, 4.2,
               "Root locus over speed (upper half-plane; colour: speed)."),
        figure(lambda f: plot_campbell(pm, fig=f, crossings=cs), 6.3, 5.0,
               "Frequency and growth rate of the eight least stable modes over speed "
               "(circles: certified crossings)."),
    ])


def section_stability_map(inputs) -> Section:
    """Growth rate over speed x the first named factor, with the certified boundary on it."""
    fam, settings = inputs.model, inputs.settings
    if not fam.parameters:
        return Section("stability-map", "Stability map", [Note(
            "Does not apply to this model: it has no named factor to vary (give one "
            "in the [parameters] table of its model file).")])
    name = next(iter(fam.parameters))
    s_lo, s_hi = settings.speed_range
    ns = min(settings.map_speeds[2], MAP_GRID[0])
    nm = min(settings.map_mu[2], MAP_GRID[1])
    return stability_map_section(inputs, f"Stability map (speed x {name})", name,
                                 factor_values(fam, name, nm), (s_lo, s_hi, ns),
                                 every=max(1, nm // 5))


def section_boundaries(inputs) -> Section:
    """Critical speed against each named factor."""
    fam, settings = inputs.model, inputs.settings
    title = "Stability boundaries"
    if not fam.parameters:
        return Section("boundaries", title, [Note(
            "Does not apply to this model: it has no named factor to vary.")])
    curves = {f: {"model": stability_boundary(
        fam, f, factor_values(fam, f, settings.boundary_points),
        settings.speed_range, progress=False)} for f in fam.parameters}
    return Section("boundaries", title, [
        Paragraph("Critical speed(s) against each named factor of the model, from half to "
                  "one and a half times its value. Where a curve stops, there is no "
                  "crossing in range." + lower_end_text(curves)),
        figure(lambda f: plot_boundaries(curves, fig=f), 6.3,
               2.9 if len(curves) <= 2 else 5.2,
               "Critical speed against the named factors of the model."),
    ])


def section_modal_table(inputs) -> Section:
    """The least stable modes just above the critical speed (or mid-range)."""
    lo, hi = inputs.settings.speed_range
    crit = inputs.critical.critical_speed
    if crit is not None and crit > lo:
        speed, where = min(1.05 * crit, hi), "just above the critical speed"
    else:
        speed, where = math.sqrt(lo * hi), "the geometric middle of the range"
    m = modes(inputs.model, speed)
    rows = tuple((f"{x.frequency_hz:.5g}", f"{x.growth_rate:.4g}",
                  "—" if math.isnan(x.damping_ratio) else f"{x.damping_ratio:.4g}",
                  ", ".join(f"{d} {100 * sh:.0f} %" for d, sh in x.participating[:4]))
                 for x in m.least_stable(MODES_LISTED))
    return Section("modal-table", "Least stable modes", [
        Paragraph(f"The {min(MODES_LISTED, len(m))} least stable of the model's {len(m)} "
                  f"modes at {speed:.6g} rad/s ({where}); {len(m.unstable)} grow. The DOFs "
                  "taking part are those with at least 5 % of the mode (share of "
                  "M_ii |φ_i|²)."),
        Table(("frequency (Hz)", "growth rate (1/s)", "damping ratio", "DOFs taking part"),
              rows, "Least stable modes of the model."),
    ])


def section_time_responses(inputs) -> Section:
    return not_applicable("time-responses", "Time responses and spectra",
                          "the coupled brake-gear simulation")


def section_floquet(inputs) -> Section:
    return not_applicable("floquet", "Floquet stability of the periodic coupled model",
                          "the periodic brake-gear model")


def section_limit_cycles(inputs) -> Section:
    """Limit cycles need a nonlinear model: a speed family is linear."""
    return Section("limit-cycles", "Squeal amplitude and persistence: limit cycles", [
        Paragraph("A speed family is linear: it has no limit cycles. For a model file with a "
                  "[nonlinear] table, brakectl limit-cycles --model FILE computes the Hopf "
                  "points and the branches of cycles (docs/nonlinear.md).")])


def section_comparison(inputs) -> Section:
    return not_applicable("comparison", "Paper versus model", "recomputing the paper's claims")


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
    section_limit_cycles,
    section_comparison,
)
"""The sections of a report of a speed family, in order; each takes the inputs."""
