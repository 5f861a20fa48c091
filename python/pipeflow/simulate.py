"""Non-linear time simulation (paper §2–3): fictitious loads (A7), co-ordinate updates
(2a)–(2b) and Newmark stepping (3)–(9), with optional control (21) and base excitation.

:func:`simulate` is ``Simulation(...).run()``; the options and their defaults live in
:class:`pipeflow.Simulation`. :class:`Stepper` advances a simulation step by step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pipeflow import _core
from pipeflow.model import Pipe
from pipeflow.results import SimulationResult, Stats
from pipeflow.simulation import Simulation

__all__ = ["simulate", "Stepper", "static_deflection", "n_steps_for", "initial_state"]


def n_steps_for(duration: float, dt: float) -> int:
    """N = round(duration/dt), the one step-count rule (checked in the Rust core).

    Parameters
    ----------
    duration : float
        Simulated time [s].
    dt : float
        Time step [s], 0 < dt ≤ duration.

    Returns
    -------
    int
        The number of steps N.

    Raises
    ------
    pipeflow.InvalidParameterError
        duration/dt is not within 1e-9·N of an integer, or dt is out of range.
    """
    return _core.n_steps_for(duration, dt)


def simulate(pipe: Pipe, flow_speed: float, duration: float, *, progress: bool | None = None,
             **options: Any) -> SimulationResult:
    """Simulates the non-linear pipe at ``flow_speed`` for ``duration`` seconds.

    ``simulate(pipe, v, T, **options)`` is ``Simulation(pipe, v, T, **options).run()``:
    see :class:`pipeflow.Simulation` for every option (Δt, start, formulation,
    integrator, iterations, control, base excitation, what is recorded) and its default.

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    flow_speed : float
        Flow speed v ≥ 0 [m/s].
    duration : float
        Simulated time [s].
    progress : bool or None
        Progress bar on stderr (None: only for runs of ≥ 50 000 steps).
    **options
        Keyword arguments of :class:`pipeflow.Simulation`.

    Returns
    -------
    SimulationResult
        ``result.inputs`` is the :class:`pipeflow.Simulation`.

    Raises
    ------
    ValueError
        Bad input (the message names the argument, its value and the valid range).
    TypeError
        An unknown option.
    pipeflow.DivergenceError
        The state became non-finite or exceeded 10 L (the message names step and time;
        ``err.result`` holds the samples up to the last finite step).
    """
    return Simulation(pipe, flow_speed, duration, **options).run(progress=progress)


def initial_state(pipe: Pipe, initial_tip_displacement: float) -> tuple[float, np.ndarray]:
    """The start shape of a run, at rest.

    The non-linear static shape at v = 0 under the transverse tip dead force that gives
    tip w = ``initial_tip_displacement`` (found to 1e-12 L).

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    initial_tip_displacement : float
        The tip w of the shape [m], |w| < L.

    Returns
    -------
    force : float
        The tip force [N].
    displacement : ndarray (3n,)
        D⁰ over the free DOFs (u, w, θ) of nodes 1 … n, flat.
    """
    return _core.deflection_with_tip_w(pipe._core_pipe, initial_tip_displacement)


def static_deflection(pipe: Pipe, tip_force: float) -> np.ndarray:
    """Large static deflection under a transverse dead tip force [N] at v = 0.

    Solves K(θ)D = P + R_f(θ) (Kohnke's fictitious loads, (A7)) by Newton's method with
    load stepping.

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    tip_force : float
        The transverse dead force at the free end [N].

    Returns
    -------
    ndarray (n_nodes, 3)
        (u, w, θ) of every node, root row (zeros) included [m, m, rad].
    """
    d = _core.static_deflection(pipe._core_pipe, tip_force)
    return np.vstack([np.zeros((1, 3)), d.reshape(-1, 3)])


class Stepper:
    """Step-by-step run of a :class:`pipeflow.Simulation` (the same scheme as
    :meth:`Simulation.run`), for interactive use or a controller written in Python.

    The simulation's ``duration`` does not limit the stepper, except that its base
    acceleration record (if any) must cover the steps taken.

    Parameters
    ----------
    simulation : Simulation
        The run to step; the stepper starts at its t = 0 state.

    Examples
    --------
    >>> s = Stepper(Simulation(Pipe.lin_tsai_1997(), 22.0, 1.0))   # doctest: +SKIP
    >>> s.step(); s.t                                               # doctest: +SKIP
    0.001
    """

    def __init__(self, simulation: Simulation) -> None:
        if not isinstance(simulation, Simulation):
            raise TypeError(f"Stepper takes a pipeflow.Simulation, not {type(simulation).__name__}")
        self.simulation = simulation
        self._s = _core.Stepper(simulation._core)

    def step(self, base_acceleration: float | None = None) -> None:
        """Advances one step.

        Parameters
        ----------
        base_acceleration : float or None, optional
            a_g at the end of the step [m/s²] (None: the simulation's record, or 0
            without one).
        """
        self._s.step(base_acceleration)

    def run(self, n_steps: int) -> dict[str, Any]:
        """Advances ``n_steps`` steps in Rust (Ctrl-C honoured).

        Parameters
        ----------
        n_steps : int
            Steps to take, ≥ 0.

        Returns
        -------
        dict of str to ndarray
            The samples after each step: ``t`` (k,), ``cost_history`` (k,) and the
            simulation's recorded channels, time first.
        """
        return self._s.run(n_steps)

    @property
    def t(self) -> float:
        """Time [s]."""
        return self._s.t

    @property
    def dt(self) -> float:
        """Time step Δt [s]."""
        return self._s.dt

    def _nodes(self, flat: np.ndarray) -> np.ndarray:
        return np.vstack([np.zeros((1, 3)), flat.reshape(-1, 3)])

    @property
    def displacement(self) -> np.ndarray:
        """(n_nodes, 3) global (u, w, θ), root row included."""
        return self._nodes(self._s.displacement)

    @property
    def velocity(self) -> np.ndarray:
        """(n_nodes, 3) rates."""
        return self._nodes(self._s.velocity)

    @property
    def acceleration(self) -> np.ndarray:
        """(n_nodes, 3) accelerations."""
        return self._nodes(self._s.acceleration)

    @property
    def tip_displacement(self) -> float:
        """Tip w [m]."""
        return float(self._s.displacement[-2])

    @property
    def control_input(self) -> np.ndarray:
        """Current control moments (r,) [N·m]."""
        return self._s.control_input

    @property
    def sample_cost(self) -> float:
        """J^k of the current sample (eq. 15)."""
        return self._s.sample_cost

    @property
    def energy(self) -> float:
        """½ḊᵀMḊ + Σ½ d_defᵀ k_p d_def [J]."""
        return self._s.energy

    @property
    def initial_tip_force(self) -> float:
        """Tip force of the static start shape [N]."""
        return self._s.initial_tip_force

    @property
    def stats(self) -> Stats:
        """Work counters."""
        return Stats(**self._s.stats)
