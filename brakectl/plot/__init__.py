"""All plotting of brakectl (the only package that imports matplotlib), by what is drawn.

- :mod:`~brakectl.plot.style`: the figure style, new axes, :func:`save`;
- :mod:`~brakectl.plot.vector`: SVG and PDF forms of a figure for the report;
- :mod:`~brakectl.plot.poles`: pole maps, root loci, modal tables;
- :mod:`~brakectl.plot.boundaries`: critical speeds, stability boundaries and maps;
- :mod:`~brakectl.plot.responses`: time responses, spectra, the mesh stiffness;
- :mod:`~brakectl.plot.floquet`: Floquet multipliers, stability charts, the brake shift.

Every plot function takes ``ax=`` (a new figure when ``None``; multi-panel ones ``fig=``)
and returns the axes it drew on. The result objects' ``.plot()`` methods call these.
"""

from brakectl.plot.style import A4_WIDTH, PALETTE, RC, degree_ticks, save, style, subplots

__all__ = ["A4_WIDTH", "PALETTE", "RC", "degree_ticks", "save", "style", "subplots"]
