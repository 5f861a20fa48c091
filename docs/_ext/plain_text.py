"""Lets the package's plain-text docstrings through reStructuredText.

The docstrings are written to be read in ``help()`` and write an absolute value as ``|x|``,
which reStructuredText would take for a substitution reference. Outside inline literals, a
``|`` in a docstring line that is not a table row is escaped before numpydoc and autodoc
parse it (numpydoc's validation reads the original docstring, so it is unaffected).
"""

from __future__ import annotations

import re
from typing import Any

from sphinx.application import Sphinx

_LITERAL = re.compile(r"(``.+?``)")


def _escape(line: str) -> str:
    if line.lstrip().startswith(("|", "+")):
        return line  # a table row or a line block
    parts = _LITERAL.split(line)
    return "".join(p if p.startswith("``") else p.replace("|", r"\|") for p in parts)


def escape_bars(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    lines[:] = [_escape(line) for line in lines]


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("autodoc-process-docstring", escape_bars, priority=100)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
