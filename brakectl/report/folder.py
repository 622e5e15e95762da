"""Writing a report's folder: ``report.html`` and ``report.pdf``, atomically.

Everything is built in a temporary folder inside the output folder, which is renamed to
``report`` only when complete (a previous report is replaced in one step), so a
half-written report never looks complete. A folder that already holds other files
(``brakectl report --out .``) is the user's: only ``report.html`` and ``report.pdf`` are
renamed into it and nothing else is touched.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from brakectl.report.document import Document, to_html
from brakectl.report.pdf import to_pdf

REPORT_FILES = ("report.html", "report.pdf")


def check_folder(folder: str | Path) -> Path:
    """The resolved report folder, refused (``ValueError``) before any work if its parent
    does not exist (never created silently) or cannot be written, or it is a file."""
    target = Path(folder).resolve()
    out_dir = target.parent
    if not out_dir.exists():
        raise ValueError(f"cannot write the report: folder {str(out_dir)!r} does not exist")
    if not out_dir.is_dir():
        raise ValueError(f"cannot write the report: {str(out_dir)!r} is a file")
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write the report: folder {str(out_dir)!r} is not writable")
    if target.exists() and not target.is_dir():
        raise ValueError(f"report folder {str(target)!r} is a file")
    return target


def write_folder(doc: Document, target: Path) -> Path:
    """Write ``doc`` as ``target/report.html`` and ``target/report.pdf`` (``target`` from
    :func:`check_folder`); returns ``target``."""
    out_dir, name = target.parent, target.name
    # a folder that holds anything but a previous report belongs to the user (e.g. --out .):
    # then only the two files are renamed into it, one by one, and nothing else is touched
    into = target.is_dir() and any(p.name not in REPORT_FILES for p in target.iterdir())
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=target if into else out_dir))
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        (tmp / "report.html").write_text(to_html(doc), encoding="utf-8")
        (tmp / "report.pdf").write_bytes(to_pdf(doc))
        if into:
            for f in REPORT_FILES:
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
