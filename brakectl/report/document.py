"""A small document model for reports, and its self-contained HTML form.

A report is a title and a list of :class:`Section`; a section holds blocks:
:class:`Paragraph`, :class:`Table`, :class:`Figure` (drawn once, kept as SVG for the
HTML page and as PDF for the PDF file) and :class:`Note` (a visible remark, e.g. that
an analysis is not available in this version). The same blocks feed
:func:`to_html` and :func:`brakectl.report.pdf.to_pdf`, so both files say the same.

Examples
--------
>>> doc = Document("Demo", "subtitle", [Section("intro", "Intro", [Paragraph("Hello.")])])
>>> "<h2>1 Intro</h2>" in to_html(doc)
True
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Paragraph:
    """Plain text (escaped in HTML)."""

    text: str


@dataclass(frozen=True)
class Note:
    """A remark set apart from the text, e.g. an analysis that could not be run."""

    text: str


@dataclass(frozen=True)
class Table:
    """A table of strings with a header row and an optional caption."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    caption: str = ""

    def __post_init__(self):
        n = len(self.header)
        for row in self.rows:
            if len(row) != n:
                raise ValueError(f"table row {row!r} has {len(row)} cells, header has {n}")


@dataclass(frozen=True)
class Figure:
    """A drawn figure: SVG text (HTML), PDF bytes (PDF), size in inches, caption."""

    svg: str
    pdf: bytes
    width: float
    height: float
    caption: str = ""


Block = Paragraph | Note | Table | Figure


@dataclass(frozen=True)
class Section:
    """A numbered section: an HTML anchor ``id``, a title and its blocks."""

    id: str
    title: str
    blocks: list[Block] = field(default_factory=list)


@dataclass(frozen=True)
class Document:
    """Title, subtitle (one line under the title) and sections."""

    title: str
    subtitle: str
    sections: list[Section]


CSS = """
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; font-size: 10.5pt;
       color: #1a1a1a; max-width: 52rem; margin: 2rem auto; padding: 0 1.5rem;
       line-height: 1.45; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; }
.subtitle { color: #555; margin-top: 0; }
h2 { font-size: 1.3em; border-bottom: 1px solid #ccc; padding-bottom: 0.2em;
     margin-top: 2.2em; }
nav ol { columns: 2; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
th, td { border-bottom: 1px solid #ddd; padding: 0.25em 0.7em; text-align: left;
         vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
caption { caption-side: bottom; text-align: left; color: #444; font-style: italic;
          padding-top: 0.4em; }
figure { margin: 1.2em 0; }
figure svg { width: 100%; height: auto; display: block; }
figcaption { color: #444; font-style: italic; font-size: 0.92em; }
.note { border-left: 4px solid #E69F00; background: #fff8e6; padding: 0.5em 0.9em; }
@media print { body { max-width: none; margin: 0; } section { break-before: page; } }
"""

_NUMBER = re.compile(r"^[-+−]?[\d.,]+(e[-+]?\d+)?( \S+)?$|^—$")


def _svg_inline(svg: str) -> str:
    """Strip the XML prolog and DOCTYPE matplotlib writes, so the SVG can be inlined."""
    start = svg.find("<svg")
    if start < 0:
        raise ValueError("figure is not SVG")
    return svg[start:]


def _block_html(block: Block, fig_no: list[int], tab_no: list[int]) -> str:
    esc = html.escape
    if isinstance(block, Paragraph):
        return f"<p>{esc(block.text)}</p>"
    if isinstance(block, Note):
        return f'<p class="note">{esc(block.text)}</p>'
    if isinstance(block, Table):
        tab_no[0] += 1
        head = "".join(f"<th>{esc(h)}</th>" for h in block.header)
        body = []
        for row in block.rows:
            cells = "".join(
                f'<td class="num">{esc(c)}</td>' if _NUMBER.match(c) else f"<td>{esc(c)}</td>"
                for c in row
            )
            body.append(f"<tr>{cells}</tr>")
        cap = f"<caption>Table {tab_no[0]}. {esc(block.caption)}</caption>" if block.caption \
            else ""
        return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"
    if isinstance(block, Figure):
        fig_no[0] += 1
        cap = f"<figcaption>Figure {fig_no[0]}. {esc(block.caption)}</figcaption>"
        style = f"max-width: {block.width:.2f}in"
        return f'<figure style="{style}">{_svg_inline(block.svg)}{cap}</figure>'
    raise TypeError(f"unknown block {type(block).__name__}")


def to_html(doc: Document) -> str:
    """The document as one self-contained HTML page (inline CSS and SVG, no network).

    Parameters
    ----------
    doc : Document

    Returns
    -------
    str
        HTML5 text; every section is a ``<section id=...>`` with a numbered ``<h2>``.
    """
    esc = html.escape
    fig_no, tab_no = [0], [0]
    toc = "".join(
        f'<li><a href="#{esc(s.id)}">{esc(s.title)}</a></li>' for s in doc.sections
    )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(doc.title)}</title><style>{CSS}</style></head><body>",
        f"<header><h1>{esc(doc.title)}</h1><p class=\"subtitle\">{esc(doc.subtitle)}</p>"
        f"<nav><ol>{toc}</ol></nav></header>",
    ]
    for i, s in enumerate(doc.sections, start=1):
        blocks = "\n".join(_block_html(b, fig_no, tab_no) for b in s.blocks)
        parts.append(
            f'<section id="{esc(s.id)}"><h2>{i} {esc(s.title)}</h2>\n{blocks}</section>'
        )
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
