"""Figures as vector graphics (SVG text and PDF bytes) for the report."""

from __future__ import annotations

import io

import matplotlib as mpl
import matplotlib.pyplot as plt

from brakectl.plot.style import style


def figure_svg_pdf(draw, width, height) -> tuple[str, bytes]:
    """Draw a figure of ``width`` x ``height`` inches and return it as SVG text and PDF bytes.

    ``draw(fig)`` fills a new constrained-layout figure in the brakectl style (it is
    drawn once, so both forms show the same thing); the figure is closed afterwards.
    Text is embedded as Type 3 font subsets in the PDF and as paths in the SVG, so
    neither needs fonts where it is opened.
    """
    with style(), mpl.rc_context({"pdf.fonttype": 3, "svg.fonttype": "path",
                                  "savefig.bbox": "standard"}):
        fig = plt.figure(figsize=(width, height), layout="constrained")
        try:
            draw(fig)
            svg, pdf = io.StringIO(), io.BytesIO()
            fig.savefig(svg, format="svg")
            fig.savefig(pdf, format="pdf")
        finally:
            plt.close(fig)
    return svg.getvalue(), pdf.getvalue()


def page_pdf(width, height, items) -> bytes:
    """One PDF page of ``width`` x ``height`` inches with text and rules, as bytes.

    Parameters
    ----------
    width, height : float
        Page size (inches).
    items : iterable of tuple
        ``("text", x, y, string, size_pt, weight, style, family)`` with ``(x, y)`` the
        top-left corner of the text in inches from the page's top-left corner, or
        ``("rule", x0, x1, y, width_pt)`` for a horizontal line.
    """
    with style(), mpl.rc_context({"pdf.fonttype": 3, "savefig.bbox": "standard"}):
        fig = plt.figure(figsize=(width, height))
        try:
            for item in items:
                if item[0] == "text":
                    _, x, y, text, size, weight, fstyle, family = item
                    fig.text(x / width, 1 - y / height, text, fontsize=size, fontweight=weight,
                             fontstyle=fstyle, family=family, ha="left", va="top")
                elif item[0] == "rule":
                    _, x0, x1, y, lw = item
                    fig.add_artist(mpl.lines.Line2D([x0 / width, x1 / width],
                                                    [1 - y / height] * 2, lw=lw, color="0.6"))
                else:
                    raise ValueError(f"unknown page item {item[0]!r}")
            out = io.BytesIO()
            fig.savefig(out, format="pdf")
        finally:
            plt.close(fig)
    return out.getvalue()
