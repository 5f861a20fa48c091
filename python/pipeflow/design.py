"""Controller design on the exported plant: discrete LQR, and actuator placement
(beyond the paper, which names optimal placement and several actuators as future work).

LQR
---
On the integrator's exact one-step map z_{k+1} = Φ z_k + Γ u_k
(:meth:`pipeflow.StateSpace.discretize`, ``method="integrator"``), the moments
u_k = −K z_k minimise

.. math::

    J = \\sum_{k \\ge 0} z_k^T Q z_k + u_k^T R u_k ,

with K = (R + ΓᵀPΓ)⁻¹ ΓᵀPΦ and P the stabilising solution of the discrete algebraic
Riccati equation P = ΦᵀPΦ − ΦᵀPΓ(R + ΓᵀPΓ)⁻¹ΓᵀPΦ + Q (scipy's
``solve_discrete_are``). Because u_k = F^{k+1} is the moment of the new time level, the
gain is exactly the explicit law ``Control(law="gain", gain=K, sensors="state")`` of the
simulations (see :mod:`pipeflow.sensors <pipeflow.model>`). Compare with the paper's law
(21), which minimises the one-step cost (15), J^{t+Δt} = Yᵀ Q Y + Fᵀ W F, at each step.

Placement
---------
:func:`place_actuators` searches node subsets for the best objective: the paper's cost
(15) of a run with law (21), the physical growth rate of the linearised closed loop, or
its H2 norm from the base acceleration to the tip w.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core
from pipeflow.model import Control, Pipe, _real_tuple

__all__ = ["dlqr", "dlqe", "lqr", "lqg", "Placement", "place_actuators", "h2_norm", "EXHAUSTIVE_MAX", "H2_MARGIN", "H2_MAX_MARGIN"]

#: How many times its own rounding error a multiplier must stay inside the unit circle
#: for :func:`h2_norm` to be finite. The norm grows as (1 − ρ)^(−½), so a computed 1 − |μ|
#: no larger than ``H2_MARGIN`` times the accuracy of |μ| (ε ‖Φ‖_F κ(μ), κ its eigenvalue
#: condition number) leaves the norm undetermined by more than ~5 %: such a loop is
#: marginally stable (as the undamped, uncontrolled pipe, whose multipliers lie on the
#: unit circle up to that rounding, ~1e-12 at Δt = 1 ms) and its norm is ``inf``.
H2_MARGIN = 10.0
#: The largest margin 1 − |μ| ever treated as marginal (a badly conditioned multiplier far
#: inside the circle still gives a finite norm).
H2_MAX_MARGIN = 1e-6

#: The largest number of subsets :func:`place_actuators` evaluates exhaustively; beyond
#: it (``method="auto"``) the search is greedy.
EXHAUSTIVE_MAX = 256


#: Most doubling steps of :func:`_dare` (each squares the closed loop: 60 reach a spectral
#: radius 1 − 1e-17) before it falls back to scipy's Schur method.
SDA_MAX_STEPS = 60
#: Relative residual of the Riccati equation a doubling solution must reach to be accepted.
SDA_RESIDUAL = 1e-10


def _dare(a: npt.NDArray[np.float64], b: npt.NDArray[np.float64], q: npt.NDArray[np.float64],
          r: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The stabilising solution P of P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q.

    By the structure-preserving doubling algorithm (E. K.-W. Chu, H.-Y. Fan, W.-W. Lin,
    *A structure-preserving doubling algorithm for continuous-time algebraic Riccati
    equations*, Linear Algebra Appl. 396 (2005); the discrete form of their §2): from
    A₀ = A, G₀ = BR⁻¹Bᵀ, H₀ = Q,
    W = I + G_k H_k, A_{k+1} = A_k W⁻¹ A_k, G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,
    H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k, H_k → P quadratically (the error falls as ρ^{2^k},
    ρ the closed loop's spectral radius): O(n³) per step with n × n matrices, against the
    QZ decomposition of a 2n × 2n pencil of scipy's ``solve_discrete_are`` (a dozen steps
    on the pipe's map, 50–100 times faster). Accepted when the Riccati residual is below
    :data:`SDA_RESIDUAL` relative; otherwise (no convergence in :data:`SDA_MAX_STEPS`, a
    singular W, an unobservable mode on the unit circle) scipy's Schur method answers.
    """
    import scipy.linalg  # imported here: `import pipeflow` loads no SciPy

    n = a.shape[0]
    eye = np.eye(n)
    with np.errstate(all="ignore"):
        try:
            ak, gk, hk = a.copy(), b @ np.linalg.solve(r, b.T), q.copy()
            for _ in range(SDA_MAX_STEPS):
                w = eye + gk @ hk
                wa, wg = np.linalg.solve(w, ak), np.linalg.solve(w, gk)
                h_next = hk + ak.T @ hk @ wa
                gk, ak = gk + ak @ wg @ ak.T, ak @ wa
                done = np.linalg.norm(h_next - hk) <= 1e-14 * np.linalg.norm(h_next)
                hk = h_next
                if done or not np.all(np.isfinite(hk)):
                    break
            p = (hk + hk.T) / 2
            bp = b.T @ p
            res = a.T @ p @ a - a.T @ bp.T @ np.linalg.solve(r + bp @ b, bp @ a) + q - p
            scale = np.linalg.norm(p) + np.linalg.norm(q)
            if np.all(np.isfinite(res)) and np.linalg.norm(res) <= SDA_RESIDUAL * scale:
                return np.asarray(p, dtype=float)
        except np.linalg.LinAlgError:
            pass
    return np.asarray(scipy.linalg.solve_discrete_are(a, b, q, r), dtype=float)


def dlqr(A: npt.ArrayLike, B: npt.ArrayLike, Q: npt.ArrayLike,
         R: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.complex128]]:
    """Discrete LQR: the gain K of u_k = −K x_k minimising Σ xᵀQx + uᵀRu subject to
    x_{k+1} = A x_k + B u_k.

    Parameters
    ----------
    A, B : array_like
        (n, n) and (n, r).
    Q, R : array_like
        (n, n) ≥ 0 and (r, r) > 0.

    Returns
    -------
    K : ndarray (r, n)
        (R + BᵀPB)⁻¹ BᵀPA.
    P : ndarray (n, n)
        The stabilising solution of the DARE (the doubling algorithm of :func:`_dare`,
        scipy's ``solve_discrete_are`` where it does not converge).
    poles : ndarray
        Eigenvalues of A − BK.
    """
    a, b, q, r = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, Q, R))
    P = _dare(a, b, q, r)
    K = np.linalg.solve(r + b.T @ P @ b, b.T @ P @ a)
    return K, P, np.linalg.eigvals(a - b @ K).astype(complex)


def dlqe(A: npt.ArrayLike, G: npt.ArrayLike, C: npt.ArrayLike, QN: npt.ArrayLike,
         RN: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.complex128]]:
    """Steady-state discrete Kalman filter (predictor form), the dual of :func:`dlqr`.

    For x_{k+1} = A x_k + B u_k + G w_k, y_k = C x_k + v_k with E[wwᵀ] = QN and
    E[vvᵀ] = RN, the estimate x̂_{k+1} = A x̂_k + B u_k + L (y_k − C x̂_k) has the least
    steady-state error covariance P for L = A P Cᵀ (C P Cᵀ + RN)⁻¹.

    Parameters
    ----------
    A, G, C : array_like
        (n, n), (n, p) and (m, n).
    QN, RN : array_like
        (p, p) ≥ 0 and (m, m) > 0.

    Returns
    -------
    L : ndarray (n, m)
        The filter gain.
    P : ndarray (n, n)
        The stabilising solution of the dual DARE (scipy ``solve_discrete_are``).
    poles : ndarray
        Eigenvalues of A − L C.
    """
    import scipy.linalg  # imported here: `import pipeflow` loads no SciPy

    a, g, c, qn, rn = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, G, C, QN, RN))
    P = np.asarray(scipy.linalg.solve_discrete_are(a.T, c.T, g @ qn @ g.T, rn), dtype=float)
    L = np.linalg.solve(c @ P @ c.T + rn, c @ P @ a.T).T
    return L, P, np.linalg.eigvals(a - L @ c).astype(complex)


def _reals(name: str, value: Any, what: str) -> npt.NDArray[np.float64]:
    """`value` as a float array, or an error naming `name` (bools, complex and strings refused)."""
    raw = np.asarray(value)
    if raw.dtype.kind not in "iuf":
        raise _core.InvalidParameterError(f"`{name}` = {value!r:.80} is invalid: expected {what} (real numbers)")
    return raw.astype(float)


def _weight(name: str, value: npt.ArrayLike, n: int) -> npt.NDArray[np.float64]:
    a = _reals(name, value, "a weight: a scalar or a matrix")
    if a.ndim == 0:
        if not (np.isfinite(a) and a >= 0):
            raise _core.InvalidParameterError(f"`{name}` = {value!r} is invalid: expected a finite weight >= 0")
        return a
    if a.shape != (n, n) or not np.all(np.isfinite(a)):
        raise _core.InvalidParameterError(f"`{name}` has shape {a.shape}: expected a finite scalar or a ({n}, {n}) matrix")
    return a


def _state_scale(nz: int, nb: int, dt: float) -> npt.NDArray[np.float64]:
    """S = diag(1, Δt, Δt²) on the (D, Ḋ, D̈) blocks of `nb` DOFs, 1 on the rest (F, a_g)."""
    s = np.ones(nz)
    s[nb:2 * nb], s[2 * nb:3 * nb] = dt, dt**2
    return s


def _dense_guard(pipe: Pipe) -> None:
    """The core's one dense-size guard for the designs on the discrete plant: a mesh too
    large for its dense map is refused before the state-space plant is formed."""
    if isinstance(pipe, Pipe):
        _core.dense_guard(pipe._core_pipe, "discrete_plant")


def _check_stable(poles: npt.NDArray[np.complex128], what: str, remedy: str) -> None:
    """A `SolverError` unless every closed-loop multiplier lies strictly inside the unit
    circle: a Riccati solution that is not stabilising (the solver's answer on a badly
    scaled plant) must not be returned as a design."""
    rho = float(np.max(np.abs(poles))) if np.size(poles) else 0.0
    if not rho < 1.0:  # NaN included
        raise _core.SolverError(
            f"{what}: its closed loop's spectral radius is {rho:.6g}, not below 1 (the Riccati solver's answer is "
            f"not stabilising, as happens on a badly scaled plant: check the pipe's parameters and {remedy})")


def lqr(pipe: Pipe, flow_speed: float, actuators: float | Sequence[float], q: npt.ArrayLike, r: npt.ArrayLike,
        dt: float, *, scheme: str | None = None,
        integrator: str | None = None, beta: float | None = None, gamma: float | None = None,
        rho_inf: float | None = None, model: str = "auto", n_modes: int | None = None,
        **control: Any) -> Control:
    """A discrete LQR on the exported plant, as a gain :class:`pipeflow.Control`.

    Parameters
    ----------
    pipe : Pipe
        The pipe.
    flow_speed : float
        v [m/s] of the linearised plant.
    actuators : sequence of float
        Actuator positions x/L (on mesh nodes).
    q : float or ndarray (n_z, n_z)
        State weight Q: a scalar weighs the displacements D over the bending DOFs,
        Q = q·diag(I, 0, …) (the paper's Q* I of (15) without the u DOFs); a matrix is
        used as given over the integrator's state (``discretize(dt).states``).
    r : float or ndarray (r, r)
        Moment weight R (scalar: r·I) > 0.
    dt : float
        Δt [s]; the gain is for runs with this Δt and these numerics.
    scheme, integrator, beta, gamma, rho_inf : str, str, float, float, float, optional
        The integrator whose one-step map is the plant, as in :class:`pipeflow.Simulation`
        (the one home of their defaults): run the gain with the same numerics (the gain
        has one column per state the integrator carries, so a mismatch is refused).
    model : {"auto", "dense", "reduced"}, optional
        The design model (:mod:`pipeflow.reduced`): the dense plant (up to 150 elements),
        or the reduced modal model on the ``n_modes`` slowest modes with a static
        correction, whose gain is mapped back to the full state; ``"auto"`` (default):
        dense up to :data:`pipeflow.reduced.AUTO_DENSE_ELEMENTS` elements, reduced beyond.
    n_modes : int or None, optional
        m of the reduced model (default :data:`pipeflow.reduced.DEFAULT_MODES`).
    **control
        Further :class:`pipeflow.Control` fields (``max_moment``, ``noise``, ``t_on``,
        ``weighting``, ``q_over_w``/``w`` for the reported cost (15), …).

    Returns
    -------
    Control
        ``law="gain"``, ``sensors="state"``, ``gain=K`` (over the full state in both
        models). ``control.lqr`` holds (K, P, closed-loop multipliers), P and the
        multipliers those of the design model (over z_r for the reduced one).

    Raises
    ------
    InvalidParameterError
        ``model="dense"`` on a mesh too large for the dense discrete plant (more than 150
        elements), refused before anything is formed; bad weights.
    SolverError
        The Riccati equation has no stabilising solution, or the solver's gain does not
        stabilise the plant: the spectral radius of Φ − ΓK is not below 1 (checked on
        every design, so a returned gain always stabilises the linear plant).
    """
    from pipeflow.reduced import reduced_plant, use_reduced
    from pipeflow.statespace import state_space

    numerics: dict[str, Any] = {k: v for k, v in dict(scheme=scheme, integrator=integrator, beta=beta,
                                                       gamma=gamma, rho_inf=rho_inf).items() if v is not None}
    reduced = use_reduced(pipe, model)
    if reduced:
        red = reduced_plant(pipe, flow_speed, actuators, dt, n_modes=n_modes, **numerics)
        phi, gam = red.Phi, red.Gamma
        nr = gam.shape[1]
        nz = 3 * red.n_bending + (phi.shape[0] - 3 * red.k)
        Q = red.state_weight(_weight("q", q, nz))
    else:
        _dense_guard(pipe)
        plant = state_space(pipe, flow_speed, actuators).discretize(dt, **numerics)
        phi, gam = plant.Phi, plant.Gamma
        nz, nr = plant.Gamma.shape
        Q = _weight("q", q, nz)
        if Q.ndim == 0:
            qd = np.zeros(nz)
            qd[:nz // 3 if plant.integrator == "newmark" else (nz - nr - 1) // 3] = float(Q)
            Q = np.diag(qd)
    R = _weight("r", r, nr)
    if R.ndim == 0:
        R = float(R) * np.eye(nr)
    if not np.all(np.linalg.eigvalsh((R + R.T) / 2) > 0):
        raise _core.InvalidParameterError(f"`r` = {r!r} is invalid: expected a positive definite weight")
    # solved on the scaled state S z = (D, Δt Ḋ, Δt² D̈, …) (a similarity: the same gain and
    # cost), whose entries are of one size
    sc = red.scale if reduced else _state_scale(nz, nz // 3 if plant.integrator == "newmark" else (nz - nr - 1) // 3,
                                                plant.dt)
    phi, gam, Q = phi * sc[:, None] / sc[None, :], gam * sc[:, None], Q / sc[:, None] / sc[None, :]
    try:
        K, P, poles = dlqr(phi, gam, Q, R)
    except (np.linalg.LinAlgError, ValueError) as e:
        raise _core.SolverError(f"the discrete Riccati equation has no stabilising solution: {e}") from None
    _check_stable(poles, "the LQR gain does not stabilise the plant (Φ − ΓK)", "`q`, `r` and `dt`")
    K, P = K * sc[None, :], P * sc[:, None] * sc[None, :]
    if reduced:
        K = red.full_gain(K)
    acts = (actuators,) if isinstance(actuators, (int, float)) else tuple(actuators)
    control.setdefault("sensors", "state")
    ctl = Control(acts, law="gain", gain=K, **control)
    object.__setattr__(ctl, "lqr", (K, P, poles))
    if reduced:
        object.__setattr__(ctl, "reduced", red)
    return ctl


# -- placement -------------------------------------------------------------------------


def h2_norm(pipe: Pipe, flow_speed: float, control: Control, *, dt: float | None = None,
            output: str = "tip_w", model: str = "auto", n_modes: int | None = None, **numerics: Any) -> float:
    """H2 norm from the base acceleration to ``output`` of the linearised closed loop
    with law (21).

    From the integrator's one-step map z' = Φ_cl z + Γ_g a_g:
    ‖G‖₂ = √(trace(C P Cᵀ)/Δt), P = Φ_cl P Φ_clᵀ + Γ_g Γ_gᵀ, which for a white a_g of
    spectral density S₀ (per-step variance S₀/Δt) gives the output variance S₀‖G‖₂².

    Parameters
    ----------
    pipe : Pipe
        The pipe.
    flow_speed : float
        v [m/s].
    control : Control
        Law (21)'s settings and actuators.
    dt : float or None, optional
        Δt [s] (None: :class:`pipeflow.Simulation`'s default).
    output : str, optional
        The output (as in :func:`pipeflow.state_space`), default the tip w.
    model, n_modes : str, int or None, optional
        The closed loop's model, as in :func:`pipeflow.closed_loop`: the dense map, or the
        reduced model's (:mod:`pipeflow.reduced`; ``"auto"``: by the mesh).
    **numerics
        ``scheme``, ``integrator``, ``beta``, ``gamma``, ``rho_inf`` as in
        :class:`pipeflow.Simulation`.

    Returns
    -------
    float
        ‖G‖₂ [output unit · s^½ per m/s²]; ``inf`` when the closed loop is unstable *or
        marginally stable*: the sum P = Σ Φ_clᵏ Γ_g Γ_gᵀ Φ_clᵏᵀ diverges when the spectral
        radius ρ(Φ_cl) is 1 (an undamped pipe without effective control, whose multipliers
        lie on the unit circle), so a loop with a multiplier whose distance 1 − |μ| to the
        unit circle is within :data:`H2_MARGIN` (10) times its rounding error (at most
        :data:`H2_MAX_MARGIN`) is ``inf``. Never NaN.

    Raises
    ------
    SolverError
        The Lyapunov solution of a loop with ρ below that margin is not finite.
    """
    from pipeflow.linear import _speed
    from pipeflow.reduced import reduced_plant, use_reduced
    from pipeflow.simulation import Simulation

    opts: dict[str, Any] = dict(numerics) if dt is None else {**numerics, "dt": dt}
    sim = Simulation(pipe, 0.0, 1.0, **opts)  # Δt and the numerics resolved as a run's
    kw = sim._core_kwargs(1)
    if use_reduced(pipe, model):
        red = reduced_plant(pipe, flow_speed, None, sim.dt, outputs=(output,), control=control,
                            n_modes=n_modes, **numerics)
        phi, gam_g, c, nb = red.Phi, red.E, red.C, red.k
    else:
        phi, gam_g, _ = _core.closed_loop_base(pipe._core_pipe, _speed(flow_speed), dt=sim.dt,
                                               formulation=kw["formulation"], integrator=kw["integrator"],
                                               beta=kw["beta"], gamma=kw["gamma"], rho_inf=kw["rho_inf"],
                                               control=control._core_control)
        c_dof, _, _ = _core.output_matrix(pipe._core_pipe, [output])
        keep = np.flatnonzero(np.arange(c_dof.shape[1]) % 3 != 0)
        c = np.zeros((1, phi.shape[0]))
        c[:, :keep.size] = c_dof[:, keep]
        nb = keep.size
    # solved for the scaled state (D, Δt Ḋ, Δt² D̈, …), a similarity transform whose entries
    # are O(1): on the raw, strongly non-normal map the solver loses several digits
    s = np.ones(phi.shape[0])
    s[nb:2 * nb], s[2 * nb:3 * nb] = sim.dt, sim.dt**2
    phi_s, g_s = phi * s[:, None] / s[None, :], gam_g * s[:, None]
    import scipy.linalg

    if _marginal(phi_s):
        return math.inf

    P = scipy.linalg.solve_discrete_lyapunov(phi_s, g_s @ g_s.T)
    var = float(np.trace(c @ P @ c.T))
    if not np.isfinite(var):
        raise _core.SolverError(f"the H2 norm's Lyapunov equation gave a non-finite variance ({var})")
    # P is a covariance (≥ 0): a negative trace is rounding of a zero one
    return float(np.sqrt(max(var, 0.0) / sim.dt))


def _marginal(phi: npt.NDArray[np.float64]) -> bool:
    """Whether a multiplier of `phi` is on or outside the unit circle within
    :data:`H2_MARGIN` times its rounding error (or is not finite)."""
    import scipy.linalg

    if not np.all(np.isfinite(phi)):
        return True
    eig: Any = scipy.linalg.eig(phi, left=True, right=True)  # (w, vl, vr); the stubs know only two
    mu, left, right = eig
    # eigenvalue condition numbers 1/|yᴴx| (unit left and right vectors; 0 for a defective one)
    overlap = np.abs(np.sum(left.conj() * right, axis=0))
    with np.errstate(divide="ignore"):
        kappa = 1.0 / overlap
    margin = np.minimum(H2_MARGIN * np.finfo(float).eps * np.linalg.norm(phi) * kappa, H2_MAX_MARGIN)
    return bool(np.any(~(np.abs(mu) < 1.0 - margin)))  # NaN included


@dataclass(frozen=True)
class Placement:
    """The result of :func:`place_actuators`.

    Attributes
    ----------
    actuators : tuple of float
        The best positions x/L.
    value : float
        Its objective value.
    method : {"exhaustive", "greedy"}
    evaluated : dict
        Every evaluated subset (tuple of x/L) and its objective value.
    """

    actuators: tuple[float, ...]
    value: float
    method: str
    evaluated: dict[tuple[float, ...], float]


OBJECTIVES = ("cost", "growth_rate", "h2")

#: Elements of the reference mesh of ``weighting="reference"`` (the core's ``Weighting::N_REF``).
REFERENCE_ELEMENTS = 10


def _default_candidates(n_elements: int, weighting: str) -> list[float]:
    """Every node x/L = k/n of the mesh, or for the reference weighting the nodes it
    shares with the reference mesh (x/L = k/g, g = gcd(n, 10))."""
    n = math.gcd(n_elements, REFERENCE_ELEMENTS) if weighting == "reference" else n_elements
    return [k / n for k in range(1, n + 1)]


def place_actuators(pipe: Pipe, flow_speed: float, n_actuators: int, *, objective: str = "cost",
                    candidates: Sequence[float] | None = None, control: Control | None = None,
                    method: str = "auto", duration: float = 0.9, executor: Executor | None = None,
                    progress: bool = False, model: str = "auto", n_modes: int | None = None,
                    **options: Any) -> Placement:
    """The best ``n_actuators`` positions among node subsets.

    Parameters
    ----------
    pipe : Pipe
        The pipe (its mesh gives the candidate nodes).
    flow_speed : float
        v [m/s].
    n_actuators : int
        r ≥ 1.
    objective : {"cost", "growth_rate", "h2"}
        ``"cost"``: the paper's cost (15), Σ J^k, of a run of ``duration`` with law (21)
        (the ``control`` template with the candidate actuators) — the paper's criterion
        for Fig. 2. ``"growth_rate"``: the physical growth rate of the linearised closed
        loop (:func:`pipeflow.closed_loop`). ``"h2"``: the H2 norm from a_g to the tip w
        of the linearised closed loop (:func:`h2_norm`). Lower is better for all three.
    candidates : sequence of float or None
        Allowed positions x/L. None: the nodes the law can use — every node x/L = 1/n … 1,
        except with ``weighting="reference"`` (the default of :class:`pipeflow.Control`),
        whose gain lives on the 10-element reference mesh and so needs its actuators on
        nodes of that mesh: then the nodes the mesh shares with it, x/L = 0.1, 0.2, … 1
        on a mesh of a multiple of 10 elements (the only meshes that weighting accepts).
    control : Control or None
        The law's settings (``q_over_w``, ``w``, ``weighting``, …); its ``actuators`` are
        replaced. None: ``Control()``'s defaults.
    method : {"auto", "exhaustive", "greedy"}
        ``"exhaustive"`` evaluates every subset; ``"greedy"`` adds one actuator at a time,
        each the best given those chosen; ``"auto"`` is exhaustive up to
        :data:`EXHAUSTIVE_MAX` (256) subsets and greedy beyond.
    duration : float
        Run length [s] of the ``"cost"`` objective (the paper's 0.9 s).
    executor, progress : concurrent.futures.Executor or None, bool
        As in :func:`pipeflow.sweep`, through which the ``"cost"`` runs go (in parallel).
    model, n_modes : str, int or None, optional
        The linear objectives' model, as in :func:`pipeflow.closed_loop` (dense, or the
        reduced model of :mod:`pipeflow.reduced`; ``"auto"``: by the mesh).
    **options
        :class:`pipeflow.Simulation` options of the runs (``scheme``, ``dt``,
        ``initial_tip_displacement``, …); for the linear objectives only the numerics
        (``dt``, ``scheme``, ``integrator``, ``beta``, ``gamma``, ``rho_inf``).

    Returns
    -------
    Placement
        The best subset, its value, the method and every evaluated subset.
    """
    from pipeflow.linear import closed_loop
    from pipeflow.reduced import use_reduced
    from pipeflow.simulation import Simulation
    from pipeflow.sweep import FailedCase, sweep

    use_reduced(pipe, model)  # validated before any run
    if objective not in OBJECTIVES:
        raise _core.InvalidParameterError(f"`objective` = {objective!r} is invalid: expected one of {list(OBJECTIVES)}")
    if method not in ("auto", "exhaustive", "greedy"):
        raise _core.InvalidParameterError(f"`method` = {method!r} is invalid: expected 'auto', 'exhaustive' or 'greedy'")
    template = Control() if control is None else control
    if template.is_explicit:
        raise _core.InvalidParameterError("`control` is invalid: placement uses law (21) (instantaneous or lagged)")
    if candidates is None:
        candidates = _default_candidates(pipe.n_elements, template.weighting)
    cands = tuple(sorted(set(_real_tuple("candidates", candidates, "actuator positions x/L"))))
    if not (isinstance(n_actuators, (int, np.integer)) and 1 <= n_actuators <= len(cands)):
        raise _core.InvalidParameterError(
            f"`n_actuators` = {n_actuators!r} is invalid: expected an integer in [1, {len(cands)}] (the candidates)")

    def controls(subsets: list[tuple[float, ...]]) -> list[Control]:
        return [Control(**{**template.to_dict(), "actuators": list(s)}) for s in subsets]

    def evaluate(subsets: list[tuple[float, ...]]) -> list[float]:
        if objective == "cost":
            cases = [Simulation(pipe, flow_speed, duration, control=c, **options) for c in controls(subsets)]
            res = sweep(cases, executor=executor, progress=progress, reduce=lambda r: r.cost)
            return [math.inf if isinstance(v, FailedCase) else float(v) for v in res]
        numerics = {k: options[k] for k in ("dt", "scheme", "integrator", "beta", "gamma", "rho_inf") if k in options}
        unknown = set(options) - set(numerics)
        if unknown:
            raise TypeError(f"options {sorted(unknown)} do not apply to objective={objective!r}")
        if objective == "growth_rate":
            return [closed_loop(pipe, flow_speed, control=c, model=model, n_modes=n_modes, **numerics).growth_rate
                    for c in controls(subsets)]
        return [h2_norm(pipe, flow_speed, c, model=model, n_modes=n_modes, **numerics) for c in controls(subsets)]

    n_subsets = math.comb(len(cands), n_actuators)
    exhaustive = method == "exhaustive" or (method == "auto" and n_subsets <= EXHAUSTIVE_MAX)
    evaluated: dict[tuple[float, ...], float] = {}
    if exhaustive:
        subsets = list(itertools.combinations(cands, n_actuators))
        evaluated.update(zip(subsets, evaluate(subsets), strict=True))
        best = min(subsets, key=lambda s: evaluated[s])
    else:
        best = ()
        for _ in range(n_actuators):
            subsets = [tuple(sorted((*best, x))) for x in cands if x not in best]
            evaluated.update(zip(subsets, evaluate(subsets), strict=True))
            best = min(subsets, key=lambda s: evaluated[s])
    return Placement(best, evaluated[best], "exhaustive" if exhaustive else "greedy", evaluated)


def lqg(pipe: Pipe, flow_speed: float, actuators: float | Sequence[float], q: npt.ArrayLike, r: npt.ArrayLike,
        dt: float, *, sensors: str | Sequence[str] = ("tip_w",), noise: float | Sequence[float],
        process_noise: float = 1.0, scheme: str | None = None, integrator: str | None = None,
        beta: float | None = None, gamma: float | None = None, rho_inf: float | None = None,
        model: str = "auto", n_modes: int | None = None, **control: Any) -> Control:
    """LQG: the LQR of :func:`lqr` on a steady-state Kalman estimate from noisy outputs.

    The filter (:func:`dlqe`, predictor form) runs in the core at every step on the
    integrator's map of the exported plant: x̂_{k+1} = Φ x̂_k + Γ F^{k+1} + L (ỹ_k − C x̂_k)
    from x̂₀ = 0, with u_k = −K x̂_k. Its model of the disturbance is the base acceleration,
    white with standard deviation ``process_noise`` per step (G = Γ_g), and of the
    measurement noise the sensors' ``noise``.

    Parameters
    ----------
    pipe : Pipe
        The pipe.
    flow_speed : float
        v [m/s] of the linearised plant.
    actuators : sequence of float
        Actuator positions x/L.
    q, r : float or ndarray
        The LQR weights, as in :func:`lqr`.
    dt : float
        Δt [s].
    sensors : sequence of str, optional
        The measured outputs (as in :func:`pipeflow.state_space`), default the tip w.
    noise : float or sequence of float
        Measurement noise standard deviation(s) > 0 [output units]: the filter's R_N and
        the sensors' noise in the runs.
    process_noise : float, optional
        Standard deviation of the base acceleration per step [m/s²] in the filter's model.
    scheme, integrator, beta, gamma, rho_inf : str, str, float, float, float, optional
        The integrator of the plant, as in :func:`lqr`.
    model, n_modes : str, int or None, optional
        The design model, as in :func:`lqr`: with the reduced one the filter is designed on
        it and its gain mapped to the full state, L = diag(V, V, V[, I]) L_r (the core
        runs the filter on the full plant, which it forms densely: at most 150 elements).
    **control
        Further :class:`pipeflow.Control` fields.

    Returns
    -------
    Control
        ``law="gain"`` with ``gain=K`` (one column per state) and ``estimator=L``;
        ``control.lqg`` holds (K, L, controller poles, estimator poles).

    Raises
    ------
    SolverError
        As :func:`lqr`, for the regulator (Φ − ΓK) and for the estimator (Φ − LC): each
        spectral radius must be below 1.
    """
    from pipeflow.reduced import reduced_plant, use_reduced
    from pipeflow.statespace import state_space

    numerics: dict[str, Any] = {k: v for k, v in dict(scheme=scheme, integrator=integrator, beta=beta,
                                                       gamma=gamma, rho_inf=rho_inf).items() if v is not None}
    reduced = use_reduced(pipe, model)
    sens = (sensors,) if isinstance(sensors, str) else tuple(sensors)
    if reduced:
        red = reduced_plant(pipe, flow_speed, actuators, dt, outputs=sens, n_modes=n_modes, **numerics)
        phi, gam_g, c = red.Phi, red.E, red.C
    else:
        _dense_guard(pipe)
        plant = state_space(pipe, flow_speed, actuators, outputs=sens).discretize(dt, **numerics)
        phi, gam_g, c = plant.Phi, plant.E, plant.C
    try:
        sigma = np.broadcast_to(_reals("noise", noise, "standard deviations > 0"), (len(sens),))
    except ValueError as e:
        if isinstance(e, _core.InvalidParameterError):
            raise
        raise _core.InvalidParameterError(
            f"`noise` = {noise!r:.80} is invalid: expected one standard deviation or one per sensor ({len(sens)})"
        ) from None
    if not np.all((sigma > 0) & (sigma < 1e150)):  # σ² must stay finite
        raise _core.InvalidParameterError(
            f"`noise` = {noise!r:.80} is invalid: expected standard deviations > 0 whose squares are finite")
    pn = _reals("process_noise", process_noise, "a standard deviation > 0")
    if not (pn.ndim == 0 and 0 < pn < 1e150):  # its square must stay finite
        raise _core.InvalidParameterError(
            f"`process_noise` = {process_noise!r:.80} is invalid: expected a value > 0 whose square is finite")
    ctl = lqr(pipe, flow_speed, actuators, q, r, dt, **numerics, model=model, n_modes=n_modes, sensors=sens,
              noise=tuple(sigma), **control)
    K, _, k_poles = ctl.lqr  # type: ignore[attr-defined]
    # the reduced filter on the scaled state, as the regulator (L = S⁻¹ L_s)
    sc = red.scale if reduced else np.ones(phi.shape[0])
    phi, gam_g, c = phi * sc[:, None] / sc[None, :], gam_g * sc[:, None], c / sc[None, :]
    try:
        L, _, l_poles = dlqe(phi, gam_g, c, [[process_noise**2]], np.diag(sigma**2))
    except (np.linalg.LinAlgError, ValueError) as err:
        raise _core.SolverError(f"the Kalman filter's Riccati equation has no stabilising solution: {err}") from None
    _check_stable(l_poles, "the Kalman filter gain does not stabilise the estimator (Φ − LC)",
                  "`noise`, `process_noise` and `dt`")
    L = L / sc[:, None]
    if reduced:
        L = red.full_columns(L)
    out = Control(**{**ctl.to_dict(), "gain": K, "estimator": L})
    object.__setattr__(out, "lqg", (K, L, k_poles, l_poles))
    return out
