"""Progress bars come from ``tqdm.auto``: a widget in Jupyter, text on a terminal."""

from __future__ import annotations

import tqdm.auto
from pipeflow import _progress


def test_progress_bar_is_tqdm_auto():
    with _progress.progress(total=3, enabled=False) as bar:
        assert type(bar) is tqdm.auto.tqdm
        bar.update(3)


def test_disabled_bar_passes_items_through(capsys):
    assert list(_progress.progress(range(3), enabled=False)) == [0, 1, 2]
    assert capsys.readouterr().err == ""
