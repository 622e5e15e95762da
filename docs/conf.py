"""Sphinx configuration of the brakectl documentation site (``make docs``).

Three parts are written here before Sphinx reads anything, from the package and the
repository as they are, so that nothing is listed by hand:

- ``api/``: a page for every public name of ``brakectl/__init__.py`` (its ``_PUBLIC``
  table), from its docstring (numpydoc), grouped by the room that defines it;
- ``gallery/``: a page for every figure script ``analyses/fig*.py``, with its figures and
  its code. The figures are the ones ``make reproduce`` wrote to ``analyses/out/`` (the
  folder ``BRAKECTL_FIGURES`` names instead, if set); the quick scripts (``RENDERED``, a few
  seconds each) are run here, next to the build, when their figures are not there; the
  others (ten seconds to an hour each) are not, and a figure not made yet is a note saying
  how to make it;
- the README, ``analyses/README.md`` and ``examples/README.md`` are included as pages, their
  links between repository files rewritten to links between pages (``include-read``).
"""

from __future__ import annotations

import ast
import os
import re
import shutil
from pathlib import Path

import brakectl

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
FIGURES = Path(os.environ.get("BRAKECTL_FIGURES") or ROOT / "analyses" / "out")

project = "brakectl"
author = "the brakectl developers"
copyright = "the brakectl developers"  # noqa: A001 (Sphinx's name)
release = version = brakectl.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
nitpicky = True  # every reference must resolve (see _internal_reference below)
myst_heading_anchors = 4
myst_enable_extensions = ["dollarmath"]
suppress_warnings = ["myst.header"]  # the docs' pages may start at any heading level

autodoc_typehints = "none"  # numpydoc's Parameters sections say the types
autodoc_member_order = "bysource"
autosummary_generate = False  # the pages are written below, one per public name
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "pydata_sphinx_theme"
html_title = f"brakectl {release}"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2,
                      "secondary_sidebar_items": ["page-toc"]}
html_context = {"default_mode": "auto"}  # else the theme logs "invalid theme mode" once
html_static_path = ["gallery/_static"]  # written with the gallery (setup below)
html_css_files = ["gallery.css"]
html_show_sourcelink = False
html_copy_source = False


# -- API reference --------------------------------------------------------------------------

ROOM_TITLES = {
    "models": "Models and parameters",
    "stability": "Stability: critical speeds, boundaries, poles",
    "design": "Design",
    "dynamics": "Time simulation and Floquet stability",
    "feedback": "Feedback",
    "studies": "Studies under scatter",
    "report": "Reports",
}


def _kind(obj) -> str:
    import inspect

    if inspect.isclass(obj):
        return "class"
    return "function" if callable(obj) else "data"


def _write(path: Path, text: str) -> None:
    """Write only what changed, so that Sphinx rebuilds only what changed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _api() -> None:
    rooms: dict[str, list[str]] = {}
    for module, names in brakectl._PUBLIC.items():
        rooms.setdefault(module.split(".")[1], []).extend(names)
    lines = ["API reference", "=============", "",
             "Every public name of ``brakectl``: ``import brakectl`` and use "
             "``brakectl.NAME``. Each is loaded when first used, so ``import brakectl`` itself "
             "is fast. Grouped by the room of the package that defines it "
             "(:doc:`../architecture`).", "",
             ".. currentmodule:: brakectl", ""]
    for room, names in rooms.items():
        title = ROOM_TITLES.get(room, room.capitalize())  # a room added since
        lines += [title, "-" * len(title), "", ".. autosummary::", ""]
        lines += [f"   {name}" for name in sorted(names, key=str.lower)]
        lines += ["", ".. toctree::", "   :hidden:", ""]
        lines += [f"   {name}" for name in sorted(names, key=str.lower)]
        lines.append("")
        for name in names:
            kind = _kind(getattr(brakectl, name))
            options = "   :members:\n" if kind == "class" else ""
            _write(DOCS / "api" / f"{name}.rst",
                   f"{name}\n{'=' * len(name)}\n\n.. currentmodule:: brakectl\n\n"
                   f".. auto{kind}:: {name}\n{options}")
    _write(DOCS / "api" / "index.rst", "\n".join(lines))


# -- gallery --------------------------------------------------------------------------------

RENDERED = ("fig06_root_locus", "fig13_mesh_stiffness", "fig_feedback_quieting")
"""The figure scripts run while the site is built (each a few seconds on one core), when
``FIGURES`` has no figure of theirs. The others take from ten seconds to an hour: their page
shows the figures ``make reproduce`` wrote, or a note saying how to make them."""

RENDER_LIMIT = float(os.environ.get("BRAKECTL_GALLERY_LIMIT") or 300)
"""Seconds each rendered script may take (they run side by side, one thread each); a script
that fails or overruns is a warning, so ``-W`` fails the build."""


def figure_scripts() -> list[Path]:
    """The figure scripts of ``analyses/`` in the order of ``make reproduce``."""
    return sorted((ROOT / "analyses").glob("fig*.py"))


def figures_of(script: Path, folder: Path = FIGURES) -> list[Path]:
    """The PNG figures ``script`` writes into ``folder``: ``fig06_root_locus.py`` ->
    ``fig06*.png``, ``fig14_16_responses.py`` -> ``fig14_16*.png``, ``fig_design.py`` ->
    ``fig_design*.png`` (the names its docstring lists)."""
    m = re.match(r"fig\d+(?:_\d+)?(?=_)", script.stem)
    stem = m.group(0) if m else script.stem
    others = [s.stem for s in figure_scripts() if s.stem != script.stem
              and s.stem.startswith(stem)]  # fig_floquet vs a fig_floquet_chart, say
    return sorted(p for p in folder.glob(f"{stem}*.png")
                  if not any(p.stem.startswith(o) for o in others))


def _fingerprint(script: Path) -> str:
    """What a rendered figure depends on: the analyses' code and the package's."""
    import hashlib

    digest = hashlib.sha256()
    for path in sorted([*script.parent.glob("*.py"), *(ROOT / "brakectl").rglob("*.py")]):
        digest.update(path.name.encode() + path.read_bytes())
    return f"{script.stem} {digest.hexdigest()}"


def render(scripts: list[Path], run: Path) -> dict[str, Path]:
    """Run ``scripts`` side by side, each in ``run/<stem>/`` on a copy of its folder
    (``analyses/``: so that its ``out/`` is there, not in the tree), unless a run of the
    same code is there already. Returns ``{stem: folder of its figures}`` of those that
    finished in ``RENDER_LIMIT``; the seconds written next to each are wall time, with the
    others running beside it."""
    import subprocess
    import sys
    import time

    from sphinx.util import logging

    log = logging.getLogger(__name__)
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1"}
    running = {}
    for script in scripts:
        home = run / script.stem
        key = home / "fingerprint.txt"
        if key.is_file() and key.read_text(encoding="utf-8") == _fingerprint(script):
            continue
        shutil.rmtree(home, ignore_errors=True)
        (home / "analyses").mkdir(parents=True)
        for path in script.parent.glob("*.py"):
            shutil.copy2(path, home / "analyses" / path.name)
        with open(home / "stdout.txt", "w", encoding="utf-8") as out, \
                open(home / "stderr.txt", "w", encoding="utf-8") as err:
            running[script] = subprocess.Popen([sys.executable, f"analyses/{script.name}"],
                                               cwd=home, env=env, stdout=out, stderr=err)
    t0 = time.monotonic()
    while running:
        time.sleep(0.05)
        seconds = time.monotonic() - t0
        for script, proc in list(running.items()):
            home = run / script.stem
            if proc.poll() is None and seconds < RENDER_LIMIT:
                continue
            del running[script]
            if proc.returncode is None:
                proc.kill()
                proc.wait()
                log.warning("gallery: %s did not finish in %g s (BRAKECTL_GALLERY_LIMIT)",
                            script.name, RENDER_LIMIT)
            elif proc.returncode != 0:
                log.warning("gallery: %s failed:\n%s", script.name,
                            (home / "stderr.txt").read_text(encoding="utf-8")[-2000:])
            else:
                (home / "seconds.txt").write_text(f"{seconds:.1f}", encoding="utf-8")
                (home / "fingerprint.txt").write_text(_fingerprint(script), encoding="utf-8")
    return {s.stem: run / s.stem / "analyses" / "out" for s in scripts
            if (run / s.stem / "fingerprint.txt").is_file()}


GALLERY_CSS = """/* the gallery's front page: its thumbnails in a grid (docs/conf.py writes this) */
.brakectl-gallery { display: grid; gap: 1.5rem 1rem;
                    grid-template-columns: repeat(auto-fill, minmax(16rem, 1fr)); }
.brakectl-gallery figure { margin: 0; text-align: center; }
.brakectl-gallery img { width: 100%; height: 12rem; object-fit: contain; }
"""


def _gallery(run: Path) -> None:
    out = DOCS / "gallery"
    figures = out / "figures"
    shutil.rmtree(figures, ignore_errors=True)
    figures.mkdir(parents=True)
    scripts = figure_scripts()
    rendered = render([s for s in scripts if s.stem in RENDERED and not figures_of(s)], run)
    quick = ", ".join(f":doc:`{s}`" for s in RENDERED)
    index = ["Gallery", "=======", "",
             "Each figure of ``analyses/`` with the script that made it. The quick scripts "
             f"({quick}) are run while the site is built, unless ``make reproduce`` has "
             "written their figures to ``analyses/out/`` already; the others take from ten "
             "seconds to an hour and show the figures of ``make reproduce``, or a note "
             "saying how to make them. The numbers behind the figures are in "
             ":doc:`../analyses`.", "",
             ".. toctree::", "   :hidden:", ""]
    index += [f"   {s.stem}" for s in scripts]
    index.append("")
    thumbnails, waiting = [], []
    for script in scripts:
        doc = ast.get_docstring(ast.parse(script.read_text(encoding="utf-8"))) or ""
        title = script.stem
        page = [title, "=" * len(title), "", doc, ""]
        folder = rendered.get(script.stem, FIGURES)
        pngs = figures_of(script, folder)
        if pngs and script.stem in rendered:
            seconds = (folder.parent.parent / "seconds.txt").read_text(encoding="utf-8")
            page += [f"These figures were made by running ``analyses/{script.name}`` while "
                     f"this site was built ({seconds} s of wall time, beside the other quick "
                     "scripts).", ""]
        elif pngs:
            page += ["These figures are the ones ``make reproduce`` wrote to "
                     "``analyses/out/``.", ""]
        for png in pngs:
            shutil.copy2(png, figures / png.name)
            page += [f".. figure:: figures/{png.name}", f"   :alt: {png.stem}", "",
                     f"   ``{png.name}``", ""]
        if not pngs:
            page += [".. note::", f"   ``{script.stem}.py`` has not been run in this tree: "
                     "``make reproduce`` writes its figures to ``analyses/out/``, then "
                     "``make docs`` shows them here.", ""]
        printed = folder.parent.parent / "stdout.txt"
        said = printed.read_text(encoding="utf-8") if script.stem in rendered else ""
        if said.strip():
            page += ["What it printed", "---------------", "", ".. code-block:: text", ""]
            page += [f"   {line}" for line in said.splitlines()]
            page.append("")
        page += ["The code", "--------", "",
                 f".. literalinclude:: ../../analyses/{script.name}", "   :language: python",
                 ""]
        _write(out / f"{script.stem}.rst", "\n".join(page))
        if pngs:
            thumbnails += [f"   .. figure:: figures/{pngs[0].name}",
                      f"      :target: {script.stem}.html", f"      :alt: {script.stem}", "",
                      f"      :doc:`{script.stem}`", ""]
        else:
            waiting.append(script.stem)
    if thumbnails:
        index += [".. container:: brakectl-gallery", "", *thumbnails]
    if waiting:
        index += ["Not run in this tree yet (``make reproduce``):", ""]
        index += [f"- :doc:`{stem}`" for stem in waiting] + [""]
    _write(out / "index.rst", "\n".join(index))
    _write(out / "_static" / "gallery.css", GALLERY_CSS)


# -- pages outside docs/ ----------------------------------------------------------------------

PAGES = {"README.md": "index", "analyses/README.md": "analyses",
         "examples/README.md": "examples"}
"""Files of the repository shown as pages of the site (included by the page named)."""


def _page_link(source: Path, target: str, docname: str) -> str:
    """A link of ``source`` to ``target`` as a link of page ``docname`` of the site."""
    path, _, anchor = target.partition("#")
    if not path or re.match(r"\w+:", path):
        return target  # an anchor of the page itself, or a URL
    repo = (source.parent / path).resolve().relative_to(ROOT).as_posix()
    repo = repo + "/README.md" if (ROOT / repo).is_dir() else repo
    if repo in PAGES:
        page = PAGES[repo]
    elif repo.startswith("docs/") and repo.endswith(".md"):
        page = repo.removeprefix("docs/").removesuffix(".md")
    else:
        raise ValueError(f"{source.relative_to(ROOT)}: link to {target} has no page on the "
                         "site (add it to PAGES in docs/conf.py)")
    depth = docname.count("/")
    return "../" * depth + page + ".md" + (f"#{anchor}" if anchor else "")


def _rewrite_links(app, relative_path, parent_docname, content):
    source = (DOCS / relative_path).resolve()
    if source.is_relative_to(DOCS):
        return
    content[0] = re.sub(r"\]\(([^)\s]+)\)",
                        lambda m: f"]({_page_link(source, m.group(1), parent_docname)})",
                        content[0])


# -- references to names without a page ---------------------------------------------------

def _find(path: str) -> bool:
    """True if ``path`` (``brakectl.models.family.MATRICES``, a dataclass field ...) names
    something that exists: its longest importable module, then attributes."""
    import importlib

    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for part in parts[i:]:
            fields = getattr(obj, "__dataclass_fields__", {})
            if part in fields:
                obj = fields[part]
            elif hasattr(obj, part):
                obj = getattr(obj, part)
            else:
                return False
        return True
    return False


def _internal_reference(app, env, node, contnode):
    """A reference of a docstring to a name of the package that has no page of its own (an
    internal module, constant or function: ``:data:`MATRICES```) is shown as code without a
    link, if the name exists where the docstring stands; any other missing target stays a
    warning, so that a docstring naming something renamed or removed fails ``make docs``."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    scopes = [node.get("py:module"), ".".join(filter(None, [node.get("py:module"),
                                                             node.get("py:class")]))]
    page = env.docname.rpartition("/")[2]
    if env.docname == "api/index":  # a summary line in the table: any public class's
        scopes += [f"brakectl.{name}" for name in brakectl.__all__
                   if _kind(getattr(brakectl, name)) == "class"]
    if env.docname.startswith("api/") and page in brakectl.__all__:
        obj = getattr(brakectl, page)
        scopes += [obj.__module__, f"{obj.__module__}.{obj.__qualname__}"]
        if node.get("py:class"):  # a method's docstring: the class the method is defined in
            cls = getattr(brakectl, node["py:class"].partition(".")[0], None)
            scopes += [getattr(cls, "__module__", "")]
    for scope in ["", "brakectl", *filter(None, scopes)]:
        if _find(f"{scope}.{target}" if scope else target):
            return contnode
    return None


def setup(app):
    _api()
    _gallery(Path(app.doctreedir).parent / "gallery-run")
    app.connect("include-read", _rewrite_links)
    app.connect("missing-reference", _internal_reference)
