"""The reduced (modal) design model: control design on any mesh (beyond the paper).

On a fine mesh the plant has hundreds of states, most of them stiff, well-damped modes a
controller never sees, and the dense designs (a Riccati or Lyapunov solve on the 6n-state
one-step map, O(n³)) become slow and are refused above 150 elements. The reduced model
keeps the m least-damped, lowest-frequency modes:

- **basis**: the m slowest eigenpairs (λᵢ, xᵢ) of the band pencil λ²M + λC + K
  (shift-invert Arnoldi and Newton, as :func:`pipeflow.eigenvalues` with ``n_modes``), the
  real vectors Re xᵢ, Im xᵢ, plus the static correction K⁻¹H (each actuator) and K⁻¹Mr
  (the base), M-orthonormalised: V (2n × k, k ≤ 2m + r + 1), VᵀMV = I;
- **projection** (Galerkin, D ≈ Vq): M_r = I, C_r = VᵀCV, K_r = VᵀKV, H_r = VᵀH,
  (Mr)_r = VᵀMr; law (21)'s gain keeps the full mesh's Z = K̂⁻¹H;
- **discretisation**: the reduced second-order system through the stepper's own one-step
  map (Newmark (3)–(9) or generalized-α, the same Rust code as
  :meth:`pipeflow.StateSpace.discretize` and :func:`pipeflow.closed_loop`), over
  z_r = (q, q̇, q̈[, F^k, a_g(t_k)]).

A gain K_r designed on it is mapped to the stepper's full state (D, Ḋ, D̈[, F, a_g]) by
the projector P = VᵀM applied blockwise, K = K_r · diag(P, P, P[, I]), so that
``Control(law="gain", gain=K, sensors="state")`` runs it unchanged on the non-linear pipe.

Truncation error
----------------
Every eigenpair whose eigenvector lies in span V is an eigenpair of the projected system,
so the retained modes are exact (to the round-off of their eigenvectors), and the static
correction makes the response to a constant moment or base acceleration exact. What is
lost is the dynamic part of the truncated modes: for a mode j of frequency ωⱼ beyond the
band of the controller (ω ≪ ωⱼ) its contribution to the response at frequency ω is, after
the static correction, of relative size (ω/ωⱼ)² — it falls as the fourth power of the
index of the first truncated mode (ωⱼ ∝ j² for a beam). The design's error follows: the
LQR gain, its cost and the closed-loop rates converge in m (see docs/lqr.md for the
measured convergence), and at the default :data:`DEFAULT_MODES` the gain, the cost and
the closed-loop growth rate agree with the dense design within 1 % on every mesh where
both run (tests/test_reduced.py). The gain mapped back through P does not act on the
truncated part of the state; its loop on the full plant (spill-over) is checked against
the dense loop in the same tests.

Switch
------
``model="auto"`` (the default of :func:`pipeflow.lqr`, :func:`pipeflow.lqg`,
:func:`pipeflow.h2_norm`, :func:`pipeflow.place_actuators` and
:func:`pipeflow.closed_loop`) uses the dense path up to :data:`AUTO_DENSE_ELEMENTS`
elements and the reduced model beyond; ``"dense"`` and ``"reduced"`` force one. ``n_modes``
(default :data:`DEFAULT_MODES`) sets m.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core
from pipeflow.model import Control, Pipe, _real_tuple, _str_tuple

__all__ = ["ReducedPlant", "reduced_plant", "DEFAULT_MODES", "AUTO_DENSE_ELEMENTS", "MODELS"]

#: m, the slowest modes the reduced model keeps by default (the one home of the default).
DEFAULT_MODES = 16
#: ``model="auto"`` designs on the dense plant up to this many elements, on the reduced
#: model beyond.
AUTO_DENSE_ELEMENTS = 20
#: The design models.
MODELS = ("auto", "dense", "reduced")


def use_reduced(pipe: Pipe, model: Any) -> bool:
    """The one validator of the ``model`` switch: whether the design uses the reduced model."""
    if not isinstance(model, str) or model not in MODELS:
        raise _core.InvalidParameterError(f"`model` = {model!r:.80} is invalid: expected one of {list(MODELS)}")
    if model == "auto":
        return pipe.n_elements > AUTO_DENSE_ELEMENTS
    return model == "reduced"


def _n_modes(n_modes: Any) -> int:
    return DEFAULT_MODES if n_modes is None else n_modes


@dataclass(frozen=True, eq=False)
class ReducedPlant:
    """The reduced discrete plant z_r' = Φ z_r + Γ u + Γ_g a_g, y = C z_r (module docs).

    Attributes
    ----------
    Phi, Gamma, E : ndarray
        Φ_r, Γ_r (moments u_k = F^{k+1}; no column with the law (21)) and Γ_g (a_g(t_{k+1})).
    C : ndarray
        The outputs over z_r.
    basis, projector : ndarray
        V (2n × k) and P = VᵀM (k × 2n) over the bending DOFs (w, θ of nodes 1 … n).
    eigenvalues : ndarray, complex
        The retained open-loop eigenvalues (Im λ ≥ 0) [1/s].
    dt : float
    integrator : str
    carries_f : bool
        Whether the state carries F^k and a_g(t_k) (generalized-α).
    closed_loop : tuple
        (multipliers, spectral radius, continuous eigenvalues, physical flags) of Φ_r.
    """

    Phi: npt.NDArray[np.float64]
    Gamma: npt.NDArray[np.float64]
    E: npt.NDArray[np.float64]
    C: npt.NDArray[np.float64]
    basis: npt.NDArray[np.float64]
    projector: npt.NDArray[np.float64]
    eigenvalues: npt.NDArray[np.complex128]
    dt: float
    integrator: str
    carries_f: bool
    closed_loop: tuple[Any, ...]

    @property
    def k(self) -> int:
        """Dimension of the reduced coordinates q."""
        return int(self.basis.shape[1])

    @property
    def n_bending(self) -> int:
        """Bending DOFs of the full mesh (2n)."""
        return int(self.basis.shape[0])

    @property
    def scale(self) -> npt.NDArray[np.float64]:
        """S = diag(1, Δt, Δt²[, 1]) per block: the scaled state S z_r = (q, Δt q̇, Δt² q̈[, F, a_g])
        whose entries are of one size (the designs solve their Riccati equations on it)."""
        s = np.ones(self.Phi.shape[0])
        s[self.k:2 * self.k], s[2 * self.k:3 * self.k] = self.dt, self.dt**2
        return s

    def _blocks(self, a: npt.NDArray[np.float64], full: bool) -> npt.NDArray[np.float64]:
        """a · diag(P, P, P, I) (`full` False: reduce columns) or diag(V, V, V, I) · a."""
        k, nb = self.k, self.n_bending
        extra = self.Phi.shape[0] - 3 * k
        if full:  # rows: reduced → full
            out = np.zeros((3 * nb + extra, a.shape[1]))
            for b in range(3):
                out[b * nb:(b + 1) * nb] = self.basis @ a[b * k:(b + 1) * k]
            out[3 * nb:] = a[3 * k:]
            return out
        out = np.zeros((a.shape[0], 3 * nb + extra))
        for b in range(3):
            out[:, b * nb:(b + 1) * nb] = a[:, b * k:(b + 1) * k] @ self.projector
        out[:, 3 * nb:] = a[:, 3 * k:]
        return out

    def full_gain(self, gain: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """A gain over z_r as the gain over the stepper's state.

        Parameters
        ----------
        gain : array_like (r, n_z_r)
            K_r, u = −K_r z_r.

        Returns
        -------
        ndarray (r, n_z)
            K = K_r · diag(P, P, P[, I]) over (D, Ḋ, D̈[, F, a_g]).
        """
        return self._blocks(np.atleast_2d(np.asarray(gain, dtype=float)), full=False)

    def full_columns(self, x: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Columns over z_r as columns over the full state.

        Parameters
        ----------
        x : array_like (n_z_r, p)
            Columns over z_r (e.g. a filter gain L_r).

        Returns
        -------
        ndarray (n_z, p)
            diag(V, V, V[, I]) · x.
        """
        return self._blocks(np.atleast_2d(np.asarray(x, dtype=float)).reshape(self.Phi.shape[0], -1), full=True)

    def state_weight(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """A state weight over the full state as the weight over z_r.

        Parameters
        ----------
        q : float or array_like (n_z, n_z)
            Q over (D, Ḋ, D̈[, F, a_g]), or a scalar q: q·I on the displacements D.

        Returns
        -------
        ndarray (n_z_r, n_z_r)
            Tᵀ Q T, T = diag(V, V, V[, I]).
        """
        qa = np.asarray(q, dtype=float)
        nz = self.Phi.shape[0]
        if qa.ndim == 0:
            out = np.zeros((nz, nz))
            out[:self.k, :self.k] = float(qa) * (self.basis.T @ self.basis)
            return out
        t = self.full_columns(np.eye(nz))
        return np.asarray(t.T @ qa @ t, dtype=float)


def reduced_plant(pipe: Pipe, flow_speed: float, actuators: float | Sequence[float] | None, dt: float, *,
                  outputs: str | Sequence[str] = ("tip_w",), control: Control | None = None,
                  n_modes: int | None = None, **numerics: Any) -> ReducedPlant:
    """The reduced plant on the ``n_modes`` slowest modes (module docs).

    Parameters
    ----------
    pipe : Pipe
        The pipe.
    flow_speed : float
        v [m/s].
    actuators : sequence of float or None
        Moment inputs at these x/L (mesh nodes); None or empty: none (the open loop);
        ignored with ``control``.
    dt : float
        Δt [s] of the stepper's map.
    outputs : sequence of str, optional
        As in :func:`pipeflow.state_space` (displacement outputs: ``"tip_w"``, ``"w@X"``, …).
    control : Control or None, optional
        Law (21)'s setting: the reduced closed loop (with the base input) instead of the
        open-loop plant.
    n_modes : int or None, optional
        m (default :data:`DEFAULT_MODES`).
    **numerics
        ``scheme``, ``integrator``, ``beta``, ``gamma``, ``rho_inf``, ``formulation`` as
        in :class:`pipeflow.Simulation`.

    Returns
    -------
    ReducedPlant
        The reduced map, its outputs, basis, projector and closed loop.
    """
    from pipeflow.simulation import Simulation

    # Δt and the numerics resolved and checked as a run's (their one home and validator)
    sim = Simulation(pipe, 0.0, 1.0, dt=dt, **numerics)
    kw = sim._core_kwargs(1)
    v = _core._real("flow_speed", flow_speed)  # the binding's one converter; the core checks the range
    acts = [] if control is not None or actuators is None or (isinstance(actuators, Sequence) and not actuators) \
        else list(_real_tuple("actuators", actuators, "actuator positions x/L"))
    outs = _str_tuple("outputs", outputs)
    (V, P, lam, phi, gam, gam_g, carries_f), cl = _core.reduced_model(
        pipe._core_pipe, v, dt=sim.dt, formulation=kw["formulation"], integrator=kw["integrator"],
        beta=kw["beta"], gamma=kw["gamma"], rho_inf=kw["rho_inf"], n_modes=_n_modes(n_modes),
        actuators=acts, control=None if control is None else control._core_control)
    c_dof, _, _ = _core.output_matrix(pipe._core_pipe, list(outs))
    keep = np.flatnonzero(np.arange(c_dof.shape[1]) % 3 != 0)
    c = np.zeros((len(outs), phi.shape[0]))
    c[:, :V.shape[1]] = c_dof[:, keep] @ V
    return ReducedPlant(phi, gam, gam_g, c, V, P, lam, sim.dt, kw["integrator"], carries_f, cl)
