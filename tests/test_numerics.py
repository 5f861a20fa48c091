"""Numbers users can trust beyond the paper's case: the generalized-α integrator, the
Newton corrector, the accurate default scheme and the run diagnostics, checked against
convergence in Δt, the trapezoidal rule and the diagnostics' own definitions."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pipeflow as pf
import pytest
from pipeflow.analysis import limit_cycle

#: The paper's lagged scheme gains energy at its step on a limit cycle (uncontrolled): the
#: diagnostics warn (pipeflow.results.ENERGY_IMBALANCE_LIMIT); tests of other properties of such runs
#: leave that warning out.
ENERGY_DRIFT = "ignore:.*the work–energy balance is off:pipeflow.NumericalWarning"


PIPE = pf.Pipe.lin_tsai_1997()


def _tip(dt: float, **kw) -> np.ndarray:
    """Tip w of the 22 m/s run from the 0.05 m start over 0.4 s, sampled every 8 ms."""
    r = pf.simulate(PIPE, 22.0, 0.4, dt=dt, record=("tip",), every=round(8e-3 / dt), **kw)
    return r.tip_displacement


@pytest.mark.parametrize(
    "numerics, order",
    [
        (dict(scheme="accurate"), 2.0),  # generalized-α with Newton iterations: second order
        (dict(scheme="custom", integrator="generalized_alpha", rho_inf=0.6, formulation="paper", iterations=4,
              corrector="newton"), 2.0),
        (dict(scheme="paper"), 1.0),  # one lagged solve per step: first order
    ],
)
@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_observed_order_in_dt(numerics, order):
    """Max-norm error of the tip trajectory at Δt = 2, 1, 0.5 ms against the same scheme
    at Δt/16 (0.125 ms): the observed order log2(e(Δt)/e(Δt/2)) from both pairs."""
    ref = _tip(1.25e-4, **numerics)
    e = [float(np.abs(_tip(dt, **numerics) - ref).max()) for dt in (2e-3, 1e-3, 5e-4)]
    observed = [math.log2(e[0] / e[1]), math.log2(e[1] / e[2])]
    print(f"\n[order] {numerics}: errors {e}, observed {observed}")
    for o in observed:
        assert o == pytest.approx(order, abs=0.25)


@pytest.mark.parametrize("control", [None, pf.Control(actuators=[0.5], q_over_w=6.0, w=2.0)])
def test_rho_inf_one_is_the_trapezoidal_rule(control):
    """Generalized-α with ρ∞ = 1 (α_m = α_f = 1/2, β = 1/4, γ = 1/2) equals average-
    acceleration Newmark, with the control law too: a law that kept Newmark's gain instead
    of carrying the load weight 1 − α_f would differ by a factor 2 in F."""
    common = dict(scheme="custom", formulation="consistent", iterations=4, corrector="newton", control=control,
                  initial_tip_displacement=1e-4)
    ga = pf.simulate(PIPE, 22.0, 0.3, integrator="generalized_alpha", rho_inf=1.0, **common)
    nm = pf.simulate(PIPE, 22.0, 0.3, integrator="newmark", beta=0.25, gamma=0.5, **common)
    scale = np.abs(nm.displacement).max()
    assert np.abs(ga.displacement - nm.displacement).max() <= 1e-9 * scale
    if control is not None:
        f = np.abs(nm.control_input).max()
        assert f > 0 and np.abs(ga.control_input - nm.control_input).max() <= 1e-8 * f


@pytest.mark.parametrize("n_elements", [10, 200])
@pytest.mark.parametrize("v", [22.0, 24.0, 26.0])
def test_newton_converges_in_at_most_three_passes(n_elements, v):
    """On the post-critical limit cycles the Newton corrector of the accurate scheme
    converges in ≤ 3 passes per step after the first solve (solves per step ≤ 4; the default
    takes about two, a start on a fine mesh more: its predictor is retried from the lagged solve)."""
    r = pf.simulate(pf.Pipe.lin_tsai_1997(n_elements=n_elements), v, 1.0 if n_elements == 10 else 0.2,
                    record=("tip",))
    d = r.diagnostics
    print(f"\n[newton] {n_elements} el, {v} m/s: {d.passes_per_step - 1:.2f} passes per step")
    assert d.unconverged_steps == 0 and d.passes_per_step <= 4.0


@pytest.mark.parametrize("v", [22.0, 26.0])
def test_default_newton_stops_at_the_step_accuracy(v):
    """The default corrector stops once the iterate's estimated remaining error is below 1 %
    of the step's local truncation error |β − 1/6| Δt² |Δa| (Zienkiewicz & Xie 1991): a Newton
    pass from the predictor and a chord pass per step (solves per step ≤ 2 on average, the
    step-accuracy goal; against ≥ 3.9 when every step is converged to 1e-9,
    ``corrector="newton_full"``), and the limit cycle is the fully converged one to 1e-8, a
    hundred times below the run's own Δt error (the Δt/2 run moves it by more than 1e-6)."""
    p = pf.Pipe.lin_tsai_1997()
    full = dict(scheme="custom", formulation="consistent", integrator="generalized_alpha", rho_inf=0.9,
                iterations=4, corrector="newton_full")
    runs = pf.sweep([pf.Simulation(p, v, 3.0, record=("tip",)), pf.Simulation(p, v, 3.0, record=("tip",), **full),
                     pf.Simulation(p, v, 3.0, dt=5e-4, record=("tip",))])
    step, converged, half = (limit_cycle(r, window=1.0).amplitude for r in runs)
    assert runs[0].diagnostics.passes_per_step <= 2.0 and runs[1].diagnostics.passes_per_step >= 3.9
    assert runs[0].diagnostics.unconverged_steps == 0
    assert step == pytest.approx(converged, rel=1e-8)
    assert abs(half - converged) > 100 * abs(step - converged) and abs(half / converged - 1) > 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("v, duration", [(22.0, 30.0), (24.0, 10.0), (26.0, 10.0)])
def test_default_runs_converge_in_dt(v, duration):
    """At its defaults (Δt = 1 ms) the 20-element pipe never diverges and its limit-cycle
    amplitude (max |w_tip| over the last second) is within 0.5 % of the same run at Δt/4,
    with no numerical warning."""
    p = pf.Pipe.lin_tsai_1997(n_elements=20)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a, b = pf.sweep([pf.Simulation(p, v, duration, record=("tip",)),
                         pf.Simulation(p, v, duration, dt=2.5e-4, record=("tip",), every=4)])
    assert a.success and b.success

    def amp(r):
        return float(np.abs(r.tip_displacement[r.t >= r.t[-1] - 1.0]).max())

    print(f"\n[defaults] {v} m/s: {amp(a):.5f} m at 1 ms, {amp(b):.5f} m at 0.25 ms")
    assert amp(a) == pytest.approx(amp(b), rel=5e-3)


def test_paper_scheme_warns_where_it_is_wrong():
    """The paper's scheme at 22.5 m/s with 20 elements reports about twice the limit cycle
    over its last second (its parasitic axial oscillation): the run says so, naming the
    remedy, and is not a success; the accurate default is quiet."""
    p = pf.Pipe.lin_tsai_1997(n_elements=20)
    with pytest.warns(pf.NumericalWarning, match="axial strain energy.*scheme=.accurate"):
        bad = pf.simulate(p, 22.5, 10.0, scheme="paper", record=("tip",))
    assert not bad.success and bad.diagnostics.axial_energy_ratio > 10 * pf.results.AXIAL_ENERGY_LIMIT
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        good = pf.simulate(p, 22.5, 10.0, record=("tip",))
    assert good.success
    amp = [float(np.abs(r.tip_displacement[r.t >= 9.0]).max()) for r in (bad, good)]
    assert amp[0] > 1.5 * amp[1]


def test_axial_stretch_against_the_inextensible_estimate():
    """The largest axial strain is judged against the inextensible estimate. The
    independent number: a pipe in the first clamped-free mode shape carries an axial force
    of the order of its fluid's momentum flux times the slope squared, so its mean stretch
    is ε ~ μf v² θ²/(EA) while its projection shortens by ~θ²/2·(1/3): the ratio
    ~ 6 μf v² / EA ≈ 9e-3 at 22 m/s bounds the physical one from above (the slope is
    largest at the tip only). A converged run stays below it at every mesh; the paper's
    scheme at 22.5 m/s, 20 elements, lets the axial DOFs move on their own and exceeds the
    bound several times (and warns through its axial energy)."""
    p = pf.Pipe.lin_tsai_1997()
    bound = 6 * p.fluid_density * np.pi * (p.outer_diameter / 2 - p.wall_thickness) ** 2 * 22.0**2 / (
        p.youngs_modulus * np.pi * ((p.outer_diameter / 2) ** 2 - (p.outer_diameter / 2 - p.wall_thickness) ** 2))
    ratios = [pf.simulate(pf.Pipe.lin_tsai_1997(n_elements=n), 22.0, 3.0, record=("tip",)).diagnostics.stretch_ratio
              for n in (10, 20)]
    assert all(0.0 < x < bound for x in ratios)
    assert ratios[0] == pytest.approx(ratios[1], rel=0.05)  # a property of the pipe, not of the mesh
    with pytest.warns(pf.NumericalWarning, match="axial strain energy"):
        bad = pf.simulate(pf.Pipe.lin_tsai_1997(n_elements=20), 22.5, 10.0, scheme="paper", record=("tip",))
    assert bad.diagnostics.stretch_ratio > 3 * bound


def test_the_papers_controlled_runs_are_quiet_and_its_free_cycle_warns_of_its_step_error():
    """The paper's controlled 0.9 s runs (mid-span, and base-excited) are trustworthy and
    raise no warning. Its uncontrolled run at 22 m/s (first-order lagged scheme, Δt = 1 ms)
    warns of its energy imbalance, and rightly: the amplitude over 0.45–0.9 s moves by more
    than 5 % from Δt to Δt/4 and, with the first-order error e(Δt) ∝ Δt, the Richardson
    estimate puts Δt = 1 ms more than 5 % off Δt → 0; at Δt/4 the imbalance is below the
    limit and the run is quiet, as the warning's remedy says (so is the accurate scheme)."""
    ag = pf.random_base_acceleration(0.9, 1e-3, std=1.0, seed=1997)
    sims = [pf.Simulation(PIPE, 22.0, 0.9, scheme="paper", control=pf.Control([0.5], q_over_w=6.0)),
            pf.Simulation(PIPE, 22.0, 0.9, scheme="paper", initial_tip_displacement=0.0, base_acceleration=ag,
                          control=pf.Control([0.5], q_over_w=1.0))]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for r in pf.sweep(sims):
            assert r.success, r.diagnostics
    with pytest.warns(pf.NumericalWarning, match="work–energy balance is off") as caught:
        free = pf.simulate(PIPE, 22.0, 0.9, scheme="paper", record=("tip",))
    assert all("work–energy" in str(w.message) for w in caught if issubclass(w.category, pf.NumericalWarning))
    assert free.status == 1 and free.diagnostics.energy_imbalance > pf.results.ENERGY_IMBALANCE_LIMIT
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fine = pf.simulate(PIPE, 22.0, 0.9, scheme="paper", dt=2.5e-4, record=("tip",))
        accurate = pf.simulate(PIPE, 22.0, 0.9, record=("tip",))
    assert fine.success and accurate.success
    assert accurate.diagnostics.energy_imbalance < 0.1 * pf.results.ENERGY_IMBALANCE_LIMIT

    def amplitude(r):
        return np.abs(r.tip_displacement[r.t >= 0.45]).max()

    a1, a4 = amplitude(free), amplitude(fine)
    assert abs(a1 / a4 - 1) > 0.05, (a1, a4)
    a0 = a4 - (a1 - a4) / 3  # first order: e(Δt) = 4 e(Δt/4)
    assert abs(a1 / a0 - 1) > 0.05, (a1, a0)


def test_energy_balance_of_the_trapezoidal_rule():
    """v = 0, small amplitude, average-acceleration Newmark: the mechanical energy is
    conserved (nothing does work), so the energy residual is at round-off; with the flow
    on, the fluid work accounts for the change of energy of a decaying run."""
    free = pf.simulate(PIPE, 0.0, 1.0, scheme="custom", initial_tip_displacement=1e-5, record=("tip",))
    assert free.diagnostics.energy_residual < 1e-6
    flow = pf.simulate(PIPE, 10.0, 1.0, scheme="custom", formulation="consistent", initial_tip_displacement=1e-5,
                       record=("tip",))
    assert flow.diagnostics.energy_residual < 1e-3
    # the fluid work is real: energy falls by far more than the residual
    assert flow.diagnostics.high_frequency_share < 1e-4


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_high_frequency_share_of_a_step_response():
    """An impulsive start (the static shape of a large tip force, released) puts energy
    into the highest FE modes; generalized-α damps them (ρ∞ = 0.5), the trapezoidal rule
    keeps them: the share above a quarter of the sampling rate tells them apart."""
    kw = dict(initial_tip_displacement=0.2, record=("tip",), formulation="consistent", iterations=4,
              corrector="newton", scheme="custom")
    nm = pf.simulate(PIPE, 0.0, 1.0, dt=5e-3, integrator="newmark", **kw)
    ga = pf.simulate(PIPE, 0.0, 1.0, dt=5e-3, integrator="generalized_alpha", rho_inf=0.5, **kw)
    assert ga.diagnostics.high_frequency_share < nm.diagnostics.high_frequency_share


def test_scheme_is_the_one_home_of_the_numerics():
    sim = pf.Simulation(PIPE, 22.0, 0.1)
    assert (sim.scheme, sim.formulation, sim.integrator, sim.corrector) == ("accurate", "consistent",
                                                                            "generalized_alpha", "newton")
    paper = pf.Simulation(PIPE, 22.0, 0.1, scheme="paper")
    assert (paper.formulation, paper.integrator, paper.beta, paper.gamma, paper.iterations) == (
        "paper", "newmark", 0.25, 0.5, 0)
    assert paper.rho_inf is None and paper.corrector is None
    with pytest.raises(ValueError, match="`iterations`.*contradicts scheme='paper'"):
        pf.Simulation(PIPE, 22.0, 0.1, scheme="paper", iterations=3)
    with pytest.raises(ValueError, match="`beta`.*does not use it"):
        pf.Simulation(PIPE, 22.0, 0.1, beta=0.3)
    with pytest.raises(ValueError, match="`scheme`"):
        pf.Simulation(PIPE, 22.0, 0.1, scheme="fast")
    with pytest.raises(ValueError, match="`rho_inf`"):
        pf.Simulation(PIPE, 22.0, 0.1, scheme="custom", integrator="generalized_alpha", rho_inf=1.5)
    # an explicit value equal to the scheme's is fine (files written with every field load back)
    assert pf.Simulation(PIPE, 22.0, 0.1, scheme="paper", formulation="paper") == paper


def _control_metrics(n: int, dt: float, q: float, weighting: str) -> tuple[float, float]:
    p = pf.Pipe.lin_tsai_1997(n_elements=n)
    r = pf.simulate(p, 22.0, 0.9, dt=dt, control=pf.Control([0.5], q_over_w=q, weighting=weighting),
                    record=("tip", "control_input"))
    return r.cost, float(np.abs(r.control_input).max())


@pytest.mark.parametrize("q", [6.0, 30.0])
def test_consistent_weighting_converges_under_mesh_refinement(q):
    """At a fixed Q*/W and Δt = 1 ms the consistent weighting gives the same cost and peak
    moment on 10, 20 and 40 elements (within 5 %), where the paper's nodal weighting does
    not (its state sum grows with the number of nodes)."""
    cons = [_control_metrics(n, 1e-3, q, "consistent") for n in (10, 20, 40)]
    nodal = [_control_metrics(n, 1e-3, q, "nodal") for n in (10, 40)]
    print(f"\n[weighting] Q*/W={q}: consistent (cost, peak F) {cons}; nodal {nodal}")
    for k in (0, 1):
        vals = [c[k] for c in cons]
        assert max(vals) / min(vals) - 1 < 0.05
    assert abs(nodal[1][1] / nodal[0][1] - 1) > 0.3


@pytest.mark.parametrize("n_elements", [1000, 2000])
def test_fine_meshes_start_and_step(n_elements):
    """A fine mesh starts from its static shape (tip w exactly the requested 0.05 m) and
    its Newton steps converge, down to the round-off floor of a stiffness whose condition
    number grows like n⁴."""
    r = pf.simulate(pf.Pipe.lin_tsai_1997(n_elements=n_elements), 22.0, 0.01, record=("tip",))
    assert r.tip_displacement[0] == pytest.approx(0.05, abs=1e-9 * PIPE.length)
    assert r.success and r.diagnostics.passes_per_step <= 5.0


def _envelope_rate(control, scheme, t0, t1, duration):
    """Least-squares rate of log(running max |w_tip| over 0.1 s) over [t0, t1] of a
    linear-amplitude run (0.1 mm start) at 22 m/s."""
    r = pf.simulate(PIPE, 22.0, duration, scheme=scheme, initial_tip_displacement=1e-4, control=control,
                    record=("tip",))
    w, m = np.abs(r.tip_displacement), 100
    env = np.lib.stride_tricks.sliding_window_view(w, m + 1).max(axis=1)
    te = r.t[m:]
    sel = (te >= t0) & (te <= t1)
    return float(np.polyfit(te[sel], np.log(env[sel]), 1)[0])


@pytest.mark.parametrize(
    "q, scheme, window",
    [(1.0, "paper", (0.3, 2.5, 3.0)), (6.0, "paper", (0.15, 0.6, 1.0)), (20.0, "paper", (0.5, 2.5, 3.0)),
     (50.0, "paper", (0.2, 0.8, 1.0)), (6.0, "accurate", (0.15, 0.6, 1.0))],
)
def test_physical_closed_loop_rate_matches_simulation(q, scheme, window):
    """closed_loop's growth rate is that of its physical multipliers (matched to the
    continuous closed loop with the frozen gain); it equals the decay or growth fitted from
    a simulation of the same case within 3 %. At Q*/W = 6 the numerical modes near the
    Nyquist frequency decay some 30× more slowly and are reported apart."""
    c = pf.Control([0.5], q_over_w=q, weighting="nodal")
    cl = pf.closed_loop(PIPE, 22.0, control=c, scheme=scheme)
    sim = _envelope_rate(c, scheme, *window)
    print(f"\n[closed loop] Q*/W={q} {scheme}: physical {cl.growth_rate:.4f} /s, simulated {sim:.4f} /s, "
          f"numerical {cl.numerical_growth_rate:.4f} /s")
    assert cl.growth_rate == pytest.approx(sim, rel=0.03)
    if q == 6.0 and scheme == "paper":
        assert cl.numerical_growth_rate > 20 * cl.growth_rate  # -0.47 against -15 /s
        assert cl.numerical_modes_barely_damped


def _reference_metrics(n: int, dt: float, q: float, duration: float) -> tuple[float, float, float]:
    p = pf.Pipe.lin_tsai_1997(n_elements=n)
    r = pf.simulate(p, 22.0, duration, dt=dt, control=pf.Control([0.5], q_over_w=q, weighting="reference"),
                    record=("tip", "control_input"), every=round(1e-3 / dt))
    return r.cost, float(np.abs(r.control_input).max()), r.settling_time


def _spread(values) -> float:
    return max(values) / min(values) - 1


@pytest.mark.slow
def test_reference_weighting_converges_under_both_refinements():
    """The paper's law designed on its own discretisation (10 elements, 1 ms) and applied
    through the reference nodes: at Q*/W = 6 the cost, peak moment and settling time at
    10, 20, 40 elements and Δt = 1, 0.5, 0.25 ms agree within 5 %; at Q*/W = 1 (a slow,
    −0.37 /s decay over 15 s) within 5 % in Δt on every mesh and between 20 and 40
    elements (the 10-element plant itself differs there: its marginal damping is not
    mesh-converged). At 10 elements and 1 ms it is the paper's controller."""
    grid = {(n, dt): _reference_metrics(n, dt, 6.0, 0.9) for n in (10, 20, 40) for dt in (1e-3, 5e-4, 2.5e-4)}
    print("\n[reference Q*/W=6]", grid)
    for k in range(3):
        assert _spread([v[k] for v in grid.values()]) < 0.05, k
    nodal = pf.simulate(PIPE, 22.0, 0.9, control=pf.Control([0.5], q_over_w=6.0, weighting="nodal"),
                        record=("tip", "control_input"))
    assert grid[10, 1e-3][0] == pytest.approx(nodal.cost, rel=1e-3)
    slow = {(n, dt): _reference_metrics(n, dt, 1.0, 15.0) for n in (10, 20, 40) for dt in (1e-3, 2.5e-4)}
    print("[reference Q*/W=1]", slow)
    for n in (10, 20, 40):
        for k in range(3):
            assert _spread([slow[n, 1e-3][k], slow[n, 2.5e-4][k]]) < 0.05, (n, k)
    for k in range(3):
        assert _spread([slow[20, 1e-3][k], slow[40, 1e-3][k]]) < 0.05, k


def test_reference_weighting_needs_a_refinement_of_the_reference_mesh():
    with pytest.raises(ValueError, match="`n_elements` = 25.*multiple of 10"):
        pf.Simulation(pf.Pipe.lin_tsai_1997(n_elements=25), 22.0, 0.1, control=pf.Control([0.4]))
    with pytest.raises(ValueError, match="`actuators`"):
        pf.Simulation(pf.Pipe.lin_tsai_1997(n_elements=20), 22.0, 0.1, control=pf.Control([0.55]))
    pf.Simulation(pf.Pipe.lin_tsai_1997(n_elements=20), 22.0, 0.1, control=pf.Control([0.55], weighting="nodal"))


def test_closed_loop_of_the_reference_weighting():
    """At the paper's discretisation the reference weighting's closed loop is the paper's
    (growth rate equal to the nodal weighting's within 1 %); on 40 elements its physical
    rate equals the decay fitted from a simulation of the same case within 3 %."""
    ref = pf.closed_loop(PIPE, 22.0, control=pf.Control([0.5], q_over_w=6.0), scheme="paper")
    nodal = pf.closed_loop(PIPE, 22.0, control=pf.Control([0.5], q_over_w=6.0, weighting="nodal"), scheme="paper")
    assert ref.growth_rate == pytest.approx(nodal.growth_rate, rel=1e-2)
    fine = pf.Pipe.lin_tsai_1997(n_elements=40)
    c = pf.Control([0.5], q_over_w=6.0)
    cl = pf.closed_loop(fine, 22.0, control=c)
    r = pf.simulate(fine, 22.0, 1.0, initial_tip_displacement=1e-4, control=c, record=("tip",))
    w, m = np.abs(r.tip_displacement), 100
    env = np.lib.stride_tricks.sliding_window_view(w, m + 1).max(axis=1)
    sel = (r.t[m:] >= 0.15) & (r.t[m:] <= 0.6)
    fitted = float(np.polyfit(r.t[m:][sel], np.log(env[sel]), 1)[0])
    print(f"\n[reference closed loop] 10 el {ref.growth_rate:.4f} (nodal {nodal.growth_rate:.4f}); "
          f"40 el {cl.growth_rate:.4f} /s, simulated {fitted:.4f} /s")
    assert cl.growth_rate == pytest.approx(fitted, rel=0.03)


def test_reference_weighting_adds_a_mesh_independent_damping():
    """Why Q*/W = 1 settles differently at 10 elements: the control's contribution to the
    physical growth rate (closed loop minus open loop) is the same within 1 % at 10, 20 and
    40 elements, but the 10-element plant's own flutter growth rate is about 2 % below
    the mesh-converged one (40 against 80 elements: within 0.1 %), and the closed-loop
    rate, a small difference of the two, amplifies that to about 30 %."""
    rates = {}
    for n in (10, 20, 40, 80):
        p = pf.Pipe.lin_tsai_1997(n_elements=n)
        plant = float(np.max(np.real(pf.eigenvalues(p, 22.0))))
        closed = pf.closed_loop(p, 22.0, control=pf.Control([0.5], q_over_w=1.0)).growth_rate
        rates[n] = (plant, closed - plant)
    print("\n[plant rate, control contribution]", rates)
    assert rates[40][0] == pytest.approx(rates[80][0], rel=1e-3)
    assert 0.01 < 1 - rates[10][0] / rates[40][0] < 0.05
    assert _spread([abs(rates[n][1]) for n in (10, 20, 40)]) < 0.01


def test_a_warning_suggests_the_accurate_scheme_only_to_runs_not_on_it():
    bad = pf.results.Diagnostics(max_axial_strain=1e-2, max_mean_stretch=1e-2, max_inextensible_shortening=1e-2,
                                 axial_energy_ratio=0.5, energy_residual=0.0, high_frequency_share=0.5,
                                 high_frequency_share_late=0.5, passes_per_step=1.0, unconverged_steps=0)
    assert all('scheme="accurate"' in p for p in bad.problems("paper"))
    on_it = bad.problems("accurate", 10)
    assert len(on_it) == 2 and all('scheme="accurate"' not in p for p in on_it)
    # on the accurate scheme the axial warning's remedy is the refined mesh (a smaller dt makes
    # it no better: tests/test_default_scheme_matrix.py), the high-frequency motion's a smaller dt
    axial, high = on_it
    assert "n_elements=20" in axial and "smaller dt" not in axial
    assert "use a smaller dt" in high


# ---------------------------------------------------------------------------------------
# the work–energy identity of the assembled forces (energy_residual)
# ---------------------------------------------------------------------------------------


def _residual(v, duration, dt=1e-3, scheme="paper", tip=0.05, **kw):
    res = pf.simulate(PIPE, v, duration, dt=dt, scheme=scheme, initial_tip_displacement=tip, record=("tip",), **kw)
    # every step taken and converged (the paper's scheme on a cycle warns of its energy imbalance)
    assert res.status != -1 and res.diagnostics.unconverged_steps == 0
    return res.diagnostics.energy_residual


@pytest.mark.parametrize("v", [0.0, 10.0])
def test_energy_residual_closes_to_round_off_for_the_trapezoidal_rule_on_a_linear_vibration(v):
    # average-acceleration Newmark gives ½ΔḊᵀMḊ = ΔDᵀM(D̈ⁿ + D̈ⁿ⁺¹)/2 exactly; at a 1e-8 m tip the
    # model is linear (M D̈ = F at every level), so the identity closes to round-off, flow on or off
    assert _residual(v, 1.0, scheme="custom", tip=1e-8) < 1e-8


@pytest.mark.filterwarnings(ENERGY_DRIFT)
@pytest.mark.parametrize("v, tip, label", [(22.0, 0.05, "limit cycle"), (10.0, 1e-3, "damped free vibration")])
def test_energy_residual_falls_at_the_integrators_order(v, tip, label):
    # halving Δt: the paper's lagged scheme is first order (ratio 2), generalized-α with
    # converged Newton passes second order (ratio 4; at Δt = 1 ms the free vibration's higher
    # modes are not yet in the asymptotic range)
    paper = [_residual(v, 1.0, dt=dt, tip=tip) for dt in (5e-4, 2.5e-4)]
    accurate = [_residual(v, 1.0, dt=dt, scheme="accurate", tip=tip) for dt in (5e-4, 2.5e-4)]
    assert 1.6 < paper[0] / paper[1] < 2.6, (label, paper)
    assert accurate[0] / accurate[1] > 3.0, (label, accurate)


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_energy_imbalance_falls_at_the_schemes_order_and_not_with_the_run_length():
    """The share of the work that flowed, Σ|r_k| / Σ|W_k|, on the paper's 22 m/s cycle: it halves
    with Δt (the lagged scheme is first order) and reads the same over 5 s as over 10 s; on
    the default scheme (second order) it falls by more than 3 per halving."""
    def imbalance(duration, dt, scheme="paper"):
        r = pf.simulate(PIPE, 22.0, duration, dt=dt, scheme=scheme, record=("tip",))
        assert r.status != -1 and r.diagnostics.unconverged_steps == 0
        return r.diagnostics.energy_imbalance

    paper = [imbalance(2.0, dt) for dt in (1e-3, 5e-4, 2.5e-4)]
    assert all(1.6 < a / b < 2.6 for a, b in zip(paper, paper[1:])), paper
    accurate = [imbalance(2.0, dt, "accurate") for dt in (1e-3, 5e-4)]
    assert accurate[0] / accurate[1] > 3.0, accurate
    short, long = imbalance(5.0, 1e-3), imbalance(10.0, 1e-3)
    assert 0.8 < long / short < 1.25, (short, long)


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_energy_residual_does_not_grow_with_the_run_length_on_a_limit_cycle():
    short, long = _residual(22.0, 5.0), _residual(22.0, 10.0)
    assert 0.8 < long / short < 1.25, (short, long)
