"""The open control loop: the exported plant, explicit laws on the non-linear pipe,
sensors, and stepper checkpoints.

Glossary (SI): x = [D; Ḋ] over the bending DOFs (w [m], θ [rad] of nodes 1 … n); F the
actuator moments [N·m]; a_g the base acceleration [m/s²]; Φ, Γ the integrator's one-step
map; K a gain, u_k = −K y_k.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pipeflow as pf
import pytest
from pipeflow import _core

PIPE = pf.Pipe.lin_tsai_1997()
BENDING = np.flatnonzero(np.arange(PIPE.n_elements * 3) % 3 != 0)


def _match(a, b):
    """Largest relative distance from each value of b to the nearest value of a."""
    return max(np.min(np.abs(a - z)) / abs(z) for z in b)


# -- plant export ----------------------------------------------------------------------


@pytest.mark.parametrize("dofs", ["bending", "all"])
def test_exported_A_has_the_eigenvalues_of_the_linear_model(dofs):
    ss = pf.state_space(PIPE, 22.0, [0.5], outputs=("tip_w",), dofs=dofs)
    lam = np.linalg.eigvals(ss.A)
    ref = pf.eigenvalues(PIPE, 22.0)
    if dofs == "bending":
        ref = ref[~pf.axial_flags(PIPE, 22.0)]
    assert ss.A.shape == (2 * (20 if dofs == "bending" else 30),) * 2
    both = np.concatenate([ref, ref.conj()])
    assert _match(lam, both) <= 1e-10  # measured 6e-12 (bending), 8e-12 (all)
    assert _match(both, lam) <= 1e-10


@pytest.mark.parametrize("scheme, tol", [("paper", 1e-10), ("accurate", 1e-9)])
def test_integrator_discretisation_has_the_open_loop_multipliers_of_closed_loop(scheme, tol):
    d = pf.state_space(PIPE, 22.0, [0.5]).discretize(1e-3, scheme=scheme)
    ref = pf.closed_loop(PIPE, 22.0, dt=1e-3, scheme=scheme).multipliers
    mu = d.multipliers
    mu, ref = mu[np.abs(mu) > 1e-7], ref[np.abs(ref) > 1e-7]
    assert mu.size == ref.size
    assert _match(mu, ref) <= tol and _match(ref, mu) <= tol  # measured 2e-13 (Newmark), 2e-10 (gen-α)


def test_plant_inputs_outputs_and_labels():
    ss = pf.state_space(PIPE, 22.0, [0.5, 1.0], outputs=("tip_w", "tip_theta", "w@0.5", "moment@0.25"))
    n = 20
    assert ss.B.shape == (2 * n, 2) and ss.C.shape == (4, 2 * n) and ss.E.shape == (2 * n, 1)
    assert ss.outputs == ("tip_w", "tip_theta", "w@0.5", "moment@0.25")
    assert ss.output_units == ("m", "rad", "m", "N·m") and ss.input_units == ("N·m", "N·m")
    assert ss.state_units[:2] == ("m", "rad") and ss.state_units[n:n + 2] == ("m/s", "rad/s")
    assert ss.states[:2] == ("w1", "theta1") and ss.states[n] == "w1_dot"
    # B = [0; M⁻¹H], E = [0; −r]: M·(lower half) is H, resp. −M r
    m, _, _ = pf.global_matrices(PIPE, 22.0)
    mb = m[np.ix_(BENDING, BENDING)]
    h = np.zeros((n, 2))
    h[2 * 5 - 1, 0] = h[2 * 10 - 1, 1] = 1.0
    np.testing.assert_allclose(mb @ ss.B[n:], h, atol=1e-12)
    # M r for the rigid translation of the whole pipe (root included) is the consistent
    # load of the uniform line load μ = μp + μf: μl at interior nodes, μl/2 and −μl²/12 at the tip
    mu, l = PIPE.pipe_mass_per_length + PIPE.fluid_mass_per_length, PIPE.length / 10
    load = np.zeros(n)
    load[0:n:2] = mu * l
    load[n - 2], load[n - 1] = mu * l / 2, -mu * l * l / 12
    np.testing.assert_allclose(mb @ ss.E[n:, 0], -load, rtol=1e-12, atol=1e-15)
    # the tip rows pick the tip DOFs; the moment row is EI w'' (exact on a cubic w = x³)
    assert ss.C[0, n - 2] == 1.0 and ss.C[1, n - 1] == 1.0 and ss.C[2, 2 * 5 - 2] == 1.0
    x = np.repeat(np.arange(1, 11) * PIPE.length / 10, 2)
    dof = np.where(np.arange(n) % 2 == 0, x**3, 3 * x**2)
    assert ss.C[3, :n] @ dof == pytest.approx(PIPE.bending_stiffness * 6 * 0.25 * PIPE.length, rel=1e-9)


def test_zoh_discretisation_is_the_matrix_exponential():
    import scipy.linalg

    ss = pf.state_space(PIPE, 10.0, [0.5])
    d = ss.discretize(1e-3, method="zoh")
    np.testing.assert_allclose(d.Phi, scipy.linalg.expm(ss.A * 1e-3), rtol=1e-9, atol=1e-12)
    # Γ = ∫₀^Δt e^{Aτ} dτ B, checked against the series A⁻¹(Φ − I)B (A invertible at 10 m/s)
    np.testing.assert_allclose(d.Gamma, np.linalg.solve(ss.A, (d.Phi - np.eye(40)) @ ss.B), rtol=1e-6, atol=1e-14)


def test_plant_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="actuators"):
        pf.state_space(PIPE, 22.0, [0.55])
    with pytest.raises(ValueError, match="outputs"):
        pf.state_space(PIPE, 22.0, [0.5], outputs=("tip_u",))
    with pytest.raises(ValueError, match="outputs"):
        pf.state_space(PIPE, 22.0, [0.5], outputs=("w@0.55",))
    with pytest.raises(ValueError, match="dofs"):
        pf.state_space(PIPE, 22.0, [0.5], dofs="axial")
    with pytest.raises(ValueError, match="dofs"):
        pf.state_space(PIPE, 22.0, [0.5], dofs="all").discretize(1e-3)
    with pytest.raises(ValueError, match="method"):
        pf.state_space(PIPE, 22.0, [0.5]).discretize(1e-3, method="tustin")


def test_to_control_is_the_same_plant():
    ct = pytest.importorskip("control")
    ss = pf.state_space(PIPE, 22.0, [0.5], outputs=("tip_w", "tip_theta"))
    sys = ss.to_control()
    assert isinstance(sys, ct.StateSpace)
    np.testing.assert_array_equal(sys.A, ss.A)
    lam = np.sort_complex(ct.poles(sys))
    assert _match(lam, np.linalg.eigvals(ss.A)) <= 1e-12
    assert ss.to_control(base=True).ninputs == 2
    d = ss.discretize(1e-3, scheme="paper").to_control()
    assert d.dt == 1e-3 and d.nstates == 60


# -- explicit laws on the non-linear pipe ----------------------------------------------


def _small_start(w_tip=1e-6):
    d0 = _core.deflection_with_tip_w(PIPE._core_pipe, w_tip)[1]
    return np.vstack([np.zeros((1, 3)), d0.reshape(-1, 3)])


def test_gain_run_follows_the_discrete_closed_loop_of_the_exported_plant():
    """From a 1e-6 m start the non-linear terms are of relative size 1e-12: the gain run
    follows z_{k+1} = (Φ − Γ K C) z_k of the exported Newmark plant."""
    outputs = ("tip_w", "tip_theta")
    K = np.array([[0.3, 0.02]])
    d = pf.state_space(PIPE, 22.0, [0.5], outputs=outputs).discretize(1e-3, scheme="paper")
    control = pf.Control([0.5], law="gain", gain=K, sensors=outputs, weighting="nodal")
    sim = pf.Simulation(PIPE, 22.0, 0.9, scheme="paper", control=control, initial_displacement=_small_start())
    st = sim.stepper()
    z = np.concatenate([st.displacement[1:].ravel()[BENDING], st.velocity[1:].ravel()[BENDING],
                        st.acceleration[1:].ravel()[BENDING]])
    res = sim.run()
    phi_cl = d.closed_loop(K)
    worst = 0.0
    for k in range(1, 901):
        z = phi_cl @ z
        dk = res.displacement[k, 1:].ravel()[BENDING]
        worst = max(worst, np.linalg.norm(dk - z[:20]) / np.linalg.norm(z[:20]))
    assert worst <= 1e-6  # measured 2.3e-10
    # the recorded moment is F^{k+1} = −K y_k
    assert res.control_input[-1, 0] == pytest.approx(-(K @ res.tip[-2, 1:3])[0], rel=1e-12)


@pytest.mark.parametrize("scheme", ["paper", "accurate"])
def test_callable_law_equals_the_gain_law(scheme):
    K = np.array([[0.3, 0.01]])
    kw = dict(sensors=("tip_w", "moment@0"), weighting="nodal", noise=(1e-5, 1e-3), delay=2, seed=3,
              max_moment=0.01, lag=2e-3)
    gain = pf.Simulation(PIPE, 22.0, 0.5, scheme=scheme, control=pf.Control([0.5], law="gain", gain=K, **kw)).run()
    seen = []

    def law(t, y):
        seen.append(t)
        # the core sums K_ij y_j in order; ``K @ y`` may use fused multiply-adds (BLAS),
        # a difference of an ulp per step that the unstable pipe grows to about 4e-13
        return -(K * y).sum(axis=1)

    ext = pf.Simulation(PIPE, 22.0, 0.5, scheme=scheme, control=pf.Control([0.5], law=law, **kw)).run()
    assert len(seen) == 500 and seen[0] == 0.0 and seen[1] == pytest.approx(1e-3)
    scale = np.abs(gain.displacement).max()
    assert np.abs(ext.displacement - gain.displacement).max() <= 1e-14 * scale
    assert np.abs(ext.control_input - gain.control_input).max() <= 1e-14 * np.abs(gain.control_input).max()
    assert ext.stats.saturated == gain.stats.saturated > 0


def test_stepper_with_callable_law_and_manual_moments_match_the_run():
    K = np.array([[0.3]])
    control = pf.Control([0.5], law="gain", gain=K, weighting="nodal")
    sim = pf.Simulation(PIPE, 22.0, 0.2, scheme="paper", control=control)
    ref = sim.run()
    st = sim.stepper()
    for _ in range(200):
        st.step(moment=-K @ st.measurement)  # a fully manual loop
    np.testing.assert_array_equal(st.displacement, ref.displacement[-1])
    law = pf.Control([0.5], law=lambda t, y: -K @ y, weighting="nodal")
    st2 = sim.replace(control=law).stepper()
    for _ in range(200):
        st2.step()
    np.testing.assert_array_equal(st2.displacement, ref.displacement[-1])


def test_sensor_delay_and_noise():
    control = pf.Control([0.5], law="gain", gain=[[0.0]], weighting="nodal", delay=3)
    st = pf.Simulation(PIPE, 22.0, 0.1, scheme="paper", control=control).stepper()
    tips = [st.tip_displacement]
    got = [st.measurement[0]]
    for _ in range(10):
        st.step()
        tips.append(st.tip_displacement)
        got.append(st.measurement[0])
    assert got[:3] == [0.0, 0.0, 0.0]  # nothing has arrived yet
    assert got[3:] == tips[:-3]  # ỹ_k = y_{k−3}
    noisy = pf.Control([0.5], law="gain", gain=[[0.0]], weighting="nodal", noise=1e-3, seed=11)
    st = pf.Simulation(PIPE, 0.0, 1.0, scheme="paper", initial_tip_displacement=0.0, control=noisy).stepper()
    e = []
    for _ in range(4000):
        st.step()
        e.append(st.measurement[0] - st.tip_displacement)
    e = np.array(e)
    assert abs(e.mean()) < 4 * 1e-3 / np.sqrt(e.size) and e.std() == pytest.approx(1e-3, rel=0.05)


def test_actuator_lag_is_the_zero_order_hold_of_a_first_order_lag():
    tau, dt = 5e-3, 1e-3
    control = pf.Control([0.5], law=lambda t, y: [0.01], weighting="nodal", lag=tau)
    r = pf.Simulation(PIPE, 0.0, 0.03, scheme="paper", control=control).run()
    k = np.arange(r.t.size)
    np.testing.assert_allclose(r.control_input[:, 0], 0.01 * (1 - np.exp(-k * dt / tau)), rtol=1e-12, atol=1e-18)


def test_explicit_law_options_are_validated():
    with pytest.raises(ValueError, match="gain"):
        pf.Simulation(PIPE, 22.0, 0.1, control=pf.Control([0.5], law="gain", gain=[[1.0, 2.0]], weighting="nodal"))
    with pytest.raises(ValueError, match="gain"):
        pf.Control([0.5], law="gain", weighting="nodal")
    with pytest.raises(ValueError, match="lag"):
        pf.Control([0.5], lag=1e-3)  # law (21) has no actuator model
    with pytest.raises(ValueError, match="lag"):
        pf.Control([0.5], law="gain", gain=[[1.0]], lag=-1.0)
    with pytest.raises(ValueError, match="noise"):
        pf.Control([0.5], law="gain", gain=[[1.0]], noise=-1.0)
    with pytest.raises(ValueError, match="outputs"):
        pf.Control([0.5], law="gain", gain=[[1.0]], sensors=("tip_q",))
    with pytest.raises(ValueError, match="law"):
        pf.Control([0.5], law="external")
    st = pf.Simulation(PIPE, 22.0, 0.1, scheme="paper").stepper()
    with pytest.raises(ValueError, match="moment"):
        st.step(moment=[1.0])  # no actuators
    st = pf.Simulation(PIPE, 22.0, 0.1, scheme="paper",
                       control=pf.Control([0.5], law="gain", gain=[[1.0]], weighting="nodal")).stepper()
    with pytest.raises(ValueError, match="moment"):
        st.step(moment=[1.0, 2.0])
    with pytest.raises(ValueError, match="moment"):
        st.step(moment=[np.nan])

    def bad(t, y):
        raise ZeroDivisionError("controller bug")

    with pytest.raises(ZeroDivisionError, match="controller bug"):
        pf.Simulation(PIPE, 22.0, 0.1, scheme="paper", control=pf.Control([0.5], law=bad, weighting="nodal")).run()


# -- checkpoints -----------------------------------------------------------------------


@pytest.mark.parametrize("scheme", ["paper", "accurate"])
def test_branched_stepper_continues_bit_for_bit(scheme):
    control = pf.Control([0.5], law="gain", gain=[[0.3, 0.01]], sensors=("tip_w", "tip_theta"), noise=1e-5,
                         delay=1, seed=5, weighting="nodal")
    sim = pf.Simulation(PIPE, 22.0, 0.2, scheme=scheme, control=control)
    straight = sim.stepper()
    for _ in range(200):
        straight.step()
    branched = sim.stepper()
    for _ in range(80):
        branched.step()
    twin = copy.copy(branched)
    thawed = pickle.loads(pickle.dumps(branched))
    for s in (branched, twin, thawed):
        for _ in range(120):
            s.step()
        np.testing.assert_array_equal(s.displacement, straight.displacement)
        np.testing.assert_array_equal(s.velocity, straight.velocity)
        np.testing.assert_array_equal(s.control_input, straight.control_input)
        np.testing.assert_array_equal(s.measurement, straight.measurement)
        assert s.stats == straight.stats and s.t == straight.t


def _zero_law(t, y):
    return [0.0]


def test_results_of_explicit_laws_save_and_load(tmp_path):
    gain = pf.Control([0.5], law="gain", gain=[[0.3, 0.01]], sensors=("tip_w", "tip_theta"), noise=1e-5,
                      weighting="nodal")
    r = pf.simulate(PIPE, 22.0, 0.05, scheme="paper", control=gain)
    r.save(tmp_path / "gain.npz")
    back = pf.load(tmp_path / "gain.npz")
    assert back.inputs.control == gain
    np.testing.assert_array_equal(back.inputs.run().displacement, r.displacement)
    # a Python controller is saved by name; the loaded result says so when rerun
    r = pf.simulate(PIPE, 22.0, 0.05, scheme="paper", control=pf.Control([0.5], law=_zero_law, weighting="nodal"))
    r.save(tmp_path / "callable.npz")
    back = pf.load(tmp_path / "callable.npz")
    np.testing.assert_array_equal(back.displacement, r.displacement)
    with pytest.raises(RuntimeError, match="_zero_law"):
        back.inputs.run()


def test_stepper_run_with_a_callable_law_equals_its_steps():
    K = np.array([[0.3]])
    sim = pf.Simulation(PIPE, 22.0, 0.05, scheme="paper", record=("tip", "control_input"),
                        control=pf.Control([0.5], law=lambda t, y: -K @ y, weighting="nodal"))
    ref = pf.Simulation(PIPE, 22.0, 0.05, scheme="paper", record=("tip", "control_input"),
                        control=pf.Control([0.5], law="gain", gain=K, weighting="nodal")).stepper().run(50)
    got = sim.stepper().run(50)
    assert got["tip"].shape == ref["tip"].shape == (50, 3)
    np.testing.assert_array_equal(got["tip"], ref["tip"])
    np.testing.assert_array_equal(got["control_input"], ref["control_input"])


def test_closed_loop_of_an_explicit_law_points_to_the_exported_plant():
    with pytest.raises(ValueError, match="state_space"):
        pf.closed_loop(PIPE, 22.0, control=pf.Control([0.5], law="gain", gain=[[0.3]]))
