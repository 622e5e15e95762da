"""Progress bars for long work (boundaries, maps, simulations, reports), on a terminal only.

One helper, :func:`progress`, wraps :class:`tqdm.tqdm`: the bar goes to stderr and is
shown only when stderr is a terminal, so piped output, logs and test runs stay clean.

Examples
--------
>>> from brakectl.progress import progress
>>> sum(x for x in progress(range(4), desc="sum"))
6
>>> with progress(total=3, desc="steps") as bar:
...     for _ in range(3):
...         bar.update()
"""

from __future__ import annotations

import sys
from collections.abc import Iterable

from tqdm import tqdm


def progress(iterable: Iterable | None = None, *, total: int | None = None,
             desc: str | None = None, unit: str = "it", show: bool | None = None) -> tqdm:
    """A tqdm bar over ``iterable`` (or a manual one of ``total`` steps), terminal only.

    Parameters
    ----------
    iterable : iterable, optional
        What to loop over; leave out and call ``.update(n)`` for manual steps.
    total : int, optional
        Number of steps (taken from ``len(iterable)`` when it has one).
    desc : str, optional
        Label in front of the bar.
    unit : str
        Name of one step.
    show : bool, optional
        ``None`` (default): a bar only when stderr is a terminal; ``True``: always;
        ``False``: never (e.g. when the caller runs inside a larger job). Every public
        function with a bar takes this as its ``progress`` argument.

    Returns
    -------
    tqdm.tqdm
        Iterable and context manager; drawn only once the work has taken more than a
        second.
    """
    return tqdm(iterable, total=total, desc=desc, unit=unit, leave=False, delay=1.0,
                disable=not (sys.stderr.isatty() if show is None else show), file=sys.stderr)
