"""Engineering report of one brake design: ``report.html`` and ``report.pdf``.

The sections are those of the model's kind (:mod:`brakectl.report.sections`): the paper's
brake parameters (:mod:`~brakectl.report.sections.brake`) or any speed family, e.g. a model
file (:mod:`~brakectl.report.sections.family`, where the sections that need the paper's
brake say so and the stability sections vary its named factors). Each section is a function
of the shared :class:`~brakectl.report.inputs.ReportInputs`, which computes what several
sections use (the critical speeds, the operating points, the modal table) once. Each figure
is drawn once and kept as SVG (inlined in the HTML page) and as vector PDF (placed on the A4
pages by :mod:`brakectl.report.pdf`), so both files say the same; the folder is written
atomically by :mod:`brakectl.report.folder`.

Examples
--------
>>> import brakectl, tempfile
>>> out = brakectl.build_report(brakectl.preset("paper"), tempfile.mkdtemp() + "/report",
...                             settings=brakectl.ReportSettings.quick())  # doctest: +SKIP
>>> sorted(p.name for p in out.iterdir())  # doctest: +SKIP
['report.html', 'report.pdf']
"""

from __future__ import annotations

import datetime
import warnings
from pathlib import Path

from brakectl.models.family import SpeedFamily
from brakectl.models.params import Params
from brakectl.progress import progress as progress_bar
from brakectl.report.document import Document, Section
from brakectl.report.folder import check_folder, write_folder
from brakectl.report.inputs import ReportInputs
from brakectl.report.settings import ReportSettings


def sections_of(model: Params | SpeedFamily) -> tuple:
    """The report's sections for the kind of ``model``, in order (each takes the
    :class:`~brakectl.report.inputs.ReportInputs`)."""
    from brakectl.report.sections import brake, family

    return (family if isinstance(model, SpeedFamily) else brake).SECTIONS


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
    inputs = ReportInputs(params, settings, tuple(set_by_user))
    sections: list[Section] = [
        fn(inputs) for fn in progress_bar(sections_of(params), desc="report", unit="section",
                                          show=progress)]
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
    target = check_folder(folder)
    doc = report_document(params, settings, source, study=study, progress=progress,
                          set_by_user=set_by_user)
    return write_folder(doc, target)
