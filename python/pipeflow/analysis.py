"""Post-processing of simulations: limit cycles and the bifurcation diagram.

Beyond the paper: the post-critical limit cycle of §4 (Fig. 6, uncontrolled) is
characterised by its amplitude and frequency, and followed over flow speed to see
whether the flutter onset is a supercritical Hopf bifurcation (amplitude² growing
linearly with v − v_cr).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeflow.linear import critical_flow_speed
from pipeflow.model import Pipe
from pipeflow.results import SimulationResult
from pipeflow.simulate import simulate

__all__ = ["LimitCycle", "limit_cycle", "Bifurcation", "bifurcation"]


@dataclass(frozen=True)
class LimitCycle:
    """Amplitude [m] (max |tip w| over the window) and frequency [Hz] (from upward zero
    crossings of the tip w, linearly interpolated) over the last ``window`` seconds."""

    amplitude: float
    frequency: float
    window: float


def limit_cycle(result: SimulationResult, window: float = 1.0) -> LimitCycle:
    """The limit cycle at the end of ``result`` (the last ``window`` seconds)."""
    t, w = result.t, result.tip_displacement
    if not (0 < window <= t[-1] - t[0]):
        raise ValueError(f"`window` = {window!r} is invalid: expected 0 < window <= the run's duration {t[-1] - t[0]!r} s")
    sel = t >= t[-1] - window
    ts, ws = t[sel], w[sel]
    up = np.nonzero((ws[:-1] < 0) & (ws[1:] >= 0))[0]
    tz = ts[up] - ws[up] * (ts[up + 1] - ts[up]) / (ws[up + 1] - ws[up])
    if len(tz) < 2:
        raise ValueError(
            f"no oscillation to measure: fewer than two upward zero crossings of the tip w in the last "
            f"`window` = {window!r} s"
        )
    freq = (len(tz) - 1) / (tz[-1] - tz[0])
    return LimitCycle(float(np.max(np.abs(ws))), float(freq), float(window))


@dataclass(frozen=True, eq=False)
class Bifurcation:
    """Limit-cycle amplitude and frequency against flow speed.

    ``slope``, ``intercept`` and ``r_squared`` describe the least-squares line
    amplitude² = slope·(v − v_cr) + intercept; a supercritical Hopf bifurcation has
    amplitude² ≈ linear in v − v_cr near onset (intercept ≈ 0). ``onset`` is where
    that line reaches zero.
    """

    flow_speed: np.ndarray
    amplitude: np.ndarray
    frequency: np.ndarray
    critical_speed: float
    formulation: str
    slope: float
    intercept: float
    r_squared: float

    @property
    def onset(self) -> float:
        """Flow speed where the fitted amplitude² vanishes [m/s]."""
        return self.critical_speed - self.intercept / self.slope

    def plot(self, ax=None, **kwargs):
        """Amplitude against flow speed (see :func:`pipeflow.plots.plot_bifurcation`)."""
        from pipeflow.plots import plot_bifurcation

        return plot_bifurcation(self.flow_speed, self.amplitude, ax=ax, **kwargs)


def bifurcation(
    pipe: Pipe,
    flow_speeds,
    duration: float = 10.0,
    dt: float = 1e-3,
    formulation: str = "paper",
    iterations: int = 20,
    initial_tip_displacement: float = 0.05,
    window: float = 1.0,
) -> Bifurcation:
    """Bifurcation diagram: uncontrolled limit cycles at each of ``flow_speeds`` (all above
    the critical speed). Corrector passes (``iterations``) are on by default: the paper's
    single solve per step overestimates the amplitude by ~10 % at Δt = 1e-3 s and can blow up
    at large amplitude (24 m/s)."""
    vs = np.asarray(flow_speeds, dtype=float)
    vcr = critical_flow_speed(pipe)
    if vs.ndim != 1 or vs.size < 2 or np.any(vs <= vcr):
        raise ValueError(f"`flow_speeds` = {flow_speeds!r} is invalid: expected ≥ 2 speeds above v_cr = {vcr:.4f} m/s")
    cycles = [
        limit_cycle(
            simulate(pipe, v, duration, dt=dt, formulation=formulation, iterations=iterations,
                     initial_tip_displacement=initial_tip_displacement),
            window,
        )
        for v in vs
    ]
    amp = np.array([c.amplitude for c in cycles])
    freq = np.array([c.frequency for c in cycles])
    x, y = vs - vcr, amp**2
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (slope * x + intercept)
    r2 = 1.0 - float(np.sum(resid**2) / np.sum((y - y.mean()) ** 2))
    return Bifurcation(vs, amp, freq, vcr, formulation, float(slope), float(intercept), r2)
