"""Independent NumPy/SciPy reference implementation of Lin & Tsai (1997).

Y.-H. Lin and Y.-K. Tsai, "Non-linear active vibration control of a cantilever
pipe conveying fluid", Journal of Sound and Vibration (1997).

This module is written directly from the paper (sections 2, 3 and the Appendix)
and is used as the second, independent implementation against which the Rust
core of ``pipeflow`` is cross-checked.  It does not import or share code with
``crates/`` or ``python/``.  All quantities are SI.

Model (paper section 2 and Appendix)
------------------------------------
* Element DOFs ``(u1, w1, th1, u2, w2, th2)``; shape functions (A2)-(A3):
  ``N = [0, N1, N2, 0, N3, N4]`` (Hermite cubics) for ``w`` and
  ``U = [U1, 0, 0, U2, 0, 0]`` (linear) for ``u``.
* Pipe matrices (A4)-(A5): ``m_p = mu_p (int N^T N + int U^T U)``,
  ``k_p = EI int N_xx^T N_xx + EA int U_x^T U_x``.
* Fluid matrices (A6): ``m_f = mu_f (int N^T N + int U^T U)``,
  ``c_f = 2 mu_f v int N^T N_x - mu_f v [N^T N]_0^l``,
  ``k_f = mu_f v^2 int N^T N_xx - mu_f v^2 [N^T N_x]_0^l``; at the free end the
  outflow term is added back ("paper" formulation).  The "consistent"
  formulation drops all boundary terms and takes the fluid's inertia from the
  continuum: the fluid particle at s moves with r_t + v r_s, so its inertia
  force per length is -mu_f (r_tt + 2 v r_ts + v^2 r_ss), on *both*
  components of r = (x + u, w) in the element's frame.  The weak form on the
  element is c = 2 mu_f v (int N^T N_x + int U^T U_x) (the Coriolis term on w
  and on u) and k_f = mu_f v^2 (int N^T N_xx + int U^T U_xx), whose axial part
  is zero for the linear U.  All integrals use exact 5-point Gauss-Legendre
  quadrature.
* Large rotations by successive co-ordinate transformation (2a)-(2b):
  ``M = sum T_j^T m T_j`` etc., with ``T_j`` built from the current chord angle
  of element ``j``, and the fictitious loads (A7) ``R_f = sum T_j^T f_lj``.
  (A7) equals ``k_p d_rigid(theta)`` with
  ``d_rigid = (0, 0, th, l(1-cos th), l sin th, th)``.
* Time integration: Newmark method, eqs (3)-(9) (paper's alpha, delta are
  called ``beta``, ``gamma`` here).  Matrices and fictitious loads are lagged
  (evaluated at the geometry of time t), optionally corrected by
  ``iterations`` fixed-point passes.

Control (paper section 3)
-------------------------
Instantaneous optimal closed-loop control: state-space form (10)-(14),
cost (15), control law (21) ``F = -W^-1 H^T N3^T Q Y^{t+dt}``.  With
``Q = diag(Q* I, 0)`` and ``N3 = [K^-1; a7 a0 K^-1]`` this reduces to
``F^{t+dt} = -(Q*/w) H^T Khat^-T D^{t+dt} = -(Q*/w) Z^T D^{t+dt}`` with
``Z = Khat^-1 H`` (``H^T Khat^-T = (Khat^-1 H)^T``; Khat is non-symmetric for
v != 0, so ``(Khat^-T H)^T D`` would be wrong).  It is solved jointly with the
Newmark step, ``D^{t+dt} = D0 + Z F``, because ``D^{t+dt}`` depends on
``F^{t+dt}``: ``(I + (Q*/w) Z^T Z) F = -(Q*/w) Z^T D0``.
``control_law_literal`` evaluates (11), (13), (14), (21) literally with dense
inverses, for testing.

Notes on the printed equations
------------------------------
* (10)-(11) are correct as printed: with D''^t eliminated through (1),
  N1 Y^t + N2 R^t + N3 R^{t+dt} reproduces the Newmark step (6)-(8) to
  round-off for any (alpha, delta).  For alpha=1/4, delta=1/2 the factor
  a7 a3 - a6 is zero, so the M^-1 terms of A5-A7 vanish.
* (19) should read 2 W F - H^T N3^T p = 0 (printed as H, which does not
  conform); (21) is consistent with H^T.
* (2a): the first sum has T^T where T_j^T is meant.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = [
    "pipe_properties",
    "shape_functions",
    "element_matrices",
    "transformation_matrices",
    "global_matrices",
    "chord_angles",
    "element_global_displacements",
    "rigid_local_displacement",
    "fictitious_load_local",
    "fictitious_load",
    "newmark_constants",
    "actuator_matrix",
    "state_space_matrices",
    "control_law_literal",
    "simulate_reference",
    "energy",
]

_FORMULATIONS = ("paper", "consistent")


# --------------------------------------------------------------------------
# properties and element matrices
# --------------------------------------------------------------------------
def pipe_properties(E, L, D, t, rho_p, rho_f, inertia="exact"):
    """Cross-section and per-length properties of the pipe.

    A = pi/4 (D^2 - (D-2t)^2); I exact annulus pi/64 (D^4 - (D-2t)^4) or
    ``inertia="thin_wall"``: pi r_m^3 t with r_m = (D - t)/2.
    mu_p = rho_p A, mu_f = rho_f pi (D - 2t)^2 / 4.
    Returns a dict with A, I, EI, EA, mu_p, mu_f (plus the inputs E, L, D, t,
    rho_p, rho_f, Di, inertia for convenience).
    """
    Di = D - 2.0 * t
    if Di <= 0.0:
        raise ValueError("wall thickness too large: inner diameter <= 0")
    A = np.pi / 4.0 * (D**2 - Di**2)
    if inertia == "exact":
        I = np.pi / 64.0 * (D**4 - Di**4)
    elif inertia == "thin_wall":
        r_m = (D - t) / 2.0
        I = np.pi * r_m**3 * t
    else:
        raise ValueError(f"unknown inertia option {inertia!r}")
    return {
        "A": A,
        "I": I,
        "EI": E * I,
        "EA": E * A,
        "mu_p": rho_p * A,
        "mu_f": rho_f * np.pi * Di**2 / 4.0,
        "E": E,
        "L": L,
        "D": D,
        "t": t,
        "Di": Di,
        "rho_p": rho_p,
        "rho_f": rho_f,
        "inertia": inertia,
    }


def shape_functions(x, l):
    """Shape-function rows (A2)-(A3) at points ``x`` (array) of an element of length l.

    Returns N, N_x, N_xx, U, U_x, each of shape (len(x), 6).
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    s = x / l
    z = np.zeros_like(s)
    one = np.ones_like(s)
    N = np.stack([z, 1 - 3 * s**2 + 2 * s**3, x * (s - 1) ** 2,
                  z, 3 * s**2 - 2 * s**3, x * (s**2 - s)], axis=1)
    N_x = np.stack([z, (-6 * s + 6 * s**2) / l, 3 * s**2 - 4 * s + 1,
                    z, (6 * s - 6 * s**2) / l, 3 * s**2 - 2 * s], axis=1)
    N_xx = np.stack([z, (-6 + 12 * s) / l**2, (6 * s - 4) / l,
                     z, (6 - 12 * s) / l**2, (6 * s - 2) / l], axis=1)
    U = np.stack([1 - s, z, z, s, z, z], axis=1)
    U_x = np.stack([-one / l, z, z, one / l, z, z], axis=1)
    return N, N_x, N_xx, U, U_x


def element_matrices(l, EI, EA, mu_p, mu_f, v, formulation, kv_ratio=0.0, c_ext=0.0):
    """Local 6x6 element matrices (Appendix, (A4)-(A6)).

    Beyond the paper: Kelvin-Voigt damping kv_ratio = E*/E [s] gives the element
    damping (E*/E) k_p (stress E eps + E* d(eps)/dt on the bending and axial strain),
    and an external viscous drag c_ext [N s/m^2] acting on the absolute velocity in
    both directions gives c_ext * int(N^T N + U^T U).

    ``formulation="consistent"``: the continuum's Coriolis force -2 mu_f v r_ts acts on
    the axial velocity too, c = 2 mu_f v (int N^T N_x + int U^T U_x); its power on the
    whole pipe is -mu_f v |r_t(L)|^2 <= 0 (the momentum leaving with the flow).

    Returns dict with ``m``, ``c``, ``k_p``, ``k_f``, ``free_end_c`` and
    ``free_end_k`` (corrections added to the last element only).
    """
    if formulation not in _FORMULATIONS:
        raise ValueError(f"unknown formulation {formulation!r}")
    xi, wg = np.polynomial.legendre.leggauss(5)
    x = 0.5 * l * (xi + 1.0)
    wq = 0.5 * l * wg
    N, N_x, N_xx, U, U_x = shape_functions(x, l)

    def integ(a, b):
        return np.einsum("g,gi,gj->ij", wq, a, b)

    m = (mu_p + mu_f) * (integ(N, N) + integ(U, U))
    k_p = EI * integ(N_xx, N_xx) + EA * integ(U_x, U_x)
    c = 2.0 * mu_f * v * integ(N, N_x)
    k_f = mu_f * v**2 * integ(N, N_xx)
    free_end_c = np.zeros((6, 6))
    free_end_k = np.zeros((6, 6))
    if formulation == "paper":
        Ne, Nxe, _, _, _ = shape_functions(np.array([0.0, l]), l)
        NN_l = np.outer(Ne[1], Ne[1])
        NN_0 = np.outer(Ne[0], Ne[0])
        NNx_l = np.outer(Ne[1], Nxe[1])
        NNx_0 = np.outer(Ne[0], Nxe[0])
        c = c - mu_f * v * (NN_l - NN_0)
        k_f = k_f - mu_f * v**2 * (NNx_l - NNx_0)
        free_end_c = mu_f * v * NN_l
        free_end_k = mu_f * v**2 * NNx_l
    else:
        c = c + 2.0 * mu_f * v * integ(U, U_x)
    c = c + kv_ratio * k_p + c_ext * (integ(N, N) + integ(U, U))
    return {"m": m, "c": c, "k_p": k_p, "k_f": k_f,
            "free_end_c": free_end_c, "free_end_k": free_end_k}


def gravity_stiffness(props, n_el, g_axial, tip_mass=0.0):
    """Geometric stiffness of the weight of a straight vertical pipe,
    sum_j int T(x) N_x^T N_x dx with the axial force T(x) = g (mu (L - x) + M_tip)
    (g > 0 along the pipe from the clamp: hanging; g < 0 standing). Free DOFs."""
    L = props["L"]
    l = L / n_el
    mu = props["mu_p"] + props["mu_f"]
    xi, wg = np.polynomial.legendre.leggauss(5)
    xs = 0.5 * l * (xi + 1.0)
    wq = 0.5 * l * wg
    _, N_x, _, _, _ = shape_functions(xs, l)
    local = np.array([np.einsum("g,gi,gj->ij", wq * g_axial * (mu * (L - j * l - xs) + tip_mass), N_x, N_x)
                      for j in range(n_el)])
    return _assemble(local, n_el)


def add_tip_mass(M, tip_mass=0.0, tip_rotary_inertia=0.0):
    """M with a point mass on the tip node's u and w and a rotary inertia on its theta."""
    M = M.copy()
    M[-3, -3] += tip_mass
    M[-2, -2] += tip_mass
    M[-1, -1] += tip_rotary_inertia
    return M


# --------------------------------------------------------------------------
# assembly and kinematics
# --------------------------------------------------------------------------
def transformation_matrices(thetas):
    """Stack of T_j (eq. 2b) for the element angles ``thetas``: shape (n, 6, 6)."""
    th = np.asarray(thetas, dtype=float)
    c, s = np.cos(th), np.sin(th)
    T = np.zeros(th.shape + (6, 6))
    for o in (0, 3):
        T[..., o, o] = c
        T[..., o, o + 1] = s
        T[..., o + 1, o] = -s
        T[..., o + 1, o + 1] = c
        T[..., o + 2, o + 2] = 1.0
    return T


def _element_dofs(n_el):
    """(n_el, 6) indices into the full (root-included) DOF vector."""
    return 3 * np.arange(n_el)[:, None] + np.arange(6)[None, :]


def _assemble(local, n_el):
    """Scatter (n_el, 6, 6) element matrices; drop the clamped root DOFs."""
    idx = _element_dofs(n_el)
    full = np.zeros((3 * (n_el + 1), 3 * (n_el + 1)))
    np.add.at(full, (idx[:, :, None], idx[:, None, :]), local)
    return full[3:, 3:]


def _assemble_vec(local, n_el):
    idx = _element_dofs(n_el)
    full = np.zeros(3 * (n_el + 1))
    np.add.at(full, idx, local)
    return full[3:]


def _rotate(T, a):
    """T^T a T for a stack of T and a single or stacked 6x6 a."""
    return np.einsum("eki,...kl,elj->eij", T, a, T)


def _global_from_em(em, n_el, thetas):
    T = transformation_matrices(thetas)
    M = _assemble(_rotate(T, em["m"]), n_el)
    C = _assemble(_rotate(T, em["c"]), n_el)
    K = _assemble(_rotate(T, em["k_p"] + em["k_f"]), n_el)
    # free-end (outflow) corrections with the last element's T
    Tl = T[-1]
    C[-6:, -6:] += Tl.T @ em["free_end_c"] @ Tl
    K[-6:, -6:] += Tl.T @ em["free_end_k"] @ Tl
    return M, C, K


def _em(props, n_el, v, formulation, kv_ratio=0.0, c_ext=0.0):
    l = props["L"] / n_el
    return element_matrices(l, props["EI"], props["EA"], props["mu_p"],
                            props["mu_f"], v, formulation, kv_ratio, c_ext)


def global_matrices(props, n_el, v, formulation="paper", thetas=None):
    """Assembled free-DOF (M, C, K), eq. (2a), each element rotated by T_j.

    ``thetas`` (n_el,) are the element chord angles; None means straight pipe.
    Free DOFs are (u, w, theta) of nodes 1..n_el (root node 0 clamped).
    """
    if thetas is None:
        thetas = np.zeros(n_el)
    thetas = np.asarray(thetas, dtype=float)
    if thetas.shape != (n_el,):
        raise ValueError("thetas must have shape (n_el,)")
    return _global_from_em(_em(props, n_el, v, formulation), n_el, thetas)


def global_matrices_with(props, n_el, v, formulation, g_axial=0.0, kv_ratio=0.0, c_ext=0.0,
                         tip_mass=0.0, tip_rotary_inertia=0.0):
    """Straight-pipe (M, C, K) with the additions beyond the paper: the weight's
    geometric stiffness (:func:`gravity_stiffness`), damping (:func:`element_matrices`)
    and a tip mass (:func:`add_tip_mass`)."""
    M, C, K = _global_from_em(_em(props, n_el, v, formulation, kv_ratio, c_ext), n_el, np.zeros(n_el))
    return (add_tip_mass(M, tip_mass, tip_rotary_inertia), C,
            K + gravity_stiffness(props, n_el, g_axial, tip_mass))


def _full_displacements(D):
    return np.concatenate([np.zeros(3), np.asarray(D, dtype=float)])


def chord_angles(props, n_el, D):
    """Chord angle of every element from the deformed node positions.

    Node k starts at (k l, 0) and moves by (u_k, w_k); the root is fixed.
    """
    l = props["L"] / n_el
    Df = _full_displacements(D).reshape(n_el + 1, 3)
    X = l * np.arange(n_el + 1) + Df[:, 0]
    Z = Df[:, 1]
    return np.arctan2(np.diff(Z), np.diff(X))


def element_global_displacements(D, n_el):
    """(n_el, 6) global DOFs of each element, including the clamped root zeros."""
    return _full_displacements(D)[_element_dofs(n_el)]


def rigid_local_displacement(thetas, l):
    """d_rigid(theta) = (0, 0, th, l(1-cos th), l sin th, th) for each theta: (n, 6)."""
    th = np.atleast_1d(np.asarray(thetas, dtype=float))
    z = np.zeros_like(th)
    return np.stack([z, z, th, l * (1 - np.cos(th)), l * np.sin(th), th], axis=1)


def fictitious_load_local(thetas, l, EI, EA):
    """Element fictitious load vectors (A7), shape (n, 6)."""
    th = np.atleast_1d(np.asarray(thetas, dtype=float))
    a = EA * (1 - np.cos(th))
    b = th - np.sin(th)
    return np.stack([-a, 12 * EI / l**2 * b, 6 * EI / l * b,
                     a, -12 * EI / l**2 * b, 6 * EI / l * b], axis=1)


def _fictitious_from_thetas(props, n_el, em, thetas, formulation):
    l = props["L"] / n_el
    f = fictitious_load_local(thetas, l, props["EI"], props["EA"])
    if formulation == "consistent":
        f = f + rigid_local_displacement(thetas, l) @ em["k_f"].T
    T = transformation_matrices(thetas)
    return _assemble_vec(np.einsum("eki,ek->ei", T, f), n_el)


def fictitious_load(props, n_el, v, D, formulation):
    """Assembled fictitious load R_f = sum T_j^T f_lj (eq. 2a, A7) on free DOFs.

    For ``formulation="consistent"`` f_lj = (A7) + k_f d_rigid(theta_j).
    """
    if formulation not in _FORMULATIONS:
        raise ValueError(f"unknown formulation {formulation!r}")
    em = _em(props, n_el, v, formulation)
    return _fictitious_from_thetas(props, n_el, em, chord_angles(props, n_el, D),
                                   formulation)


# --------------------------------------------------------------------------
# Newmark and control
# --------------------------------------------------------------------------
def newmark_constants(dt, beta=0.25, gamma=0.5):
    """Integration constants a0..a7 of eqs (5) and (9) (alpha=beta, delta=gamma)."""
    a0 = 1.0 / (beta * dt**2)
    a1 = gamma / (beta * dt)
    a2 = 1.0 / (beta * dt)
    a3 = 1.0 / (2.0 * beta) - 1.0
    a4 = gamma / beta - 1.0
    a5 = dt / 2.0 * (gamma / beta - 2.0)
    a6 = dt * (1.0 - gamma)
    a7 = gamma * dt
    return a0, a1, a2, a3, a4, a5, a6, a7


def actuator_matrix(n_el, actuators):
    """H (n_dof x r): 1 at the theta DOF of each actuator node (1..n_el)."""
    acts = [] if actuators is None else list(actuators)
    H = np.zeros((3 * n_el, len(acts)))
    for i, node in enumerate(acts):
        node = int(node)
        if not 1 <= node <= n_el:
            raise ValueError(f"actuator node {node} outside 1..{n_el}")
        H[3 * (node - 1) + 2, i] = 1.0
    return H


def state_space_matrices(M, C, K, beta, gamma, dt):
    """A1..A8 of eq. (11) and N1, N2, N3 of eq. (14), with dense inverses."""
    a0, a1, a2, a3, a4, a5, a6, a7 = newmark_constants(dt, beta, gamma)
    n = M.shape[0]
    I = np.eye(n)
    Minv = np.linalg.inv(M)
    Kh = K + a0 * M + a1 * C
    Khinv = np.linalg.inv(Kh)
    A1 = Khinv @ (a0 * M - a3 * K + a1 * C - a5 * C @ Minv @ K)
    A2 = Khinv @ (a2 * M - a3 * C + a4 * C - a5 * C @ Minv @ C)
    A3 = Khinv @ (a3 * I + a5 * C @ Minv)
    A4 = Khinv
    A5 = (a7 * a3 - a6) * Minv @ K + a7 * a0 * A1 - a7 * a0 * I
    A6 = I + (a7 * a3 - a6) * Minv @ C + a7 * a0 * A2 - a7 * a2 * I
    A7 = (a6 - a7 * a3) * Minv + a7 * a0 * A3
    A8 = a7 * a0 * A4
    N1 = np.block([[A1, A2], [A5, A6]])
    N2 = np.vstack([A3, A7])
    N3 = np.vstack([A4, A8])
    return {"A1": A1, "A2": A2, "A3": A3, "A4": A4, "A5": A5, "A6": A6,
            "A7": A7, "A8": A8, "N1": N1, "N2": N2, "N3": N3}


def control_law_literal(M, C, K, H, q_star, w, D_t, V_t, A_t, Rf_t, Rf_next,
                        F_t, beta, gamma, dt):
    """Control force F^{t+dt} from (11), (13), (14), (21) evaluated literally.

    Y^{t+dt} = N1 Y^t + N2 (H F^t + Rf^t) + N3 (H F^{t+dt} + Rf^{t+dt})  (13)
    F^{t+dt} = -W^-1 H^T N3^T Q Y^{t+dt}                                (21)
    with Q = diag(q_star I, 0), W = w I; F^{t+dt} appears on both sides and
    is obtained from the linear system (I + P N3 H) F = -P Y0,
    P = W^-1 H^T N3^T Q.

    ``A_t`` (the acceleration at t) does not enter (13): A3/A7 contain M^-1,
    which eliminates it through eq. (1), so the result matches the direct
    Newmark step only if M A_t + C V_t + K D_t = H F_t + Rf_t.  It is accepted
    for signature parity with the direct step and is otherwise unused.
    """
    del A_t  # eliminated through eq. (1); see docstring
    n = M.shape[0]
    H = np.asarray(H, dtype=float).reshape(n, -1)
    r = H.shape[1]
    ss = state_space_matrices(M, C, K, beta, gamma, dt)
    N1, N2, N3 = ss["N1"], ss["N2"], ss["N3"]
    Y_t = np.concatenate([D_t, V_t])
    F_t = np.asarray(F_t, dtype=float).reshape(r)
    Q = np.zeros((2 * n, 2 * n))
    Q[:n, :n] = q_star * np.eye(n)
    Winv = np.eye(r) / w
    Y0 = N1 @ Y_t + N2 @ (H @ F_t + Rf_t) + N3 @ Rf_next
    P = Winv @ H.T @ N3.T @ Q
    return np.linalg.solve(np.eye(r) + P @ N3 @ H, -P @ Y0)


def _root_w_mass_coupling(em, thetas):
    """Column of the full (root-included) mass matrix at the root's w DOF, free rows.

    Only element 1 couples the root to the free DOFs: the rows of its node 2
    (free DOFs 0..2) of T_1^T m T_1, column of its local DOF w1.
    """
    T1 = transformation_matrices(np.asarray(thetas, dtype=float)[:1])[0]
    m1 = T1.T @ em["m"] @ T1
    n_el = len(thetas)
    col = np.zeros(3 * n_el)
    col[0:3] = m1[3:6, 1]
    return col


def _base_load(M, ag, m_root_w):
    """Free-DOF part of -M_full r a_g, r = 1 at every node's w DOF, root included.

    M_full is the assembled mass with the root node's rows and columns; the root
    moves with the base, so its coupling column ``m_root_w`` = M_fc r_c is added
    to M r restricted to the free DOFs.
    """
    if ag == 0.0:
        return np.zeros(M.shape[0])
    r = np.zeros(M.shape[0])
    r[1::3] = 1.0
    return -ag * (M @ r + m_root_w)


def simulate_reference(E, L, D, t, rho_p, rho_f, n_el, v, D0, dt, n_steps,
                       formulation="paper", iterations=0, beta=0.25, gamma=0.5,
                       actuators=None, q_star=None, w=None,
                       law="instantaneous", t_on=0.0, base_acceleration=None,
                       inertia="exact", g_axial=0.0, kv_ratio=0.0, c_ext=0.0,
                       tip_mass=0.0, tip_rotary_inertia=0.0):
    """Newmark time integration of the fictitious-load model with control.

    ``D0``: initial displacement on free DOFs (n_dof = 3 n_el), velocity zero.
    ``base_acceleration``: None, a callable a_g(t) or an array of n_steps+1
    samples a_g(t_k) [m/s^2] (transverse).
    ``actuators``: node indices 1..n_el with a control moment on the theta DOF;
    control is active if actuators is non-empty (then q_star is required, w
    defaults to 1).  ``law``: "instantaneous" (eq. 21 solved jointly with the
    step) or "lagged" (uses D^t).  Control is zero for t+dt < t_on.
    The cost J^k = q_star D.D + w F.F uses q_star=1, w=1 when they are None.

    Beyond the paper: ``g_axial`` [m/s^2] is gravity along the undeformed pipe
    (clamp to tip; the weight is a dead load -M_full r_g with r_g = -g_axial on
    every node's u DOF, root included, so it follows the rotated element masses);
    ``kv_ratio``, ``c_ext`` damping as in :func:`element_matrices`; ``tip_mass``,
    ``tip_rotary_inertia`` at the tip node (:func:`add_tip_mass`).

    Returns dict t, D, V, A, F, cost_history, cost (= sum_{k=1..N} J^k) and
    passes (n_steps,): corrector passes used at each step (0 when
    iterations=0).
    """
    if formulation not in _FORMULATIONS:
        raise ValueError(f"unknown formulation {formulation!r}")
    if law not in ("instantaneous", "lagged"):
        raise ValueError(f"unknown law {law!r}")
    props = pipe_properties(E, L, D, t, rho_p, rho_f, inertia=inertia)
    n_dof = 3 * n_el
    em = _em(props, n_el, v, formulation, kv_ratio, c_ext)
    a0, a1, a2, a3, a4, a5, a6, a7 = newmark_constants(dt, beta, gamma)

    H = actuator_matrix(n_el, actuators)
    r = H.shape[1]
    controlled = r > 0
    if controlled and q_star is None:
        raise ValueError("q_star is required when actuators are given")
    w_ = 1.0 if w is None else float(w)
    q_ = 1.0 if q_star is None else float(q_star)
    g = q_ / w_  # Q*/w

    times = dt * np.arange(n_steps + 1)
    if base_acceleration is None:
        ag = np.zeros(n_steps + 1)
    elif callable(base_acceleration):
        ag = np.array([float(base_acceleration(tk)) for tk in times])
    else:
        ag = np.asarray(base_acceleration, dtype=float)
        if ag.shape != (n_steps + 1,):
            raise ValueError("base_acceleration array must have n_steps+1 samples")

    Dh = np.zeros((n_steps + 1, n_dof))
    Vh = np.zeros((n_steps + 1, n_dof))
    Ah = np.zeros((n_steps + 1, n_dof))
    Fh = np.zeros((n_steps + 1, r))
    Jh = np.zeros(n_steps + 1)
    passes = np.zeros(n_steps, dtype=int)

    def geometry(Dvec):
        th = chord_angles(props, n_el, Dvec)
        M, C, K = _global_from_em(em, n_el, th)
        M = add_tip_mass(M, tip_mass, tip_rotary_inertia)
        Rf = _fictitious_from_thetas(props, n_el, em, th, formulation)
        if g_axial != 0.0:
            # the weight: -M_full r_g, r_g = -g_axial on every u (root coupling included)
            r = np.zeros(n_dof)
            r[0::3] = -g_axial
            T1 = transformation_matrices(np.asarray(th, dtype=float)[:1])[0]
            root = np.zeros(n_dof)
            root[0:3] = (T1.T @ em["m"] @ T1)[3:6, 0] * (-g_axial)
            Rf = Rf - (M @ r + root)
        return M, C, K, Rf, _root_w_mass_coupling(em, th)

    Dc = np.asarray(D0, dtype=float).reshape(n_dof).copy()
    Vc = np.zeros(n_dof)
    M, C, K, Rf, Mc = geometry(Dc)
    R0 = Rf + _base_load(M, ag[0], Mc)
    Ac = np.linalg.solve(M, R0 - C @ Vc - K @ Dc)
    Dh[0], Vh[0], Ah[0] = Dc, Vc, Ac
    Jh[0] = q_ * Dc @ Dc
    tol = 1e-10 * L

    for k in range(n_steps):
        t_next = times[k + 1]
        active = controlled and t_next >= t_on
        hist_m = a0 * Dc + a2 * Vc + a3 * Ac
        hist_c = a1 * Dc + a4 * Vc + a5 * Ac

        def solve(M, C, K, Rf, Mc):
            Kh = K + a0 * M + a1 * C
            lu = sla.lu_factor(Kh)
            Rhat0 = Rf + _base_load(M, ag[k + 1], Mc) + M @ hist_m + C @ hist_c
            Dn0 = sla.lu_solve(lu, Rhat0)
            if not active:
                return Dn0, np.zeros(r)
            # (21): F = -(Q*/w) H^T Khat^-T D = -(Q*/w) Z^T D with Z = Khat^-1 H
            # (note H^T Khat^-T = (Khat^-1 H)^T; Khat is not symmetric for v != 0)
            Z = sla.lu_solve(lu, H)
            if law == "lagged":
                F = -g * (Z.T @ Dc)
            else:
                # D = Dn0 + Z F  and  F = -g Z^T D  solved jointly
                F = np.linalg.solve(np.eye(r) + g * (Z.T @ Z), -g * (Z.T @ Dn0))
            return Dn0 + Z @ F, F

        Dn, F = solve(M, C, K, Rf, Mc)
        for _ in range(iterations):
            Dprev = Dn
            Dn, F = solve(*geometry(Dn))
            passes[k] += 1
            if np.max(np.abs(Dn - Dprev)) <= tol:
                break

        An = a0 * (Dn - Dc) - a2 * Vc - a3 * Ac
        Vn = Vc + a6 * Ac + a7 * An
        Dc, Vc, Ac = Dn, Vn, An
        Dh[k + 1], Vh[k + 1], Ah[k + 1], Fh[k + 1] = Dc, Vc, Ac, F
        Jh[k + 1] = q_ * Dc @ Dc + w_ * F @ F
        if k + 1 < n_steps:
            M, C, K, Rf, Mc = geometry(Dc)

    return {"t": times, "D": Dh, "V": Vh, "A": Ah, "F": Fh,
            "cost_history": Jh, "cost": float(Jh[1:].sum()),
            "passes": passes}


def energy(props, n_el, D, V, M):
    """E = 1/2 V^T M V + sum_j 1/2 d_def^T k_p d_def, d_def = T_j D_j - d_rigid."""
    l = props["L"] / n_el
    em = element_matrices(l, props["EI"], props["EA"], props["mu_p"],
                          props["mu_f"], 0.0, "consistent")
    th = chord_angles(props, n_el, D)
    T = transformation_matrices(th)
    d_def = (np.einsum("eij,ej->ei", T, element_global_displacements(D, n_el))
             - rigid_local_displacement(th, l))
    strain = 0.5 * np.einsum("ei,ij,ej->", d_def, em["k_p"], d_def)
    V = np.asarray(V, dtype=float)
    return float(0.5 * V @ M @ V + strain)
