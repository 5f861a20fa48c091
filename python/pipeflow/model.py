"""Inputs: the pipe (paper §4 data) and the controller (paper §3).

Units are SI throughout: Pa, m, kg/m³, N·m, s.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core

__all__ = ["Pipe", "Control"]



def _real_tuple(name: str, value: Any, what: str, *, allow_empty: bool = False) -> tuple[float, ...]:
    """One real number or a sequence of them, as floats (bools, complex and strings refused)."""
    items = (value,) if isinstance(value, (numbers.Real, str)) else value
    try:
        items = tuple(items)
    except TypeError:
        items = (value,)
    if (not items and not allow_empty) or not all(isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) for x in items):
        raise _core.InvalidParameterError(
            f"`{name}` = {value!r:.80} is invalid: expected one or more {what} (real numbers)")
    return tuple(float(x) for x in items)


def _str_tuple(name: str, value: Any) -> tuple[str, ...]:
    """One output name or a sequence of them (the sensors of a law, the outputs of a plant)."""
    items = (value,) if isinstance(value, str) else value
    try:
        items = tuple(items)
    except TypeError:
        items = (value,)
    if not all(isinstance(x, str) for x in items):
        raise _core.InvalidParameterError(
            f"`{name}` = {value!r:.80} is invalid: expected an output name or a sequence of them "
            f"(\"tip_w\", \"tip_theta\", \"w@x\", \"theta@x\", \"moment@x\")")
    return items


@dataclass(frozen=True)
class Pipe:
    """A uniform cantilever pipe conveying fluid, clamped at x = 0, discharging at x = L.

    Parameters
    ----------
    youngs_modulus : float
        Young's modulus E [Pa], > 0.
    length : float
        Length L [m], > 0.
    outer_diameter : float
        Outer diameter D [m], > 0.
    wall_thickness : float
        Wall thickness t [m], 0 < t < D/2.
    pipe_density : float
        Pipe material density ρp [kg/m³], > 0.
    fluid_density : float
        Fluid density ρf [kg/m³], ≥ 0 (0 is an empty pipe).
    n_elements : int
        Number of finite elements, 1 … 10 000 (paper: 10).
    inertia : {"exact", "thin_wall"}
        Area moment of inertia: the exact annulus ``π(D⁴ − Dᵢ⁴)/64`` or the thin-wall
        ``π r_m³ t`` (r_m the mean radius). With the paper's data the exact I gives a
        critical speed of about 21.6 m/s; the thin-wall I gives the paper's 21.2 m/s.
    orientation : {"horizontal", "hanging", "standing"}
        Direction of gravity. ``"horizontal"`` (the default, the paper's pipe): gravity
        acts out of the plane of motion and has no effect. ``"hanging"``/``"standing"``:
        the weight (μp + μf) g acts along the pipe, adding −[T(x) w′]′ with the axial
        force T(x) = ±g ((μp + μf)(L − x) + M_tip) (tension hanging, compression
        standing) to the linear model, γ = ±(μp + μf) g L³/EI (Païdoussis' sign); in the
        non-linear model it is a dead load on the rotating elements.
    gravity : float
        g [m/s²], ≥ 0 (9.81); used only when the pipe is vertical.
    internal_damping : float
        Kelvin–Voigt coefficient E* [Pa·s], ≥ 0: stress E ε + E* ε̇ on the bending and
        axial strain rates in each element's frame, the term E* I ∂⁴ẇ/∂x⁴ (element
        damping (E*/E) k_p); α = (E*/E) √(EI/((μp+μf) L⁴)). Modal damping ratio of an
        undamped mode of angular frequency ω: ζ = (E*/E) ω/2.
    external_damping : float
        Viscous damping c [N·s/m²] per unit length, ≥ 0: the force −c ẇ (isotropic in
        the plane in the non-linear model).
    tip_mass : float
        M_tip [kg] at the free end, ≥ 0 (on both displacements of the tip node).
    tip_rotary_inertia : float
        J_tip [kg·m²] at the free end, ≥ 0.
    springs : sequence of (x_over_L, k_w, k_theta)
        Support springs at mesh nodes (x/L a multiple of 1/n_elements, 0 < x/L ≤ 1): a
        translational stiffness k_w [N/m] (anchoring the node isotropically in the plane,
        so at θ = 0 it acts on w) and a rotational one k_θ [N·m/rad]. At most 16.
    end_load : float
        Axial force P [N] at the free end, finite: compressive > 0, tensile < 0 (0). It
        adds −P∫N′ᵀN′ (the term P w″) to the linear model; p = P L²/EI is
        :attr:`end_load_parameter`. In statics and the time step it is a force on the
        tip node. Not the transverse ``tip_force`` of :func:`static_deflection` (beyond
        the buckling load a small ``tip_force`` is the imperfection that sets the side).
    end_load_kind : {"dead", "follower"}
        ``"dead"`` (the default): the force keeps the direction of the undeformed axis,
        EI w‴ + P w′ = 0 at x = L (Euler's column buckles at p = π²/4).
        ``"follower"``: it stays tangent to the pipe at the tip, EI w‴ = 0 at x = L, a
        non-symmetric stiffness (Beck's column flutters at p ≈ 20.05).

    Raises
    ------
    pipeflow.InvalidParameterError
        A value out of its range (a :class:`ValueError`, checked in the Rust core).

    Notes
    -----
    The flow speed is not a property of the pipe; it is an argument of each analysis.
    The defaults of the options beyond the paper leave every result of the paper's pipe
    unchanged.

    Examples
    --------
    >>> import pipeflow as pf
    >>> pipe = pf.Pipe.lin_tsai_1997()
    >>> round(pipe.mass_ratio, 3), pipe.n_nodes
    (0.484, 11)
    >>> hanging = pf.Pipe.lin_tsai_1997(orientation="hanging", tip_mass=0.01)
    >>> round(hanging.gamma, 3)
    2.532
    """

    youngs_modulus: float
    length: float
    outer_diameter: float
    wall_thickness: float
    pipe_density: float
    fluid_density: float
    n_elements: int = 10
    inertia: str = "exact"
    orientation: str = "horizontal"
    gravity: float = 9.81
    internal_damping: float = 0.0
    external_damping: float = 0.0
    tip_mass: float = 0.0
    tip_rotary_inertia: float = 0.0
    springs: tuple[tuple[float, float, float], ...] = ()
    end_load: float = 0.0
    end_load_kind: str = "dead"
    _core_pipe: _core.CorePipe = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # the core converts (a real number, an integer; bools refused) and validates
        core = _core.CorePipe(**{f.name: getattr(self, f.name) for f in fields(self) if f.init})
        for name, value in core.fields().items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_core_pipe", core)

    @classmethod
    def lin_tsai_1997(cls, **overrides: Any) -> Pipe:
        """The pipe of Lin & Tsai (1997) §4, with optional field overrides.

        E = 2.5217e8 Pa, L = 0.6858 m, D = 9.525e-3 m, t = 1.5875e-3 m,
        ρp = 852.59 kg/m³, ρf = 1000 kg/m³, 10 elements.

        Parameters
        ----------
        **overrides
            Fields of :class:`Pipe` to change, e.g. ``n_elements=20`` or
            ``inertia="thin_wall"``.

        Returns
        -------
        Pipe
            The paper's pipe with the overrides applied.

        Raises
        ------
        TypeError
            An override that is not a field of :class:`Pipe`.
        """
        data = dict(_core.lin_tsai_1997())  # the §4 data are written once, in the Rust core
        unknown = set(overrides) - set(data)
        if unknown:
            raise TypeError(f"unknown Pipe field(s): {sorted(unknown)}")
        data.update(overrides)
        return cls(**data)

    @classmethod
    def dimensionless(cls, beta: float, gamma: float = 0.0, alpha: float = 0.0, tip_mass_ratio: float = 0.0,
                      tip_inertia_ratio: float = 0.0, n_elements: int = 20, p: float = 0.0,
                      end_load_kind: str = "dead") -> Pipe:
        r"""A pipe in the field's own variables (Païdoussis 1998, §3.3): L = 1 m,
        EI = 1 N·m², μp + μf = 1 kg/m, so that the flow speed v [m/s] is u/√β, time is
        the dimensionless τ = t √(EI/((μp+μf)L⁴)) and angular frequencies are ω̄.

        Parameters
        ----------
        beta : float
            Mass ratio β = μf/(μp + μf), 0 < β < 1.
        gamma : float, optional
            Gravity parameter γ = (μp+μf) g L³/EI: > 0 hanging, < 0 standing, 0 horizontal.
        alpha : float, optional
            Kelvin–Voigt parameter α = (E*/E) √(EI/((μp+μf)L⁴)) ≥ 0.
        tip_mass_ratio : float, optional
            r = M_tip/((μp+μf) L) ≥ 0.
        tip_inertia_ratio : float, optional
            j = J_tip/((μp+μf) L³) ≥ 0.
        n_elements : int, optional
            Number of finite elements.
        p : float, optional
            End load p = P L²/EI (compressive > 0), see ``end_load``.
        end_load_kind : {"dead", "follower"}, optional
            The kind of the end load.

        Returns
        -------
        Pipe
            A pipe of D = 0.02 m, t = 0.002 m with E = 1/I, ρp = (1 − β)/A,
            ρf = β/(π Dᵢ²/4) (the section only sets EA, which enters the axial modes).
            ``pipe.gamma``, ``pipe.alpha``, ``pipe.mass_ratio`` and
            ``pipe.end_load_parameter`` give back γ, α, β and p.

        Examples
        --------
        >>> import pipeflow as pf
        >>> p = pf.Pipe.dimensionless(0.2, gamma=10.0)
        >>> round(p.bending_stiffness, 12), p.orientation, round(p.gamma, 12)
        (1.0, 'hanging', 10.0)
        """
        b = _core_real("beta", beta)
        if not 0.0 < b < 1.0:
            raise _core.InvalidParameterError(f"`beta` = {beta!r} is invalid: expected a mass ratio 0 < beta < 1")
        g = _core_real("gamma", gamma)
        a = _core_real("alpha", alpha)
        d, t = 0.02, 0.002
        area = math.pi * t * (d - t)
        di = d - 2 * t
        inertia = math.pi * t * (d - t) * (d * d + di * di) / 16.0
        e = 1.0 / inertia
        return cls(youngs_modulus=e, length=1.0, outer_diameter=d, wall_thickness=t,
                   pipe_density=(1.0 - b) / area, fluid_density=b / (math.pi * di * di / 4.0),
                   n_elements=n_elements, orientation="horizontal" if g == 0 else ("hanging" if g > 0 else "standing"),
                   gravity=abs(g), internal_damping=a * e, tip_mass=tip_mass_ratio,
                   tip_rotary_inertia=tip_inertia_ratio, end_load=_core_real("p", p),
                   end_load_kind=end_load_kind)

    def replace(self, **changes: Any) -> Pipe:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Fields of :class:`Pipe` and their new values.

        Returns
        -------
        Pipe
            The changed copy.
        """
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The constructor arguments.

        Returns
        -------
        dict
            Field name to value; ``Pipe(**d)`` rebuilds the pipe.
        """
        return {f.name: getattr(self, f.name) for f in fields(self) if f.init}

    def __reduce__(self) -> tuple[Any, ...]:
        return (_pipe_from_dict, (self.to_dict(),))

    # derived values ------------------------------------------------------------------
    @property
    def second_moment(self) -> float:
        """Area moment of inertia I [m⁴]."""
        return self._core_pipe.second_moment

    @property
    def area(self) -> float:
        """Wall cross-section A [m²]."""
        return self._core_pipe.area

    @property
    def bending_stiffness(self) -> float:
        """EI [N·m²]."""
        return self._core_pipe.bending_stiffness

    @property
    def axial_stiffness(self) -> float:
        """EA [N]."""
        return self._core_pipe.axial_stiffness

    @property
    def pipe_mass_per_length(self) -> float:
        """μp = ρp A [kg/m]."""
        return self._core_pipe.pipe_mass_per_length

    @property
    def fluid_mass_per_length(self) -> float:
        """μf = ρf π Dᵢ²/4 [kg/m]."""
        return self._core_pipe.fluid_mass_per_length

    @property
    def mass_ratio(self) -> float:
        """β = μf/(μp + μf) (Païdoussis' mass ratio; not Newmark's β)."""
        return self._core_pipe.mass_ratio

    @property
    def n_nodes(self) -> int:
        """Mesh nodes including the root, n_elements + 1."""
        return self.n_elements + 1

    @property
    def node_positions(self) -> npt.NDArray[np.float64]:
        """x of every node [m], root first."""
        return np.linspace(0.0, self.length, self.n_nodes)

    @property
    def gamma(self) -> float:
        """γ = (μp+μf) g L³/EI, > 0 hanging, < 0 standing, 0 horizontal."""
        return self._core_pipe.gamma

    @property
    def end_load_parameter(self) -> float:
        """p = P L²/EI, the dimensionless end load (compressive > 0)."""
        return self._core_pipe.end_load_parameter

    @property
    def alpha(self) -> float:
        """α = (E*/E) √(EI/((μp+μf) L⁴)), the dimensionless Kelvin–Voigt damping."""
        return self._core_pipe.alpha

    def dimensionless_speed(self, flow_speed: float) -> float:
        """The dimensionless flow speed u = v L √(μf/EI).

        Parameters
        ----------
        flow_speed : float
            Flow speed v [m/s].

        Returns
        -------
        float
            u, the speed of Païdoussis' dimensionless equations.
        """
        return flow_speed * self.length * math.sqrt(self.fluid_mass_per_length / self.bending_stiffness)


def _core_real(name: str, value: Any) -> float:
    """A finite real number, converted by the binding's one converter (bools, complex,
    strings and arrays refused, naming the argument)."""
    x = _core._real(name, value)
    if not math.isfinite(x):
        raise _core.InvalidParameterError(f"`{name}` = {value!r} is invalid: expected a finite real number")
    return x


def _pipe_from_dict(d: dict[str, Any]) -> Pipe:
    return Pipe(**d)


@dataclass(frozen=True)
class Control:
    """Instantaneous optimal closed-loop control, paper §3, eq. (21).

    Control moments act at the rotation DOF of the mesh nodes at ``actuators`` (x/L,
    each in (0, 1] and on a node). Weights: Q = diag(Q*·I, 0) over u, w, θ of every free
    node with Q* = ``q_over_w`` · ``w``, and W = ``w`` · I. The law (21) reduces to
    F = −W⁻¹ Q* Hᵀ K̂⁻ᵀ D^{t+Δt}, solved together with the Newmark step.

    Parameters
    ----------
    actuators : sequence of float
        Actuator positions x/L (r ≥ 1, distinct).
    q_over_w : float
        Q*/W ≥ 0 (the paper's weighting parameter). The controlled response depends on
        Δt at a fixed Q*/W (the law contains K̂⁻¹): quote Q*/W together with Δt.
    w : float
        Control weight W > 0.
    t_on : float
        Switch-on time [s] (0: on from the start).
    max_moment : float or None
        Actuator saturation |F| ≤ max_moment [N·m]; clipped moments are counted in stats.
    law : {"instantaneous", "lagged", "gain"} or callable
        ``"lagged"`` uses the previous displacement, F^{t+Δt} = −W⁻¹Q*HᵀK̂⁻ᵀDᵗ.
        ``"gain"`` (with ``gain``) and a callable ``law(t, y) -> moments`` are the
        explicit laws (see Notes).
    weighting : {"reference", "nodal", "consistent"}
        How the state weight of (15) enters the law (and, for the explicit laws, only the
        reported cost).

        - ``"reference"`` (default): the paper's law designed on the paper's discretisation
          (10 elements, Δt = 1 ms, Q = Q*·I over the nodal DOFs, the straight pipe at the
          run's flow speed) and applied on any mesh and Δt through the reference nodes,
          F = −G_ref P D^{t+Δt} (solved with the step). It is the paper's controller at the
          paper's discretisation, and its results (cost, peak moment, settling time)
          converge under mesh and time-step refinement. The mesh must be a multiple of 10
          elements and the actuators on its nodes (x/L = 0.1, 0.2, …); the cost is
          Σ (Q*|P D|² + W|F|²) Δt/Δt_ref, the paper's sum at Δt_ref.
        - ``"nodal"``: the paper's (15) on the run's own mesh and Δt. Its effect grows with
          the number of nodes and, through K̂⁻¹ ≈ βΔt²M⁻¹ in the law, fades as Δt² (at
          Q*/W = 6 the tip amplitude after 0.6 s rises from 3 µm at Δt = 1 ms to 4 mm at
          0.125 ms): quote Q*/W with Δt and the mesh.
        - ``"consistent"``: Q = Q*(n_ref/L)∫(u² + w² + w′²)dx per element, scaled by
          (Δt_ref/Δt)² in the law: mesh-convergent, but several times weaker than the
          paper's law at the paper's mesh (the nodal weight acts also through the
          mesh-scale part of K̂⁻¹H).

    gain : array_like (r, m) or None
        K of ``law="gain"``: one row per actuator, one column per measured value.
    sensors : sequence of str or "state", default ("tip_w",)
        What the explicit laws measure: outputs ``"tip_w"``, ``"tip_theta"``,
        ``"w@X"``, ``"theta@X"`` (X = x/L on a node), ``"moment@X"`` (the bending moment
        EI w″ at any section), or ``"state"``, the integrator's state over the bending
        DOFs (that of :meth:`pipeflow.StateSpace.discretize` with ``"integrator"``), for
        full-state gains such as :func:`pipeflow.lqr`'s.
    noise : float or sequence of float, default 0
        Standard deviation of the Gaussian measurement noise, one for all or one per
        measured value [output units].
    delay : int, default 0
        Measurement delay d [steps]: ỹ_k = y_{k−d} + noise (zero before the first sample
        arrives).
    seed : int, default 0
        Seed of the noise (runs are reproducible bit for bit).
    lag : float or None, default None
        First-order actuator lag τ [s].
    estimator : array_like (n_z, m) or None
        The gain L of a steady-state Kalman filter (predictor form, python-control's
        ``dlqe``) on the integrator's map of the exported plant, for ``law="gain"`` on
        noisy outputs: x̂_{k+1} = Φ x̂_k + Γ F^{k+1} + L (ỹ_k − C x̂_k) from x̂₀ = 0, and
        u_k = −K x̂_k (K then has one column per state). :func:`pipeflow.lqg` designs both.

    Notes
    -----
    Explicit laws (bring your own controller): ``law="gain"`` with ``gain=K`` is a linear
    output or state feedback evaluated in Rust at every step; ``law=callable`` calls ``callable(t, y) -> moments`` once per
    step from Python (slower: one Python call per step). Both are explicit: the command
    over the step from t_k to t_{k+1} is u_k = −K ỹ_k (or the callable's value at t_k,
    ỹ_k), from the measurement ỹ_k = y_{k−d} + noise at t_k, while (21) stays implicit.
    The actuator clips the command to ``max_moment`` and, with ``lag=τ``, follows it as
    τ Ḟ + F = u (zero-order hold: F^{k+1} = e^{−Δt/τ} F^k + (1 − e^{−Δt/τ}) u_k). F^{k+1}
    is the moment of the new time level in the load (12): Newmark solves
    K̂ D^{k+1} = R̂ + H F^{k+1}; generalized-α applies (1 − α_f) H F^{k+1} + α_f H F^k.
    F^{k+1} is the recorded ``control_input`` and enters the cost (15).
    """

    actuators: Sequence[float] = (0.5,)
    q_over_w: float = 1.0
    w: float = 1.0
    t_on: float = 0.0
    max_moment: float | None = None
    law: str | Callable[[float, Any], Any] = "instantaneous"
    weighting: str = "reference"
    gain: Any = None
    sensors: Sequence[str] | str = ("tip_w",)
    noise: float | Sequence[float] = 0.0
    delay: int = 0
    seed: int = 0
    lag: float | None = None
    estimator: Any = None

    _core_control: _core.CoreControl = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        acts: Any = self.actuators  # a bare number is accepted too
        if isinstance(acts, (int, float, np.integer, np.floating)) and not isinstance(acts, bool):
            acts = (acts,)
        law = self.law
        if isinstance(law, str) and law.startswith(_SAVED_PREFIX):
            # a Python controller named in a saved result: it cannot be rebuilt from the file
            law = UnsavedController(law[len(_SAVED_PREFIX):])
            object.__setattr__(self, "law", law)
        if callable(law):
            law = "external"
        elif not isinstance(law, str):
            raise _core.InvalidParameterError(
                f"`law` = {law!r:.80} is invalid: expected one of {list(_core.LAWS[:3])} or a callable (t, y) -> moments")
        elif law == "external":
            raise _core.InvalidParameterError(
                '`law` = \'external\' is invalid: pass the controller itself, a callable (t, y) -> moments')
        sensors = _str_tuple("sensors", self.sensors)
        noise = _real_tuple("noise", self.noise, "standard deviations [output units]", allow_empty=True)
        gain, estimator = _matrix("gain", self.gain, "(r, m)"), _matrix("estimator", self.estimator, "(n_z, m)")
        # the core converts and validates (mesh-independent checks; the mesh is
        # checked with the run)
        core = _core.CoreControl(actuators=acts, q_over_w=self.q_over_w, w=self.w, t_on=self.t_on,
                                 max_moment=self.max_moment, law=law, weighting=self.weighting, gain=gain,
                                 sensors=list(sensors), noise=noise, delay=self.delay, seed=self.seed, lag=self.lag,
                                 estimator=estimator)
        for name, value in core.fields().items():
            if name == "law" and callable(self.law):
                continue
            if name == "noise":
                value = tuple(value)
            if name in ("gain", "estimator") and value is not None:
                value.flags.writeable = False
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_core_control", core)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Control):
            return NotImplemented
        a, b = self.to_dict(), other.to_dict()
        for name in ("gain", "estimator"):
            ga, gb = a.pop(name), b.pop(name)
            if (ga is None) != (gb is None) or (ga is not None and not np.array_equal(ga, gb)):
                return False
        return a == b

    def __hash__(self) -> int:
        d = self.to_dict()
        d.pop("gain")
        d.pop("estimator")
        return hash(tuple((k, tuple(v) if isinstance(v, list) else v) for k, v in d.items()))

    @property
    def is_explicit(self) -> bool:
        """Whether the law is explicit (a gain or a callable) rather than (21)."""
        return callable(self.law) or self.law == "gain"

    def __reduce__(self) -> tuple[Any, ...]:
        d = self.to_dict()
        d.update(gain=self.gain, estimator=self.estimator)  # the arrays themselves: their shapes exactly
        return (_control_from_dict, (d,))

    @property
    def q_star(self) -> float:
        """Q* = (Q*/W) · W."""
        return self.q_over_w * self.w

    def to_dict(self) -> dict[str, Any]:
        """The constructor arguments.

        Returns
        -------
        dict
            Field name to value (actuators as a list); ``Control(**d)`` rebuilds it.
        """
        return dict(
            actuators=list(self.actuators),
            q_over_w=self.q_over_w,
            w=self.w,
            t_on=self.t_on,
            max_moment=self.max_moment,
            law=self.law,
            weighting=self.weighting,
            gain=None if self.gain is None else np.array(self.gain).tolist(),
            sensors=list(self.sensors),
            noise=[self.noise] if isinstance(self.noise, (int, float)) else list(self.noise),
            delay=self.delay,
            seed=self.seed,
            lag=self.lag,
            estimator=None if self.estimator is None else np.array(self.estimator).tolist(),
        )



#: How a saved result names a Python controller (``law=callable``) in its JSON inputs.
_SAVED_PREFIX = "callable:"


def law_name(law: Any) -> str:
    """The JSON form of a law: its name, or ``"callable:<module>.<qualname>"`` for a Python
    controller (which a file cannot hold)."""
    if isinstance(law, UnsavedController):
        return _SAVED_PREFIX + law.name
    if callable(law):
        return _SAVED_PREFIX + f"{getattr(law, '__module__', '?')}.{getattr(law, '__qualname__', type(law).__name__)}"
    return str(law)


class UnsavedController:
    """Stands for a Python controller of a loaded result: calling it raises, naming it."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __call__(self, t: float, y: Any) -> Any:
        raise RuntimeError(f"the Python controller {self.name!r} of this loaded result was not saved with it; "
                           "pass it again as Control(law=...) to rerun")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, UnsavedController) and other.name == self.name

    def __hash__(self) -> int:
        return hash(self.name)

    def __repr__(self) -> str:
        return f"UnsavedController({self.name!r})"


def _matrix(name: str, value: Any, shape: str) -> npt.NDArray[np.float64] | None:
    """A real two-dimensional float64 copy of an array-like (None stays None)."""
    if value is None:
        return None
    g = np.asarray(value)
    if np.iscomplexobj(g) or g.dtype == object:
        raise _core.InvalidParameterError(f"`{name}` = {value!r:.80} is invalid: expected a real {shape} array")
    g = np.atleast_2d(np.require(g, dtype=float, requirements=("C_CONTIGUOUS", "ALIGNED"))).copy()
    if g.ndim != 2:
        raise _core.InvalidParameterError(f"`{name}` has shape {g.shape}: expected a two-dimensional {shape} array")
    return g


def _control_from_dict(d: dict[str, Any]) -> Control:
    return Control(**d)
