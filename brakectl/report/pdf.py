"""The PDF form of a :class:`~brakectl.report.document.Document`: A4 pages, vector figures.

Route: pure Python, no system packages. The text and tables of each page are typeset
by a small flow layout (this module) and drawn as one matplotlib PDF page
(:func:`brakectl.plot.page_pdf`); each figure's own vector PDF (drawn once, the same
drawing as the SVG of the HTML page) is then placed on its page with pypdf. Every
section starts on a new page; every page carries "page i of N".

Text widths are estimated from the character count (DejaVu Sans for text, DejaVu Sans
Mono for tables, both shipped with matplotlib), with a safety margin.
"""

from __future__ import annotations

import io
import textwrap
from dataclasses import dataclass, field

from pypdf import PdfReader, PdfWriter, Transformation

from brakectl.plot.vector import page_pdf
from brakectl.report.document import Document, Figure, Note, Paragraph, Table

PAGE_W, PAGE_H = 8.27, 11.69  # A4, inches
LEFT, RIGHT, TOP, BOTTOM = 0.85, 0.85, 0.8, 0.9
WIDTH = PAGE_W - LEFT - RIGHT
SANS, MONO = "DejaVu Sans", "DejaVu Sans Mono"
SANS_EM, MONO_EM = 0.58, 0.602  # average / exact glyph advance, in em
TEXT_PT, TABLE_PT, CAPTION_PT, HEADING_PT, TITLE_PT = 9.5, 7.4, 8.5, 14.0, 20.0


def _line_h(size: float) -> float:
    return 1.38 * size / 72


def _chars(width_in: float, size: float, em: float) -> int:
    return max(10, int(width_in * 72 / (em * size)))


@dataclass
class _Page:
    items: list = field(default_factory=list)
    figures: list = field(default_factory=list)  # (Figure, x, y_top, scale) in inches


class _Layout:
    def __init__(self):
        self.pages: list[_Page] = []
        self.y = 0.0
        self.new_page()

    def new_page(self):
        self.pages.append(_Page())
        self.y = TOP

    @property
    def page(self) -> _Page:
        return self.pages[-1]

    def room(self) -> float:
        return PAGE_H - BOTTOM - self.y

    def text_lines(self, lines, size, weight="normal", style="normal", family=SANS, x=LEFT):
        h = _line_h(size)
        for line in lines:
            if self.room() < h:
                self.new_page()
            self.page.items.append(("text", x, self.y, line, size, weight, style, family))
            self.y += h

    def wrapped(self, text, size, width=WIDTH, **kw):
        lines = []
        for para in text.split("\n"):
            lines += textwrap.wrap(para, _chars(width, size, SANS_EM)) or [""]
        self.text_lines(lines, size, **kw)

    def gap(self, inches):
        self.y = min(self.y + inches, PAGE_H - BOTTOM)

    def table(self, t: Table):
        budget = _chars(WIDTH, TABLE_PT, MONO_EM)
        sep = 2
        natural = [max(len(t.header[j]), *(len(r[j]) for r in t.rows)) if t.rows
                   else len(t.header[j]) for j in range(len(t.header))]
        widths = list(natural)
        while sum(widths) + sep * (len(widths) - 1) > budget:
            j = max(range(len(widths)), key=widths.__getitem__)
            widths[j] -= 1
        x = [LEFT]
        for w in widths[:-1]:
            x.append(x[-1] + (w + sep) * MONO_EM * TABLE_PT / 72)
        h = _line_h(TABLE_PT)

        def row_lines(row):
            cells = [textwrap.wrap(c, w) or [""] for c, w in zip(row, widths, strict=True)]
            return cells, max(len(c) for c in cells)

        def header():
            cells, n = row_lines(t.header)
            for k in range(n):
                for j, c in enumerate(cells):
                    if k < len(c):
                        self.page.items.append(("text", x[j], self.y, c[k], TABLE_PT, "bold",
                                                "normal", MONO))
                self.y += h
            self.page.items.append(("rule", LEFT, LEFT + WIDTH, self.y + 0.02, 0.6))
            self.y += 0.05

        if self.room() < 4 * h:
            self.new_page()
        header()
        for row in t.rows:
            cells, n = row_lines(row)
            if self.room() < n * h:
                self.new_page()
                header()
            for k in range(n):
                for j, c in enumerate(cells):
                    if k < len(c):
                        self.page.items.append(("text", x[j], self.y, c[k], TABLE_PT, "normal",
                                                "normal", MONO))
                self.y += h
        self.page.items.append(("rule", LEFT, LEFT + WIDTH, self.y + 0.02, 0.6))
        self.y += 0.08

    def figure(self, f: Figure, caption: str):
        scale = min(1.0, WIDTH / f.width)
        w, hgt = f.width * scale, f.height * scale
        cap_h = 3 * _line_h(CAPTION_PT)
        if self.room() < hgt + cap_h and self.y > TOP:
            self.new_page()
        self.page.figures.append((f, LEFT + (WIDTH - w) / 2, self.y, scale))
        self.y += hgt + 0.08
        self.wrapped(caption, CAPTION_PT, style="italic")


def _layout(doc: Document) -> list[_Page]:
    lay = _Layout()
    lay.text_lines([doc.title], TITLE_PT, weight="bold")
    lay.gap(0.1)
    lay.wrapped(doc.subtitle, TEXT_PT)
    lay.gap(0.3)
    lay.text_lines(["Contents"], 11.0, weight="bold")
    lay.text_lines([f"{i}  {s.title}" for i, s in enumerate(doc.sections, start=1)], TEXT_PT)
    fig_no = tab_no = 0
    for i, s in enumerate(doc.sections, start=1):
        lay.new_page()
        lay.text_lines([f"{i} {s.title}"], HEADING_PT, weight="bold")
        lay.page.items.append(("rule", LEFT, LEFT + WIDTH, lay.y + 0.02, 0.8))
        lay.gap(0.15)
        for b in s.blocks:
            if isinstance(b, Paragraph):
                lay.wrapped(b.text, TEXT_PT)
            elif isinstance(b, Note):
                lay.wrapped("Note: " + b.text, TEXT_PT, width=WIDTH - 0.2, style="italic",
                            x=LEFT + 0.2)
            elif isinstance(b, Table):
                tab_no += 1
                lay.table(b)
                if b.caption:
                    lay.wrapped(f"Table {tab_no}. {b.caption}", CAPTION_PT, style="italic")
            elif isinstance(b, Figure):
                fig_no += 1
                lay.figure(b, f"Figure {fig_no}. {b.caption}")
            else:
                raise TypeError(f"unknown block {type(b).__name__}")
            lay.gap(0.14)
    return lay.pages


def to_pdf(doc: Document) -> bytes:
    """The document as an A4 PDF (text pages typeset here, figures as vector PDF).

    Parameters
    ----------
    doc : Document

    Returns
    -------
    bytes
        The PDF file; page ``i`` of ``N`` carries the footer ``"<title> - page i of N"``.
    """
    pages = _layout(doc)
    writer = PdfWriter()
    n = len(pages)
    for i, pg in enumerate(pages, start=1):
        footer = f"{doc.title} - page {i} of {n}"
        items = [*pg.items, ("text", LEFT, PAGE_H - 0.55, footer, 7.5, "normal", "normal", SANS)]
        page = writer.add_page(PdfReader(io.BytesIO(page_pdf(PAGE_W, PAGE_H, items))).pages[0])
        for f, x, y_top, scale in pg.figures:
            fig_page = PdfReader(io.BytesIO(f.pdf)).pages[0]
            bottom = PAGE_H - y_top - f.height * scale
            page.merge_transformed_page(
                fig_page, Transformation().scale(scale, scale).translate(72 * x, 72 * bottom))
    writer.add_metadata({"/Title": doc.title, "/Creator": "brakectl"})
    out = io.BytesIO()
    writer.write(out)
    return out.getvalue()
