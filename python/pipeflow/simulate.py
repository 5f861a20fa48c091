"""Non-linear time simulation (paper §2–3): fictitious loads (A7), co-ordinate updates
(2a)–(2b) and Newmark stepping (3)–(9), with optional control (21) and base excitation.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from pipeflow import _core
from pipeflow._progress import progress as _progress
from pipeflow.model import Control, Pipe
from pipeflow.results import SimulationResult

__all__ = ["simulate", "Stepper", "static_deflection", "n_steps_for", "initial_state"]

_FORMULATIONS = ("paper", "consistent")
_CHUNK = 5000
#: runs of at least this many steps show a progress bar when ``progress=None``
PROGRESS_THRESHOLD = 50_000


def _version() -> str:
    return _core.__version__


def _finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise _core.InvalidParameterError(f"`{name}` = {value!r} is invalid: expected a finite number") from None
    if not math.isfinite(v):
        raise _core.InvalidParameterError(f"`{name}` = {v!r} is invalid: expected a finite number")
    return v


def n_steps_for(duration: float, dt: float) -> int:
    """N = round(duration/dt); an error unless duration/dt is within 1e-9·N of an integer."""
    duration = _finite("duration", duration)
    dt = _finite("dt", dt)
    if duration <= 0:
        raise _core.InvalidParameterError(f"`duration` = {duration!r} is invalid: expected a finite time > 0 s")
    if dt <= 0:
        raise _core.InvalidParameterError(f"`dt` = {dt!r} is invalid: expected a finite time step > 0 s")
    if dt > duration:
        raise _core.InvalidParameterError(f"`dt` = {dt!r} is invalid: expected 0 < dt <= duration = {duration!r} s")
    ratio = duration / dt
    n = round(ratio)
    if abs(ratio - n) > 1e-9 * n:
        raise _core.InvalidParameterError(
            f"`duration` = {duration!r} is invalid: expected an integer multiple of dt = {dt!r} s "
            f"(duration/dt = {ratio!r})"
        )
    return int(n)


def _check_formulation(formulation: str) -> str:
    if formulation not in _FORMULATIONS:
        raise _core.InvalidParameterError(
            f"`formulation` = {formulation!r} is invalid: expected \"paper\" or \"consistent\""
        )
    return formulation


def _check_iterations(iterations: Any) -> int:
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise _core.InvalidParameterError(f"`iterations` = {iterations!r} is invalid: expected an integer >= 0")
    return int(iterations)


def _check_tip(pipe: Pipe, w0: Any) -> float:
    w0 = _finite("initial_tip_displacement", w0)
    if abs(w0) >= pipe.length:
        raise _core.InvalidParameterError(
            f"`initial_tip_displacement` = {w0!r} is invalid: expected |w| < L = {pipe.length!r} m"
        )
    return w0


def _check_base(base_acceleration: Any, n_steps: int) -> np.ndarray | None:
    if base_acceleration is None:
        return None
    # aligned too: an array unpickled from a buffer (e.g. by dask) may be misaligned
    a = np.require(base_acceleration, dtype=float, requirements=("C_CONTIGUOUS", "ALIGNED"))
    if a.ndim != 1 or a.shape[0] != n_steps + 1:
        raise _core.InvalidParameterError(
            f"`base_acceleration` has shape {a.shape}: expected ({n_steps + 1},), one sample per step plus t = 0"
        )
    if not np.all(np.isfinite(a)):
        raise _core.InvalidParameterError("`base_acceleration` is invalid: expected finite values")
    return a


def _check_control(control: Any) -> Control | None:
    if control is None or isinstance(control, Control):
        return control
    raise _core.InvalidParameterError(f"`control` = {control!r} is invalid: expected a pipeflow.Control or None")


def initial_state(pipe: Pipe, initial_tip_displacement: float) -> tuple[float, np.ndarray]:
    """The paper does not state its disturbance; pipeflow starts from the non-linear static
    shape at v = 0 under the transverse tip dead force that gives tip w =
    ``initial_tip_displacement`` (found to 1e-12 L), at rest. Returns (force [N], D⁰)."""
    w0 = _check_tip(pipe, initial_tip_displacement)
    return _core.deflection_with_tip_w(pipe._core_pipe, w0)


def static_deflection(pipe: Pipe, tip_force: float) -> np.ndarray:
    """Large static deflection under a transverse dead tip force [N] at v = 0.

    Solves K(θ)D = P + R_f(θ) (Kohnke's fictitious loads, (A7)) by Newton's method with
    load stepping. Returns (n_nodes, 3) of (u, w, θ) at every node, root included.
    """
    d = _core.static_deflection(pipe._core_pipe, _finite("tip_force", tip_force))
    return np.vstack([np.zeros((1, 3)), d.reshape(-1, 3)])


def _result(pipe: Pipe, raw: dict, inputs: dict, base: np.ndarray | None, force: float) -> SimulationResult:
    stats = dict(raw["stats"])
    if stats.get("unconverged", 0):
        warnings.warn(
            f"{stats['unconverged']} of {stats['steps']} steps did not converge within "
            f"iterations={inputs['iterations']} corrector passes",
            RuntimeWarning,
            stacklevel=3,
        )
    return SimulationResult(
        t=raw["t"],
        displacement=raw["d"],
        velocity=raw["v"],
        acceleration=raw["a"],
        bending_moment=raw["moment"],
        control_input=raw["f"],
        cost_history=raw["cost"],
        stats=stats,
        inputs=inputs,
        base_acceleration=base,
        initial_tip_force=float(force),
    )


def _inputs(pipe, flow_speed, duration, dt, w0, formulation, iterations, control, beta, gamma) -> dict:
    return dict(
        pipe=pipe.to_dict(),
        flow_speed=flow_speed,
        duration=duration,
        dt=dt,
        initial_tip_displacement=w0,
        formulation=formulation,
        iterations=iterations,
        control=None if control is None else control.to_dict(),
        beta=beta,
        gamma=gamma,
        pipeflow_version=_version(),
    )


def _prepare(
    pipe: Pipe,
    flow_speed: float,
    duration: float,
    dt: float = 1e-3,
    initial_tip_displacement: float = 0.05,
    formulation: str = "paper",
    iterations: int = 0,
    control: Control | None = None,
    base_acceleration: Any = None,
    beta: float = 0.25,
    gamma: float = 0.5,
) -> tuple[dict, dict, np.ndarray | None]:
    """Validates the keyword arguments of :func:`simulate` (the one place that does) and
    returns (core case dict for ``_core.simulate_cases``, result ``inputs``, base record)."""
    flow_speed = _finite("flow_speed", flow_speed)
    n_steps = n_steps_for(duration, dt)
    formulation = _check_formulation(formulation)
    iterations = _check_iterations(iterations)
    control = _check_control(control)
    base = _check_base(base_acceleration, n_steps)
    w0 = _check_tip(pipe, initial_tip_displacement)
    inputs = _inputs(pipe, flow_speed, float(duration), float(dt), float(initial_tip_displacement), formulation,
                     iterations, control, float(beta), float(gamma))
    case = dict(
        flow_speed=flow_speed, n_steps=n_steps, dt=float(dt), beta=float(beta), gamma=float(gamma),
        iterations=iterations, formulation=formulation, initial_tip_displacement=w0, base_acceleration=base,
        **({} if control is None else control._kwargs()),
    )
    return case, inputs, base


def simulate(
    pipe: Pipe,
    flow_speed: float,
    duration: float,
    dt: float = 1e-3,
    initial_tip_displacement: float = 0.05,
    formulation: str = "paper",
    iterations: int = 0,
    control: Control | None = None,
    base_acceleration: Any = None,
    beta: float = 0.25,
    gamma: float = 0.5,
    progress: bool | None = None,
) -> SimulationResult:
    """Simulates the non-linear pipe at ``flow_speed`` for ``duration`` seconds.

    Parameters
    ----------
    pipe : Pipe
    flow_speed : float
        v ≥ 0 [m/s].
    duration : float
        Simulated time [s]; N = duration/dt must be an integer (to 1e-9 N).
    dt : float
        Time step Δt [s] (paper: 1e-3).
    initial_tip_displacement : float
        Tip w of the static start shape [m], |w| < L (0: start straight at rest). The
        paper does not state its disturbance; 0.05 m reproduces its claims for Figs 6–9.
    formulation : {"paper", "consistent"}
        ``"paper"``: (A6) with inflow/outflow and free-end terms, fictitious load (A7)
        with R_f lagged. ``"consistent"``: fluid matrices without boundary terms rotated
        with each element, fictitious load (A7) + k_f d_rigid (no spurious load on a
        rigidly rotated pipe).
    iterations : int
        Maximum corrector passes per step (0 = the paper's one solve per step); stop at
        ‖ΔD‖∞ ≤ 1e-10 L. Unconverged steps are counted in ``stats`` and warned about.
    control : Control or None
        Instantaneous optimal control (21).
    base_acceleration : array_like (N + 1,) or None
        Transverse base acceleration a_g(t_k) [m/s²], applied as −M r a_g; displacements
        are relative to the base.
    beta, gamma : float
        Newmark parameters (the paper's α = 0.25, δ = 0.5).
    progress : bool or None
        Progress bar on stderr (None: only for runs of ≥ 50 000 steps).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        Bad input (the message names the argument, its value and the valid range).
    pipeflow.DivergenceError
        The state became non-finite or exceeded 10 L (the message names step and time).
    """
    case, inputs, base = _prepare(pipe, flow_speed, duration, dt, initial_tip_displacement, formulation, iterations,
                                  control, base_acceleration, beta, gamma)
    n_steps = case["n_steps"]
    show = n_steps >= PROGRESS_THRESHOLD if progress is None else bool(progress)
    if not show:
        # the whole run in Rust: static start, stepping and recording, one result dict
        # (the same path as pipeflow.sweep)
        (raw,) = _core.simulate_cases(pipe._core_pipe, [case])
        if isinstance(raw, BaseException):
            raise raw
        return _result(pipe, raw, inputs, base, raw["initial_tip_force"])
    force, d0 = initial_state(pipe, case["initial_tip_displacement"])
    ckw = {} if control is None else control._kwargs()
    stepper = _core.Stepper(
        pipe._core_pipe, case["flow_speed"], case["dt"], d0, beta=case["beta"], gamma=case["gamma"],
        formulation=case["formulation"], iterations=case["iterations"],
        base_acceleration=0.0 if base is None else float(base[0]), **ckw,
    )
    chunks = [stepper.sample()]
    bar = _progress(total=n_steps, desc=f"simulate v={case['flow_speed']:g} m/s", enabled=True)
    done = 0
    with bar:
        while done < n_steps:
            k = min(_CHUNK, n_steps - done)
            acc = None if base is None else base[done + 1 : done + 1 + k]
            chunks.append(stepper.run(k, acc))
            done += k
            bar.update(k)
    raw = {key: np.concatenate([c[key] for c in chunks]) for key in chunks[0]}
    raw["stats"] = stepper.stats
    return _result(pipe, raw, inputs, base, force)


class Stepper:
    """Step-by-step simulation for interactive use (the same scheme as :func:`simulate`).

    >>> s = Stepper(Pipe.lin_tsai_1997(), 22.0)        # doctest: +SKIP
    >>> s.step(); s.t                                   # doctest: +SKIP
    0.001
    """

    def __init__(
        self,
        pipe: Pipe,
        flow_speed: float,
        dt: float = 1e-3,
        initial_tip_displacement: float = 0.05,
        formulation: str = "paper",
        iterations: int = 0,
        control: Control | None = None,
        beta: float = 0.25,
        gamma: float = 0.5,
    ) -> None:
        self.pipe = pipe
        _, d0 = initial_state(pipe, initial_tip_displacement)
        control = _check_control(control)
        ckw = {} if control is None else control._kwargs()
        self._s = _core.Stepper(
            pipe._core_pipe, _finite("flow_speed", flow_speed), _finite("dt", dt), d0, beta=float(beta),
            gamma=float(gamma), formulation=_check_formulation(formulation),
            iterations=_check_iterations(iterations), **ckw,
        )

    def step(self, base_acceleration: float = 0.0) -> None:
        """Advances one step (``base_acceleration``: a_g at the end of the step, m/s²)."""
        self._s.step(float(base_acceleration))

    @property
    def t(self) -> float:
        """Time [s]."""
        return self._s.t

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
    def tip_displacement(self) -> float:
        """Tip w [m]."""
        return float(self._s.displacement[-2])

    @property
    def control_input(self) -> np.ndarray:
        """Current control moments (r,) [N·m]."""
        return self._s.control_input

    @property
    def cost(self) -> float:
        """J of the current sample (eq. 15)."""
        return self._s.cost

    @property
    def energy(self) -> float:
        """½ḊᵀMḊ + Σ½ d_defᵀ k_p d_def [J]."""
        return self._s.energy

    @property
    def stats(self) -> dict[str, int]:
        """Work counters."""
        return self._s.stats
