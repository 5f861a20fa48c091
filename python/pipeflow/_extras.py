"""The one home of the install hints of pipeflow's optional extras.

The distribution is ``pipeflow-dynamics`` (``pipeflow`` on the package index is another
project). From a clone the working form is ``pip install ".[data]"``; the index form
``pip install "pipeflow-dynamics[data]"`` works once the distribution is published. Every
error message that asks for an extra takes its text from :func:`install_hint`, and the
README and the docs show the same two forms (``tests/test_api.py`` checks both).

This module imports nothing of pipeflow, so that any module can use it.
"""

from __future__ import annotations

from typing import Any

__all__ = ["DISTRIBUTION", "EXTRAS", "install_hint", "require"]

#: The distribution's name on the package index.
DISTRIBUTION = "pipeflow-dynamics"
#: The optional extras an error message may ask for, and what each brings.
EXTRAS = {"data": "xarray and pandas", "control": "python-control"}


def install_hint(extra: str) -> str:
    """How to install an optional extra: from a clone, and from the package index.

    Parameters
    ----------
    extra : str
        ``"data"`` or ``"control"`` (:data:`EXTRAS`).

    Returns
    -------
    str
        ``pip install ".[data]"`` (from a clone) or ``pip install "pipeflow-dynamics[data]"``
        (once published).
    """
    if extra not in EXTRAS:
        raise ValueError(f"`extra` = {extra!r} is invalid: expected one of {sorted(EXTRAS)}")
    return f'pip install ".[{extra}]" (from a clone) or pip install "{DISTRIBUTION}[{extra}]" (once published)'


def require(module: str, extra: str, what: str | None = None) -> Any:
    """Imports an optional dependency, or raises ImportError with the extra's install hint.

    Parameters
    ----------
    module : str
        The module to import (``"xarray"``, ``"pandas"``, ``"control"``).
    extra : str
        The extra that brings it (:data:`EXTRAS`).
    what : str, optional
        What needs it (``"to_control()"``), for the message.

    Returns
    -------
    module
        The imported module.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as err:
        needs = f"{what} needs {module}" if what else f"{module} is needed for this"
        raise ImportError(f"{needs}: install the optional extra {extra!r} ({EXTRAS[extra]}): "
                          f"{install_hint(extra)}") from err
