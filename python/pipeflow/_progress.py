"""Progress bars for long runs (sweeps, figure reproduction).

This is a thin wrapper around :mod:`tqdm.auto`: a widget bar in Jupyter (when
``ipywidgets`` is installed; a text bar, without a warning, when it is not), a
text bar in a terminal. The text bar is always written to standard error, so
standard output stays clean for results. tqdm is imported at the first bar that is
shown, not with pipeflow: a disabled bar is a small stand-in that passes the items
through and prints nothing (a run with ``progress=False`` imports no tqdm).
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterable, Iterator
from types import TracebackType
from typing import Any, Protocol

__all__ = ["Bar", "progress"]


class Bar(Protocol):
    """What pipeflow uses of a progress bar: :class:`tqdm.tqdm` has all of it."""

    @property
    def n(self) -> float:
        """The count so far."""

    def __iter__(self) -> Iterator[Any]: ...
    def __enter__(self) -> Any: ...
    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None, /) -> Any: ...
    def update(self, n: float = 1, /) -> Any: ...
    def set_postfix_str(self, s: str = "", /) -> Any: ...
    def close(self) -> Any: ...


class _Disabled:
    """A bar that is not shown: it counts, passes the items through and prints nothing."""

    def __init__(self, iterable: Iterable[Any] | None) -> None:
        self.iterable = iterable
        self.n: float = 0

    def __iter__(self) -> Iterator[Any]:
        return iter(() if self.iterable is None else self.iterable)

    def __enter__(self) -> _Disabled:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        return None

    def update(self, n: float = 1) -> None:
        self.n += n

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        return None

    def close(self) -> None:
        return None


def progress(
    iterable: Iterable[Any] | None = None,
    total: int | None = None,
    desc: str | None = None,
    enabled: bool = True,
) -> Bar:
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
        unchanged, prints nothing, and tqdm is not imported.

    Returns
    -------
    Bar
        The progress bar: a notebook widget in Jupyter, a text bar
        elsewhere (a silent stand-in when disabled). Iterate over it, or
        use it as a context manager.

    Examples
    --------
    >>> [x for x in progress(range(3), enabled=False)]
    [0, 1, 2]
    """
    if not enabled:
        return _Disabled(iterable)
    from tqdm import TqdmWarning

    with warnings.catch_warnings():
        # In Jupyter without ipywidgets tqdm.auto warns once and falls back to the text bar:
        # the text bar is what we want there, so the warning is not passed on.
        warnings.simplefilter("ignore", TqdmWarning)
        from tqdm.auto import tqdm

    bar: Bar = tqdm(iterable, total=total, desc=desc, file=sys.stderr)
    return bar
