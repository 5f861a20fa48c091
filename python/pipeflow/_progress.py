"""Progress bars for long runs (sweeps, figure reproduction).

This is a thin wrapper around :mod:`tqdm.auto`: a widget bar in Jupyter (when
``ipywidgets`` is installed; a text bar, without a warning, when it is not), a
text bar in a terminal. The text bar is always written to standard error, so
standard output stays clean for results. tqdm is imported at the first bar, not
with pipeflow.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from tqdm.auto import tqdm

__all__ = ["progress"]


def progress(
    iterable: Iterable[Any] | None = None,
    total: int | None = None,
    desc: str | None = None,
    enabled: bool = True,
) -> tqdm[Any]:
    """Return a progress bar (:func:`tqdm.auto.tqdm`) on standard error.

    Parameters
    ----------
    iterable : iterable, optional
        Items to iterate over. If omitted, update the bar by hand with
        ``bar.update(n)``.
    total : int, optional
        Expected number of items. The default is ``len(iterable)`` when
        that is defined.
    desc : str, optional
        Text shown before the bar.
    enabled : bool, default True
        If False, the bar is disabled: it yields the items of `iterable`
        unchanged and prints nothing.

    Returns
    -------
    tqdm.auto.tqdm
        The progress bar: a notebook widget in Jupyter, a text bar
        elsewhere. Iterate over it, or use it as a context manager.

    Examples
    --------
    >>> [x for x in progress(range(3), enabled=False)]
    [0, 1, 2]
    """
    from tqdm import TqdmWarning

    with warnings.catch_warnings():
        # In Jupyter without ipywidgets tqdm.auto warns once and falls back to the text bar:
        # the text bar is what we want there, so the warning is not passed on.
        warnings.simplefilter("ignore", TqdmWarning)
        from tqdm.auto import tqdm

    return tqdm(iterable, total=total, desc=desc, disable=not enabled, file=sys.stderr)
