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
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core
from pipeflow._extras import require
from pipeflow.model import Pipe, _real_tuple, _str_tuple

__all__ = ["StateSpace", "DiscreteStateSpace", "state_space"]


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
    _keep: np.ndarray = field(repr=False)
    _c_dof: np.ndarray = field(repr=False)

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
                                      ex[:nx, nx + r:], float(dt), self.states, self.inputs, self.outputs, "zoh")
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
                                  self.outputs, "integrator", integrator=kw["integrator"])


@dataclass(frozen=True, eq=False)
class DiscreteStateSpace:
    """Sampled plant z_{k+1} = Φ z_k + Γ u_k + Γ_g a_g, y_k = C z_k + D u_k.

    For ``method="integrator"``, u_k = F^{k+1} is the moment of the new time level and
    a_g is taken at t_{k+1} (see the module docs); for ``"zoh"``, u_k and a_g are held over
    [t_k, t_{k+1}).

    Attributes
    ----------
    Phi, Gamma, C, D, E : ndarray
        Φ, Γ, the output map, the feedthrough and Γ_g (the base input).
    dt : float
        Δt [s].
    states, inputs, outputs : tuple of str
    method : str
    integrator : str or None
        The integrator of an ``"integrator"`` map.
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    C: np.ndarray
    D: np.ndarray
    E: np.ndarray
    dt: float
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    method: str
    integrator: str | None = None

    @property
    def multipliers(self) -> np.ndarray:
        """Eigenvalues of Φ, by decreasing modulus."""
        mu = np.linalg.eigvals(self.Phi)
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
            return np.asarray(self.Phi - self.Gamma @ k @ self.C, dtype=float)
        if sensing == "state":
            return np.asarray(self.Phi - self.Gamma @ k, dtype=float)
        raise _core.InvalidParameterError(f"`sensing` = {sensing!r} is invalid: expected 'outputs' or 'state'")

    def to_control(self) -> Any:
        """The sampled plant as a python-control discrete ``StateSpace``.

        Returns
        -------
        control.StateSpace
            With time step ``dt``; its inputs are the moments (the base input is ``E``).
        """
        ct = _require_control()
        return ct.ss(self.Phi, self.Gamma, self.C, self.D, self.dt, states=_signals(self.states),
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
    return StateSpace(
        A=a, B=b, C=cm, D=np.zeros((len(outputs), len(actuators))), E=e,
        states=tuple([*labels, *(f"{s}_dot" for s in labels)]),
        inputs=tuple(f"F@{x:g}" for x in actuators),
        outputs=tuple(names),
        state_units=tuple([*s_units, *(f"{u}/s" for u in s_units)]),
        input_units=tuple("N·m" for _ in actuators),
        output_units=tuple(units),
        pipe=pipe, flow_speed=v, actuators=actuators, dofs=dofs, _keep=keep, _c_dof=c_dof,
    )
