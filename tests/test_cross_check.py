"""Cross-check of the Rust core against the independent NumPy reference (a second implementation written from the paper).

Both start from the same initial state (``pipeflow.simulation.initial_state``: the non-linear
static shape under the tip force giving tip w = 0.05 m, at rest). Tolerances:
global matrices within 1e-12 of max|entry|; 900-step trajectories within 1e-9 in
max_t ‖D − D_ref‖∞ / max_t ‖D_ref‖∞; control input and cost within the same relative
tolerance. Measured when written: trajectories 2e-13 … 2.5e-12, control inputs ≤ 3.3e-13,
costs ≤ 1.6e-13, matrices ≤ 6.5e-16.

The reference is slow (≈ 0.7 ms a step, ≈ 3 ms with 3 corrector passes), so each case is
run once per module and shared.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import pipeflow as pf  # noqa: E402
from pipeflow.simulation import initial_state  # noqa: E402
from reference import numpy_pipe as ref  # noqa: E402

#: The paper's lagged scheme gains energy at its step on a limit cycle (uncontrolled): the
#: diagnostics warn (pipeflow.results.ENERGY_IMBALANCE_LIMIT); tests of other properties of such runs
#: leave that warning out.
ENERGY_DRIFT = "ignore:.*the work–energy balance is off:pipeflow.NumericalWarning"


V = 22.0
DT = 1e-3
N_STEPS = 900
RTOL = 1e-9


@pytest.fixture(scope="module")
def pipe() -> pf.Pipe:
    return pf.Pipe.lin_tsai_1997()


def _ref_args(p: pf.Pipe) -> dict:
    return dict(E=p.youngs_modulus, L=p.length, D=p.outer_diameter, t=p.wall_thickness, rho_p=p.pipe_density,
                rho_f=p.fluid_density, inertia=p.inertia)


def _props(p: pf.Pipe) -> dict:
    a = _ref_args(p)
    return ref.pipe_properties(a["E"], a["L"], a["D"], a["t"], a["rho_p"], a["rho_f"], inertia=a["inertia"])


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """max_t ‖a − b‖∞ / max_t ‖b‖∞ over a (time, …) history."""
    a = a.reshape(a.shape[0], -1)
    b = b.reshape(b.shape[0], -1)
    return float(np.abs(a - b).max() / np.abs(b).max())


# ---------------------------------------------------------------------------------------
# matrices
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("formulation", ["paper", "consistent"])
@pytest.mark.parametrize("v", [0.0, 18.0, 22.0])
@pytest.mark.parametrize("n_el", [2, 10, 40])  # the reference needs n_el >= 2
def test_global_matrices_straight(formulation, v, n_el):
    p = pf.Pipe.lin_tsai_1997(n_elements=n_el)
    rust = pf.global_matrices(p, v, formulation=formulation)
    numpy = ref.global_matrices(_props(p), n_el, v, formulation)
    for name, a, b in zip("MCK", rust, numpy, strict=False):
        assert a.shape == b.shape == (3 * n_el, 3 * n_el)
        scale = np.abs(b).max()
        if scale == 0.0:  # C at v = 0
            assert np.abs(a).max() == 0.0, name
        else:
            assert np.abs(a - b).max() <= 1e-12 * scale, (name, np.abs(a - b).max() / scale)


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_global_matrices_deformed(pipe, formulation):
    """M, C, K at a strongly deformed state (|θ| up to ≈ 0.45 rad) against the reference's
    assembly at the same chord angles."""
    s = pf.Stepper(pf.Simulation(pipe, V, DT, scheme="custom", dt=DT, initial_tip_displacement=0.3, formulation=formulation))
    for _ in range(57):
        s.step()
    D = s.displacement
    th = ref.chord_angles(_props(pipe), pipe.n_elements, D[1:].ravel())
    assert np.abs(th).max() > 0.3
    rust = pf.global_matrices(pipe, V, formulation=formulation, displacement=D)
    numpy = ref.global_matrices(_props(pipe), pipe.n_elements, V, formulation, thetas=th)
    for name, a, b in zip("MCK", rust, numpy, strict=True):
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max(), name
    with pytest.raises(ValueError, match="displacement"):
        pf.global_matrices(pipe, V, formulation=formulation, displacement=np.zeros(5))


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_energy_at_deformed_state(pipe, formulation):
    """Stepper.energy = ½ḊᵀM(θ)Ḋ + Σ½d_defᵀk_p d_def against the reference's energy with its
    M at the same chord angles, at a strongly deformed moving state (|θ| up to ≈ 0.45 rad)."""
    props = _props(pipe)
    s = pf.Stepper(pf.Simulation(pipe, V, DT, scheme="custom", dt=DT, initial_tip_displacement=0.3, formulation=formulation))
    for _ in range(57):
        s.step()
    D = s.displacement[1:].ravel()
    Vel = s.velocity[1:].ravel()
    th = ref.chord_angles(props, pipe.n_elements, D)
    assert np.abs(th).max() > 0.3
    M, _, _ = ref.global_matrices(props, pipe.n_elements, V, formulation, thetas=th)
    e_ref = ref.energy(props, pipe.n_elements, D, Vel, M)
    assert s.energy == pytest.approx(e_ref, rel=1e-12)


def test_initial_state_is_static(pipe):
    """The shared initial state solves K(θ)D = P + R_f(θ) for the reported tip force."""
    force, d0 = initial_state(pipe, 0.05)
    assert d0[-2] == pytest.approx(0.05, abs=1e-12 * pipe.length)
    props = _props(pipe)
    K = ref.global_matrices(props, pipe.n_elements, 0.0, "paper", thetas=ref.chord_angles(props, pipe.n_elements, d0))[2]
    rf = ref.fictitious_load(props, pipe.n_elements, 0.0, d0, "paper")
    P = np.zeros_like(d0)
    P[-2] = force
    resid = K @ d0 - P - rf
    assert np.abs(resid).max() <= 1e-9 * np.abs(K @ d0).max()


EXTRAS = dict(orientation="hanging", internal_damping=2e4, external_damping=0.02, tip_mass=0.004,
              tip_rotary_inertia=2e-7)


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
@pytest.mark.parametrize("extras", [EXTRAS, dict(EXTRAS, orientation="standing")])
def test_global_matrices_with_weight_damping_and_tip_mass(formulation, extras):
    """The straight pipe's M, C, K with gravity (K includes the weight's geometric
    stiffness), Kelvin–Voigt and external damping and a tip mass, against the reference."""
    p = pf.Pipe.lin_tsai_1997(n_elements=10, **extras)
    props = _props(p)
    g = p.gravity if extras["orientation"] == "hanging" else -p.gravity
    M, C, K = ref.global_matrices_with(props, 10, V, formulation, g, p.internal_damping / p.youngs_modulus,
                                       p.external_damping, p.tip_mass, p.tip_rotary_inertia)
    for name, a, b in zip("MCK", pf.global_matrices(p, V, formulation=formulation), (M, C, K), strict=True):
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max(), (name, np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.filterwarnings(ENERGY_DRIFT)
@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_trajectory_with_weight_damping_and_tip_mass(formulation):
    """900 steps of a hanging, damped pipe with a tip mass from its static start (which
    carries the weight) against the reference, within 1e-9."""
    p = pf.Pipe.lin_tsai_1997(**EXTRAS)
    _, d0 = initial_state(p, 0.05)
    r = pf.simulate(p, V, N_STEPS * DT, scheme="custom", dt=DT, initial_tip_displacement=0.05,
                    formulation=formulation, iterations=0)
    o = ref.simulate_reference(**_ref_args(p), n_el=p.n_elements, v=V, D0=d0, dt=DT, n_steps=N_STEPS,
                               formulation=formulation, g_axial=p.gravity,
                               kv_ratio=p.internal_damping / p.youngs_modulus, c_ext=p.external_damping,
                               tip_mass=p.tip_mass, tip_rotary_inertia=p.tip_rotary_inertia)
    D = r.displacement[:, 1:, :].reshape(N_STEPS + 1, -1)
    assert np.abs(o["D"]).max() > 1e-3
    assert _rel(D, o["D"]) <= RTOL, _rel(D, o["D"])


# ---------------------------------------------------------------------------------------
# trajectories
# ---------------------------------------------------------------------------------------
CONTROL = dict(actuators=[0.5], q_over_w=6.0, w=1.0)
CASES = {
    "paper": dict(formulation="paper"),
    "consistent": dict(formulation="consistent"),
    "paper-it3": dict(formulation="paper", iterations=3),
    "consistent-it3": dict(formulation="consistent", iterations=3),
    "paper-control": dict(formulation="paper", control=CONTROL),
    "consistent-control": dict(formulation="consistent", control=CONTROL),
    "paper-control-it3": dict(formulation="paper", control=CONTROL, iterations=3),
    "consistent-control-it3": dict(formulation="consistent", control=CONTROL, iterations=3),
    "paper-control-lagged": dict(formulation="paper", control=dict(CONTROL, law="lagged")),
    "paper-base": dict(formulation="paper", base=True),
    "consistent-base": dict(formulation="consistent", base=True),
}


def _run_pair(pipe: pf.Pipe, case: dict):
    formulation = case["formulation"]
    iterations = case.get("iterations", 0)
    ctrl = case.get("control")
    base = pf.random_base_acceleration(N_STEPS * DT, DT, std=1.0, seed=1) if case.get("base") else None
    w0 = 0.0 if base is not None else 0.05
    _, d0 = initial_state(pipe, w0)
    control = None if ctrl is None else pf.Control(**ctrl, weighting="nodal")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # unconverged corrector steps (iterations=3)
        r = pf.simulate(pipe, V, N_STEPS * DT, scheme="custom", dt=DT, initial_tip_displacement=w0, formulation=formulation,
                        iterations=iterations, control=control, base_acceleration=base)
    kw = {}
    if control is not None:
        nodes = [round(a * pipe.n_elements) for a in control.actuators]
        kw = dict(actuators=nodes, q_star=control.q_star, w=control.w, law=control.law, t_on=control.t_on)
    o = ref.simulate_reference(**_ref_args(pipe), n_el=pipe.n_elements, v=V, D0=d0, dt=DT, n_steps=N_STEPS,
                               formulation=formulation, iterations=iterations, base_acceleration=base, **kw)
    return r, o, d0


@pytest.fixture(scope="module")
def runs(pipe):
    cache: dict = {}

    def get(name):
        if name not in cache:
            cache[name] = _run_pair(pipe, CASES[name])
        return cache[name]

    return get


@pytest.mark.filterwarnings(ENERGY_DRIFT)
@pytest.mark.parametrize("name", list(CASES))
def test_trajectory(runs, name, record_property):
    r, o, d0 = runs(name)
    n = N_STEPS + 1
    assert r.t.shape == o["t"].shape == (n,)
    np.testing.assert_allclose(r.t, o["t"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(r.displacement[0, 1:].ravel(), d0)
    D = r.displacement[:, 1:, :].reshape(n, -1)
    Vel = r.velocity[:, 1:, :].reshape(n, -1)
    Acc = r.acceleration[:, 1:, :].reshape(n, -1)
    dev = dict(D=_rel(D, o["D"]), V=_rel(Vel, o["V"]), A=_rel(Acc, o["A"]))
    print(f"{name}: max_t|D−D_ref|∞/max_t|D_ref|∞ = {dev['D']:.3g}, V {dev['V']:.3g}, A {dev['A']:.3g}, "
          f"max|D_ref| = {np.abs(o['D']).max():.4g}")
    record_property("deviation", dev)
    assert np.abs(o["D"]).max() > 1e-3  # a non-trivial motion
    assert dev["D"] <= RTOL
    assert dev["V"] <= RTOL


@pytest.mark.parametrize("name", [k for k, c in CASES.items() if "control" in c])
def test_control_input_and_cost(runs, name):
    r, o, _ = runs(name)
    assert r.control_input.shape == o["F"].shape == (N_STEPS + 1, 1)
    assert np.abs(o["F"]).max() > 0
    dF = _rel(r.control_input, o["F"])
    dJ = _rel(r.cost_history, o["cost_history"])
    dcost = abs(r.cost - o["cost"]) / abs(o["cost"])
    print(f"{name}: control input {dF:.3g}, cost history {dJ:.3g}, cost {dcost:.3g} (cost = {o['cost']:.6g})")
    assert dF <= RTOL
    assert dJ <= RTOL
    assert dcost <= RTOL


@pytest.mark.parametrize("name", [k for k, c in CASES.items() if c.get("iterations")])
def test_corrector_passes_agree(runs, name):
    """Both stop at ‖ΔD‖∞ ≤ 1e-10 L; the pass counts agree (to 1 % for borderline steps)."""
    r, o, _ = runs(name)
    n_ref = int(o["passes"].sum())
    print(f"{name}: corrector passes Rust {r.stats.iterations}, reference {n_ref}")
    assert abs(r.stats.iterations - n_ref) <= 0.01 * n_ref


def test_base_excitation_includes_root_coupling(pipe, runs):
    """The base load is −M_full r a_g on the free DOFs, with the root node moving with the base
    (M_fc·1 included). Dropping that coupling (the reference's former −M_ff r a_g) changes the
    response by ≈ 1 %, far beyond the 1e-9 agreement: the cross-check does see this term."""
    r, o, _ = runs("paper-base")
    saved = ref._root_w_mass_coupling
    try:
        ref._root_w_mass_coupling = lambda em, th: np.zeros(3 * len(th))
        _, o_old, _ = _run_pair(pipe, CASES["paper-base"])
    finally:
        ref._root_w_mass_coupling = saved
    D = r.displacement[:, 1:, :].reshape(N_STEPS + 1, -1)
    assert _rel(D, o["D"]) <= RTOL
    assert _rel(D, o_old["D"]) > 1e-3
