"""Meeting users where they work: install hints, python-control, scipy-style outcomes,
labelled data."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

import pipeflow as pf

ROOT = Path(__file__).resolve().parent.parent


# -- install hints ---------------------------------------------------------------------
def _hint_files() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "python").rglob("*.py"))]
    return [f for f in files if f.is_file()]


def test_every_index_install_hint_has_its_clone_form_beside_it() -> None:
    # the distribution is not on the package index yet: a hint `pip install "pipeflow-dynamics[x]"`
    # alone cannot work; every file that gives it also gives the form that works from a clone
    index = re.compile(r"pipeflow-dynamics\[(\w+)\]")
    checked = 0
    for f in _hint_files():
        text = f.read_text(encoding="utf-8")
        for extra in set(index.findall(text)):
            checked += 1
            assert f'".[{extra}]"' in text or "install_hint" in text, f"{f}: [{extra}] without the clone form"
    assert checked >= 3


@pytest.mark.parametrize(("module", "call"), [
    ("xarray", lambda res: res.to_xarray()),
    ("pandas", lambda res: res.to_pandas()),
])
def test_a_missing_data_extra_says_how_to_install_it_from_a_clone(monkeypatch: pytest.MonkeyPatch, module: str,
                                                                  call) -> None:
    res = pf.simulate(pf.Pipe.lin_tsai_1997(), 10.0, 0.004)
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    with pytest.raises(ImportError) as info:
        call(res)
    assert 'pip install ".[data]"' in str(info.value)
    assert 'pip install "pipeflow-dynamics[data]"' in str(info.value)


def test_a_missing_control_extra_says_how_to_install_it_from_a_clone(monkeypatch: pytest.MonkeyPatch) -> None:
    plant = pf.state_space(pf.Pipe.lin_tsai_1997(), 10.0, [0.5])
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match=re.escape('pip install ".[control]"')):
        plant.to_control()
