"""Non-linear time simulation (paper §2–3): fictitious loads (A7), co-ordinate updates
(2a)–(2b) and Newmark stepping (3)–(9), with optional control (21) and base excitation.

:func:`simulate` is ``Simulation(...).run()``; the options and their defaults live in
:class:`pipeflow.Simulation`. :class:`Stepper` advances a simulation step by step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

import pipeflow._core as _core
from pipeflow.model import Pipe
from pipeflow.results import SimulationResult, Stats  # noqa: F401 -- Stats: importable from here as before
from pipeflow.simulation import Simulation, Stepper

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
