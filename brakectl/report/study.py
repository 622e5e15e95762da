"""The report's study section: squeal propensity and what drives it, from a study file."""

from __future__ import annotations

import numpy as np

from brakectl.report.document import Figure, Paragraph, Section, Table

MAX_ROWS = 12
"""Operating speeds listed in the propensity table (evenly picked from the study's), besides
the speed of the largest propensity."""


def load_study(path):
    """A study dataset from its netCDF file, or a ``ValueError`` naming the problem."""
    import xarray as xr

    try:
        ds = xr.load_dataset(path, engine="netcdf4")
    except FileNotFoundError:
        raise ValueError(f"study file {str(path)!r} does not exist") from None
    except (OSError, ValueError) as exc:
        raise ValueError(f"study file {str(path)!r} cannot be read: {exc}") from None
    missing = {"status", "unstable_poles", "critical_speed"} - set(ds.variables)
    if missing:
        raise ValueError(f"{str(path)!r} is not a brakectl study (no {sorted(missing)[0]})")
    return ds


class UncheckedStudyWarning(UserWarning):
    """A study file without a model fingerprint (written before brakectl kept one)."""


def check_study_model(ds, model, source: str = "") -> str | None:
    """``ValueError`` if the study ``ds`` was run on another model than ``model``.

    The study keeps the fingerprint of its model in its attribute ``model_fingerprint``
    (:func:`~brakectl.studies.study.model_fingerprint`). A study written before the
    fingerprint existed cannot be checked: it is accepted, and the returned one-line note
    says so (``None`` when the study was checked).
    """
    from brakectl.studies.study import model_fingerprint

    what = f"study {source!r}" if source else "the study"
    theirs = ds.attrs.get("model_fingerprint")
    if theirs is None:
        return (f"{what} has no model fingerprint (written by brakectl "
                f"{ds.attrs.get('brakectl_version', '?')}); it is not checked to be of the "
                "report's model")
    mine = model_fingerprint(model)
    if str(theirs) != mine:
        origin = ds.attrs.get("model_file") or "a parameter set or model given in code"
        raise ValueError(f"{what} was run on another model (its model: {origin}; model "
                         f"fingerprint {str(theirs)[:12]} there, {mine[:12]} for the report's "
                         "model); make the report of the study's model or rerun the study")
    return None


def section_study(ds, source: str = "") -> Section:
    """Propensity over speed (table and figure), tornado chart and critical-speed scatter."""
    from brakectl.plot.studies import (
        plot_critical_speed_scatter,
        plot_propensity,
        plot_tornado,
    )
    from brakectl.plot.vector import figure_svg_pdf
    from brakectl.studies.summary import propensity, rank_correlation

    p = propensity(ds)
    sens = rank_correlation(ds) if p.n_ok >= 3 else None
    pick = np.unique(np.linspace(0, len(p) - 1, min(len(p), MAX_ROWS)).round().astype(int))
    pick = np.union1d(pick, [p.peak])  # never hide the largest propensity between the rows
    rows = tuple((f"{p.speeds[i]:.4g}", f"{100 * p.fraction[i]:.1f}",
                  f"{100 * p.lower[i]:.1f} .. {100 * p.upper[i]:.1f}") for i in pick)
    a = ds.attrs
    blocks = [
        Paragraph(f"Study {source or ''} (brakectl {a.get('brakectl_version', '?')}, model "
                  f"{a.get('model_file') or 'given in the study file'}): "
                  f"{ds.sizes['sample']} samples ({a.get('sampling_method', '?')} design, "
                  f"seed {a.get('seed', '?')}) of {a.get('scatter', 'the scatter')}; "
                  f"{p.n_ok} certified, {p.n_failed} could "
                  "not be certified and are left out (their reasons are in the study file). "
                  "A sample squeals at a speed when its certified crossings leave a pole in "
                  f"the right half-plane there. The {p.describe_peak()}. " + (
                      f"The study's model fingerprint ({str(a['model_fingerprint'])[:12]}) is "
                      "the report's model's." if "model_fingerprint" in a else
                      "The study file has no model fingerprint: it was not checked to be of "
                      "the report's model.")),
        Table(("speed (rad/s)", "propensity (%)", "95 % Wilson interval (%)"), rows,
              "Squeal propensity: the fraction of the samples that squeal at each speed."),
    ]

    def draw(fig):
        axes = fig.subplots(1, 3 if sens else 1, squeeze=False)[0]
        plot_propensity(p, ax=axes[0])
        if sens:
            plot_tornado(sens, ax=axes[1])
            plot_critical_speed_scatter(sens, sens.strongest, ax=axes[2])

    svg, pdf = figure_svg_pdf(draw, 6.3, 2.6)
    blocks.append(Figure(svg=svg, pdf=pdf, width=6.3, height=2.6, caption=(
        "Left: squeal propensity over disc speed with its 95 % Wilson interval. Middle: "
        "Spearman rank correlation of the critical speed with each scattered parameter. "
        "Right: critical speed against the strongest parameter." if sens else
        "Squeal propensity over disc speed with its 95 % Wilson interval.")))
    if sens:
        blocks.append(Table(("parameter", "Spearman ρ", "p-value"), tuple(
            (n, f"{r:+.3f}", f"{q:.2g}") for n, r, q in zip(sens.names, sens.rho,
                                                            sens.p_value, strict=True)),
            "Rank correlation of the critical speed with each scattered parameter."))
    return Section("study", "Squeal propensity under scatter", blocks)
