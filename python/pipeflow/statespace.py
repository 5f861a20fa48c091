"""The linearised plant as a state-space model, for control design (beyond the paper).

About the straight pipe the equations of motion (1) with the load (12) and the base
excitation are linear (the fictitious loads (A7) are of second order):

.. math::

    M \\ddot D + C \\dot D + K D = H F - M r\\, a_g ,

with M, C, K the assembled (A5)–(A6) matrices at θ = 0 (2a), H the unit moments at the
actuators' rotation DOFs (12) and r the rigid transverse translation of every node, root
included (so M r, over the free DOFs, holds the root's coupling through the first
element; displacements are relative to the base).
In first-order form over the chosen DOFs, x = [D; Ḋ]:

.. math::

    \\dot x = A x + B F + E a_g, \\quad y = C x + D F,

    A = \\begin{bmatrix} 0 & I \\\\ -M^{-1}K & -M^{-1}C \\end{bmatrix},\\;
    B = \\begin{bmatrix} 0 \\\\ M^{-1}H \\end{bmatrix},\\;
    E = \\begin{bmatrix} 0 \\\\ -M^{-1} M r \\end{bmatrix} .

``dofs="bending"`` (default) keeps w and θ: at θ = 0 the axial DOFs are decoupled from
bending and from the moments, undamped and uncontrollable, and they make Riccati solvers
fail (scipy's ``ordqz``: "very ill-conditioned"). Outputs are ``"tip_w"``,
``"tip_theta"``, ``"w@X"``, ``"theta@X"`` (X = x/L on a node) and ``"moment@X"``, the
bending moment EI w″ at any section from the elements' Hermite curvature (A5).

:meth:`StateSpace.discretize` gives the sampled plant: ``"zoh"`` (a zero-order hold on F
and a_g), or ``"integrator"``, the exact one-step map of the time integrator that the
simulations use (Newmark (3)–(9) or generalized-α), computed in the Rust core by the same
code as :func:`pipeflow.closed_loop`, over the state that integrator really carries:

.. math::

    z_{k+1} = \\Phi z_k + \\Gamma u_k + \\Gamma_g a_g(t_{k+1}),
    \\quad z = (D, \\dot D, \\ddot D)\\;[\\,, F^k, a_g(t_k)\\,],

where u_k = F^{k+1} is the moment of the new time level and generalized-α also carries the
previous moments and base acceleration (its load is the two-level
(1 − α_f) H F^{k+1} + α_f H F^k). An explicit law ``Control(law="gain", gain=K)`` measuring
y_k = C_d z_k gives exactly the closed loop z_{k+1} = (Φ − Γ K C_d) z_k.

The state layout
----------------
Over the bending DOFs (``dofs="bending"``) of a mesh of n elements, with r actuators:

- the continuous plant (and its ``"zoh"`` sampling): x = (w₁, θ₁, …, w_n, θ_n,
  ẇ₁, θ̇₁, …, ẇ_n, θ̇_n), 4n values, node 1 next to the clamp, node n the tip;
- the integrator's map, which is also what ``Control(law="gain", sensors="state")``
  measures in a run: z = (D, Ḋ, D̈) over the same 2n DOFs, 6n values, then, for
  generalized-α (the default scheme), the previous moment of each of the r actuators and
  the previous base acceleration: 6n + r + 1 values.

``states`` labels every entry (``"w3"``, ``"theta3_dot"``, ``"w3_ddot"``, ``"F_prev@0.5"``,
``"a_g_prev"``).

python-control
--------------
``StateSpace.to_control()`` and ``DiscreteStateSpace.to_control()`` give python-control
systems; :func:`gain_control` turns a gain designed on either (``control.lqr`` on the
continuous plant, ``control.dlqr`` on ``discretize(dt)``) into the
``Control(law="gain", sensors="state")`` of a run: a gain on x gets zero columns for D̈
(and F, a_g), a gain on z passes as it is. On the integrator's map weigh only the
displacements: z holds D̈, which the step determines from D, Ḋ and F, so a weight
Q = I on all of z makes the Riccati equation ill-conditioned (SciPy's "very
ill-conditioned"); :func:`pipeflow.lqr`'s scalar ``q`` is that weight, Q = q·diag(I, 0, 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core
from pipeflow._extras import require
from pipeflow.model import Control, Pipe, _real_tuple, _str_tuple

__all__ = ["StateSpace", "DiscreteStateSpace", "state_space", "gain_control"]


def _require_control() -> Any:
    return require("control", "control", "to_control()")


def _signals(names: Sequence[str]) -> list[str]:
    """Labels as python-control signal names (no '.': ``"F@0.5"`` → ``"F_at_0p5"``)."""
    return [n.replace("@", "_at_").replace(".", "p") for n in names]


def _node_labels(n_nodes: int, keep: np.ndarray) -> list[str]:
    names = ("u", "w", "theta")
    return [f"{names[i % 3]}{i // 3 + 1}" for i in keep]


@dataclass(frozen=True, eq=False)
class StateSpace:
    """Continuous linear plant ẋ = A x + B F + E a_g, y = C x + D F about the straight
    pipe (see the module docs).

    Attributes
    ----------
    A, B, C, D : ndarray
        (n_x, n_x), (n_x, r), (m, n_x), (m, r). SI units: x = [D; Ḋ] in m, rad, m/s,
        rad/s; F in N·m.
    E : ndarray (n_x, 1)
        Input matrix of the base acceleration a_g [m/s²].
    states, inputs, outputs : tuple of str
        Labels: ``"w3"``, ``"theta3"`` (node 3), ``"w3_dot"``, …; ``"F@0.5"``; the output
        names.
    state_units, input_units, output_units : tuple of str
        SI units of each (``"N·m"`` for the moments; E's a_g is in m/s²).
    pipe, flow_speed, actuators, dofs
        What the plant was built from.

    Notes
    -----
    The state layout is in the module docs (:mod:`pipeflow.statespace`): x = (w, θ of
    nodes 1 … n, then their rates) over the bending DOFs.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    E: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    state_units: tuple[str, ...]
    input_units: tuple[str, ...]
    output_units: tuple[str, ...]
    pipe: Pipe
    flow_speed: float
    actuators: tuple[float, ...]
    dofs: str
    _keep: np.ndarray = field(init=False, repr=False)
    _c_dof: np.ndarray = field(init=False, repr=False)

    def __repr__(self) -> str:
        return (f"StateSpace(v = {self.flow_speed:g} m/s, {self.A.shape[0]} states ({self.dofs} DOFs of "
                f"{self.pipe.n_elements} elements), inputs {list(self.inputs)}, outputs {list(self.outputs)})")

    def to_control(self, *, base: bool = False) -> Any:
        """The plant as a python-control ``StateSpace``.

        python-control is an optional dependency, the ``control`` extra: ``pip install ".[control]"``
        from a clone (``pip install "pipeflow-dynamics[control]"`` once published).

        Parameters
        ----------
        base : bool, optional
            Whether the base acceleration is the last input (B and E side by side).

        Returns
        -------
        control.StateSpace
            The continuous plant; signal names have no '.' there (``"F@0.5"`` becomes
            ``"F_at_0p5"``).
        """
        ct = _require_control()
        b = np.hstack([self.B, self.E]) if base else self.B
        d = np.hstack([self.D, np.zeros((self.D.shape[0], 1))]) if base else self.D
        inputs = [*self.inputs, "a_g"] if base else list(self.inputs)
        return ct.ss(self.A, b, self.C, d, states=_signals(self.states), inputs=_signals(inputs),
                     outputs=_signals(self.outputs))

    def discretize(self, dt: float, method: str = "integrator", **numerics: Any) -> DiscreteStateSpace:
        """The sampled plant at Δt.

        Parameters
        ----------
        dt : float
            Δt [s].
        method : {"integrator", "zoh"}
            ``"integrator"``: the exact one-step map of the simulations' time integrator
            (Newmark (3)–(9) or generalized-α) over the state it carries (bending DOFs
            only); its non-zero multipliers are those of :func:`pipeflow.closed_loop`
            without control. ``"zoh"``: zero-order hold of F and a_g on (A, B, E).
        **numerics
            For ``"integrator"``: ``scheme``, ``integrator``, ``beta``, ``gamma``,
            ``rho_inf`` as in :class:`pipeflow.Simulation` (the one home of their
            defaults).

        Returns
        -------
        DiscreteStateSpace
            Φ, Γ, the output map over the sampled state and Γ_g.
        """
        if method == "zoh":
            if numerics:
                raise TypeError(f"method='zoh' takes no numerics options, got {sorted(numerics)}")
            nx, r = self.B.shape
            big = np.zeros((nx + r + 1, nx + r + 1))
            big[:nx, :nx] = self.A
            big[:nx, nx:nx + r] = self.B
            big[:nx, nx + r:] = self.E
            import scipy.linalg  # imported here: `import pipeflow` loads no SciPy

            ex = scipy.linalg.expm(big * _positive("dt", dt))
            return DiscreteStateSpace(ex[:nx, :nx], ex[:nx, nx:nx + r], self.C.copy(), self.D.copy(),
                                      ex[:nx, nx + r:], float(dt), self.states, self.inputs, self.outputs, "zoh",
                                      source=self)
        if method != "integrator":
            raise _core.InvalidParameterError(f"`method` = {method!r} is invalid: expected 'integrator' or 'zoh'")
        if self.dofs != "bending":
            raise _core.InvalidParameterError(
                f"`dofs` = {self.dofs!r} is invalid for method='integrator': the integrator's map is built on the "
                "bending DOFs (use dofs='bending', or method='zoh')")
        from pipeflow.simulation import Simulation

        unknown = set(numerics) - {"scheme", "integrator", "beta", "gamma", "rho_inf"}
        if unknown:
            raise TypeError(f"unknown numerics option(s) {sorted(unknown)}")
        sim = Simulation(self.pipe, 0.0, _positive("dt", dt), **numerics)
        kw = sim._core_kwargs(1)
        phi, gam, gam_g, carries_f = _core.discrete_plant(
            self.pipe._core_pipe, self.flow_speed, dt=sim.dt, formulation=kw["formulation"],
            integrator=kw["integrator"], beta=kw["beta"], gamma=kw["gamma"], rho_inf=kw["rho_inf"],
            actuators=list(self.actuators))
        nb = self._keep.size
        names = _node_labels(self.pipe.n_nodes, self._keep)
        states = [*names, *(f"{s}_dot" for s in names), *(f"{s}_ddot" for s in names)]
        if carries_f:
            states += [f"F_prev@{x:g}" for x in self.actuators] + ["a_g_prev"]
        c = np.zeros((self.C.shape[0], phi.shape[0]))
        c[:, :nb] = self._c_dof[:, self._keep]
        return DiscreteStateSpace(phi, gam, c, self.D.copy(), gam_g, sim.dt, tuple(states), self.inputs,
                                  self.outputs, "integrator", integrator=kw["integrator"], source=self)


@dataclass(frozen=True, eq=False)
class DiscreteStateSpace:
    """Sampled plant z_{k+1} = A z_k + B u_k + E a_g, y_k = C z_k + D u_k (A = Φ, B = Γ,
    E = Γ_g), named as python-control and SciPy name a discrete system.

    For ``method="integrator"``, u_k = F^{k+1} is the moment of the new time level and
    a_g is taken at t_{k+1} (see the module docs); for ``"zoh"``, u_k and a_g are held over
    [t_k, t_{k+1}). The state layout is in the module docs (:mod:`pipeflow.statespace`).

    Attributes
    ----------
    A, B, C, D, E : ndarray
        Φ, Γ (``Phi`` and ``Gamma`` are their aliases), the output map, the feedthrough
        and Γ_g (the base input).
    dt : float
        Δt [s].
    states, inputs, outputs : tuple of str
        Labels of the state (the layout of the module docs), the moments and the outputs.
    method : str
        ``"integrator"`` or ``"zoh"``.
    integrator : str or None
        The integrator of an ``"integrator"`` map.
    source : StateSpace or None
        The continuous plant it was sampled from.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    E: np.ndarray
    dt: float
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    method: str
    integrator: str | None = None
    source: StateSpace | None = field(default=None, repr=False)

    @property
    def Phi(self) -> np.ndarray:  # noqa: N802 -- the paper's symbol
        """Φ, the state matrix (an alias of ``A``)."""
        return self.A

    @property
    def Gamma(self) -> np.ndarray:  # noqa: N802 -- the paper's symbol
        """Γ, the moment input matrix (an alias of ``B``)."""
        return self.B

    def __repr__(self) -> str:
        how = self.method if self.integrator is None else f"{self.method}, {self.integrator}"
        return (f"DiscreteStateSpace(dt = {self.dt:g} s ({how}), {self.A.shape[0]} states, "
                f"inputs {list(self.inputs)}, outputs {list(self.outputs)})")

    @property
    def multipliers(self) -> np.ndarray:
        """Eigenvalues of Φ, by decreasing modulus."""
        mu = np.linalg.eigvals(self.A)
        return mu[np.argsort(-np.abs(mu), kind="stable")]

    def closed_loop(self, gain: npt.ArrayLike, *, sensing: str = "outputs") -> npt.NDArray[np.float64]:
        """The closed loop of ``Control(law="gain", gain=K)``.

        Parameters
        ----------
        gain : array_like (r, m)
            K.
        sensing : {"outputs", "state"}, optional
            u_k = −K y_k with y_k = C z_k, or u_k = −K z_k.

        Returns
        -------
        ndarray
            Φ − Γ K C, or Φ − Γ K.
        """
        k = np.atleast_2d(np.asarray(gain, dtype=float))
        if sensing == "outputs":
            return np.asarray(self.A - self.B @ k @ self.C, dtype=float)
        if sensing == "state":
            return np.asarray(self.A - self.B @ k, dtype=float)
        raise _core.InvalidParameterError(f"`sensing` = {sensing!r} is invalid: expected 'outputs' or 'state'")

    def to_control(self) -> Any:
        """The sampled plant as a python-control discrete ``StateSpace``.

        Returns
        -------
        control.StateSpace
            With time step ``dt``; its inputs are the moments (the base input is ``E``).
        """
        ct = _require_control()
        return ct.ss(self.A, self.B, self.C, self.D, self.dt, states=_signals(self.states),
                     inputs=_signals(self.inputs), outputs=_signals(self.outputs))


def _positive(name: str, x: Any) -> float:
    try:
        v = _core._real(name, x)  # the binding's one converter (bools, complex, strings refused)
    except _core.InvalidParameterError:
        v = float("nan")
    if not (np.isfinite(v) and v > 0):
        raise _core.InvalidParameterError(f"`{name}` = {x!r} is invalid: expected a finite time step > 0 s")
    return v


def state_space(pipe: Pipe, flow_speed: float, actuators: float | Sequence[float],
                outputs: str | Sequence[str] = ("tip_w",), dofs: str = "bending") -> StateSpace:
    """The linear plant of the straight pipe at ``flow_speed``, in first-order form.

    Parameters
    ----------
    pipe : Pipe
        The pipe (its mesh sets the DOFs).
    flow_speed : float
        v ≥ 0 [m/s].
    actuators : sequence of float
        Actuator positions x/L (each on a mesh node, distinct): unit moments at the
        rotation DOFs, the H of (12).
    outputs : sequence of str, default ("tip_w",)
        ``"tip_w"``, ``"tip_theta"``, ``"w@X"``, ``"theta@X"`` (X = x/L on a node > 0),
        ``"moment@X"`` (bending moment EI w″ [N·m] at any section X ∈ [0, 1]).
    dofs : {"bending", "all"}, default "bending"
        The DOFs of the state: w and θ of nodes 1 … n (the axial DOFs are decoupled at
        θ = 0, undamped and uncontrollable), or all of (u, w, θ).

    Returns
    -------
    StateSpace
        A's eigenvalues are those of :func:`pipeflow.eigenvalues` (both conjugates).

    Raises
    ------
    InvalidParameterError
        A mesh whose dense A would exceed 128 MiB (more than 1024 elements on the bending
        DOFs, 682 on all), refused before anything is formed.

    Examples
    --------
    >>> import pipeflow as pf
    >>> ss = pf.state_space(pf.Pipe.lin_tsai_1997(), 22.0, [0.5], outputs=("tip_w", "moment@0"))
    >>> ss.A.shape, ss.B.shape, ss.C.shape
    ((40, 40), (40, 1), (2, 40))
    """
    from pipeflow.linear import _speed, global_matrices

    actuators = _real_tuple("actuators", actuators, "actuator positions x/L")
    outputs = _str_tuple("outputs", outputs)
    v = _speed(flow_speed)
    if dofs not in ("bending", "all"):
        raise _core.InvalidParameterError(f"`dofs` = {dofs!r} is invalid: expected 'bending' or 'all'")
    # the core's one dense-size guard, before any matrix is formed (A is 4n × 4n or 6n × 6n)
    _core.dense_guard(pipe._core_pipe, "state_space" if dofs == "bending" else "state_space_all")
    h_full = _core.actuator_matrix(pipe._core_pipe, list(actuators))
    c_dof, names, units = _core.output_matrix(pipe._core_pipe, list(outputs))
    m_full, c_full, k_full = global_matrices(pipe, v)
    n_dof = m_full.shape[0]
    keep = np.arange(n_dof) if dofs == "all" else np.flatnonzero(np.arange(n_dof) % 3 != 0)
    ix = np.ix_(keep, keep)
    m, c, k = m_full[ix], c_full[ix], k_full[ix]
    nb = keep.size
    minv_k = np.linalg.solve(m, k)
    minv_c = np.linalg.solve(m, c)
    minv_h = np.linalg.solve(m, h_full[keep])
    a = np.zeros((2 * nb, 2 * nb))
    a[:nb, nb:] = np.eye(nb)
    a[nb:, :nb] = -minv_k
    a[nb:, nb:] = -minv_c
    b = np.zeros((2 * nb, len(actuators)))
    b[nb:] = minv_h
    e = np.zeros((2 * nb, 1))
    e[nb:, 0] = -np.linalg.solve(m, _core.base_inertia(pipe._core_pipe)[keep])
    cm = np.zeros((len(outputs), 2 * nb))
    cm[:, :nb] = c_dof[:, keep]
    labels = _node_labels(pipe.n_nodes, keep)
    unit = {"u": "m", "w": "m", "theta": "rad"}
    s_units = [unit[s.rstrip("0123456789")] for s in labels]
    plant = StateSpace(
        A=a, B=b, C=cm, D=np.zeros((len(outputs), len(actuators))), E=e,
        states=tuple([*labels, *(f"{s}_dot" for s in labels)]),
        inputs=tuple(f"F@{x:g}" for x in actuators),
        outputs=tuple(names),
        state_units=tuple([*s_units, *(f"{u}/s" for u in s_units)]),
        input_units=tuple("N·m" for _ in actuators),
        output_units=tuple(units),
        pipe=pipe, flow_speed=v, actuators=actuators, dofs=dofs,
    )
    object.__setattr__(plant, "_keep", keep)
    object.__setattr__(plant, "_c_dof", c_dof)
    return plant


def gain_control(plant: StateSpace | DiscreteStateSpace, gain: npt.ArrayLike, *, dt: float | None = None,
                 scheme: str | None = None, integrator: str | None = None, beta: float | None = None,
                 gamma: float | None = None, rho_inf: float | None = None, check: bool = True,
                 **control: Any) -> Control:
    """A gain designed (with python-control, say) on an exported plant, as the
    ``Control(law="gain", sensors="state")`` of a run.

    A run's state feedback measures the integrator's state z (the layout of the module
    docs); a gain on the continuous plant (or its ``"zoh"`` sampling) acts on
    x = (D, Ḋ) over the bending DOFs and gets zero columns for D̈ (and, for
    generalized-α, for the previous moments and base acceleration). A gain designed on
    the integrator's map ``plant.discretize(dt)`` acts on z already and passes as it is:
    ``control.dlqr`` with :func:`pipeflow.lqr`'s Q, R and Δt gives :func:`pipeflow.lqr`'s
    gain, hence its run.

    Parameters
    ----------
    plant : StateSpace or DiscreteStateSpace
        The plant the gain was designed on (``dofs="bending"``).
    gain : array_like (r, n_x)
        K of u = −K x, one row per actuator, one column per state of `plant`.
    dt : float, optional
        Δt [s] of the runs, for the stability check of a continuous design (default:
        :class:`pipeflow.Simulation`'s; a sampled plant has its own, and another is refused).
    scheme, integrator, beta, gamma, rho_inf : str, str, float, float, float, optional
        The runs' numerics, as in :class:`pipeflow.Simulation` (the one home of their
        defaults), for a continuous or ``"zoh"`` plant: they decide the layout of z.
        An ``"integrator"`` plant has its own and refuses them.
    check : bool, default True
        Refuse a gain whose explicit law does not stabilise the integrator's map of the
        linear plant at Δt (spectral radius of Φ − ΓK ≥ 1): a continuous design applied
        once per step with a zero-order hold is unstable when its bandwidth is too high for Δt.
    **control
        Further :class:`pipeflow.Control` fields (``max_moment``, ``noise``, ``q_over_w``,
        ``w`` for the reported cost (15), …).

    Returns
    -------
    Control
        ``law="gain"``, ``sensors="state"``, ``gain`` over z, the plant's actuators.

    Raises
    ------
    InvalidParameterError
        `gain` is not (r, n_x) (the message names the plant's state layout); the plant is
        on ``dofs="all"``; numerics or a `dt` that contradict a sampled plant; the gain
        does not stabilise the plant at Δt (with ``check``).

    Examples
    --------
    >>> import control, numpy as np, pipeflow as pf          # doctest: +SKIP
    >>> pipe = pf.Pipe.lin_tsai_1997()                       # doctest: +SKIP
    >>> plant = pf.state_space(pipe, 22.0, [0.5]).discretize(1e-3)  # doctest: +SKIP
    >>> Q = np.diag([1.0] * 20 + [0.0] * (plant.A.shape[0] - 20))    # doctest: +SKIP
    >>> K, _, _ = control.dlqr(plant.to_control(), Q, 1e-4 * np.eye(1))  # doctest: +SKIP
    >>> pf.simulate(pipe, 22.0, 0.5, control=pf.gain_control(plant, K))  # doctest: +SKIP
    """
    from pipeflow.simulation import default_dt

    numerics: dict[str, Any] = {k: v for k, v in dict(scheme=scheme, integrator=integrator, beta=beta, gamma=gamma,
                                                       rho_inf=rho_inf).items() if v is not None}
    source = plant.source if isinstance(plant, DiscreteStateSpace) else plant
    if not isinstance(plant, (StateSpace, DiscreteStateSpace)) or source is None:
        raise _core.InvalidParameterError(
            f"`plant` = {plant!r} is invalid: expected a pipeflow StateSpace or its discretize(dt)")
    if source.dofs != "bending":
        raise _core.InvalidParameterError(
            f"`plant` is on dofs={source.dofs!r}: a run's state feedback measures the bending DOFs only; design on "
            "pf.state_space(..., dofs='bending')")
    nx = plant.A.shape[0]
    r = len(source.actuators)
    layout = ", ".join(plant.states[:3]) + ", …, " + plant.states[-1]
    try:
        k = np.asarray(gain, dtype=float)
    except (TypeError, ValueError):
        k = np.full((0, 0), np.nan)
    if k.ndim == 1 and r == 1:
        k = k[None, :]
    if k.shape != (r, nx) or not np.all(np.isfinite(k)):
        raise _core.InvalidParameterError(
            f"`gain` of shape {k.shape} is invalid: expected finite values of shape (r, n_x) = ({r}, {nx}), one row "
            f"per actuator {list(plant.inputs)}, one column per state of the plant ({layout}: plant.states)")
    if isinstance(plant, DiscreteStateSpace):
        if dt is not None and float(dt) != plant.dt:
            raise _core.InvalidParameterError(
                f"`dt` = {dt!r} is invalid: the plant is sampled at dt = {plant.dt!r} s (leave dt out)")
        dt = plant.dt
        if plant.method == "integrator" and numerics:
            raise _core.InvalidParameterError(
                f"`{sorted(numerics)[0]}` is invalid for an integrator plant, whose map fixes the numerics "
                "(give them to discretize instead)")
    if isinstance(plant, DiscreteStateSpace) and plant.method == "integrator":
        kz, target = k, plant
    else:
        step: Any = dt
        if step is None:  # the runs' default Δt, from its one home (the pipe's rule)
            step = default_dt(source.pipe, str(numerics.get("scheme", "accurate")))
        target = source.discretize(_positive("dt", step), **numerics)
        kz = np.zeros((r, target.A.shape[0]))
        kz[:, :nx] = k  # (D, Ḋ) lead z in the same order; D̈ (and F, a_g) get zero columns
    if check:
        rho = float(np.max(np.abs(np.linalg.eigvals(target.closed_loop(kz, sensing="state")))))
        if not rho < 1.0:
            raise _core.InvalidParameterError(
                f"`gain` does not stabilise the plant as a run applies it (once per step of dt = {target.dt:g} s, "
                f"held over the step): the spectral radius of Φ − ΓK is {rho:.6g} >= 1; design on "
                "plant.discretize(dt) (control.dlqr), use a smaller dt, or pass check=False")
    control.setdefault("sensors", "state")
    return Control(source.actuators, law="gain", gain=kz, **control)
