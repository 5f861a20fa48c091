"""pytest configuration: import ``pipeflow`` from the source tree.

``python/`` is put first on ``sys.path`` so the tests exercise the package
in this checkout (with ``maturin develop`` the compiled ``_core`` lands in
``python/pipeflow/`` as well).
"""

from __future__ import annotations

import sys
from pathlib import Path

_PYTHON_SRC = str(Path(__file__).resolve().parent.parent / "python")
if _PYTHON_SRC not in sys.path:
    sys.path.insert(0, _PYTHON_SRC)
