"""pytest configuration shared by the suite.

The tests import the *installed* ``pipeflow`` (``pip install .``), so that they
exercise exactly what a user gets, compiled extension included. ``tests/`` itself
is on ``sys.path`` (pytest's rootdir insertion), which makes the independent
references ``analytic`` and ``reference.numpy_pipe`` importable.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")
