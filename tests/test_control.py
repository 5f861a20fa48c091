"""Verification of the instantaneous optimal closed-loop control: the law (21) against its literal form,
actuator mapping, bad input, switch-on, saturation, the lagged law and the closed-loop map.

Lin & Tsai (1997) §3. The paper-figure claims of §4 are in ``test_paper.py``.

What is checked here, against the independent NumPy reference ``tests/reference/numpy_pipe.py``
(written from the paper, sharing no code with ``crates/`` or ``python/``) or against the
definitions of the paper:

1. The reduced law F = −(Q*/w) Hᵀ K̂⁻ᵀ D^{t+Δt}, solved jointly with the Newmark step in the
   Rust core, equals (21) F = −W⁻¹ Hᵀ N3ᵀ Q Y^{t+Δt} evaluated literally, with A1 … A8 of
   (11) and N1, N2, N3 of (14) built in full with dense inverses, on a random deformed
   state; the state Y^{t+Δt} of (13) equals the Rust step too.
2. The cost (15) recomputed from the result equals ``cost_history``; ``cost`` = Σ_{k≥1} J^k.
3. Actuator mapping (θ DOF of node round(x/L·n)) and bad input.
4. ``t_on``: exact uncontrolled trajectory before switch-on; a limit cycle is suppressed.
5. ``max_moment`` saturation.
6. The lagged law, literally.
7. The linearised closed-loop analysis agrees with time simulations (decay versus growth and
   growth rates), including that very large weights and a tip moment destabilise.
8. The controlled result depends on Δt at a fixed Q*/W.

Measured when written (v = 22 m/s, Δt = 1e-3 s, 10 elements): literal-law relative errors
of F, D^{t+Δt}, Ḋ^{t+Δt} ≤ 4.2e-13 (≤ 8.2e-13 with other seeds). The literal form carries
M⁻¹ and K̂⁻¹ as dense inverses (cond(K̂) ≈ 2.0e5, cond(M) ≈ 1.7e5), so ~1e-12 is round-off
at that conditioning (ε·cond ≈ 4e-11); tolerance 1e-10. Lagged law ≤ 3e-15.
Closed loop at 22 m/s, Δt = 1e-3 s (growth rate ln ρ/Δt vs the simulated tip envelope):
uncontrolled 2.915 vs 2.912 /s; x/L = 0.5: Q*/W = 1 … 10 stable, 20: 0.316 vs 0.315,
50: 12.169 vs 12.170, 100: 16.81 vs 16.81 /s; Q*/W = 6: x/L = 0.2, 0.4, 0.9 stable,
0.7: 0.384 vs 0.384, 1.0: 8.259 vs 8.229 /s.

``ClosedLoop`` works on the bending DOFs: the axial modes are undamped, decoupled and kept
exactly on the unit circle by the Newmark map, so they are left out and
``growth_rate`` = ln ρ(Φ)/Δt is the rate of the bending motion.

Run with ``pytest -s`` to see the measured numbers.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import pipeflow as pf  # noqa: E402
from pipeflow import _core  # noqa: E402
from reference import numpy_pipe as ref  # noqa: E402

#: The paper's lagged scheme gains energy at its step on a limit cycle (uncontrolled): the
#: diagnostics warn (pipeflow.results.ENERGY_IMBALANCE_LIMIT); tests of other properties of such runs
#: leave that warning out.
ENERGY_DRIFT = "ignore:.*the work–energy balance is off:pipeflow.NumericalWarning"


V = 22.0
DT = 1e-3
BETA, GAMMA = 0.25, 0.5
LITERAL_RTOL = 1e-10


@pytest.fixture(scope="module")
def pipe() -> pf.Pipe:
    return pf.Pipe.lin_tsai_1997()


def _props(p: pf.Pipe) -> dict:
    return ref.pipe_properties(p.youngs_modulus, p.length, p.outer_diameter, p.wall_thickness, p.pipe_density,
                               p.fluid_density, inertia=p.inertia)


def _random_state(p: pf.Pipe, seed: int = 20240604) -> np.ndarray:
    """A random deformed state over the free DOFs (u, w, θ of nodes 1..n): entries ~ 1e-2 m / rad."""
    rng = np.random.default_rng(seed)
    return 1e-2 * rng.standard_normal(3 * p.n_elements)


def _reference_state(p: pf.Pipe, D0: np.ndarray, v: float = V):
    """M, C, K at the chord angles of D0, R_f(θ⁰), and D̈⁰ from (1) with Ḋ⁰ = 0, F⁰ = 0."""
    props = _props(p)
    n = p.n_elements
    th = ref.chord_angles(props, n, D0)
    M, C, K = ref.global_matrices(props, n, v, "paper", th)
    Rf = ref.fictitious_load(props, n, v, D0, "paper")
    A0 = np.linalg.solve(M, Rf - K @ D0)
    return M, C, K, Rf, A0


def _H(p: pf.Pipe, positions) -> np.ndarray:
    n = p.n_elements
    return ref.actuator_matrix(n, [round(x * n) for x in positions])


def _one_rust_step(p: pf.Pipe, D0: np.ndarray, v: float = V, dt: float = DT, **control) -> _core.Stepper:
    """One step of the Rust stepper from the flat start shape D0 (nodes 1 … n)."""
    d0 = np.vstack([np.zeros((1, 3)), np.asarray(D0).reshape(-1, 3)])
    ctl = pf.Control(**control, weighting="nodal") if control else None
    s = _core.Stepper(pf.Simulation(p, v, dt, dt=dt, initial_displacement=d0, control=ctl, scheme="paper")._core)
    s.step()
    return s


def _rel(a, b) -> float:
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / np.abs(b).max())


def _literal_step(p, D0, positions, q_star, w, dt=DT, v=V):
    """F^{t+Δt} by (21) literally and Y^{t+Δt} by (13), both with the full N1, N2, N3."""
    M, C, K, Rf, A0 = _reference_state(p, D0, v)
    n = D0.size
    H = _H(p, positions)
    zeros_r = np.zeros(H.shape[1])
    V0 = np.zeros(n)  # the Rust stepper starts at rest
    # R_f is lagged (R_f^{t+Δt} taken at θᵗ), F⁰ = 0
    F = ref.control_law_literal(M, C, K, H, q_star, w, D0, V0, A0, Rf, Rf, zeros_r, BETA, GAMMA, dt)
    ss = ref.state_space_matrices(M, C, K, BETA, GAMMA, dt)
    Y = ss["N1"] @ np.concatenate([D0, V0]) + ss["N2"] @ Rf + ss["N3"] @ (H @ F + Rf)
    return F, Y, (M, C, K, Rf, H)


# ---------------------------------------------------------------------------------------
# 1. reduced law == (21) literally
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("positions", [[0.5], [0.3, 0.8], [1.0]], ids=["r1-mid", "r2", "r1-tip"])
@pytest.mark.parametrize("q_over_w,w", [(1.0, 1.0), (6.0, 1.0), (6.0, 2.5)], ids=["q1w1", "q6w1", "q6w2.5"])
def test_reduced_law_equals_literal_21(pipe, positions, q_over_w, w):
    D0 = _random_state(pipe)
    s = _one_rust_step(pipe, D0, actuators=positions, q_over_w=q_over_w, w=w)
    F_lit, Y_lit, (M, C, K, _, _) = _literal_step(pipe, D0, positions, q_over_w * w, w)
    F = s.control_input
    assert F.shape == (len(positions),)
    assert np.all(np.abs(F_lit) > 1e-4)  # a non-trivial control moment
    a0, a1 = ref.newmark_constants(DT, BETA, GAMMA)[:2]
    cond = np.linalg.cond(K + a0 * M + a1 * C)
    err_f = _rel(F, F_lit)
    err_d = _rel(s.displacement, Y_lit[: D0.size])
    err_v = _rel(s.velocity, Y_lit[D0.size:])
    print(f"\n[literal 21] x/L={positions} Q*/W={q_over_w} w={w}: F={F}, rel err F {err_f:.2e}, "
          f"D {err_d:.2e}, Ḋ {err_v:.2e}, cond(K̂)={cond:.2e}")
    # machine precision relative to the conditioning of the dense inverses in (11)
    assert err_f <= LITERAL_RTOL, (err_f, F, F_lit)
    assert err_d <= LITERAL_RTOL, err_d
    assert err_v <= LITERAL_RTOL, err_v


def test_joint_solve_is_needed(pipe):
    """The literal check discriminates: F = −κ Zᵀ D₀ with the uncontrolled D₀ (F and D not
    solved together) is off by κ ZᵀZ ≈ 6 % at Q*/W = 6, x/L = 0.5 (70 % at x/L = 1)."""
    D0 = _random_state(pipe)
    for x, low in ((0.5, 0.03), (1.0, 0.3)):
        F_lit, _, (M, C, K, Rf, H) = _literal_step(pipe, D0, [x], 6.0, 1.0)
        a0, a1 = ref.newmark_constants(DT, BETA, GAMMA)[:2]
        Kh = K + a0 * M + a1 * C
        ss = ref.state_space_matrices(M, C, K, BETA, GAMMA, DT)
        D_unc = (ss["N1"] @ np.concatenate([D0, np.zeros_like(D0)]) + ss["N2"] @ Rf + ss["N3"] @ Rf)[: D0.size]
        F_explicit = -6.0 * np.linalg.solve(Kh, H).T @ D_unc
        assert _rel(F_explicit, F_lit) > low


def test_literal_law_depends_only_on_ratio(pipe):
    """F depends on Q* and W only through Q*/W (W = w I): w = 1 and w = 2.5 at Q*/W = 6 agree."""
    D0 = _random_state(pipe)
    f1 = _one_rust_step(pipe, D0, actuators=[0.5], q_over_w=6.0, w=1.0).control_input
    f2 = _one_rust_step(pipe, D0, actuators=[0.5], q_over_w=6.0, w=2.5).control_input
    assert _rel(f2, f1) <= 1e-14


def test_literal_law_other_mesh(pipe):
    """20 elements, x/L = 0.55 is node 11: the literal law with H at node 11's θ agrees."""
    p = pipe.replace(n_elements=20)
    D0 = _random_state(p, seed=7)
    s = _one_rust_step(p, D0, actuators=[0.55, 0.3], q_over_w=6.0)
    F_lit, Y_lit, _ = _literal_step(p, D0, [0.55, 0.3], 6.0, 1.0)
    H = _H(p, [0.55, 0.3])
    assert H[3 * 10 + 2, 0] == 1.0 and H[3 * 5 + 2, 1] == 1.0  # nodes 11 and 6, θ DOF
    assert _rel(s.control_input, F_lit) <= LITERAL_RTOL
    assert _rel(s.displacement, Y_lit[: D0.size]) <= LITERAL_RTOL


# ---------------------------------------------------------------------------------------
# 2. cost (15)
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("positions,q_over_w,w", [([0.5], 6.0, 2.5), ([0.4, 1.0], 1.0, 0.3)])
def test_cost_history(pipe, positions, q_over_w, w):
    r = pf.simulate(pipe, V, 0.9, control=pf.Control(actuators=positions, q_over_w=q_over_w, w=w, weighting="nodal"), scheme="paper")
    n = r.t.size
    q_star = q_over_w * w
    D = r.displacement[:, 1:, :].reshape(n, -1)  # free DOFs: nodes 1..n, (u, w, θ)
    F = r.control_input
    assert F.shape == (n, len(positions))
    assert np.all(r.displacement[:, 0, :] == 0.0)  # the clamped root
    J = q_star * np.sum(D**2, axis=1) + w * np.sum(F**2, axis=1)
    assert r.cost_history.shape == (n,)
    assert np.abs(r.cost_history - J).max() <= 1e-12 * np.abs(J).max()
    # (15) literally, J = Yᵀ Q Y + Fᵀ W F over the state Y = (D, Ḋ), with the paper's weights
    # Q = diag(Q* I, 0) and W = w I (§4): the velocities are in the state and carry no weight
    Dv = r.velocity[:, 1:, :].reshape(n, -1)
    Y = np.hstack([D, Dv])
    Q = np.diag(np.r_[np.full(D.shape[1], q_star), np.zeros(Dv.shape[1])])
    W = w * np.eye(len(positions))
    J15 = np.einsum("ki,ij,kj->k", Y, Q, Y) + np.einsum("ki,ij,kj->k", F, W, F)
    np.testing.assert_allclose(r.cost_history, J15, rtol=1e-12, atol=0)
    assert np.max(q_star * np.sum(Dv**2, axis=1) / J15) > 1.0  # a weight on Ḋ would have shown
    assert isinstance(r.cost, float)
    assert r.cost == pytest.approx(float(np.sum(r.cost_history[1:])), rel=1e-14)
    assert np.all(F[0] == 0.0)
    assert r.cost_history[0] == pytest.approx(q_star * float(D[0] @ D[0]), rel=1e-14)
    assert np.abs(F[1:]).max() > 0


# ---------------------------------------------------------------------------------------
# 3. actuator mapping and bad input
# ---------------------------------------------------------------------------------------
def test_actuator_location_changes_response(pipe):
    r5 = pf.simulate(pipe, V, 0.3, control=pf.Control(actuators=[0.5], q_over_w=6.0, weighting="nodal"), scheme="paper")
    # the tip actuator at Q*/W = 6 destabilises the pipe (see the closed-loop tests) and the
    # paper's scheme resolves that motion badly at Δt = 1 ms: the run says so
    with pytest.warns(pf.NumericalWarning, match="axial strain energy"):
        r10 = pf.simulate(pipe, V, 0.3, control=pf.Control(actuators=[1.0], q_over_w=6.0, weighting="nodal"), scheme="paper")
    assert not np.allclose(r5.tip_displacement, r10.tip_displacement, rtol=1e-3, atol=1e-6)
    assert not np.allclose(r5.control_input, r10.control_input, rtol=1e-3, atol=1e-6)
    r2 = pf.simulate(pipe, V, 0.3, control=pf.Control(actuators=[0.5, 1.0], q_over_w=6.0, weighting="nodal"), scheme="paper")
    assert r2.control_input.shape == (r2.t.size, 2)
    assert np.all(np.abs(r2.control_input[1:]).max(axis=0) > 0)


def test_actuator_float_positions_map_to_nodes(pipe):
    """x/L = 0.3 and 0.7 (0.3·10 = 3.0000000000000004, 0.7·10 = 7.000000000000001) are nodes 3 and 7."""
    D0 = _random_state(pipe, seed=3)
    s = _one_rust_step(pipe, D0, actuators=[0.3, 0.7], q_over_w=2.0)
    F_lit, _, _ = _literal_step(pipe, D0, [0.3, 0.7], 2.0, 1.0)
    assert _rel(s.control_input, F_lit) <= LITERAL_RTOL


def _raises_naming(name, fn, *also):
    with pytest.raises(ValueError) as ei:
        fn()
    msg = str(ei.value)
    assert f"`{name}`" in msg, msg
    for s in also:
        assert s in msg, msg
    return msg


def test_actuator_not_on_node(pipe):
    c = pf.Control(actuators=[0.55], weighting="nodal")
    for fn in (lambda: pf.simulate(pipe, V, 0.01, control=c, scheme="paper"),
               lambda: pf.closed_loop(pipe, V, control=c, scheme="paper"),
               lambda: pf.Stepper(pf.Simulation(pipe, V, DT, control=c, scheme="paper"))):
        _raises_naming("actuators", fn, "0.55", "0.5", "0.6")


@pytest.mark.parametrize("bad", [[0.5, 0.5], [], [0.0], [1.2], [float("nan")], [-0.1], [float("inf")]],
                         ids=["duplicate", "empty", "zero", "1.2", "nan", "negative", "inf"])
def test_bad_actuators(bad):
    _raises_naming("actuators", lambda: pf.Control(actuators=bad, weighting="nodal"))


def test_actuators_duplicate_after_rounding(pipe):
    c = pf.Control(actuators=[0.5, 0.5 + 1e-12], weighting="nodal")  # distinct floats, same node
    _raises_naming("actuators", lambda: pf.simulate(pipe, V, 0.01, control=c, scheme="paper"))


@pytest.mark.parametrize("name,bad", [("q_over_w", -1.0), ("q_over_w", float("nan")), ("q_over_w", float("inf")),
                                      ("w", 0.0), ("w", -2.0), ("w", float("nan")), ("w", float("inf"))])
def test_bad_weights(name, bad):
    _raises_naming(name, lambda: pf.Control(actuators=[0.5], **{name: bad}, weighting="nodal"))


def test_zero_weight_is_uncontrolled(pipe):
    r0 = pf.simulate(pipe, V, 0.2, scheme="paper")
    rq = pf.simulate(pipe, V, 0.2, control=pf.Control(actuators=[0.5], q_over_w=0.0, weighting="nodal"), scheme="paper")
    assert np.array_equal(r0.displacement, rq.displacement)
    assert np.all(rq.control_input == 0.0)


# ---------------------------------------------------------------------------------------
# 4. t_on
# ---------------------------------------------------------------------------------------
@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_t_on_exact_before_switch(pipe):
    t_on = 0.5
    k_on = round(t_on / DT)  # the first controlled sample is the step landing at t_on
    r0 = pf.simulate(pipe, V, 0.8, scheme="paper")
    r1 = pf.simulate(pipe, V, 0.8, control=pf.Control(actuators=[0.5], q_over_w=6.0, t_on=t_on, weighting="nodal"), scheme="paper")
    assert np.all(r1.control_input[:k_on] == 0.0)
    assert np.array_equal(r1.displacement[:k_on], r0.displacement[:k_on])
    assert np.array_equal(r1.velocity[:k_on], r0.velocity[:k_on])
    assert r1.control_input[k_on, 0] != 0.0
    assert not np.array_equal(r1.displacement[k_on], r0.displacement[k_on])
    np.testing.assert_allclose(r1.t, DT * np.arange(r1.t.size), rtol=0, atol=1e-12)


def test_t_on_suppresses_limit_cycle(pipe):
    r = pf.simulate(pipe, V, 3.0, control=pf.Control(actuators=[0.5], q_over_w=6.0, t_on=1.5, weighting="nodal"), scheme="paper")
    k = np.arange(r.t.size)
    w = r.tip_displacement
    before = np.abs(w[(k >= 1000) & (k < 1500)]).max()  # the established limit cycle, 1.0–1.5 s
    early = np.abs(w[(k >= 500) & (k < 1000)]).max()
    last = np.abs(w[k >= k[-1] - 500]).max()
    print(f"\n[t_on] limit-cycle amplitude {before:.4e} m (0.5–1 s: {early:.4e}), last 0.5 s {last:.3e} m, "
          f"ratio {last / before:.2e}")
    assert abs(before / early - 1) < 0.02  # the limit cycle is established before switch-on
    assert last < 0.05 * before


# ---------------------------------------------------------------------------------------
# 5. saturation
# ---------------------------------------------------------------------------------------
def test_saturation(pipe):
    free = pf.simulate(pipe, V, 0.9, control=pf.Control(actuators=[0.5], q_over_w=6.0, weighting="nodal"), scheme="paper")
    sat = pf.simulate(pipe, V, 0.9, control=pf.Control(actuators=[0.5], q_over_w=6.0, max_moment=0.005, weighting="nodal"), scheme="paper")
    print(f"\n[saturation] unsaturated peak |F| {np.abs(free.control_input).max():.4f} N·m; "
          f"saturated samples {sat.stats.saturated} of {sat.stats.steps}")
    assert free.stats.saturated == 0
    assert np.abs(free.control_input).max() > 0.005
    assert np.abs(sat.control_input).max() <= 0.005 + 1e-15
    assert sat.stats.saturated > 0
    assert np.isclose(np.abs(sat.control_input).max(), 0.005)
    assert not np.allclose(sat.tip_displacement, free.tip_displacement)


def test_saturation_one_step_literal(pipe):
    """A clipped moment is the load actually applied: D^{t+Δt} of (13) with H F_clipped."""
    D0 = _random_state(pipe)
    F_lit, _, (M, C, K, Rf, H) = _literal_step(pipe, D0, [0.5, 0.8], 6.0, 1.0)
    m = 0.5 * np.abs(F_lit).min()
    s = _one_rust_step(pipe, D0, actuators=[0.5, 0.8], q_over_w=6.0, max_moment=m)
    F_clip = np.sign(F_lit) * m
    assert np.array_equal(s.control_input, F_clip)
    ss = ref.state_space_matrices(M, C, K, BETA, GAMMA, DT)
    n = D0.size
    Y = ss["N1"] @ np.concatenate([D0, np.zeros(n)]) + ss["N2"] @ Rf + ss["N3"] @ (H @ F_clip + Rf)
    assert _rel(s.displacement, Y[:n]) <= LITERAL_RTOL
    assert s.stats["saturated"] == 1


# ---------------------------------------------------------------------------------------
# 6. lagged law
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("positions", [[0.5], [0.3, 0.8]])
def test_lagged_law_literal(pipe, positions):
    D0 = _random_state(pipe)
    s = _one_rust_step(pipe, D0, actuators=positions, q_over_w=6.0, w=2.5, law="lagged")
    M, C, K, Rf, _ = _reference_state(pipe, D0)
    H = _H(pipe, positions)
    a0, a1 = ref.newmark_constants(DT, BETA, GAMMA)[:2]
    Kh = K + a0 * M + a1 * C
    # Hᵀ K̂⁻ᵀ Dᵗ = (K̂⁻¹ H)ᵀ Dᵗ
    F_lag = -6.0 * np.linalg.solve(Kh, H).T @ D0
    F_wrong = -6.0 * np.linalg.solve(Kh.T, H).T @ D0  # K̂⁻ᵀ H: K̂ is not symmetric at v ≠ 0
    err = _rel(s.control_input, F_lag)
    print(f"\n[lagged] x/L={positions}: rel err {err:.2e} "
          f"(K̂⁻ᵀH instead would differ by {_rel(F_wrong, F_lag):.2e})")
    assert err <= LITERAL_RTOL
    assert _rel(F_wrong, F_lag) > 1e-3
    # and the step applies it: D^{t+Δt} = K̂⁻¹ (R̂ + H F)
    ss = ref.state_space_matrices(M, C, K, BETA, GAMMA, DT)
    n = D0.size
    Y = ss["N1"] @ np.concatenate([D0, np.zeros(n)]) + ss["N2"] @ Rf + ss["N3"] @ (H @ F_lag + Rf)
    assert _rel(s.displacement, Y[:n]) <= LITERAL_RTOL
    F_inst = _one_rust_step(pipe, D0, actuators=positions, q_over_w=6.0, w=2.5).control_input
    assert _rel(F_inst, F_lag) > 1e-2


def test_lagged_differs_from_instantaneous(pipe):
    ri = pf.simulate(pipe, V, 0.9, control=pf.Control(actuators=[0.5], q_over_w=6.0, weighting="nodal"), scheme="paper")
    rl = pf.simulate(pipe, V, 0.9, control=pf.Control(actuators=[0.5], q_over_w=6.0, law="lagged", weighting="nodal"), scheme="paper")
    print(f"\n[lagged] cost instantaneous {ri.cost:.4f}, lagged {rl.cost:.4f}; "
          f"peak |F| {np.abs(ri.control_input).max():.4f} vs {np.abs(rl.control_input).max():.4f}")
    assert not np.allclose(ri.control_input, rl.control_input, rtol=1e-3, atol=1e-8)
    assert ri.cost != pytest.approx(rl.cost, rel=1e-4)


# ---------------------------------------------------------------------------------------
# 7. linearised closed-loop analysis versus time simulation
# ---------------------------------------------------------------------------------------
W0_SMALL = 1e-4  # m, small initial tip displacement: the response stays linear
T_SIM = 3.0
ENV_WINDOW = 0.1  # s, running-max window of the envelope (about one period of the ~9–10 Hz mode)
FIT_START = 0.2  # s
LINEAR_LIMIT = 1e-2  # m, fit the envelope only below this tip amplitude

SETTINGS = (
    [("uncontrolled", None)]
    + [(f"mid-q{q:g}", pf.Control(actuators=[0.5], q_over_w=q, weighting="nodal")) for q in (1, 2, 6, 10, 20, 50, 100)]
    + [(f"x{x:g}-q6", pf.Control(actuators=[x], q_over_w=6.0, weighting="nodal")) for x in (0.2, 0.4, 0.7, 0.9, 1.0)]
    + [("mid-q6-lagged", pf.Control(actuators=[0.5], q_over_w=6.0, law="lagged", weighting="nodal"))]
)


def _simulated_behaviour(p, control, v=V):
    """(grows, early, last, diverged): max |tip w| over 0.5–1.0 s and over the last 0.5 s of a
    3 s run; a run that diverges (|D| > 10 L) grows.

    The early window starts at 0.5 s, not at 0: the initial static shape projects mostly
    onto well-damped modes, so |w| first drops (to ~2e-5 m from 1e-4 m at Q*/W = 20) before
    a slowly growing mode takes over; comparing with the first 0.5 s (which holds the initial
    1e-4 m) would call Q*/W = 20 (growth 0.32 /s, simulated envelope 0.32 /s) decaying."""
    try:
        r = pf.simulate(p, v, T_SIM, scheme="custom", dt=DT, initial_tip_displacement=W0_SMALL, iterations=0, control=control)
    except pf.DivergenceError as e:
        return True, math.nan, math.inf, str(e)
    w = np.abs(r.tip_displacement)
    k = np.arange(w.size)
    early = w[(k >= 500) & (k <= 1000)].max()
    last = w[k >= k[-1] - 500].max()
    return bool(last > early), float(early), float(last), None


def _simulated_rate(p, control):
    """Growth rate of the tip envelope (running max of |w| over ENV_WINDOW), least squares on
    log over t ≥ FIT_START while the envelope is below LINEAR_LIMIT. Stepped in chunks with the
    stepper behind ``simulate`` and stopped at LINEAR_LIMIT (fast-growing settings would
    otherwise diverge). Returns (rate, fit window)."""
    s = pf.Stepper(pf.Simulation(p, V, DT, initial_tip_displacement=W0_SMALL, control=control, record=("tip",),
                                 scheme="paper"))
    ws = [np.array([s.tip_displacement])]
    n, done = round(T_SIM / DT), 0
    while done < n:
        k = min(50, n - done)
        ws.append(s.run(k)["tip"][:, 1])
        done += k
        if np.abs(ws[-1]).max() > LINEAR_LIMIT:
            break
    w = np.abs(np.concatenate(ws))
    t = DT * np.arange(w.size)
    m = round(ENV_WINDOW / DT)
    env = np.lib.stride_tricks.sliding_window_view(w, m + 1).max(axis=1)
    te = t[m:]
    sel = (te >= FIT_START) & (env < LINEAR_LIMIT)
    rate = np.polyfit(te[sel], np.log(env[sel]), 1)[0]
    return float(rate), (float(te[sel][0]), float(te[sel][-1]))


@pytest.mark.filterwarnings(ENERGY_DRIFT)
@pytest.mark.parametrize("name,control", SETTINGS, ids=[s[0] for s in SETTINGS])
def test_closed_loop_matches_simulation(pipe, name, control):
    cl = pf.closed_loop(pipe, V, control=control, dt=DT, scheme="paper")
    # the slowest of every bending multiplier, physical or numerical (the tip of a long
    # decaying run ends up showing the least-damped one of either kind)
    b_rate = max(cl.growth_rate, cl.numerical_growth_rate)
    grows, early, last, diverged = _simulated_behaviour(pipe, control)
    sim_rate, win = _simulated_rate(pipe, control)
    print(f"\n[closed loop] {name}: ρ = {cl.spectral_radius:.8f}, stable = {cl.stable}, growth_rate = "
          f"{cl.growth_rate:.4f}/s, bending rate = {b_rate:.4f}/s; simulated rate {sim_rate:.4f}/s over "
          f"{win[0]:.2f}–{win[1]:.2f} s; max|w| 0.5–1 s / last 0.5 s {early:.3e}/{last:.3e} m"
          + (f"; {diverged}" if diverged else ""))
    assert cl.stable == (b_rate <= 1e-6)
    if abs(b_rate) >= 0.05:
        assert cl.stable == (not grows), (name, cl.spectral_radius, early, last, diverged)
    if cl.growth_rate > 0.1:  # growing: the dominant mode takes over the tip response
        assert sim_rate == pytest.approx(cl.growth_rate, rel=0.10), (name, sim_rate, cl.growth_rate)
        assert win[1] - win[0] >= 0.15
    if cl.stable:
        # the envelope cannot decay more slowly than the least-damped bending multiplier
        # (it may decay faster where that mode, ~445 Hz, is hardly excited at the tip;
        # the physical rate alone is checked against fitted decays in test_numerics.py)
        assert sim_rate <= b_rate + 0.05, (name, sim_rate, b_rate)


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_large_weights_destabilise_again(pipe):
    rho, grows = {}, {}
    for q in (1, 2, 6, 10, 20, 50, 100):
        c = pf.Control(actuators=[0.5], q_over_w=q, weighting="nodal")
        rho[q] = pf.closed_loop(pipe, V, control=c, scheme="paper").spectral_radius
        grows[q] = _simulated_behaviour(pipe, c)[0]
    rho_unc = pf.closed_loop(pipe, V, scheme="paper").spectral_radius
    print(f"\n[large weights] ρ uncontrolled {rho_unc:.6f}; "
          + ", ".join(f"Q*/W={q}: ρ={r:.6f}" for q, r in rho.items()))
    assert rho_unc > 1 + 1e-4 and _simulated_behaviour(pipe, None)[0]
    for q in (1, 2, 6, 10):
        assert rho[q] <= 1 + 1e-9 and not grows[q], q
    for q in (20, 50, 100):
        assert rho[q] > 1 + 1e-4 and grows[q], q
    assert rho[20] < rho[50] < rho[100]


def test_tip_moment_destabilises(pipe):
    mid = pf.Control(actuators=[0.5], q_over_w=6.0, weighting="nodal")
    tip = pf.Control(actuators=[1.0], q_over_w=6.0, weighting="nodal")
    cl_mid, cl_tip = pf.closed_loop(pipe, V, control=mid, scheme="paper"), pf.closed_loop(pipe, V, control=tip, scheme="paper")
    unc = pf.closed_loop(pipe, V, scheme="paper")
    assert cl_mid.stable and not _simulated_behaviour(pipe, mid)[0]
    assert not cl_tip.stable and _simulated_behaviour(pipe, tip)[0]
    # the tip moment is worse than no control at all
    assert cl_tip.growth_rate > unc.growth_rate
    rate, _ = _simulated_rate(pipe, tip)
    rate_unc, _ = _simulated_rate(pipe, None)
    print(f"\n[tip moment] growth rate tip {cl_tip.growth_rate:.3f}/s (simulated {rate:.3f}), uncontrolled "
          f"{unc.growth_rate:.3f}/s (simulated {rate_unc:.3f})")
    assert rate > rate_unc


def test_closed_loop_uncontrolled_vs_eigenvalues(pipe):
    """Without control the map is the Newmark (trapezoidal) image of the linear problem:
    its non-zero multipliers are the Cayley transforms μ = (1 + λΔt/2)/(1 − λΔt/2) of the
    bending eigenvalues λ of pf.eigenvalues (and conjugates). The rate ln|μ|/Δt of the
    least-damped (at 18 m/s) or growing (at 22 m/s) bending mode is Re λ within 1 %. Note that
    at 18 m/s the dominant multiplier is not that mode: high-frequency bending modes
    (|λ|Δt ≫ 1) are strongly damped in continuous time but almost undamped in the map
    (rate −0.39 /s at 18 m/s vs max Re λ = −8.99 /s)."""
    for v in (18.0, 22.0):
        cl = pf.closed_loop(pipe, v, scheme="paper")
        lam = pf.eigenvalues(pipe, v)
        ax = pf.axial_flags(pipe, v)
        mu = np.asarray(cl.multipliers)
        lb_all = lam[~ax]
        cay = (1 + lb_all * DT / 2) / (1 - lb_all * DT / 2)
        for c in np.concatenate([cay, np.conj(cay)]):
            assert np.min(np.abs(mu - c)) < 1e-9, (v, c)
        assert mu.size == 6 * pipe.n_elements
        assert int(np.sum(np.abs(mu) < 1e-8)) == 2 * pipe.n_elements
        lb = lam[~ax]
        lmax = lb[np.argmax(lb.real)]
        c = (1 + lmax * DT / 2) / (1 - lmax * DT / 2)
        j = np.argmin(np.abs(mu - c))
        rate = math.log(abs(mu[j])) / DT
        print(f"\n[uncontrolled {v} m/s] max Re λ (bending) {lmax.real:.4f}/s at {lmax.imag / 2 / math.pi:.2f} Hz; "
              f"its multiplier rate {rate:.4f}/s; growth_rate {cl.growth_rate:.3e}/s; "
              )
        assert rate == pytest.approx(lmax.real, rel=0.01)
        if v == 18.0:
            assert cl.stable
            assert cl.growth_rate < 0  # the least-damped multiplier of the map
            assert not _simulated_behaviour(pipe, None, v=18.0)[0]
        else:
            assert not cl.stable
            assert cl.growth_rate == pytest.approx(lmax.real, rel=0.01)


# ---------------------------------------------------------------------------------------
# 8. Δt dependence at a fixed Q*/W
# ---------------------------------------------------------------------------------------
def test_dt_dependence(pipe):
    c = pf.Control(actuators=[0.5], q_over_w=6.0, weighting="nodal")
    out = {}
    for dt in (1e-3, 5e-4):
        r = pf.simulate(pipe, V, 0.9, dt=dt, control=c, scheme="paper")
        cl = pf.closed_loop(pipe, V, control=c, dt=dt, scheme="paper")
        out[dt] = (r.cost, r.cost * dt, float(np.abs(r.control_input).max()), cl.growth_rate)
    (c1, i1, f1, b1), (c2, i2, f2, b2) = out[1e-3], out[5e-4]
    print(f"\n[Δt] Q*/W = 6, x/L = 0.5, 0.9 s: cost Σ J^k = {c1:.4f} (Δt = 1e-3) vs {c2:.4f} (Δt = 5e-4); "
          f"Σ J^k Δt = {i1:.5f} vs {i2:.5f}; peak |F| = {f1:.5f} vs {f2:.5f} N·m; "
          f"closed-loop bending rate {b1:.4f} vs {b2:.4f}/s")
    assert abs(c2 / c1 - 1) > 0.01
    # not only the number of samples: the time-integrated cost and the peak moment differ too
    assert abs(i2 / i1 - 1) > 0.01
    assert abs(f2 / f1 - 1) > 0.01
