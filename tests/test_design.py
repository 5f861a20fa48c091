"""Controller design on the exported plant: discrete LQR against closed forms and
python-control, LQR on the non-linear pipe, actuator placement against the paper.

Glossary (SI): z the integrator's state over the bending DOFs (D [m, rad], Ḋ, D̈, and for
generalized-α the previous F [N·m] and a_g [m/s²]); Q, R the LQR weights; (15) the
paper's cost Σ J^k.
"""

from __future__ import annotations

import math

import numpy as np
import pipeflow as pf
import pytest
from pipeflow import _core

PIPE = pf.Pipe.lin_tsai_1997()
BENDING = np.flatnonzero(np.arange(PIPE.n_elements * 3) % 3 != 0)


@pytest.mark.parametrize("a, b, q, r", [(1.2, 0.5, 2.0, 0.3), (0.7, 2.0, 1.0, 5.0), (-3.0, 1.0, 0.1, 1.0)])
def test_dlqr_solves_the_scalar_riccati_equation_in_closed_form(a, b, q, r):
    # p = a²p − (abp)²/(r + b²p) + q  ⇔  b²p² + (r(1 − a²) − qb²)p − qr = 0 (positive root)
    c1 = r * (1 - a * a) - q * b * b
    p = (-c1 + math.sqrt(c1 * c1 + 4 * b * b * q * r)) / (2 * b * b)
    k = a * b * p / (r + b * b * p)
    K, P, poles = pf.dlqr([[a]], [[b]], [[q]], [[r]])
    assert P[0, 0] == pytest.approx(p, rel=1e-12)
    assert K[0, 0] == pytest.approx(k, rel=1e-12)
    assert abs(poles[0]) < 1 and poles[0] == pytest.approx(a - b * k, rel=1e-12)


@pytest.mark.parametrize("scheme", ["paper", "accurate"])
def test_lqr_matches_python_control(scheme):
    ct = pytest.importorskip("control")
    c = pf.lqr(PIPE, 22.0, [0.5, 1.0], q=2.0, r=0.5, dt=1e-3, scheme=scheme, weighting="nodal")
    K = c.gain
    d = pf.state_space(PIPE, 22.0, [0.5, 1.0]).discretize(1e-3, scheme=scheme)
    nz = d.Phi.shape[0]
    Q = np.diag(np.r_[2.0 * np.ones(20), np.zeros(nz - 20)])
    K_ct, _, _ = ct.dlqr(d.Phi, d.Gamma, Q, 0.5 * np.eye(2))
    assert np.abs(K - K_ct).max() <= 1e-8 * np.abs(K_ct).max()  # measured 6e-12 (the doubling algorithm; 2e-17 with scipy's Schur method)
    assert c.law == "gain" and c.sensors == ("state",) and K.shape == (2, nz)
    assert np.abs(np.linalg.eigvals(d.Phi - d.Gamma @ K)).max() < 1


@pytest.mark.parametrize("scheme", ["paper", "accurate"])
def test_state_feedback_run_follows_the_lqr_closed_loop(scheme):
    """The core's "state" sensor is the exported integrator state, in its order (the
    previous F and a_g of generalized-α included): from a 1e-6 m start the run follows
    z_{k+1} = (Φ − Γ K) z_k."""
    c = pf.lqr(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, scheme=scheme, weighting="nodal")
    d = pf.state_space(PIPE, 22.0, [0.5]).discretize(1e-3, scheme=scheme)
    d0 = _core.deflection_with_tip_w(PIPE._core_pipe, 1e-6)[1]
    start = np.vstack([np.zeros((1, 3)), d0.reshape(-1, 3)])
    sim = pf.Simulation(PIPE, 22.0, 0.3, scheme=scheme, control=c, initial_displacement=start)
    st = sim.stepper()
    z = st.measurement.copy()  # the sampled state at t = 0 (no noise, no delay)
    np.testing.assert_array_equal(z[:20], st.displacement[1:].ravel()[BENDING])
    np.testing.assert_array_equal(z[40:60], st.acceleration[1:].ravel()[BENDING])
    phi_cl = d.closed_loop(c.gain, sensing="state")
    worst = 0.0
    for _ in range(300):
        st.step()
        z = phi_cl @ z
        worst = max(worst, np.linalg.norm(st.measurement[:20] - z[:20]) / np.linalg.norm(z[:20]))
    assert worst <= 1e-6  # measured ~1e-10


def test_lqr_stabilises_the_non_linear_pipe_beyond_flutter():
    c = pf.lqr(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, scheme="paper", weighting="nodal")
    r = pf.Simulation(PIPE, 22.0, 0.9, scheme="paper", control=c).run()
    assert np.abs(r.tip[:, 1]).max() == pytest.approx(0.05, rel=0.02)
    assert np.abs(r.tip[r.t > 0.8, 1]).max() < 1e-5  # measured 2e-7 (uncontrolled: a growing flutter)


def test_lqr_bad_weights_are_refused():
    with pytest.raises(ValueError, match="`q`"):
        pf.lqr(PIPE, 22.0, [0.5], q=-1.0, r=1.0, dt=1e-3)
    with pytest.raises(ValueError, match="`r`"):
        pf.lqr(PIPE, 22.0, [0.5], q=1.0, r=0.0, dt=1e-3)
    with pytest.raises(ValueError, match="`q`"):
        pf.lqr(PIPE, 22.0, [0.5], q=np.eye(3), r=1.0, dt=1e-3)
    with pytest.raises(ValueError, match="gain"):  # designed for Newmark, run with generalized-α
        c = pf.lqr(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, scheme="paper", weighting="nodal")
        pf.Simulation(PIPE, 22.0, 0.1, control=c)


# -- placement -------------------------------------------------------------------------


def test_placement_by_the_papers_cost_returns_midspan():
    """Paper claim (§4, Fig. 2): one actuator at 22 m/s, Q*/W = 1, the paper's scheme and
    nodal weights, 10 elements, Δt = 1 ms, 0.9 s: the cost (15) is least at x/L = 0.5."""
    law = pf.Control(q_over_w=1.0, weighting="nodal")
    best = pf.place_actuators(PIPE, 22.0, 1, objective="cost", control=law, scheme="paper", dt=1e-3,
                              duration=0.9, initial_tip_displacement=0.05)
    assert best.actuators == (0.5,) and best.method == "exhaustive" and len(best.evaluated) == 10
    assert best.value == pytest.approx(24.43, rel=1e-2)  # the paper-claim test's measured value


def test_exhaustive_and_greedy_placement_agree_on_a_small_case():
    law = pf.Control(q_over_w=6.0, weighting="nodal")
    cands = (0.3, 0.5, 0.7, 0.9, 1.0)
    kw = dict(objective="growth_rate", candidates=cands, control=law, scheme="paper")
    ex = pf.place_actuators(PIPE, 22.0, 2, method="exhaustive", **kw)
    gr = pf.place_actuators(PIPE, 22.0, 2, method="greedy", **kw)
    assert len(ex.evaluated) == math.comb(5, 2) and gr.method == "greedy"
    assert ex.actuators == gr.actuators and ex.value == gr.value
    assert ex.value == min(ex.evaluated.values())
    # two actuators do at least as well as the best single one
    one = pf.place_actuators(PIPE, 22.0, 1, **kw)
    assert ex.value <= one.value


def test_h2_norm_equals_the_energy_of_a_simulated_base_pulse():
    """‖G‖₂² = Σ_k y_k²/Δt for a unit pulse of a_g at t₁: simulated on the non-linear pipe
    with a 1e-3 m/s² pulse (linear at that amplitude) against the Lyapunov solution."""
    law = pf.Control([0.5], q_over_w=6.0, weighting="nodal")
    h2 = pf.h2_norm(PIPE, 22.0, law, scheme="paper")
    n = 3000
    ag = np.zeros(n + 1)
    ag[1] = 1e-3
    r = pf.Simulation(PIPE, 22.0, n * 1e-3, scheme="paper", control=law, initial_tip_displacement=0.0,
                      base_acceleration=ag, record=("tip",)).run()
    sim_h2 = math.sqrt(np.sum((r.tip[:, 1] / 1e-3) ** 2) / 1e-3)
    assert h2 == pytest.approx(sim_h2, rel=1e-6)
    unstable = pf.Control([0.5], q_over_w=0.0, weighting="nodal")
    assert pf.h2_norm(PIPE, 22.0, unstable, scheme="paper") == math.inf


def test_placement_defaults_work_on_meshes_finer_than_the_reference():
    """With every default (weighting="reference", whose gain lives on the 10-element mesh),
    the candidates are the nodes the mesh shares with that mesh, x/L = 0.1 … 1, on any
    multiple of 10 elements: the paper's x/L = 0.5 at 22 m/s on 20 and 100 elements, by
    the cost (15) and by the growth rate, and the values converge under refinement (the
    reference weighting's controller does not change with the mesh)."""
    reference_nodes = {(k / 10,) for k in range(1, 11)}
    found = {}
    for n in (20, 100):
        for objective in ("cost", "growth_rate"):
            best = pf.place_actuators(pf.Pipe.lin_tsai_1997(n_elements=n), 22.0, 1, objective=objective)
            assert best.actuators == (0.5,) and best.method == "exhaustive", (n, objective)
            assert {tuple(round(x, 12) for x in s) for s in best.evaluated} == reference_nodes
            assert all(math.isfinite(v) for v in best.evaluated.values())
            found[n, objective] = best.value
    assert found[100, "cost"] == pytest.approx(found[20, "cost"], rel=1e-2)
    assert found[100, "growth_rate"] == pytest.approx(found[20, "growth_rate"], rel=3e-2)
    assert found[20, "growth_rate"] < 0  # the loop is stable beyond flutter
    # a weighting on the run's own mesh keeps every node as a candidate
    nodal = pf.place_actuators(pf.Pipe.lin_tsai_1997(n_elements=20), 22.0, 1, objective="growth_rate",
                               control=pf.Control(q_over_w=6.0, weighting="nodal"))
    assert len(nodal.evaluated) == 20


def test_h2_norm_of_a_marginally_stable_loop_is_infinite_not_nan():
    """The undamped pipe at rest without effective control (Q*/W = 0) has its multipliers
    on the unit circle: Σ Φᵏ Γ_g Γ_gᵀ Φᵏᵀ diverges, so ‖G‖₂ = inf (analytic), never NaN,
    with the default integrator and with the paper's undamped Newmark."""
    pipe = pf.Pipe.lin_tsai_1997(n_elements=4)
    idle = pf.Control([0.25, 1.0], q_over_w=0.0, weighting="nodal")
    # independent check that the loop is marginal: its spectral radius is 1 to rounding
    assert abs(pf.closed_loop(pipe, 0.0, control=idle).spectral_radius - 1.0) < 1e-11
    assert pf.h2_norm(pipe, 0.0, idle) == math.inf
    assert pf.h2_norm(pipe, 0.0, idle, scheme="paper") == math.inf
    # law (21) with the nodal weighting at rest, in the undamped Newmark, damps nothing
    # (every multiplier on the circle): still inf
    strong = pf.Control([0.25, 1.0], q_over_w=1e4, weighting="nodal")
    assert pf.h2_norm(pipe, 0.0, strong, scheme="paper") == math.inf
    # with generalized-α's dissipation the same law leaves a margin of 5e-11, 40 times
    # the rounding of the multipliers: a finite norm
    assert 0 < pf.h2_norm(pipe, 0.0, strong) < math.inf


def test_lqr_refuses_a_gain_that_does_not_stabilise():
    """The Riccati solver's answer on a badly scaled plant (fluid density 1.8e19 kg/m³) is
    not stabilising (closed-loop multiplier 1.028): SolverError, never a returned gain; and
    every returned LQR/LQG gain has a spectral radius below 1."""
    bad = pf.Pipe.lin_tsai_1997(n_elements=2, fluid_density=float(2**64 - 2))
    with pytest.raises(pf.SolverError, match=r"spectral radius is 1\.02\d*, not below 1"):
        pf.lqr(bad, 22.0, [0.5], 1.0, 1e7, 1e-3)
    with pytest.raises(pf.SolverError, match="spectral radius"):
        pf.lqg(bad, 22.0, [0.5], 1.0, 1e7, 1e-3, noise=1e-3)
    good = pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, noise=1e-4)
    K, L, k_poles, l_poles = good.lqg
    assert np.max(np.abs(k_poles)) < 1 and np.max(np.abs(l_poles)) < 1


def test_placement_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="objective"):
        pf.place_actuators(PIPE, 22.0, 1, objective="energy")
    with pytest.raises(ValueError, match="n_actuators"):
        pf.place_actuators(PIPE, 22.0, 11)
    with pytest.raises(ValueError, match="method"):
        pf.place_actuators(PIPE, 22.0, 1, method="random")


# -- LQG: the Kalman filter in the core ------------------------------------------------


def test_dlqe_solves_the_scalar_filter_riccati_equation_in_closed_form():
    # the dual of the scalar DARE: p = a²p − (apc)²/(c²p + r) + g²q
    a, g, c, q, r = 1.1, 0.7, 2.0, 0.5, 0.2
    c1 = r * (1 - a * a) - g * g * q * c * c
    p = (-c1 + math.sqrt(c1 * c1 + 4 * c * c * g * g * q * r)) / (2 * c * c)
    L, P, poles = pf.dlqe([[a]], [[g]], [[c]], [[q]], [[r]])
    assert P[0, 0] == pytest.approx(p, rel=1e-12)
    assert L[0, 0] == pytest.approx(a * p * c / (c * c * p + r), rel=1e-12)
    assert abs(poles[0]) < 1


@pytest.mark.parametrize("scheme", ["paper", "accurate"])
def test_lqg_filter_matches_python_control(scheme):
    ct = pytest.importorskip("control")
    c = pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, scheme=scheme, sensors=("tip_w", "moment@0"),
               noise=(1e-4, 1e-2), process_noise=2.0, weighting="nodal")
    d = pf.state_space(PIPE, 22.0, [0.5], outputs=("tip_w", "moment@0")).discretize(1e-3, scheme=scheme)
    L_ct, _, _ = ct.dlqe(d.Phi, d.E, d.C, [[4.0]], np.diag([1e-8, 1e-4]))
    assert np.abs(c.estimator - L_ct).max() <= 1e-8 * np.abs(L_ct).max()  # measured ~1e-16
    assert c.gain.shape == (1, d.Phi.shape[0]) and c.estimator.shape == (d.Phi.shape[0], 2)


def test_lqg_run_follows_the_linear_controller_and_filter():
    """From a 1e-6 m start, without sensor noise in the run, the core's filter and gain give
    the linear closed loop z' = Φz − ΓKx̂, x̂' = Φx̂ − ΓKx̂ + L C (z − x̂), x̂₀ = 0."""
    design = pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, scheme="paper", noise=1e-4, weighting="nodal")
    quiet = pf.Control(**{**design.to_dict(), "noise": [0.0]})
    d = pf.state_space(PIPE, 22.0, [0.5]).discretize(1e-3, scheme="paper")
    K, L = design.gain, design.estimator
    d0 = _core.deflection_with_tip_w(PIPE._core_pipe, 1e-6)[1]
    start = np.vstack([np.zeros((1, 3)), d0.reshape(-1, 3)])
    st = pf.Simulation(PIPE, 22.0, 0.3, scheme="paper", control=quiet, initial_displacement=start).stepper()
    z = np.concatenate([st.displacement[1:].ravel()[BENDING], st.velocity[1:].ravel()[BENDING],
                        st.acceleration[1:].ravel()[BENDING]])
    xh = np.zeros_like(z)
    worst = 0.0
    for _ in range(300):
        st.step()
        u = -K @ xh
        z, xh = d.Phi @ z + d.Gamma @ u, d.Phi @ xh + d.Gamma @ u + L @ (d.C @ z - d.C @ xh)
        dk = st.displacement[1:].ravel()[BENDING]
        worst = max(worst, np.linalg.norm(dk - z[:20]) / np.linalg.norm(z[:20]))
    assert worst <= 1e-6  # measured ~1e-10


def test_lqg_on_a_noisy_tip_sensor_stabilises_the_non_linear_pipe():
    c = pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, scheme="paper", noise=1e-4, weighting="nodal")
    r = pf.Simulation(PIPE, 22.0, 2.0, scheme="paper", control=c).run()
    assert np.abs(r.tip[r.t > 1.8, 1]).max() < 5e-4  # from 0.05 m; measured 7.7e-5 (noise 1e-4 m)


def test_estimator_options_are_validated():
    c = pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, scheme="paper", noise=1e-4, weighting="nodal")
    with pytest.raises(ValueError, match="delay"):
        pf.Simulation(PIPE, 22.0, 0.1, scheme="paper", control=pf.Control(**{**c.to_dict(), "delay": 1}))
    with pytest.raises(ValueError, match="estimator"):
        pf.Simulation(PIPE, 22.0, 0.1, scheme="paper",
                      control=pf.Control(**{**c.to_dict(), "estimator": np.zeros((60, 2))}))
    with pytest.raises(ValueError, match="estimator"):
        pf.Control([0.5], estimator=np.zeros((60, 1)))  # law (21)
    with pytest.raises(ValueError, match="noise"):
        pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, noise=0.0)


def test_branched_lqg_stepper_continues_bit_for_bit():
    import copy
    import pickle

    c = pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, scheme="paper", noise=1e-4, seed=9, weighting="nodal")
    sim = pf.Simulation(PIPE, 22.0, 0.2, scheme="paper", control=c)
    straight = sim.stepper()
    for _ in range(150):
        straight.step()
    branched = sim.stepper()
    for _ in range(70):
        branched.step()
    for s in (copy.copy(branched), pickle.loads(pickle.dumps(branched)), branched):
        for _ in range(80):
            s.step()
        np.testing.assert_array_equal(s.displacement, straight.displacement)
        np.testing.assert_array_equal(s.control_input, straight.control_input)


@pytest.mark.filterwarnings("ignore::pipeflow.NumericalWarning")  # a poor pair (x/L = 0.1, 1.0) trips a diagnostic
@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # … or leaves corrector steps unconverged
def test_controller_comparison_matches_peak_and_placement_at_22():
    from pipeflow.paper import controllers

    comp = controllers.compare_controllers(PIPE, (22.0,))
    rows = {r.controller: r for r in comp.rows}
    assert set(rows) == set(controllers.CONTROLLERS)
    # the LQR at the paper law's peak moment
    assert rows["LQR"].peak_moment == pytest.approx(rows["paper (21)"].peak_moment, rel=2 * controllers.PEAK_RTOL)
    # the pair is place_actuators' exhaustive answer by the same cost (15)
    best = pf.place_actuators(PIPE, 22.0, 2, objective="cost", method="exhaustive",
                              control=pf.Control(q_over_w=controllers.CONTROLLER_Q_OVER_W), dt=1e-3,
                              initial_tip_displacement=0.05)
    assert rows["two actuators"].actuators == best.actuators
    assert rows["two actuators"].cost == pytest.approx(best.value, rel=1e-12)
    assert all(r.tip_rms > 0 and np.isfinite(r.settling_time) for r in comp.rows)


@pytest.mark.parametrize(("call", "name"), [
    (lambda: pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, noise=1e-6, process_noise=1e300), "process_noise"),
    (lambda: pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, noise="x"), "noise"),
    (lambda: pf.lqg(PIPE, 22.0, [0.5], q=1.0, r=1.0, dt=1e-3, noise=1e300), "noise"),
    (lambda: pf.lqr(PIPE, 22.0, [0.5], q="x", r=1.0, dt=1e-3), "q"),
    (lambda: pf.lqr(PIPE, 22.0, [0.5], q=1.0, r=1j, dt=1e-3), "r"),
    (lambda: pf.place_actuators(PIPE, 22.0, 1, objective="growth_rate", candidates=0.5j), "candidates"),
    (lambda: pf.state_space(PIPE, 22.0, [0.5], outputs=float("nan")), "outputs"),
])
def test_design_inputs_of_the_wrong_kind_are_value_errors_naming_them(call, name):
    with pytest.raises(ValueError, match=f"`{name}`"):
        call()
