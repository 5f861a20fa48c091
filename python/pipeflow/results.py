"""Simulation results: arrays with time first, saved together with their inputs."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pipeflow._io import atomic_write_bytes

__all__ = ["SimulationResult", "load"]

_ARRAYS = ("t", "displacement", "velocity", "acceleration", "bending_moment", "control_input", "cost_history")


@dataclass(eq=False)
class SimulationResult:
    """The response of one :func:`pipeflow.simulate` run (samples k = 0 … N, time first).

    Attributes
    ----------
    t : ndarray (n,)
        Times t_k = k Δt [s], n = N + 1 samples including t = 0.
    displacement, velocity, acceleration : ndarray (n, n_nodes, 3)
        Global (u, w, θ) of every node, root row included, measured from the straight
        configuration relative to the base (w up, θ counter-clockwise) [m, m, rad] and
        their rates.
    bending_moment : ndarray (n, n_nodes)
        EI times the deformational curvature at each node [N·m].
    control_input : ndarray (n, r)
        Control moments F [N·m] (r = 0 without control), F⁰ = 0.
    cost_history : ndarray (n,)
        J^k = Yᵀ Q Y + Fᵀ W F, eq. (15), at every sample (zeros without control).
    cost : float
        Σ_{k=1..N} J^k (J⁰ is in ``cost_history[0]`` but not in the sum).
    stats : dict
        Work counters: steps, solves, iterations, unconverged, saturated.
    inputs : dict
        Every input of the run (pipe, flow speed, Δt, …) and the pipeflow version.
    base_acceleration : ndarray (n,) or None
        The base acceleration record a_g(t_k) [m/s²], if any.
    """

    t: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    bending_moment: np.ndarray
    control_input: np.ndarray
    cost_history: np.ndarray
    stats: dict[str, int]
    inputs: dict[str, Any]
    base_acceleration: np.ndarray | None = None
    initial_tip_force: float = 0.0
    success: bool = field(default=True)

    @property
    def cost(self) -> float:
        """Control cost Σ_{k=1..N} J^k (eq. 15)."""
        return float(np.sum(self.cost_history[1:]))

    @property
    def tip_displacement(self) -> np.ndarray:
        """Global transverse displacement w of the free end [m], (n,)."""
        return self.displacement[:, -1, 1]

    @property
    def dt(self) -> float:
        """Time step Δt [s]."""
        return float(self.inputs["dt"])

    @property
    def n_steps(self) -> int:
        """Number of steps N."""
        return len(self.t) - 1

    @property
    def x(self) -> np.ndarray:
        """Node positions along the undeformed pipe [m], (n_nodes,)."""
        return np.linspace(0.0, self.inputs["pipe"]["length"], self.displacement.shape[1])

    def plot(self, ax=None, **kwargs):
        """Tip response against time (see :func:`pipeflow.plots.plot_tip_response`)."""
        from pipeflow.plots import plot_tip_response

        return plot_tip_response(self, ax=ax, **kwargs)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SimulationResult):
            return NotImplemented
        same = all(np.array_equal(getattr(self, k), getattr(other, k)) for k in _ARRAYS)
        ba, bb = self.base_acceleration, other.base_acceleration
        same_base = (ba is None and bb is None) or (ba is not None and bb is not None and np.array_equal(ba, bb))
        return (
            same
            and same_base
            and self.stats == other.stats
            and self.inputs == other.inputs
            and self.initial_tip_force == other.initial_tip_force
            and self.success == other.success
        )

    def save(self, path: str | Path) -> Path:
        """Writes an ``.npz`` holding every array and the inputs (as JSON), atomically."""
        path = Path(path)
        buf = io.BytesIO()
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        if self.base_acceleration is not None:
            arrays["base_acceleration"] = self.base_acceleration
        meta = dict(
            inputs=self.inputs, stats=self.stats, initial_tip_force=self.initial_tip_force, success=self.success, format=1
        )
        np.savez_compressed(buf, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8), **arrays)
        atomic_write_bytes(path, buf.getvalue())
        return path


def load(path: str | Path) -> SimulationResult:
    """Reads a result written by :meth:`SimulationResult.save`."""
    with np.load(Path(path), allow_pickle=False) as z:
        meta = json.loads(bytes(z["meta"]).decode())
        arrays = {k: z[k] for k in _ARRAYS}
        base = z["base_acceleration"] if "base_acceleration" in z.files else None
    return SimulationResult(
        **arrays,
        stats=meta["stats"],
        inputs=meta["inputs"],
        base_acceleration=base,
        initial_tip_force=meta["initial_tip_force"],
        success=meta["success"],
    )
