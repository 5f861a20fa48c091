"""Linear stability of the straight pipe (paper Appendix (A5)–(A6)).

M D̈ + C Ḋ + K D = 0 with the assembled element matrices at θ = 0 (those of the default
scheme's consistent formulation; their bending blocks are the paper formulation's). C is gyroscopic and
K is not symmetric (the free-end term μf v² NᵀN_x makes the problem circulatory), so a
general eigensolver is used; D = φ e^{λt}. One eigenvalue is returned per conjugate
pair (Im λ ≥ 0). Axial modes are decoupled from bending and damped by the fluid's axial
Coriolis term (neutral at v = 0); they are flagged and never trigger an instability.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core
from pipeflow.model import Control, Pipe

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "Modes",
    "Flutter",
    "StabilityBoundary",
    "EigenvalueLoci",
    "global_matrices",
    "eigenvalues",
    "axial_flags",
    "modes",
    "natural_frequencies",
    "critical_flow_speed",
    "CriticalLoad",
    "critical_load",
    "flutter",
    "stability_boundaries",
    "eigenvalue_loci",
    "dimensionless_critical_speed",
    "dimensionless_stability_boundaries",
    "ClosedLoop",
    "closed_loop",
]


def _simulation_default(name: str) -> Any:
    """The default of a numerical option, from its one home, :class:`pipeflow.Simulation`."""
    from pipeflow.simulation import SCHEMES, Simulation

    defaults: dict[str, Any] = {f.name: f.default for f in fields(Simulation)}
    value = defaults[name]
    return SCHEMES[defaults["scheme"]][name] if value is None else value


def _speed(flow_speed: float) -> float:
    """``flow_speed`` as a float: a real number (numpy scalars too; not a bool, a complex
    or a string), or the error naming it (the binding's one converter; the core checks
    the range)."""
    return _core._real("flow_speed", flow_speed)


def global_matrices(
    pipe: Pipe, flow_speed: float, *, formulation: str | None = None, displacement: npt.ArrayLike | None = None
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Global mass, damping and stiffness (M, C, K), eq. (2a).

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    flow_speed : float
        Flow speed v [m/s] (enters C and K through the fluid terms (A6)).
    formulation : {"paper", "consistent"} or None, optional
        The fluid terms' formulation (see :class:`pipeflow.Simulation`); None: the
        default scheme's.
    displacement : array_like (n_nodes, 3) or (3n,), optional
        A deformed configuration, global (u, w, θ) with the root row, or flat over the
        free DOFs: the element matrices are then rotated by its chord angles (2b).
        None: the straight pipe.

    Returns
    -------
    M, C, K : ndarray (3n, 3n)
        Over the free DOFs (u, w, θ) of nodes 1 … n (root clamped), SI units.

    Raises
    ------
    InvalidParameterError
        A mesh whose dense matrices would exceed 128 MiB each (more than 1365 elements),
        refused before anything is allocated (the core's one dense-size guard).
    """
    d = None
    if displacement is not None:
        try:
            d = np.asarray(displacement, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise _core.InvalidParameterError(
                f"`displacement` = {displacement!r:.80} is invalid: expected an array of real numbers, "
                f"({pipe.n_nodes}, 3) or ({3 * pipe.n_elements},)") from None
        if d.ndim == 2 and d.shape == (pipe.n_nodes, 3):
            d = d[1:].ravel()
        d = np.ascontiguousarray(d.ravel() if d.ndim == 2 else d)
    if formulation is None:
        formulation = _simulation_default("formulation")
    return _core.global_matrices(pipe._core_pipe, _speed(flow_speed), formulation, d)


@dataclass(frozen=True, eq=False)
class Modes:
    """Eigen-solution at one flow speed.

    Attributes
    ----------
    flow_speed : float
        v [m/s].
    eigenvalues : ndarray, complex, (m,)
        λ [1/s], Im λ ≥ 0, sorted by frequency. Re λ > 0 is a growing mode.
    is_axial : ndarray, bool, (m,)
        True for the (decoupled, damped) axial modes.
    shapes : ndarray, complex, (m, n_nodes, 3)
        Mode shapes as (u, w, θ) at every node, root row (zeros) included, unit max modulus.
    """

    flow_speed: float
    eigenvalues: npt.NDArray[np.complex128]
    is_axial: npt.NDArray[np.bool_]
    shapes: npt.NDArray[np.complex128]

    @property
    def frequency(self) -> npt.NDArray[np.float64]:
        """Im λ / 2π [Hz]."""
        return self.eigenvalues.imag / (2 * math.pi)

    @property
    def growth_rate(self) -> npt.NDArray[np.float64]:
        """Re λ [1/s]."""
        return self.eigenvalues.real

    @property
    def bending(self) -> Modes:
        """The bending modes only."""
        k = ~self.is_axial
        return Modes(self.flow_speed, self.eigenvalues[k], self.is_axial[k], self.shapes[k])


def _one_per_mode(lam: npt.NDArray[np.complex128]) -> npt.NDArray[np.intp]:
    """Indices into the Im λ ≥ 0 half of a real spectrum keeping one root per mode.

    A complex root stands for its conjugate pair. Real roots come in pairs too (an
    overdamped mode: a conjugate pair that met on the real axis and split); of them the
    larger of each pair is kept (sorted descending, every other one), so that the largest
    real part, which decides stability, is never lost. The count is then always the
    number of DOFs (3n), at every flow speed.
    """
    real = np.flatnonzero(lam.imag == 0.0)
    if real.size < 2:
        return np.arange(lam.size)
    drop = real[np.argsort(-lam.real[real], kind="stable")][1::2]
    return np.setdiff1d(np.arange(lam.size), drop)


def modes(pipe: Pipe, flow_speed: float) -> Modes:
    """Eigenvalues, axial flags and mode shapes (w and θ along the pipe) at ``flow_speed``,
    one per mode as :func:`eigenvalues`.

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    flow_speed : float
        Flow speed v ≥ 0 [m/s].

    Returns
    -------
    Modes
        Eigenvalues λ [1/s], axial flags and shapes, sorted by frequency.
    """
    lam, shapes, axial = _core.modes(pipe._core_pipe, _speed(flow_speed))
    m = lam.shape[0]
    full = np.zeros((m, pipe.n_nodes, 3), dtype=complex)
    full[:, 1:, :] = shapes.reshape(m, pipe.n_elements, 3)
    keep = _one_per_mode(lam)
    return Modes(float(flow_speed), lam[keep], axial[keep], full[keep])


def eigenvalues(pipe: Pipe, flow_speed: float, *, n_modes: int | None = None, dofs: str = "all",
                conjugates: bool = False) -> npt.NDArray[np.complex128]:
    """Complex eigenvalues λ [1/s], one per mode, sorted by frequency: 3n values (n
    elements) at every flow speed, or only the ``n_modes`` slowest bending ones; with
    ``conjugates=True`` the whole spectrum, both roots of every conjugate pair.

    A mode is a conjugate pair, given by its root with Im λ > 0, or, once overdamped, a
    pair of real roots, given by the larger (which decides stability). The axial modes
    are identifiable with :func:`axial_flags` (or :func:`modes`, which also returns the
    mode shapes).

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    flow_speed : float
        Flow speed v ≥ 0 [m/s].
    n_modes : int or None, optional
        None (default): every eigenvalue, by a dense eigensolver (meshes of at most 400
        elements). An integer k in [1, min(2n, 200)]: the k bending eigenvalues with
        Im λ ≥ 0 nearest the origin (for the pipe's lightly damped spectrum the k of
        lowest frequency, the modes that lose stability first; each root of an
        overdamped pair counts), by shift-invert Arnoldi on the band matrices and Newton
        on each eigenpair: O(n) per iteration, meshes up to 100 000 elements.
    dofs : {"all", "bending"}, default "all"
        The DOFs, as in :func:`pipeflow.state_space`: all of (u, w, θ), or w and θ only
        (the axial modes, decoupled and neutral at θ = 0, left out: 2n modes). The
        ``n_modes`` slowest are bending modes either way.
    conjugates : bool, default False
        Whether to return both roots of each complex pair (λ, then its conjugate) and
        every real root: the spectrum of the first-order plant, ``np.linalg.eigvals(A)``
        of :func:`pipeflow.state_space` with the same ``dofs`` and python-control's
        ``control.poles`` of its ``to_control()`` (6n values, 4n for ``"bending"``).

    Returns
    -------
    ndarray, complex, (3n,), (2n,), (n_modes,) or, with ``conjugates``, twice as many
        λ of D = φ e^{λt}; Re λ > 0 is a growing mode.
    """
    if dofs not in ("all", "bending"):
        raise _core.InvalidParameterError(f"`dofs` = {dofs!r} is invalid: expected 'all' or 'bending'")
    both = _core._flag("conjugates", conjugates)
    if n_modes is None:
        lam, axial = _core.eigenvalues(pipe._core_pipe, _speed(flow_speed))
        if both:
            half = lam[~axial] if dofs == "bending" else lam
        else:
            idx = _one_per_mode(lam)
            keep = idx[~axial[idx]] if dofs == "bending" else idx
            out: npt.NDArray[np.complex128] = lam[keep]
            return out
    else:
        if isinstance(n_modes, (bool, np.bool_)) or not isinstance(n_modes, (int, np.integer)):
            raise _core.InvalidParameterError(
                f"`n_modes` = {n_modes!r} is invalid: expected an integer in [1, {min(2 * pipe.n_elements, 200)}] "
                "or None (every eigenvalue)")
        half, _ = _core.eigenvalues(pipe._core_pipe, _speed(flow_speed), max(min(int(n_modes), 2**62), -(2**62)))
        if not both:
            slow: npt.NDArray[np.complex128] = half
            return slow
    # each complex root followed by its conjugate, the real roots as they are, by frequency
    pairs = [z for x in half for z in ((x, np.conj(x)) if x.imag > 0 else (x,))]
    full: npt.NDArray[np.complex128] = np.asarray(pairs, dtype=np.complex128)
    return full


def axial_flags(pipe: Pipe, flow_speed: float) -> npt.NDArray[np.bool_]:
    """For each entry of :func:`eigenvalues`, whether it is an (exactly neutral) axial mode.

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    flow_speed : float
        Flow speed v ≥ 0 [m/s].

    Returns
    -------
    ndarray of bool, (3n,)
        True where the mode is axial.
    """
    lam, axial = _core.eigenvalues(pipe._core_pipe, _speed(flow_speed))
    out: npt.NDArray[np.bool_] = axial[_one_per_mode(lam)]
    return out


def natural_frequencies(pipe: Pipe, flow_speed: float = 0.0) -> npt.NDArray[np.float64]:
    """All natural frequencies Im λ / 2π [Hz], ascending (bending and axial).

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    flow_speed : float, default 0
        Flow speed v ≥ 0 [m/s].

    Returns
    -------
    ndarray (3n,)
        Frequencies [Hz].
    """
    return np.sort(eigenvalues(pipe, flow_speed).imag / (2 * math.pi))


@dataclass(frozen=True)
class Flutter:
    """The first loss of stability: critical speed [m/s], flutter frequency [Hz].

    Attributes
    ----------
    flow_speed : float
        Critical flow speed v_cr [m/s] (u_cr for the dimensionless form).
    frequency : float
        Frequency of the mode that loses stability [Hz] (ω̄/2π for the dimensionless form).
    dimensionless_speed : float
        u_cr = v_cr L √(μf/EI).
    """

    flow_speed: float
    frequency: float
    dimensionless_speed: float

    @property
    def angular_frequency(self) -> float:
        """ω = 2π f [rad/s] (dimensionless for the dimensionless form)."""
        return 2 * math.pi * self.frequency


#: Default resolution Δu of the stability searches, in u = vL√(μf/EI) (``pipe_core::linear``).
DEFAULT_RESOLUTION = 0.01
_MAX_SCAN_STEPS = 1_000_000  # pipe_core::linear::MAX_SCAN_STEPS


def _number(name: str, value: Any) -> float:
    """``value`` as a float (a real number; not a bool, a complex, a string or an array),
    or the error naming the argument (the binding's one converter; the core checks the
    range)."""
    return _core._real(name, value)


def _n_scan(n_scan: Any) -> int | None:
    if n_scan is None:
        return None
    if isinstance(n_scan, float) and n_scan.is_integer():
        n_scan = int(n_scan)
    try:
        n = operator.index(n_scan)
    except TypeError:
        n = None
    if n is None or isinstance(n_scan, bool):
        raise _core.InvalidParameterError(
            f"`n_scan` = {n_scan!r} is invalid: expected an integer in [2, {_MAX_SCAN_STEPS}] or None")
    return max(min(n, 2**62), -(2**62))  # beyond the range either way; the core names the value


#: The spectrum a stability search scans: "auto" (dense up to 20 elements for the first
#: loss and 40 for every boundary, band beyond),
#: "band" (the tracked slowest eigenvalues, O(n) per point) or "dense" (every eigenvalue,
#: the reference, at most 400 elements).
METHODS: tuple[str, ...] = tuple(_core.SEARCH_METHODS)


def _method(method: Any) -> str:
    """The `method` of a search: a str among :data:`METHODS` (the binding checks the name;
    None, which the binding reads as "auto", is refused here as any other non-str)."""
    if not isinstance(method, str):
        raise _method_error(method)
    return method


def _method_error(method: Any) -> Exception:
    choices = ", ".join(f'"{m}"' for m in METHODS[:-1]) + f' or "{METHODS[-1]}"'
    return _core.InvalidParameterError(f"`method` = {method!r} is invalid: expected one of {choices}")


def flutter(pipe: Pipe, *, v_max: float = 100.0, resolution: float = DEFAULT_RESOLUTION,
            method: str = "auto") -> Flutter:
    """Critical flow speed and flutter frequency: the first loss of stability.

    Parameters
    ----------
    pipe : Pipe
        The pipe (its mesh sets the discretisation).
    v_max : float, optional
        Upper end of the search [m/s], finite and > 0.
    resolution : float, optional
        Δu, the smallest scan step in the dimensionless speed u = vL√(μf/EI), > 0.
    method : {"auto", "band", "dense"}, optional
        The spectrum scanned at each speed: ``"dense"`` every bending eigenvalue (the
        reference; at most 400 elements), ``"band"`` the tracked set of the slowest ones
        (O(n) per speed, no element cap beyond the memory guard), ``"auto"`` (default)
        dense up to 20 elements and band beyond (40 for :func:`stability_boundaries`,
        where the dense scan stays cheaper longer).

    Returns
    -------
    Flutter
        ``flow_speed`` v_cr [m/s] (the smallest v in (0, v_max] with a growing bending
        mode; 0 if the pipe is unstable at rest), ``frequency`` |Im λ|/2π [Hz] of the mode
        that crosses, ``dimensionless_speed`` u_cr.

    Raises
    ------
    NoInstabilityError
        (a ``ValueError``) if stability is not lost in (0, v_max].
    InvalidParameterError
        (a ``ValueError``) for a bad ``v_max``, ``resolution`` or ``method``, or a search
        that would need more than 1 000 000 steps of Δu.
    SolverError
        (a ``RuntimeError``) if the eigen-solve budget is exhausted.

    Notes
    -----
    The straight pipe's linear problem M D̈ + C Ḋ + K D = 0 is assembled from the
    element matrices (A5)–(A6); a bending mode is unstable when Re λ > 1e-9 |λ|. The
    published critical-speed curve u_cr(β) (Gregory & Païdoussis 1966; Païdoussis 1998,
    §3.5, Fig. 3.30) jumps, and has S-shaped segments where stability is lost, regained
    and lost again within Δu ≈ 0.1, so the search tracks every bending eigenvalue:

    * **Scan** from zero speed with steps between Δu (``resolution``) and 40 Δu, in the
      dimensionless speed u = vL√(μf/EI) (Δv = Δu / (L√(μf/EI)) m/s for a pipe; 0.01 is
      0.0234 m/s for the paper's pipe). No eigenvalue's growth Re λ − 1e-9 |λ| may be
      predicted to cover more than half its distance to zero in one step, or deviate
      from its linear prediction by more than half of it; a step that did is rejected
      and halved. Where a real part comes near zero the step is therefore Δu.
    * **Mode matching** between scan points (nearest pairs about a linear prediction),
      so that a loss by one mode and a regain by another between two points are both
      found; a real part whose quadratic through the last three points turns back
      towards zero between two points is searched by golden section.
    * **Refinement** of each change by Brent's method on max_j (Re λ_j − 1e-9 |λ_j|) to
      a *relative* tolerance of 1e-10 on the speed (at any magnitude of the speed).
    * **Caps**: at most 1 000 000 steps of Δu over the scanned range (else
      :class:`~pipeflow.errors.InvalidParameterError` naming ``resolution`` or
      ``n_scan``) and 2 000 000 eigen-solves per search (else
      :class:`~pipeflow.errors.SolverError`).

    Every stable or unstable interval wider than Δu is found provided the real parts
    vary smoothly (quadratically) on the scale of the step; narrower ones are found
    when a tracked eigenvalue signals them. The axial modes are decoupled and damped
    and never count.

    The band method scans the same way, on the bending eigenvalues below a bound
    B = max(μf v² / √(EI m), |λ₄| at rest) plus two above it (the modes that can lose
    stability: the flow changes a mode at order one only below B), followed along the
    speed by Newton's method (with residual inverse iteration on one factorisation) on
    each eigenpair, a failed check first answered by halving the step (at most three
    times), and refreshed by a shift-invert Arnoldi solve at least every 500 Δu,
    whenever a tracked eigenvalue moved by half the gap above B, or the shortest step
    fails; the speed range is split where B
    doubles so that each part tracks only what its top speed needs
    (``pipe_core::linear::track``).

    References
    ----------
    .. [1] R. W. Gregory and M. P. Païdoussis, 1966, "Unstable oscillation of tubular
       cantilevers conveying fluid. I. Theory", Proc. R. Soc. Lond. A 293, 512–527.
    .. [2] M. P. Païdoussis, 1998, Fluid–Structure Interactions: Slender Structures and
       Axial Flow, vol. 1, Academic Press, §3.5.
    """
    v, _, omega = _core.critical_flow_speed(pipe._core_pipe, _number("v_max", v_max),
                                            _number("resolution", resolution), _method(method))
    return Flutter(v, omega / (2 * math.pi), pipe.dimensionless_speed(v))


def critical_flow_speed(pipe: Pipe, *, v_max: float = 100.0, resolution: float = DEFAULT_RESOLUTION,
                        method: str = "auto") -> float:
    """Critical flow speed v_cr [m/s]: ``flutter(pipe, v_max=..., resolution=..., method=...).flow_speed``.

    Parameters
    ----------
    pipe : Pipe
        The pipe (its mesh sets the discretisation).
    v_max : float, optional
        Upper end of the search [m/s], finite and > 0.
    resolution : float, optional
        Δu, the smallest scan step in the dimensionless speed, > 0.
    method : {"auto", "band", "dense"}, optional
        The spectrum scanned (see :func:`flutter`).

    Returns
    -------
    float
        v_cr [m/s]. See :func:`flutter` for the search, its resolution, tolerances and errors.
    """
    return flutter(pipe, v_max=v_max, resolution=resolution, method=method).flow_speed


@dataclass(frozen=True)
class CriticalLoad:
    """The first compressive end load at which the straight pipe loses stability.

    Attributes
    ----------
    end_load : float
        P_cr [N] (compressive), of the pipe's ``end_load_kind``.
    p : float
        p_cr = P_cr L²/EI.
    kind : {"divergence", "flutter"}
        How stability is lost: a real eigenvalue through zero (buckling) or a complex pair
        through the imaginary axis.
    frequency : float
        Frequency of the crossing mode [Hz] (0 for divergence).
    """

    end_load: float
    p: float
    kind: str
    frequency: float


def _max_growth(pipe: Pipe, flow_speed: float, p: float) -> tuple[float, complex]:
    """G(p) = max Re λ − 1e-9 |λ| over the modes at end load p (dimensionless), with the
    eigenvalue that attains it."""
    scale = pipe.bending_stiffness / pipe.length**2
    lam = eigenvalues(pipe.replace(end_load=p * scale), flow_speed)
    g = lam.real - 1e-9 * np.abs(lam)
    k = int(np.argmax(g))
    return float(g[k]), complex(lam[k])


def critical_load(pipe: Pipe, flow_speed: float, *, p_max: float = 100.0,
                  resolution: float = 0.01) -> CriticalLoad:
    """The first compressive end load P at which the pipe loses stability at a flow speed.

    The load is of the pipe's ``end_load_kind`` (its ``end_load`` is ignored). The search
    runs on the dimensionless p = P L²/EI as the flow-speed searches run on u: the growth
    G(p) = max_j (Re λ_j − 1e-9 |λ_j|) of the linear model is scanned from p = 0 with an
    adaptive step between ``resolution`` and 20 ``resolution`` (the next step at most
    half the distance to zero that G is predicted to cover at its current slope), an
    interior maximum of G below zero between three scan points is searched by golden
    section (a window narrower than the step), and the first change of sign is the root
    of G by Brent's method to 1e-10 relative.

    Parameters
    ----------
    pipe : Pipe
        The pipe, its mesh and ``end_load_kind``.
    flow_speed : float
        Flow speed v ≥ 0 [m/s].
    p_max : float, optional
        Upper end of the search in p, finite and > 0.
    resolution : float, optional
        Smallest scan step Δp, > 0 (at most 1e5 steps to ``p_max``).

    Returns
    -------
    CriticalLoad
        P_cr, p_cr, divergence or flutter, and the crossing mode's frequency.

    Raises
    ------
    pipeflow.InvalidParameterError
        A bad argument, or a pipe already unstable at P = 0 at this flow speed.
    pipeflow.NoInstabilityError
        The pipe stays stable up to ``p_max``.

    Examples
    --------
    >>> import pipeflow as pf
    >>> euler = pf.critical_load(pf.Pipe.dimensionless(0.2, n_elements=20), 0.0)
    >>> round(euler.p, 4), euler.kind
    (2.4674, 'divergence')
    """
    from scipy.optimize import brentq, minimize_scalar

    v = _speed(flow_speed)
    p_max = _number("p_max", p_max)
    resolution = _number("resolution", resolution)
    if not (math.isfinite(p_max) and p_max > 0):
        raise _core.InvalidParameterError(f"`p_max` = {p_max!r} is invalid: expected a finite p > 0")
    if not (math.isfinite(resolution) and resolution > 0 and p_max / resolution <= 1e5):
        raise _core.InvalidParameterError(
            f"`resolution` = {resolution!r} is invalid: expected a step > 0 with at most 1e5 steps to "
            f"p_max = {p_max!r}")

    def growth(p: float) -> float:
        return _max_growth(pipe, v, p)[0]

    g0 = growth(0.0)
    if g0 > 0.0:
        raise _core.InvalidParameterError(
            f"`flow_speed` = {flow_speed!r} is invalid: the pipe is already unstable without end load "
            "(expected a speed below the critical flow speed)")
    h_min, h_max = resolution, 20.0 * resolution
    pts = [(0.0, g0)]
    h = h_min
    root = None
    while pts[-1][0] < p_max:
        a, ga = pts[-1]
        b = min(a + h, p_max)
        gb = growth(b)
        if gb > 0.0:
            root = (a, b)
            break
        pts.append((b, gb))
        if len(pts) >= 3:
            (p0, g0_), (p1, g1), (p2, g2) = pts[-3:]
            if g1 > g0_ and g1 > g2:
                best = minimize_scalar(lambda p: -growth(p), bounds=(p0, p2), method="bounded",
                                       options={"xatol": 1e-9 * p2})
                if -best.fun > 0.0:
                    root = (p0, float(best.x))
                    break
        slope = (gb - ga) / (b - a)
        h = h_max if slope <= 0.0 else min(max(0.5 * -gb / slope, h_min), h_max)
    if root is None:
        raise _core.NoInstabilityError(
            f"no loss of stability for p = P L²/EI in [0, {p_max!r}] at flow speed {flow_speed!r} m/s")
    p_cr = float(brentq(growth, root[0], root[1], xtol=1e-12, rtol=1e-9))
    _, lam = _max_growth(pipe, v, p_cr * (1 + 1e-4) + 1e-12)
    flutter_ = lam.imag > 1e-6 * abs(lam)
    scale = pipe.bending_stiffness / pipe.length**2
    return CriticalLoad(p_cr * scale, p_cr, "flutter" if flutter_ else "divergence",
                        lam.imag / (2 * math.pi) if flutter_ else 0.0)


@dataclass(frozen=True)
class StabilityBoundary:
    """A speed where stability is ``"lost"`` or ``"regained"`` as v rises.

    Attributes
    ----------
    flow_speed : float
        The speed [m/s] (u for the dimensionless form).
    kind : {"lost", "regained"}
        What happens there as v rises.
    frequency : float
        Frequency of the crossing mode [Hz] (ω̄/2π for the dimensionless form).
    """

    flow_speed: float
    kind: str
    frequency: float


def _boundaries(out: list[tuple[float, bool, float]]) -> list[StabilityBoundary]:
    return [StabilityBoundary(v, "lost" if lost else "regained", om / (2 * math.pi)) for v, lost, om in out]


def stability_boundaries(pipe: Pipe, *, v_max: float = 100.0, resolution: float = DEFAULT_RESOLUTION,
                         n_scan: int | None = None, method: str = "auto") -> list[StabilityBoundary]:
    """Every speed in (0, v_max] where stability is lost or regained.

    Parameters
    ----------
    pipe : Pipe
        The pipe (its mesh sets the discretisation).
    v_max : float, optional
        Upper end of the search [m/s], finite and > 0.
    resolution : float, optional
        Δu, the smallest scan step in the dimensionless speed u = vL√(μf/EI), > 0.
    n_scan : int or None, optional
        If given, at least this many scan steps over (0, v_max] (no step longer than
        v_max/n_scan), 2 ≤ n_scan ≤ 1 000 000.
    method : {"auto", "band", "dense"}, optional
        The spectrum scanned (see :func:`flutter`).

    Returns
    -------
    list of StabilityBoundary
        By increasing speed: ``flow_speed`` [m/s], ``kind`` (``"lost"`` or
        ``"regained"`` as v rises) and ``frequency`` |Im λ|/2π [Hz] of the crossing mode.
        A pipe unstable at rest starts unstable (no boundary at 0).

    Raises
    ------
    InvalidParameterError
        (a ``ValueError``) for a bad ``v_max``, ``resolution`` or ``n_scan``, or a search
        that would need more than 1 000 000 steps.
    SolverError
        (a ``RuntimeError``) if the eigen-solve budget is exhausted.

    Notes
    -----
    The search, its resolution and tolerances are those of :func:`flutter` (see its
    Notes), run over the whole range instead of stopping at the first loss.
    """
    out = _core.stability_boundaries(pipe._core_pipe, _number("v_max", v_max), _number("resolution", resolution),
                                     _n_scan(n_scan), _method(method))
    return _boundaries(out)


def _dimensionless_scales(pipe: Pipe, n_elements: int | None) -> tuple[float, float]:
    """(u per m/s, dimensionless time per s) of a pipe, refusing a second mesh."""
    if n_elements is not None:
        raise _core.InvalidParameterError(
            f"`n_elements` = {n_elements!r} is invalid: expected None when a Pipe is given (its mesh is used)")
    mu = pipe.pipe_mass_per_length + pipe.fluid_mass_per_length
    return pipe.dimensionless_speed(1.0), pipe.length ** 2 * math.sqrt(mu / pipe.bending_stiffness)


def dimensionless_critical_speed(beta: float | Pipe, *, u_max: float = 20.0, n_elements: int | None = None,
                                 resolution: float = DEFAULT_RESOLUTION, method: str = "auto") -> Flutter:
    r"""First loss of stability of the dimensionless FE form
    η'''' + u²η'' + 2u√β η̇' + η̈ = 0 (EI = L = μp + μf = 1), in (0, u_max], or of any
    pipe (with gravity, damping, a tip mass, springs: see :class:`Pipe`) in u.

    Parameters
    ----------
    beta : float or Pipe
        Mass ratio β = μf/(μp + μf), 0 ≤ β < 1; or a :class:`Pipe`, for example
        ``Pipe.dimensionless(beta, gamma=..., alpha=..., tip_mass_ratio=...)``, whose
        critical speed is reported in u = vL√(μf/EI) (its mesh is used: ``n_elements``
        must then be None) and whose frequency in the dimensionless time
        τ = t √(EI/((μp+μf)L⁴)).
    u_max : float, optional
        Upper end of the search in u, finite and > 0.
    n_elements : int, optional
        Number of elements of the discretisation (20 when None and ``beta`` is a number).
    resolution : float, optional
        Δu, the smallest scan step, > 0 (see :func:`flutter` for the search, its
        resolution and tolerances).
    method : {"auto", "band", "dense"}, optional
        The spectrum scanned (see :func:`flutter`).

    Returns
    -------
    Flutter
        ``flow_speed`` and ``dimensionless_speed`` are u_cr; ``frequency`` is ω̄/(2π) in
        the dimensionless time. ``beta = 0`` with u fixed is Beck's follower-load column
        (u_cr² = 20.05). A pipe unstable at rest (a standing pipe beyond Greenhill's
        γ = −7.837) reports 0.

    Raises
    ------
    NoInstabilityError
        (a ``ValueError``) if stability is not lost in (0, u_max].

    Examples
    --------
    >>> import pipeflow as pf
    >>> f = pf.dimensionless_critical_speed(pf.Pipe.dimensionless(0.2, gamma=10.0, n_elements=20))
    >>> round(f.flow_speed, 2)
    6.34
    """
    if isinstance(beta, Pipe):
        per_v, t0 = _dimensionless_scales(beta, n_elements)
        fl = flutter(beta, v_max=_number("u_max", u_max) / per_v, resolution=resolution, method=method)
        return Flutter(fl.dimensionless_speed, fl.frequency * t0, fl.dimensionless_speed)
    n_elements = 20 if n_elements is None else n_elements
    u, _, om = _core.dimensionless_critical_speed(_number("beta", beta), n_elements, _number("u_max", u_max),
                                                  _number("resolution", resolution), _method(method))
    return Flutter(u, om / (2 * math.pi), u)


def dimensionless_stability_boundaries(beta: float | Pipe, *, u_max: float = 20.0, n_elements: int | None = None,
                                       resolution: float = DEFAULT_RESOLUTION,
                                       n_scan: int | None = None, method: str = "auto") -> list[StabilityBoundary]:
    """Every u in (0, u_max] where the dimensionless FE form (or a given pipe, in u)
    loses or regains stability.

    The search is that of :func:`dimensionless_critical_speed` and
    :func:`stability_boundaries`. A pipe buckled at rest (γ < −7.837) has its first
    boundary ``"regained"``, where the flow restabilises it.

    Parameters
    ----------
    beta : float or Pipe
        Mass ratio β = μf/(μp + μf), 0 ≤ β < 1; or a :class:`Pipe` (for example
        ``Pipe.dimensionless(beta, gamma=...)``), scanned in u with its own mesh.
    u_max : float, optional
        Upper end of the search in u, finite and > 0.
    n_elements : int or None, optional
        Number of elements of the discretisation (20 when None; None with a Pipe).
    resolution : float, optional
        Δu, the smallest scan step, > 0.
    n_scan : int or None, optional
        If given, at least this many scan steps over (0, u_max].
    method : {"auto", "band", "dense"}, optional
        The spectrum scanned (see :func:`flutter`).

    Returns
    -------
    list of StabilityBoundary
        By increasing u: ``flow_speed`` = u, ``kind``, and ``frequency`` = ω̄/(2π) in the
        dimensionless time.
    """
    if isinstance(beta, Pipe):
        per_v, t0 = _dimensionless_scales(beta, n_elements)
        found = stability_boundaries(beta, v_max=_number("u_max", u_max) / per_v, resolution=resolution,
                                     n_scan=n_scan, method=method)
        return [StabilityBoundary(b.flow_speed * per_v, b.kind, b.frequency * t0) for b in found]
    n_elements = 20 if n_elements is None else n_elements
    out = _core.dimensionless_stability_boundaries(_number("beta", beta), n_elements, _number("u_max", u_max),
                                                   _number("resolution", resolution), _n_scan(n_scan),
                                                   _method(method))
    return _boundaries(out)


@dataclass(frozen=True, eq=False)
class EigenvalueLoci:
    """Bending eigenvalues over a range of flow speeds, modes tracked by continuity.

    Attributes
    ----------
    flow_speed : ndarray (m,)
        The flow speeds [m/s].
    eigenvalues : ndarray, complex, (m, n_modes)
        ``eigenvalues[i, k]`` is mode k at ``flow_speed[i]`` (an Argand diagram's data).
    """

    flow_speed: npt.NDArray[np.float64]
    eigenvalues: npt.NDArray[np.complex128]

    def plot(self, ax: Axes | None = None, **kwargs: Any) -> Any:
        """Argand diagram (see :func:`pipeflow.plots.plot_argand`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on (default: a new figure).
        **kwargs
            Passed to :func:`pipeflow.plots.plot_argand`.

        Returns
        -------
        matplotlib.axes.Axes
            What :func:`pipeflow.plots.plot_argand` returns.
        """
        from pipeflow.plots import plot_argand

        return plot_argand(self, ax=ax, **kwargs)


def eigenvalue_loci(pipe: Pipe, flow_speeds: npt.ArrayLike, *, n_modes: int = 4,
                    method: str = "auto") -> EigenvalueLoci:
    """Argand-diagram data: the lowest ``n_modes`` bending eigenvalues at each speed,
    matched from speed to speed by minimum total distance (Hungarian assignment).

    Parameters
    ----------
    pipe : Pipe
        The pipe.
    flow_speeds : array_like (m,)
        Flow speeds [m/s], each finite and ≥ 0 (m ≥ 1).
    n_modes : int, default 4
        Modes tracked, 1 ≤ n_modes ≤ 2n (the bending modes of n elements).
    method : {"auto", "band", "dense"}, optional
        ``"dense"``: every bending eigenvalue at each speed (at most 400 elements);
        ``"band"``: the ``n_modes + 4`` slowest by the band solver
        (:func:`eigenvalues` with ``n_modes``); ``"auto"`` (default): dense up to 20
        elements, band beyond (dense when ``n_modes + 4`` exceeds the band's mode cap).

    Returns
    -------
    EigenvalueLoci
        The eigenvalues, mode by mode, at each speed.

    Raises
    ------
    InvalidParameterError
        (a ``ValueError``) ``flow_speeds`` is not a non-empty 1-D array of real speeds,
        or ``n_modes`` or ``method`` is outside its range.
    """
    from scipy.optimize import linear_sum_assignment

    if _method(method) not in METHODS:
        raise _method_error(method)

    n_bending = 2 * pipe.n_elements
    if isinstance(n_modes, (bool, np.bool_)) or not isinstance(n_modes, (int, np.integer)) or not (
        1 <= n_modes <= n_bending
    ):
        raise _core.InvalidParameterError(
            f"`n_modes` = {n_modes!r} is invalid: expected an integer in [1, {n_bending}] (the bending modes of "
            f"{pipe.n_elements} elements)"
        )
    n_modes = int(n_modes)
    raw = np.asarray(flow_speeds)
    if np.iscomplexobj(raw) or raw.dtype == bool or raw.dtype.kind not in "iuf":
        raise _core.InvalidParameterError(
            f"`flow_speeds` is invalid: expected real speeds [m/s], got an array of dtype {raw.dtype}")
    vs = raw.astype(float)
    if vs.ndim != 1 or vs.size < 1:
        raise _core.InvalidParameterError(f"`flow_speeds` has shape {vs.shape}: expected a non-empty 1-D array")
    pool_size = min(n_modes + 4, n_bending)
    band = method == "band" or (method == "auto" and pipe.n_elements > 20 and pool_size <= 200)
    out = np.empty((vs.size, n_modes), dtype=complex)
    prev: npt.NDArray[np.complex128] | None = None
    for i, v in enumerate(vs):
        if band:
            try:
                lam = eigenvalues(pipe, v, n_modes=pool_size)
            except _core.SolverError:
                if method != "auto" or pipe.n_elements > 400:
                    raise
                band = False  # the dense reference serves this mesh
                lam = modes(pipe, v).bending.eigenvalues
        else:
            lam = modes(pipe, v).bending.eigenvalues
        if prev is None:
            cur = lam[:n_modes]
        else:
            pool = lam[: n_modes + 4]
            cost = np.abs(prev[:, None] - pool[None, :])
            r, c = linear_sum_assignment(cost)
            cur = pool[c[np.argsort(r)]]
        out[i] = cur
        prev = cur
    return EigenvalueLoci(vs, out)


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """Linearised closed-loop step map about the straight pipe (one integrator step with
    the law (21)), its physical and its numerical multipliers.

    "Converges as Δt → 0" cannot tell them apart (the law's gain fades with K̂⁻¹ ≈
    βΔt²M⁻¹), so the gain is frozen at the user's Δt: a multiplier μ is **physical** when
    s = ln μ / Δt lies within 5 % of an eigenvalue of the continuous closed loop
    M s² + C s + K + H G = 0 with that gain (F = −G D) and |s|Δt ≤ 0.5; the others
    (high FE modes squeezed towards the Nyquist frequency, the annihilated equilibrium
    residual) are **numerical**.

    Attributes
    ----------
    multipliers : ndarray, complex
        Every eigenvalue μ of the one-step map over the bending DOFs (w, θ) and the state
        the integrator carries ((D, Ḋ, D̈), and F for generalized-α), by decreasing |μ|.
        The axial DOFs are left out: at θ = 0 they are decoupled from bending and from the
        control, and their multipliers lie exactly on the unit circle.
    physical : ndarray of bool
        Which multipliers are physical.
    continuous : ndarray, complex
        Eigenvalues s [1/s] of the continuous closed loop with the frozen gain.
    dt : float
        The time step of the map [s] (the law contains K̂⁻¹, so Δt matters).
    model : {"dense", "reduced"}
        ``"dense"``: the whole spectrum of the map on the mesh; ``"reduced"``: the map of
        the reduced model (:mod:`pipeflow.reduced`), whose multipliers are the slowest
        closed-loop modes (the m slowest open-loop modes and the static correction, with
        the law) — the growth rate and frequency of those, not the whole spectrum.
    """

    multipliers: npt.NDArray[np.complex128]
    physical: npt.NDArray[np.bool_]
    continuous: npt.NDArray[np.complex128]
    dt: float
    model: str = "dense"

    @property
    def spectral_radius(self) -> float:
        """max |μ| over the physical multipliers."""
        mu = self.multipliers[self.physical]
        return float(np.abs(mu).max()) if mu.size else 0.0

    @property
    def numerical_spectral_radius(self) -> float:
        """max |μ| over the numerical multipliers."""
        mu = self.multipliers[~self.physical]
        return float(np.abs(mu).max()) if mu.size else 0.0

    @property
    def stable(self) -> bool:
        """Whether no physical multiplier exceeds 1 + 1e-9 in modulus."""
        return self.spectral_radius <= 1.0 + 1e-9

    @property
    def growth_rate(self) -> float:
        """Growth rate of the physical modes, ln ρ / Δt [1/s] (> 0: growing)."""
        return math.log(self.spectral_radius) / self.dt

    @property
    def frequency(self) -> float:
        """Frequency [Hz] of the least-damped physical mode (the multiplier of
        :attr:`growth_rate`), arg μ / (2π Δt) ≥ 0; NaN without a physical multiplier."""
        mu = self.multipliers[self.physical]
        if not mu.size:
            return math.nan
        z = mu[int(np.argmax(np.abs(mu)))]
        return abs(math.atan2(z.imag, z.real)) / (2 * math.pi * self.dt)

    @property
    def numerical_growth_rate(self) -> float:
        """ln ρ_numerical / Δt [1/s] of the numerical modes."""
        rho = self.numerical_spectral_radius
        return math.log(rho) / self.dt if rho > 0 else -math.inf

    @property
    def numerical_modes_barely_damped(self) -> bool:
        """Whether a numerical mode loses less than 0.1 % per step (|μ| > 0.999): it then
        shows as high-frequency noise, e.g. a sign-flipping control moment."""
        return self.numerical_spectral_radius > 0.999

    def __repr__(self) -> str:
        return (f"ClosedLoop(growth_rate={self.growth_rate:.4g} /s, stable={self.stable}, "
                f"numerical_growth_rate={self.numerical_growth_rate:.4g} /s, dt={self.dt:g} s)")


def closed_loop(pipe: Pipe, flow_speed: float, *, control: Control | None = None, dt: float | None = None,
                scheme: str | None = None, formulation: str | None = None, integrator: str | None = None,
                beta: float | None = None, gamma: float | None = None, rho_inf: float | None = None,
                model: str = "auto", n_modes: int | None = None) -> ClosedLoop:
    """Stability of a control setting, from the discrete-time map of one integrator step
    (3)–(9) with the control law (21) linearised about the straight state.

    Parameters
    ----------
    pipe : Pipe
        The pipe and its mesh.
    flow_speed : float
        Flow speed v ≥ 0 [m/s].
    control : Control or None, optional
        The control setting (its ``t_on`` and ``max_moment`` do not enter a linear
        analysis); None: the uncontrolled pipe.
    dt : float, optional
        Time step Δt [s] of the map.
    scheme, formulation, integrator : str, optional
        The numerics, as in :class:`pipeflow.Simulation`.
    beta, gamma, rho_inf : float, optional
        Newmark's β, γ and generalized-α's ρ∞, as in :class:`pipeflow.Simulation`.
    model : {"auto", "dense", "reduced"}, optional
        The map: the dense map of the mesh (up to 150 elements), or that of the reduced
        model on the ``n_modes`` slowest modes (:mod:`pipeflow.reduced`: the slowest
        closed-loop modes, O(n) in the mesh); ``"auto"`` (default): dense up to
        :data:`pipeflow.reduced.AUTO_DENSE_ELEMENTS` elements, reduced beyond.
    n_modes : int or None, optional
        m of the reduced model (default :data:`pipeflow.reduced.DEFAULT_MODES`).

    Returns
    -------
    ClosedLoop
        The multipliers, which are physical, and the continuous closed loop's eigenvalues
        (``model`` says which map).

    Notes
    -----
    Every numerical option left None takes its default from :class:`pipeflow.Simulation`
    (their one home), resolved and checked exactly as for a run.
    """
    from pipeflow.simulation import Simulation

    if control is not None and not isinstance(control, Control):
        raise _core.InvalidParameterError(f"`control` = {control!r} is invalid: expected a pipeflow.Control or None")
    given: dict[str, Any] = dict(dt=dt, scheme=scheme, formulation=formulation, integrator=integrator, beta=beta, gamma=gamma,
                 rho_inf=rho_inf)
    # the numerics resolved (and checked) exactly as a run's: one home for their defaults
    sim = Simulation(pipe, 0.0, 1.0 if dt is None else dt, **{k: v for k, v in given.items() if v is not None})
    kw = sim._core_kwargs(1)
    from pipeflow.reduced import reduced_plant, use_reduced

    if use_reduced(pipe, model):
        red = reduced_plant(pipe, flow_speed, [], sim.dt, control=control, n_modes=n_modes,
                            **{k: v for k, v in given.items() if v is not None and k != "dt"})
        mu, _, cont, physical = red.closed_loop
        return ClosedLoop(mu, physical, cont, sim.dt, "reduced")
    mu, _, cont, physical = _core.closed_loop(pipe._core_pipe, _speed(flow_speed), dt=sim.dt, formulation=kw["formulation"],
                                integrator=kw["integrator"], beta=kw["beta"], gamma=kw["gamma"],
                                rho_inf=kw["rho_inf"], control=None if control is None else control._core_control)
    return ClosedLoop(mu, physical, cont, sim.dt)
