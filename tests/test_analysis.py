"""Limit-cycle post-processing against analytic signals, and the bifurcation diagram."""

from types import SimpleNamespace

import numpy as np
import pipeflow as pf
import pytest
from pipeflow.analysis import bifurcation, limit_cycle


def test_limit_cycle_of_a_sinusoid():
    t = np.arange(0, 5.0 + 1e-12, 1e-3)
    w = 0.08 * np.sin(2 * np.pi * 10.1 * t + 0.3)
    disp = np.zeros((t.size, 2, 3))
    disp[:, -1, 1] = w
    res = SimpleNamespace(t=t, tip_displacement=w)
    lc = limit_cycle(res, window=2.0)
    assert lc.amplitude == pytest.approx(0.08, rel=2e-3)  # sampled peak of a 10 Hz wave at 1 kHz
    assert lc.frequency == pytest.approx(10.1, rel=1e-4)
    with pytest.raises(ValueError, match="window"):
        limit_cycle(res, window=10.0)
    flat = SimpleNamespace(t=t, tip_displacement=np.exp(-t))
    with pytest.raises(ValueError, match="zero crossings"):
        limit_cycle(flat, window=1.0)


def test_bifurcation_is_supercritical_near_onset():
    """Amplitude grows with v above v_cr; amplitude² is close to linear in v − v_cr and its
    zero lies within 0.2 m/s of the linear critical speed (a supercritical Hopf)."""
    pipe = pf.Pipe.lin_tsai_1997()
    b = bifurcation(pipe, [21.8, 22.0, 22.5, 23.0], duration=6.0)
    assert np.all(np.diff(b.amplitude) > 0)
    assert np.all((b.frequency > 9.5) & (b.frequency < 11.0))
    assert b.r_squared > 0.99
    assert abs(b.onset - b.critical_speed) < 0.2
    with pytest.raises(ValueError, match="flow_speeds"):
        bifurcation(pipe, [20.0, 22.0])


def test_report_has_the_bifurcation_section(tmp_path):
    from pipeflow.paper.reproduce import reproduce

    md = reproduce(tmp_path, only="fig2", progress=False, extras=True).read_text()
    assert "## Beyond the paper: the post-critical bifurcation" in md
    assert "supercritical Hopf" in md
    assert (tmp_path / "bifurcation.png").stat().st_size > 0
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no temporary files left
