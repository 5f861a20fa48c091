"""One simulation as a value: :class:`Simulation` is the typed spec of a run of the
non-linear model (paper §2–3: fictitious loads (A7), co-ordinate updates (2a)–(2b),
Newmark stepping (3)–(9), control (12), (21), base excitation).

This module is **the one home of every simulation default** and of its documentation.
The Rust spec (``pipe_core::spec::Simulation``, bound as ``pipeflow._core.Simulation``)
has no defaults of its own, and ``Simulation::validate`` there is the only validator of a
run: building a :class:`Simulation` validates it, so a bad value raises ``ValueError``
naming the argument, its value and the valid range before anything runs.

Adding an option
----------------
1. Rust: a field (or an enum variant) of ``pipe_core::spec::Simulation``, its value in
   ``Simulation::paper`` and its check in ``Simulation::validate``.
2. Binding: one line in the keyword list of ``pipeflow._core.Simulation``
   (``simulation_keywords!`` in ``crates/pipe-py/src/simulation.rs``: the keyword, its
   type and the spec field it makes) and its line in ``_core.pyi``.
3. Here: one dataclass field with its default and its docstring entry;
   :meth:`Simulation._core_kwargs` passes every field on under its own name.

:func:`pipeflow.simulate`, :func:`pipeflow.sweep`, :class:`pipeflow.Stepper` and the CLI
take their options from here and need no change.

What is here
------------
The spec (:class:`Simulation`) and its run: :func:`simulate` (``Simulation(...).run()``),
:class:`Stepper` (step by step), :func:`run_all` (the one engine of whole runs), and the
start shape and statics (:func:`initial_state`, :func:`static_deflection`,
:func:`n_steps_for`).

Layers
------
This module sits above :mod:`pipeflow.results` (what a run returns) and
:mod:`pipeflow._data` (a result as data) and below :mod:`pipeflow.sweep` and everything
that runs simulations; no import goes back up (``tests/test_layers.py``). :func:`pipeflow.results.load` rebuilds a saved result's inputs
with :meth:`Simulation.from_dict`, which this module hands to it.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import KW_ONLY, dataclass, field, fields, replace
from typing import Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core
from pipeflow._data import flow_speed_text
from pipeflow._progress import progress as _progress
from pipeflow.errors import NumericalWarning
from pipeflow.model import Control, Pipe
from pipeflow.results import Diagnostics, SimulationResult, Stats, _set_inputs_factory, divergence_remedy

__all__ = ["Simulation", "Stepper", "simulate", "static_deflection", "initial_state", "n_steps_for", "run_all",
           "default_dt", "first_axial_frequency",
           "DEFAULT_RECORD", "RECORD_CHANNELS", "PROGRESS_THRESHOLD", "MAX_RECORD_BYTES", "error_message"]

#: Every output a run can record (``record=``), as the core names them.
RECORD_CHANNELS: tuple[str, ...] = tuple(_core.RECORD_CHANNELS)
#: What a run records unless told otherwise: every channel, every step.
DEFAULT_RECORD: tuple[str, ...] = RECORD_CHANNELS
#: The default of ``Simulation(max_record_bytes=)``: the largest record [bytes] a run may
#: allocate, and the one bound of every record whose size a user sets (also
#: :func:`pipeflow.random_base_acceleration`'s).
MAX_RECORD_BYTES = 4 * 2**30
#: Runs of at least this many steps (over all runs of a call) show a progress bar when
#: ``progress=None``.
PROGRESS_THRESHOLD = 50_000

_ARRAY_FIELDS = ("initial_displacement", "base_acceleration")

#: The numerics of each scheme, the one home of their defaults (see :class:`Simulation`).
#: A parameter a scheme does not list does not apply to it (and stays None).
SCHEMES: dict[str, dict[str, Any]] = {
    # converged steps of the exact-geometry formulation with numerical damping of the
    # unresolved high modes: the right answer away from the paper's case
    "accurate": dict(formulation="consistent", integrator="generalized_alpha", rho_inf=0.9, iterations=4,
                     corrector="newton"),
    # Lin & Tsai (1997): (A6)/(A7) with R_f lagged, average-acceleration Newmark, one solve per step
    "paper": dict(formulation="paper", integrator="newmark", beta=0.25, gamma=0.5, iterations=0),
}
#: "custom": every numerics field may be set; the unset ones are those of the paper's
#: scheme (pipeflow's behaviour before the accurate scheme became the default: Newmark
#: (1/4, 1/2), the fixed-point corrector), and ρ∞ of the accurate scheme.
_CUSTOM_BASE: dict[str, Any] = {**SCHEMES["accurate"], **SCHEMES["paper"], "corrector": "fixed_point"}
_NUMERICS = ("formulation", "integrator", "beta", "gamma", "rho_inf", "iterations", "corrector")
#: values handed to the core for parameters that the chosen integrator or corrector does
#: not use (never defaults: the core ignores them)
_INERT = dict(beta=0.25, gamma=0.5, rho_inf=1.0, corrector="newton")
#: the fields that stay here: the core takes n_steps for `duration`, the resolved numerics
#: for `scheme` (every other field goes to the core under its own name)
_PYTHON_ONLY = ("duration", "scheme")
#: the numerics chosen by name, with their names as the core declares them
_NUMERIC_CHOICES = {"formulation": _core.FORMULATIONS, "integrator": _core.INTEGRATORS,
                    "corrector": _core.CORRECTORS}


class _FromPipe(float):
    """The default of ``Simulation.dt`` before it is resolved: :func:`default_dt` of the pipe."""

    def __repr__(self) -> str:
        return "default_dt(pipe)"


_FROM_PIPE = _FromPipe("nan")

#: The paper's time step [s].
PAPER_DT = 1e-3
#: The largest ω Δt the default step leaves the first axial mode of a pipe with a tip mass
#: (relative frequency error of the trapezoidal family ≈ (ω Δt)²/12 = 0.5 %).
AXIAL_OMEGA_DT = 0.25
#: The divisors of the paper's step the default may use (decimal steps: any duration in whole
#: milliseconds stays a whole number of steps).
_DT_DIVISORS = (1, 2, 4, 5, 8, 10, 20, 25, 40, 50, 100, 200, 250, 500, 1000)


def first_axial_frequency(pipe: Pipe) -> float:
    """The first axial natural frequency of the straight pipe at rest [rad/s]: a fixed-free rod
    of stiffness EA and mass μp + μf per length with the tip mass M at its end,
    βL tan βL = (μp + μf)L / M, ω = β √(EA / (μp + μf)) (π/2 for M = 0).

    Parameters
    ----------
    pipe : Pipe
        The pipe.

    Returns
    -------
    float
        ω₁ [rad/s].
    """
    mu = pipe.pipe_mass_per_length + pipe.fluid_mass_per_length
    length, m_tip = pipe.length, pipe.tip_mass
    x = math.pi / 2
    if m_tip > 0.0:
        ratio = mu * length / m_tip
        x = 0.5 * math.pi * ratio / (1.0 + ratio) + 1e-3  # in (0, π/2), where x tan x rises from 0 to ∞
        for _ in range(60):  # Newton on f(x) = x sin x − r cos x, monotone on (0, π/2)
            f = x * math.sin(x) - ratio * math.cos(x)
            x_new = x - f / ((1.0 + ratio) * math.sin(x) + x * math.cos(x))
            x = min(max(x_new, 1e-12), math.pi / 2)
            if abs(f) < 1e-14 * (1.0 + ratio):
                break
    return x / length * math.sqrt(pipe.axial_stiffness / mu)


def default_dt(pipe: Pipe, scheme: str = "accurate") -> float:
    """The default time step of a run [s] (the one rule for ``Simulation(dt=None)``).

    The paper's 1 ms (always on ``scheme="paper"``). With a tip mass, the largest divisor
    step 1 ms/k with ω₁ Δt ≤ :data:`AXIAL_OMEGA_DT`, ω₁ the first axial frequency
    (:func:`first_axial_frequency`): a tip mass leaves that mode weakly damped (the axial
    Coriolis term's μf v acts on the tip against the whole axial mass) and heavy enough to be
    driven by the even harmonics of the bending cycle, and a 1-ms step, at which the
    integrator's frequency error there is 7-9 %, can detune it from such a resonance. Measured
    (the paper's pipe with a 10 % tip at 26 m/s, 20 elements, docs/theory.md): 209.2 mm at
    1 ms, 231.5 mm at 0.25 ms and 231.6 mm at 0.125 ms; EXUDYN 208.6 mm at 1 ms and 229.0 mm at
    0.125 ms. Without a tip mass the paper's pipe converges at 1 ms (changes ≤ 0.05 % at
    0.125 ms from 22 to 30 m/s, with and without gravity).

    Parameters
    ----------
    pipe : Pipe
        The pipe.
    scheme : str, default "accurate"
        The run's scheme.

    Returns
    -------
    float
        Δt [s]: 1e-3, or 2.5e-4 for the paper's pipe with any tip mass.
    """
    if scheme == "paper" or pipe.tip_mass <= 0.0:
        return PAPER_DT
    need = first_axial_frequency(pipe) * PAPER_DT / AXIAL_OMEGA_DT
    k = next((d for d in _DT_DIVISORS if d >= need), _DT_DIVISORS[-1])
    return PAPER_DT / k


def _resolve_numerics(sim: Simulation) -> None:
    """Fills the numerics fields left None from ``sim.scheme``; an explicit value that
    contradicts the scheme, or one it does not use, is an error."""
    scheme = _core._text("scheme", sim.scheme, f"one of {[*SCHEMES, 'custom']}")
    if scheme not in (*SCHEMES, "custom"):
        raise _core.InvalidParameterError(
            f"`scheme` = {scheme!r} is invalid: expected one of {[*SCHEMES, 'custom']}"
        )
    base = _CUSTOM_BASE if scheme == "custom" else SCHEMES[scheme]
    for name in _NUMERICS:
        given = getattr(sim, name)
        if given is None:
            object.__setattr__(sim, name, base.get(name))
            continue
        # the binding's converters, so that the comparison below is of plain values (the
        # core checks each against its choices or range)
        if name in _NUMERIC_CHOICES:
            _core._text(name, given, f"one of {list(_NUMERIC_CHOICES[name])}")
        elif name == "iterations":
            _core._integer(name, given)
        else:
            _core._real(name, given)
        if scheme == "custom":
            continue
        if name not in base:
            raise _core.InvalidParameterError(
                f"`{name}` = {given!r} is invalid: scheme={scheme!r} does not use it; pass scheme=\"custom\" to "
                f"choose the numerics freely"
            )
        if given != base[name]:
            raise _core.InvalidParameterError(
                f"`{name}` = {given!r} is invalid: it contradicts scheme={scheme!r} ({name}={base[name]!r}); leave it "
                f"unset, or pass scheme=\"custom\" to choose the numerics freely"
            )


def _float_array(name: str, value: Any, shape: tuple[int, ...] | None = None) -> np.ndarray | None:
    """A contiguous, aligned float64 copy of an array-like (None stays None); complex
    input is refused rather than silently losing its imaginary part."""
    if value is None:
        return None
    a = np.asarray(value)
    if np.iscomplexobj(a):
        raise _core.InvalidParameterError(f"`{name}` is invalid: expected real values, got a complex array")
    try:
        # aligned too: an array unpickled from a buffer (e.g. by dask) may be misaligned
        a = np.require(a, dtype=float, requirements=("C_CONTIGUOUS", "ALIGNED"))
    except (TypeError, ValueError):
        raise _core.InvalidParameterError(f"`{name}` is invalid: expected an array of real numbers") from None
    if shape is not None and a.shape != shape:
        raise _core.InvalidParameterError(f"`{name}` has shape {a.shape}: expected {shape}")
    a = a.copy()
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Simulation:
    """One run of the non-linear pipe: every input, validated, with its default.

    Parameters
    ----------
    pipe : Pipe
        The pipe (paper §4 data by :meth:`Pipe.lin_tsai_1997`).
    flow_speed : float, array_like (N + 1,) or callable
        Flow speed v ≥ 0 [m/s]: a constant, the samples v(t_k) at t_k = k Δt,
        k = 0 … N, or a function v(t) of the time [s] (sampled at the t_k when the
        simulation is made; the samples are kept). An unsteady flow adds the
        fluid-acceleration term μf v̇ (L − x) w'' to the equations (FE form
        μf v̇ ∫(L − x) NᵀN_xx dx, and C, K follow v(t)); step k → k+1 uses v_{k+1} and
        v̇_{k+1} (the equation of motion is enforced at t_{k+1}, as the base
        acceleration), with v̇_k from the samples by second-order finite differences
        (central inside, one-sided at the ends: ``numpy.gradient(v, dt, edge_order=2)``).
        The control law (21) uses the K̂ of each step, so it follows v(t).
    duration : float
        Simulated time [s]; N = duration/dt must be an integer (to 1e-9 N).
    dt : float or None, default from the pipe (:func:`default_dt`)
        Time step Δt [s]: the paper's 1 ms, or with a tip mass a step that resolves the
        first axial mode (0.25 ms for the paper's pipe: a 1-ms step detunes that mode by
        7-9 % and, with a 10 % tip at 26 m/s, misses its resonance with the cycle's
        harmonics, 209 mm against the converged 231 mm; docs/theory.md).
    initial_tip_displacement : float, default 0.05
        Tip w of the static start shape [m], |w| < L (0: straight at rest): the
        non-linear static shape at v = 0 under the transverse tip dead force that gives
        this tip w, released at rest. The paper does not state its disturbance; 0.05 m
        reproduces its claims for Figs 6–9. Ignored when ``initial_displacement`` is given.
    initial_displacement : array_like (n_nodes, 3) or None, default None
        A start shape (u, w, θ) of every node, root row (zeros) included, at rest.
    scheme : {"accurate", "paper", "custom"}, default "accurate"
        The numerics, the one home of the defaults of the six fields below.
        ``"accurate"``: the consistent formulation, generalized-α (ρ∞ = 0.9) and a Newton
        corrector of at most 4 passes per step, for anything beyond the paper.
        ``"paper"``: Lin & Tsai's scheme, the paper formulation, Newmark (1/4, 1/2) and one
        solve per step. ``"custom"``: set the fields freely (the unset ones are the paper
        scheme's, with the fixed-point corrector). A field that contradicts the scheme, or
        one the scheme does not use, raises ``ValueError``.
    formulation : {"paper", "consistent"} or None, default from `scheme`
        ``"paper"``: (A6) with inflow/outflow and free-end terms, fictitious load (A7)
        with R_f lagged. ``"consistent"``: fluid matrices without boundary terms rotated
        with each element, fictitious load (A7) + k_f d_rigid (no spurious load on a
        rigidly rotated pipe).
    integrator : {"newmark", "generalized_alpha"} or None, default from `scheme`
        The time integrator.
    beta, gamma : float or None, default from `scheme`
        Newmark parameters (5), (9): the paper's α = 0.25, δ = 0.5 (average
        acceleration). Not the mass ratio (:attr:`Pipe.mass_ratio`).
    rho_inf : float or None, default from `scheme`
        Spectral radius at infinity ρ∞ of the generalized-α integrator (Chung & Hulbert
        1993; 0.9 in the accurate scheme).
    iterations : int or None, default from `scheme`
        Maximum corrector passes per step beyond its first solve (0: the paper's one solve
        per step); a pass rebuilds the geometry, K̂, R_f and the control force from the
        latest D^{t+Δt}.
        Unconverged steps are counted in ``stats`` and warned about.
    corrector : {"newton", "newton_full", "fixed_point"} or None, default from `scheme`
        How a corrector pass updates D^{t+Δt}: Newton with the formulation's tangent,
        or fixed-point substitution. ``"newton"`` (the accurate scheme's) starts each step
        with a Newton pass from the predictor Dⁿ + Δt Ḋⁿ + Δt²/2 D̈ⁿ instead of the paper's
        lagged solve, then takes chord passes on that pass's factorised tangent (the later
        passes full Newton ones), and stops once the iterate's estimated remaining error,
        θ/(1 − θ) of the last increment, is below 1 % of the step's own local
        time-discretisation error |β − 1/6| Δt² |Δa| (Zienkiewicz & Xie 1991), or below 1e-9
        of the state: 2 solves per step on the paper's pipe (one factorisation), where
        converging further changes the limit cycle by less than 1e-6 of the run's own Δt
        error. A step whose predictor is off or whose passes do not converge starts again
        from the lagged solve (both attempts' solves counted); one whose predictor is farther
        off than Dⁿ is converged to 1e-9 of the state. ``"newton_full"`` converges
        every step from the lagged solve to 1e-9 of the state (or the round-off floor),
        whatever its own error, for uses that need each step's equations solved exactly
        (shooting on periodic orbits).
    control : Control or None, default None
        Instantaneous optimal control (21), or an explicit law: a gain on measured
        outputs evaluated in Rust, or a Python callable ``law(t, y) -> moments`` called
        once per step (see :class:`pipeflow.Control`).
    base_acceleration : array_like (N + 1,) or None, default None
        Transverse base acceleration a_g(t_k) [m/s²], k = 0 … N, applied as −M r a_g;
        displacements are relative to the base.
    record : sequence of str, default every channel
        The outputs kept: any of ``"displacement"``, ``"velocity"``, ``"acceleration"``
        (n, n_nodes, 3), ``"bending_moment"`` (n, n_nodes), ``"control_input"`` (n, r),
        ``"tip"`` (n, 3). Time and the per-sample cost are always kept.
    every : int, default 1
        Keep every k-th sample (steps 0, k, 2k, … ≤ N). The cost, the counters and every
        check still run at every step.
    max_record_bytes : int, default 4 GiB
        The largest record a run may allocate; a larger request is refused before
        anything is allocated (record fewer channels, use ``every``, or raise it).

    Examples
    --------
    >>> import pipeflow as pf
    >>> sim = pf.Simulation(pf.Pipe.lin_tsai_1997(), 22.0, 0.9, control=pf.Control([0.5], q_over_w=6.0))
    >>> res = sim.run()                          # doctest: +SKIP
    >>> res.inputs is sim                        # doctest: +SKIP
    True
    """

    pipe: Pipe
    flow_speed: float | np.ndarray | Callable[[float], float]
    duration: float
    _: KW_ONLY
    dt: float = _FROM_PIPE
    initial_tip_displacement: float = 0.05
    initial_displacement: Any = None
    scheme: str = "accurate"
    formulation: str | None = None
    integrator: str | None = None
    beta: float | None = None
    gamma: float | None = None
    rho_inf: float | None = None
    iterations: int | None = None
    corrector: str | None = None
    control: Control | None = None
    base_acceleration: Any = None
    record: Sequence[str] = DEFAULT_RECORD
    every: int = 1
    max_record_bytes: int = MAX_RECORD_BYTES
    _core: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.pipe, Pipe):
            raise _core.InvalidParameterError(f"`pipe` = {self.pipe!r} is invalid: expected a pipeflow.Pipe")
        if self.control is not None and not isinstance(self.control, Control):
            raise _core.InvalidParameterError(
                f"`control` = {self.control!r} is invalid: expected a pipeflow.Control or None"
            )
        _resolve_numerics(self)
        if self.dt is None or self.dt is _FROM_PIPE:  # the default: from the pipe (default_dt)
            object.__setattr__(self, "dt", default_dt(self.pipe, self.scheme))
        rec = (self.record,) if isinstance(self.record, str) else self.record
        try:
            rec = tuple(str(r) for r in rec)
        except TypeError:
            raise _core.InvalidParameterError(
                f"`record` = {self.record!r} is invalid: expected channel names among {list(RECORD_CHANNELS)}"
            ) from None
        object.__setattr__(self, "record", rec)
        n_steps = _core.n_steps_for(self.duration, self.dt)
        v: Any = self.flow_speed
        if callable(v):
            times = float(self.dt) * np.arange(n_steps + 1)
            try:
                v = [v(float(t)) for t in times]
            except Exception as e:  # the user's function failed: say where
                raise _core.InvalidParameterError(f"`flow_speed` is invalid: calling it raised {e!r}") from e
        if v is None:
            raise _core.InvalidParameterError(
                "`flow_speed` = None is invalid: expected a speed >= 0 m/s, its N + 1 samples or a function of time")
        if not np.isscalar(v):
            samples = _float_array("flow_speed", v)
            if samples is None or samples.ndim != 1:
                shape = None if samples is None else samples.shape
                raise _core.InvalidParameterError(f"`flow_speed` has shape {shape}: expected ({n_steps + 1},)")
            v = samples
        object.__setattr__(self, "flow_speed", v)
        object.__setattr__(self, "duration", float(self.duration))
        object.__setattr__(self, "dt", float(self.dt))
        d0 = _float_array("initial_displacement", self.initial_displacement, (self.pipe.n_nodes, 3))
        if d0 is not None and np.any(d0[0] != 0.0):
            raise _core.InvalidParameterError(
                "`initial_displacement` is invalid: its root row (x = 0) must be zero (the clamped end)"
            )
        object.__setattr__(self, "initial_displacement", d0)
        object.__setattr__(self, "base_acceleration", _float_array("base_acceleration", self.base_acceleration))
        core = _core.Simulation(**self._core_kwargs(n_steps))
        object.__setattr__(self, "_core", core)
        for name in ("flow_speed", "initial_tip_displacement", "beta", "gamma", "rho_inf"):
            if getattr(self, name) is not None and not isinstance(getattr(self, name), np.ndarray):
                object.__setattr__(self, name, float(getattr(self, name)))
        for name in ("iterations", "every", "max_record_bytes"):
            object.__setattr__(self, name, int(getattr(self, name)))

    def _core_kwargs(self, n_steps: int) -> dict[str, Any]:
        """The keywords of ``pipeflow._core.Simulation``: every field under its own name
        (but those of :data:`_PYTHON_ONLY`), converted where the core takes another value."""
        kw = {f.name: getattr(self, f.name) for f in fields(self) if f.init and f.name not in _PYTHON_ONLY}
        d0 = self.initial_displacement
        kw.update(
            pipe=self.pipe._core_pipe,
            n_steps=n_steps,
            control=None if self.control is None else self.control._core_control,
            initial_displacement=None if d0 is None else np.ascontiguousarray(d0[1:].ravel()),
            record=list(self.record),
            **{name: value for name, value in _INERT.items() if kw[name] is None},
        )
        return kw

    # ------------------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        """Number of steps N = duration/dt."""
        return int(self._core.n_steps)

    @property
    def energy_limit_applies(self) -> bool:
        """Whether the energy-imbalance limit judges this run
        (:data:`pipeflow.results.ENERGY_IMBALANCE_LIMIT`): a run without control on an
        integrator that dissipates nothing by design — average-acceleration Newmark
        (β, γ) = (1/4, 1/2) (the paper's) or generalized-α at ρ∞ = 1 — where the work–energy
        identity closes exactly on the linear part, so that its imbalance is the error of the
        lagged or unconverged steps alone (measured, ``benches/warning_matrix.py``: on the
        paper's scheme every run whose amplitude moves by < 1 % at Δt/4 stays ≤ 1.1e-3, every
        one that moves by > 3 % exceeds 5e-3). Not judged: generalized-α at ρ∞ < 1, which
        removes energy on purpose (ρ∞ ≤ 0.6 at Δt = 2–4 ms: 6e-3 … 1.2e-2 on cycles within
        0.8 % of Δt/4) and weights a step-wise input (a base record) off the identity's
        trapezoidal rule (4e-3 … 1.6e-2 at the default ρ∞ = 0.9 on runs within 0.03 %); and a
        controlled run, whose law's numerical closed-loop modes exchange work the trapezoidal
        rule does not follow (the paper's tip actuator: 0.12 … 0.23 on runs within 0.5 %).
        These runs' faults show in the other diagnostics."""
        if self.control is not None:
            return False
        if self.integrator == "newmark":
            return self.beta == 0.25 and self.gamma == 0.5
        return self.rho_inf == 1.0

    @property
    def n_samples(self) -> int:
        """Number of samples kept, t = 0 included (N // every + 1)."""
        return int(self._core.n_samples)

    def run(self, *, progress: bool | None = None, on_failure: str = "raise") -> SimulationResult:
        """Runs the simulation (see :func:`pipeflow.simulate`).

        Parameters
        ----------
        progress : bool or None
            Progress bar on stderr (None: only for runs of ≥ 50 000 steps).
        on_failure : {"raise", "return"}, default "raise"
            What a divergence does: raise :class:`pipeflow.DivergenceError`, or return
            its partial result (``success`` False, ``status`` −1, ``message`` the
            error's message: what :class:`pipeflow.FailedCase` of a sweep reports), as
            SciPy's solvers return an unsuccessful result.

        Returns
        -------
        SimulationResult
            The response, with this simulation as ``inputs``; ``status`` and
            ``message`` say how it ended.

        Raises
        ------
        pipeflow.DivergenceError
            The state became non-finite or exceeded 10 L (with ``on_failure="raise"``);
            ``err.result`` holds the samples up to the last finite step (``success``
            False).
        KeyboardInterrupt
            Ctrl-C (the run stops within a few milliseconds).
        Exception
            What a Python controller (``Control(law=callable)``) raised, as it raised it,
            with a note naming the law and the time of the failing call.
        """
        if on_failure not in ("raise", "return"):
            raise _core.InvalidParameterError(
                f"`on_failure` = {on_failure!r} is invalid: expected 'raise' or 'return'")
        (out,) = run_all([self], progress=progress)
        if isinstance(out, BaseException):
            partial = getattr(out, "result", None)
            if on_failure == "return" and isinstance(partial, SimulationResult):
                return partial
            raise out
        result: SimulationResult = out
        return result

    def stepper(self) -> Stepper:
        """A :class:`pipeflow.Stepper` at t = 0 of this simulation.

        Returns
        -------
        Stepper
            Steps this simulation one step (or ``run(n)`` steps) at a time.
        """
        return Stepper(self)

    def replace(self, **changes: Any) -> Simulation:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Fields of :class:`Simulation` and their new values.

        Returns
        -------
        Simulation
            The changed copy.
        """
        return replace(self, **changes)

    # ------------------------------------------------------------------------------
    def to_dict(self, *, arrays: bool = True) -> dict[str, Any]:
        """The constructor arguments as JSON-safe values.

        Parameters
        ----------
        arrays : bool, default True
            Whether to include the array fields as lists; False keeps only their shapes.

        Returns
        -------
        dict
            Field name to value, ``pipe`` and ``control`` as dicts.
        """
        out: dict[str, Any] = {}
        for f in fields(self):
            if not f.init:
                continue
            v = getattr(self, f.name)
            if f.name == "pipe":
                v = v.to_dict()
            elif f.name == "control":
                if v is not None:
                    from pipeflow.model import law_name

                    v = v.to_dict()
                    v["law"] = law_name(v["law"])  # a Python controller by name (JSON holds no code)
            elif (f.name in _ARRAY_FIELDS or f.name == "flow_speed") and isinstance(v, np.ndarray):
                v = v.tolist() if arrays else {"shape": list(v.shape)}
            elif f.name == "record":
                v = list(v)
            out[f.name] = v
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any], **arrays: Any) -> Simulation:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            What :meth:`to_dict` returned.
        **arrays
            The arrays that ``to_dict(arrays=False)`` left out, by field name.

        Returns
        -------
        Simulation
            The simulation, validated again.

        Raises
        ------
        TypeError
            A key of `d` is not a field of :class:`Simulation`.
        """
        kw = dict(d)
        unknown = sorted(set(kw) - {f.name for f in fields(cls) if f.init})
        if unknown:
            raise TypeError(f"unknown Simulation field(s) {unknown}")
        kw["pipe"] = Pipe(**kw["pipe"])
        if kw.get("control") is not None:
            kw["control"] = Control(**kw["control"])
        for name in (*_ARRAY_FIELDS, "flow_speed"):
            if isinstance(kw.get(name), dict):
                kw[name] = arrays.get(name)
        return cls(**kw)

    def to_json(self) -> str:
        """:meth:`to_dict` (without arrays) as a JSON string, e.g. for file attributes.

        Returns
        -------
        str
            The JSON text.
        """
        return json.dumps(self.to_dict(arrays=False))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Simulation):
            return NotImplemented
        for f in fields(self):
            if not f.init:
                continue
            a, b = getattr(self, f.name), getattr(other, f.name)
            if f.name in _ARRAY_FIELDS or isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = object.__hash__

    def __reduce__(self) -> tuple[Any, ...]:
        kw = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        return (_simulation_from_kwargs, (kw,))

    def __repr__(self) -> str:
        parts = [f"v={flow_speed_text(self.flow_speed)}", f"duration={self.duration:g} s", f"dt={self.dt:g} s",
                 f"n_elements={self.pipe.n_elements}", f"formulation={self.formulation!r}"]
        if self.iterations:
            parts.append(f"iterations={self.iterations}")
        if self.control is not None:
            c = self.control
            parts.append(f"control=Control(actuators={list(c.actuators)}, q_over_w={c.q_over_w:g})")
        if self.base_acceleration is not None:
            parts.append("base_acceleration=<record>")
        if self.record != DEFAULT_RECORD or self.every != 1:
            parts.append(f"record={list(self.record)}, every={self.every}")
        return f"Simulation({', '.join(parts)})"


def _simulation_from_kwargs(kw: dict[str, Any]) -> Simulation:
    return Simulation(**kw)


# pipeflow.results sits below this module (a run builds results) and does not import it
# back: its load() rebuilds the inputs of a saved result with this
_set_inputs_factory(Simulation.from_dict)


# --------------------------------------------------------------------------------------
# Step by step
# --------------------------------------------------------------------------------------


class Stepper:
    """Step-by-step run of a :class:`pipeflow.Simulation` (the same scheme as
    :meth:`Simulation.run`), for interactive use or a controller written in Python.

    The simulation's ``duration`` does not limit the stepper, except that its base
    acceleration record (if any) must cover the steps taken. A stepper can be copied
    (:meth:`copy`, :func:`copy.copy`) and pickled: a checkpoint that continues bit for
    bit. It may be shared between threads: a call made while another thread's
    :meth:`run` holds the state waits for that run to finish (Ctrl-C still honoured).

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

    def step(self, base_acceleration: float | None = None, *, moment: Any = None) -> None:
        """Advances one step from t_k to t_{k+1}.

        Parameters
        ----------
        base_acceleration : float or None, optional
            a_g(t_{k+1}) [m/s²] (None: the simulation's record, or 0 without one).
        moment : array_like (r,) or None, optional
            The moments of this step [N·m], one per actuator of the simulation's
            :class:`pipeflow.Control` (required to apply any). With an explicit law
            (``"gain"`` or a callable) they are its command u_k, which goes through the
            actuator model (switch-on time, saturation ``max_moment``, ``lag``); with law
            (21) they replace the law's F^{k+1} for this step. Either way they enter the
            load (12) at the new level (generalized-α: (1 − α_f) H F^{k+1} + α_f H F^k).
            None: the law decides (a callable law is called here with (t_k, ỹ_k)).
        """
        control = self.simulation.control
        law = control.law if moment is None and control is not None and callable(control.law) else None
        # the binding calls the law (t_k, ỹ_k) and checks what it returns, naming it
        self._s.step(base_acceleration, moment, law)

    @property
    def measurement(self) -> npt.NDArray[np.float64]:
        """ỹ_k, what an explicit law's sensors deliver at the current time (empty without
        one): the sensed outputs (or state), delayed by ``delay`` steps, with noise."""
        return self._s.measurement

    def __copy__(self) -> Stepper:
        new = object.__new__(Stepper)
        new.simulation = self.simulation
        new._s = self._s.__copy__()
        return new

    def __deepcopy__(self, memo: Any) -> Stepper:
        return self.__copy__()

    def copy(self) -> Stepper:
        """An independent copy of the state.

        Returns
        -------
        Stepper
            A branch point: stepping either copy leaves the other unchanged, and both
            continue bit for bit as the original would.
        """
        return self.__copy__()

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

        Raises
        ------
        pipeflow.InvalidParameterError
            ``n_steps`` is not an integer >= 0, its samples would exceed the simulation's
            ``max_record_bytes`` (checked before anything is allocated), or the steps go
            beyond the simulation's base-acceleration record.

        Notes
        -----
        With a Python controller (``Control(law=callable)``) the steps are taken here, one
        :meth:`step` (and one call of the controller) each.
        """
        control = self.simulation.control
        if control is None or not callable(control.law):
            return self._s.run(n_steps)
        n = self._s.check_steps(n_steps)  # a count whose samples fit in max_record_bytes
        samples = []
        for _ in range(n):
            self.step()
            samples.append(self._s.sample())
        if not samples:
            return self._s.run(0)
        return {k: None if samples[0][k] is None else np.concatenate([np.atleast_1d(s[k]) for s in samples])
                for k in samples[0]}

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


# --------------------------------------------------------------------------------------
# The one engine
# --------------------------------------------------------------------------------------


def _result(sim: Simulation, raw: dict[str, Any], success: bool | None = None,
            failure: str | None = None) -> SimulationResult:
    stats = Stats(**raw["stats"])
    diag = Diagnostics(**raw["diagnostics"], passes_per_step=stats.solves / max(stats.steps, 1),
                       unconverged_steps=stats.unconverged)
    if stats.unconverged and success is None:  # a failed run's error says what happened
        warnings.warn(
            f"{stats.unconverged} of {stats.steps} steps did not converge within "
            f"iterations={sim.iterations} corrector passes",
            RuntimeWarning,
            stacklevel=4,
        )
    found = diag.problems(sim.scheme, sim.pipe.n_elements, sim.energy_limit_applies)
    problems = [p for p in found if "did not converge" not in p]
    if problems and success is None:
        warnings.warn(f"{sim!r}: " + "; ".join(problems), NumericalWarning, stacklevel=4)
    ok = stats.steps == sim.n_steps and not found if success is None else success
    return SimulationResult(
        t=raw["t"],
        cost_history=raw["cost_history"],
        displacement=raw["displacement"],
        velocity=raw["velocity"],
        acceleration=raw["acceleration"],
        bending_moment=raw["bending_moment"],
        control_input=raw["control_input"],
        tip=raw["tip"],
        cost=float(raw["cost"]),
        stats=stats,
        inputs=sim,
        initial_tip_force=float(raw["initial_tip_force"]),
        success=bool(ok),
        diagnostics=diag,
        cost_integral=float(raw["cost_integral"]),
        _failure=failure,
    )


def _law_error(err: Exception, law: Any, calls: int, t: float | None) -> Exception:
    """`err`, raised by the Python controller `law` at its `calls`-th call (time `t`), with
    a note that names the law (the run's error: its type and message are the law's)."""
    from pipeflow.model import law_name

    where = "before its first call" if t is None else f"at t = {t:.6g} s (call {calls})"
    note = f"raised by the control law {law_name(law)[len('callable:'):]!r} {where}; the run stopped there"
    try:
        if hasattr(err, "add_note"):  # PEP 678: the traceback shows it
            err.add_note(note)
        else:  # Python 3.10: kept for error_message
            err.__notes__ = [*getattr(err, "__notes__", []), note]
    except (TypeError, AttributeError):  # an exception whose __notes__ is not a list
        pass
    return err


def error_message(err: BaseException) -> str:
    """The message of a run's error with its notes (e.g. the control law that raised it),
    as :class:`pipeflow.FailedCase` reports it.

    Parameters
    ----------
    err : BaseException
        The error.

    Returns
    -------
    str
        ``str(err)``, then each note after ``"; "``.
    """
    try:
        text = str(err)
    except Exception:  # noqa: BLE001 -- a user's exception whose __str__ fails
        text = f"<{type(err).__name__} whose message cannot be shown>"
    notes = getattr(err, "__notes__", None)
    notes = [n for n in notes if isinstance(n, str)] if isinstance(notes, list) else []
    return "; ".join([text, *notes])


class _CheckedLaw:
    """A Python controller as a run calls it: counts its calls, keeps the last time, and
    raises KeyboardInterrupt when `cancel()` says the caller was interrupted."""

    def __init__(self, law: Callable[[float, Any], Any], cancel: Callable[[], bool] | None) -> None:
        self.law, self.cancel, self.calls = law, cancel, 0
        self.t: float | None = None

    def __call__(self, t: float, y: Any) -> Any:
        self.calls += 1
        self.t = t
        if self.cancel is not None and self.cancel():
            raise KeyboardInterrupt("the run was cancelled")
        return self.law(t, y)


def run_all(
    simulations: Sequence[Simulation],
    *,
    progress: bool | None = None,
    desc: str | None = None,
    on_result: Callable[[int, Any], Any] | None = None,
    cancel: Callable[[], bool] | None = None,
) -> list[Any]:
    """Runs simulations in Rust on every core (rayon; ``RAYON_NUM_THREADS`` limits the
    threads) without the GIL, with one progress bar and Ctrl-C handling.

    Parameters
    ----------
    simulations : sequence of Simulation
        The runs.
    progress : bool or None, optional
        Progress bar on stderr (None: when the runs have ≥ 50 000 steps in all).
    desc : str, optional
        Text of the progress bar.
    on_result : callable, optional
        ``on_result(i, result)`` replaces each result by what it returns (for
        :func:`pipeflow.sweep`'s ``reduce``).
    cancel : callable, optional
        ``cancel()`` is asked about every 50 ms (and before each call of a Python
        controller); once it returns True the runs stop and KeyboardInterrupt is raised.
        Ctrl-C reaches only the main thread: a run in another thread (a case of
        :func:`pipeflow.sweep` on a thread or process pool) stops through this.

    Returns
    -------
    list
        In order, a :class:`SimulationResult` (or what ``on_result`` made of it) or the
        exception of each run (not raised); a :class:`pipeflow.DivergenceError` carries
        the partial result as ``err.result``. The exception of a Python controller
        (``Control(law=callable)``) that raised is that run's exception, with a note
        naming the law and the time (:func:`error_message`).

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C, or `cancel` said so: every run stops.
    """
    sims = list(simulations)
    total = sum(s.n_steps for s in sims)
    show = total >= PROGRESS_THRESHOLD if progress is None else _core._flag("progress", progress)
    if desc is None:
        desc = f"simulate v={flow_speed_text(sims[0].flow_speed)}" if len(sims) == 1 else f"{len(sims)} simulations"
    bar = _progress(total=total, desc=desc, enabled=show)
    # a Python controller (law=callable) runs in this thread, one call per step
    external = [i for i, s in enumerate(sims) if s.control is not None and callable(s.control.law)]
    with bar:
        def callback(done: int) -> None:
            if cancel is not None and cancel():
                raise KeyboardInterrupt("the runs were cancelled")
            if show:
                bar.update(done - bar.n)

        inner = [s for i, s in enumerate(sims) if i not in external]
        hook = callback if show or cancel is not None else None
        raws_inner = iter(_core.run_simulations([s._core for s in inner], hook) if inner else [])
        raws: list[dict[str, Any] | tuple[BaseException, dict[str, Any] | None]] = []
        for i, s in enumerate(sims):
            law = None if s.control is None else s.control.law
            if i in external and callable(law):
                checked = _CheckedLaw(law, cancel)
                try:
                    raws.append(_core.run_external(s._core, checked))
                except Exception as law_err:  # noqa: BLE001 -- the law's failure is this run's error
                    raws.append((_law_error(law_err, law, checked.calls, checked.t), None))
                if show:
                    bar.update(s.n_steps)
            else:
                raws.append(next(raws_inner))
    out: list[Any] = []
    for i, (sim, raw) in enumerate(zip(sims, raws, strict=True)):
        if isinstance(raw, tuple):
            err, partial = raw
            if isinstance(err, _core.DivergenceError):
                err.add_note(divergence_remedy(sim.scheme, sim.dt))
            if partial is not None:
                err.result = _result(sim, partial, success=False,  # type: ignore[attr-defined]  # DivergenceError
                                     failure=error_message(err))
            out.append(err)
            continue
        res = _result(sim, raw)
        out.append(res if on_result is None else on_result(i, res))
    return out


# --------------------------------------------------------------------------------------
# The run as a function, the start shape and the statics
# --------------------------------------------------------------------------------------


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
             on_failure: str = "raise", **options: Any) -> SimulationResult:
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
    on_failure : {"raise", "return"}, default "raise"
        ``"return"``: a divergence returns the partial result (``success`` False,
        ``status`` −1, ``message``) instead of raising (:meth:`Simulation.run`).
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
    return Simulation(pipe, flow_speed, duration, **options).run(progress=progress, on_failure=on_failure)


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
