"""The report's sections for the paper's brake (:class:`~brakectl.Params`): its parameter
table, the studies per phase angle alpha, the coupled brake-gear model (modes, time
responses, Floquet stability) and the paper's claims recomputed.

Each section is a function of the shared :class:`~brakectl.report.inputs.ReportInputs`
and returns its :class:`~brakectl.report.document.Section`; :data:`SECTIONS` is the order.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from brakectl.dynamics.simulation import simulate
from brakectl.models.params import DERIVED_DAMPING
from brakectl.plot.boundaries import plot_boundaries
from brakectl.plot.poles import plot_root_loci
from brakectl.plot.responses import plot_response_report
from brakectl.report.comparison import paper_comparison
from brakectl.report.document import Paragraph, Section, Table
from brakectl.report.sections.common import (
    alpha_text,
    critical_paragraph,
    critical_speed_rows,
    figure,
    lower_end_text,
    section_sensitivity,
    stability_map_section,
    value_text,
)
from brakectl.stability.boundary import stability_boundary
from brakectl.stability.poles.pole_map import pole_map

BOUNDARY_VALUES = {  # parameter -> (lo, hi, log): the ranges of Figs. 7-10
    "k": (1e5, 1e8, True),
    "d": (0.0, 60.0, False),
    "d_t": (0.0, 2.0, False),
    "mu": (0.05, 0.8, False),
}


def _origin(origin: str) -> str:
    if origin in ("paper", "set by the user"):
        return origin
    if origin.startswith("assumption"):
        return origin
    if origin.startswith("source"):
        return f"cited {origin}"
    return f"cited source: {origin}"


def section_parameters(inputs) -> Section:
    """Every parameter with value, unit, meaning and origin (paper, cited source, assumption)."""
    params = inputs.model
    rows = []
    for table, obj in params.tables.items():
        for f in dataclasses.fields(obj):
            md = f.metadata
            # a value that differs from the built-in one was set by the user: its
            # published source no longer applies
            # (or named in ``set_by_user``, e.g. by ``--set``, even if set to that value)
            named = f.name in inputs.set_by_user
            origin = ("set by the user" if named
                      else obj.damping_origin(f.name) if f.name in DERIVED_DAMPING
                      else "set by the user" if getattr(obj, f.name) != f.default
                      else md.get("origin", "paper"))
            rows.append((f"{table}.{f.name}", value_text(params.value(f.name), md["unit"]),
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


def section_critical_speeds(inputs) -> Section:
    """Every crossing in the speed range for each phase angle alpha."""
    rows = critical_speed_rows(inputs, alpha_text)
    return Section("critical-speeds", "Critical speeds per phase angle", [
        critical_paragraph(inputs),
        Table(("alpha", "speed (rad/s)", "direction", "frequency (Hz)", "remark"), tuple(rows),
              "Crossings of the model's eigenvalues through the imaginary axis."),
    ])


def section_root_locus(inputs) -> Section:
    """Root locus over speed, one panel per alpha (paper Fig. 6-a)."""
    params = inputs.model
    lo, hi, n = inputs.settings.locus_speeds
    speeds = np.geomspace(lo, hi, n)
    maps = [pole_map(params.with_value("alpha", a), speeds) for a in inputs.alphas]
    titles = [f"α = {alpha_text(a)}" for a in inputs.alphas]
    height = 5.2 if len(maps) > 2 else 2.9
    fig = figure(lambda f: plot_root_loci(maps, titles, fig=f), 6.3, height,
                 f"Root locus of the brake's poles for disc speeds {lo:g}..{hi:g} rad/s "
                 "(upper half-plane; colour: speed; arrows: increasing speed; circles: "
                 "crossings into the right half-plane).")
    return Section("root-locus", "Root locus over speed", [
        Paragraph("Poles of the brake as the disc speed rises; a branch entering Re(λ) > 0 "
                  "is a squeal mode."), fig])


def section_stability_map(inputs) -> Section:
    """Growth rate over speed x mu with the certified boundary on it."""
    m_lo, m_hi, nm = inputs.settings.map_mu
    return stability_map_section(inputs, "Stability map (speed x friction)", "mu",
                                 np.linspace(m_lo, m_hi, nm), inputs.settings.map_speeds,
                                 every=max(1, nm // 25))


def section_boundaries(inputs) -> Section:
    """Critical speed against k, d, d_t and mu (paper Figs. 7-10) for each alpha."""
    params, settings = inputs.model, inputs.settings
    curves = {}
    for name, (lo, hi, log) in BOUNDARY_VALUES.items():
        n = settings.boundary_points
        values = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
        curves[name] = {f"α = {alpha_text(a)}": stability_boundary(
            params.with_value("alpha", a), name, values, settings.speed_range,
            progress=False) for a in inputs.alphas}
    ranges = "; ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi, _) in BOUNDARY_VALUES.items())
    return Section("boundaries", "Stability boundaries", [
        Paragraph(f"Critical speed(s) against one parameter at a time, one curve per alpha "
                  f"(ranges: {ranges}). Where a curve stops, there is no crossing in range."
                  + lower_end_text(curves)),
        figure(lambda f: plot_boundaries(curves, fig=f), 6.3, 5.2,
               "Critical speed against contact stiffness k, contact damping d, rotational "
               "damping d_t and friction coefficient mu (paper Figs. 7-10)."),
    ])


def section_modal_table(inputs) -> Section:
    """Modes of the coupled brake-gear model at the lower operating point."""
    t, speed = inputs.modal, inputs.operating_speeds[0]
    rows = tuple(
        (str(i + 1), f"{f:.5g}", "—" if math.isnan(z) else f"{z:.4g}", d,
         f"{100 * t.energy_share[i].max():.0f} %")
        for i, (f, z, d) in enumerate(zip(t.frequency_hz, t.damping_ratio, t.dominant_dof,
                                          strict=True)))
    return Section("modal-table", "Modes of the coupled system", [
        Paragraph(f"The coupled model linearised at the mean mesh stiffness k = {t.k:.4g} N/m "
                  f"and disc speed {speed:.4g} rad/s. A negative damping ratio is a growing "
                  "(squeal) mode; the rigid-body mode of the free drivetrain has none."),
        Table(("mode", "frequency (Hz)", "damping ratio", "dominant DOF", "energy share"),
              rows, "Modal table of the coupled system (the paper's Table 4)."),
    ])


def section_time_responses(inputs) -> Section:
    """Time responses and spectra below and above the critical speed."""
    params, settings = inputs.model, inputs.settings
    blocks = [Paragraph(f"Coupled model from the static equilibrium with a small disc tilt, "
                        f"{settings.duration:g} s of simulated time at two operating points.")]
    crossing = inputs.critical.crossings
    squeal_hz = crossing[0].frequency_hz if crossing else None
    for speed, where in zip(inputs.operating_speeds, ("below", "above"), strict=True):
        result = simulate(params, speed, settings.duration, progress=False)
        blocks.append(figure(lambda f, r=result: plot_response_report(
                                 r, fig=f, squeal_hz=squeal_hz,
                                 spectrum_start=0.5 * settings.duration),
                             6.3, 8.2,
                             f"Speed {speed:.4g} rad/s ({where} the critical speed): time "
                             "signals and amplitude spectra."))
    return Section("time-responses", "Time responses and spectra", blocks)


def section_floquet(inputs) -> Section:
    """Floquet stability of the time-periodic coupled model: tongues and the brake tilt."""
    from brakectl.dynamics.floquet_chart import floquet_chart, tilt_exponent
    from brakectl.models.brake import brake_family
    from brakectl.plot.floquet import plot_floquet_chart

    params = inputs.model
    chart = floquet_chart(params, np.geomspace(0.1, 3000.0, 2000))
    rows = tuple((t.label, f"{t.speed_lo:.5g} – {t.speed_hi:.5g}", f"{t.peak_exponent:.4g}",
                  f"{t.ratio:.4f}") for t in chart)
    family = brake_family(params)
    tilt_rows = tuple(
        (f"{s:.4g}", f"{tilt_exponent(params, s):.7g}", f"{family.poles(s).real.max():.7g}")
        for s in inputs.operating_speeds)
    freqs = ", ".join(f"{f:.4g}" for f in chart.mode_frequencies_hz)
    blocks = [
        Paragraph("The mesh stiffness switches twice per mesh period, so the coupled model is "
                  "a linear time-periodic system about its periodic steady state; its "
                  "stability is decided by the Floquet multipliers (eigenvalues of the "
                  "monodromy matrix), not by poles. Drivetrain modes at the mean stiffness: "
                  f"{freqs} Hz. Each speed interval where the drivetrain's largest Floquet "
                  "exponent is positive is a parametric resonance of the mesh stiffness "
                  "(mesh frequency 2 f_i / j or (f_i + f_k) / j)."),
        figure(lambda f: plot_floquet_chart(chart, ax=f.add_subplot()), 6.3, 3.4,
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


def section_limit_cycles(inputs) -> Section:
    """Limit cycles of the brake with pad lift-off: bifurcation diagram, the sentence."""
    from brakectl.models.contact import LiftOffBrake
    from brakectl.nonlinear.limit_cycles import limit_cycles

    crit = inputs.critical.critical_speed
    title = "Squeal amplitude and persistence: limit cycles with pad lift-off"
    if crit is None:
        return Section("limit-cycles", title, [Paragraph(
            "No destabilising crossing in the speed range: no Hopf point, no limit cycle.")])
    model = LiftOffBrake(inputs.model)
    lc = limit_cycles(model, (0.5 * crit, 1.5 * crit), points=40, intervals=80,
                      max_step=0.05)
    return Section("limit-cycles", title, [
        Paragraph("Each contact point's normal force is its preload plus contact stiffness and "
                  "damping times its penetration and cannot pull: where it would, the pad "
                  "has lifted off and carries neither normal nor friction force. Below the "
                  "lift-off amplitude the brake is linear (a vertical branch at the critical "
                  "speed); the cycles with lift-off decide whether squeal persists below the "
                  "critical speed (docs/nonlinear.md). " + lc.summary[0].upper()
                  + lc.summary[1:] + "."),
        figure(lambda f: lc.plot(ax=f.add_subplot()), 6.3, 3.4,
               "Bifurcation diagram: q1 amplitude of the limit cycles over the disc speed "
               "(dashed: unstable; shaded: cycles with pad lift-off; cross: Hopf point)."),
    ])


def section_comparison(inputs) -> Section:
    """The paper's claims recomputed for these parameters."""
    rows = paper_comparison(inputs.model, inputs.settings.speed_range,
                            inputs.modal.frequency_hz)
    return Section("comparison", "Paper versus model", [
        Paragraph("Each claim the paper makes about the brake's stability, recomputed for the "
                  "parameters of this report (analyses/README.md of the source repository "
                  "discusses the same claims for the paper preset, with the figures)."),
        Table(("source", "paper", "this model", "verdict"),
              tuple((r.source, r.claim, r.model, r.verdict) for r in rows),
              "Paper versus model."),
    ])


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
"""The sections of a report of the paper's brake, in order; each takes the inputs."""
