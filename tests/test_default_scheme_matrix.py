"""The default scheme over the model options: periodic limit cycles, no warning, converged.

The paper's pipe with tip masses of 0, 10 and 30 % of (μp + μf)L, hanging and standing, with
Kelvin–Voigt damping, above its critical speed, and under the paper's control with a tip
actuator, run with the default scheme (consistent formulation, generalized-α ρ∞ = 0.9, Newton)
at Δt = 1 ms. Independent numbers: EXUDYN's ALE-ANCF cable for the 10 %-tip case (below), the
critical speeds (the continuum tests of test_linear.py pin pf.critical_flow_speed). The long
cases (40 elements, the speeds up to 30 m/s, every mesh) are ``benches/axial_matrix.py``.

A ``pipeflow.NumericalWarning`` fails any of these tests (pytest's filterwarnings = error).
"""

from __future__ import annotations

import warnings

import numpy as np
import pipeflow as pf
import pytest
from pipeflow.analysis import limit_cycle
from pipeflow.results import AXIAL_ENERGY_LIMIT

#: EXUDYN 1.13.6 references, ALE-ANCF cable: ALECable2D elements sharing one ALE coordinate
#: held at v (movingMassFactor μf/(μp + μf)), EI and EA of the paper's pipe (E = 2.5217e8 Pa,
#: L = 0.6858 m, D = 9.525 mm, t = 1.5875 mm, ρp = 852.59, ρf = 1000 kg/m³, exact annulus I,
#: horizontal, undamped), the tip mass a MassPoint2D on the tip node, root clamped (x, y and the
#: slope's y), released at rest from the static shape under the transverse tip force that gives
#: tip w = 0.05 m; generalized-α ρ∞ = 0.9, full Newton (tolerances 1e-8 / 1e-10), adaptive step
#: from Δt = 0.125 ms with a tip mass (1 ms without: that cycle changes by under 0.05 % at
#: 0.125 ms in pipeflow), EigenSparse, 8 s (`python benches/exudyn_tip.py TIP V N 8 DT 0.9`).
#: Measured: max |tip w| [m] and the frequency [Hz] from the upward crossings, over the last
#: second (the second before agrees to 0.04 %). The model is benches/vs_exudyn.py's with the
#: point mass added. Key: (tip mass / ((μp + μf)L), v [m/s]); value: {elements: (amplitude,
#: frequency)}. The issue that asked for them quoted 0.104 m and 13.0 Hz at 16 and 32 elements
#: for the first.
EXUDYN = {
    (0.1, 19.5): {16: (0.10392, 12.980), 32: (0.10408, 12.978)},
    (0.0, 30.0): {16: (0.19606, 14.955), 32: (0.19530, 14.992)},
    (0.3, 10.0): {16: (0.13008, 4.573)},
    (0.3, 12.0): {16: (0.21527, 4.393)},
    (0.3, 8.8): {16: (0.04922, 5.043)},  # 40 s, Δt = 1 ms: the cycle just above v_cr = 8.49 m/s settles slowly
    # hanging (the weight of pipe, fluid and tip along the axis, g = 9.81 m/s², in the static start too)
    (0.1, 22.0, "hanging"): {32: (0.15064, 13.034)},
    (0.0, 26.0, "hanging"): {32: (0.22998, 11.199)},
}
#: EXUDYN's largest axial strain |ε| of any element over the last 2 s (arc length of the cubic
#: ANCF element over its reference length, − 1; benches/exudyn_tip.py) at its finest mesh:
#: (tip share, v) → (elements, strain).
EXUDYN_STRAIN = {(0.1, 19.5): (32, 8.10e-4), (0.0, 30.0): (32, 6.47e-4), (0.3, 10.0): (16, 2.67e-4),
                 (0.3, 12.0): (16, 4.36e-4), (0.3, 8.8): (16, 6.24e-5), (0.1, 22.0, "hanging"): (32, 1.10e-3),
                 (0.0, 26.0, "hanging"): (32, 5.36e-4)}
#: Run lengths [s] other than 8 s (the same for EXUDYN's run).
DURATION = {(0.3, 8.8): 40.0}
#: EXUDYN (settings above) for a 30 % tip at 15 m/s (1.8 v_cr), 8 s: {(elements, Δt [s]): (max |tip w|
#: over the last second [m], over the second before [m], upward-crossing frequency of the last
#: second [Hz], largest axial strain |ε| of any element over the last 2 s: arc length of the
#: cubic ANCF element over its reference length, − 1)}. Beyond it EXUDYN's axial motion runs
#: away at Δt = 1 ms (a 30 % tip at 22 m/s: strain 29.5 at 16 elements within 3 s; a 10 % tip at
#: 30 m/s: 20.7 and 23 at 8 and 16 elements) or its solver stops (a 30 % tip at 30 m/s), so no
#: reference exists there (docs/theory.md).
EXUDYN_STRETCHING = {
    (16, 1e-3): (0.10243, 0.14825, 12.909, 9.10e-3),
    (32, 1e-3): (0.18546, 0.20946, 9.094, 7.37e-3),
    (16, 1.25e-4): (0.24360, 0.24519, 4.530, 1.11e-2),
}


def pipe(n: int, tip: float = 0.0, **kw) -> pf.Pipe:
    base = pf.Pipe.lin_tsai_1997(n_elements=n)
    mu = base.pipe_mass_per_length + base.fluid_mass_per_length
    return pf.Pipe.lin_tsai_1997(n_elements=n, tip_mass=tip * mu * base.length, **kw)


def chord_strain(r, p: pf.Pipe) -> float:
    """The largest axial strain |ε| of any element over the last 2 s of `r` (recorded with its
    displacement): the co-rotational element's chord stretch."""
    l = p.length / p.n_elements
    d = r.displacement[r.t > r.t[-1] - 2.0]
    return float(np.abs(np.hypot(l + d[:, 1:, 0] - d[:, :-1, 0], d[:, 1:, 1] - d[:, :-1, 1]) / l - 1).max())


def cycle(p: pf.Pipe, v: float, duration: float = 8.0, dt: float | None = None, record=("tip",), **kw):
    """(amplitude over the last second, frequency, amplitude over the second before, result)."""
    r = pf.simulate(p, v, duration, dt=dt, record=record, progress=False, **kw)
    lc = limit_cycle(r, window=1.0)
    prev = np.abs(r.tip_displacement[(r.t > duration - 2.0) & (r.t <= duration - 1.0)]).max()
    return lc.amplitude, lc.frequency, prev, r


@pytest.mark.parametrize("key", sorted(EXUDYN, key=str), ids=str)
def test_heavy_tip_cycle_matches_exudyn_without_a_warning(key):
    """40 elements: EXUDYN's cycle (its finest mesh) within 0.5 % in amplitude and frequency and
    its largest axial strain within 5 %, periodic, no warning: a 10 % tip at 19.5 m/s (critical speed 18.08 m/s) and 26 m/s, a 30 %
    tip at 8.8 (40 s), 10 and 12 m/s (critical speed 8.49 m/s), no tip at 30 m/s; hanging, a 10 %
    tip at 22 m/s and none at 26 m/s.
    (20 elements: 103.51 mm at 19.5 m/s, -0.56 % off EXUDYN's 32-element cycle, its own mesh
    error 0.39 %: see test_heavy_tip_cycle_is_converged_in_dt_within_the_mesh_error.)"""
    n = 40
    tip, v, *orientation = key
    p = pipe(n, tip, **(dict(orientation=orientation[0]) if orientation else {}))
    amp, f, prev, r = cycle(p, v, duration=DURATION.get(key, 8.0), record=("tip", "displacement"))
    ref_amp, ref_f = EXUDYN[key][max(EXUDYN[key])]
    strain, ref_strain = chord_strain(r, p), EXUDYN_STRAIN[key][1]
    print(f"\n[{key}, {n} el] {amp * 1e3:.2f} mm ({100 * (amp / ref_amp - 1):+.2f} %), "
          f"{f:.3f} Hz ({100 * (f / ref_f - 1):+.2f} %), axial strain {strain:.3e} ({100 * (strain / ref_strain - 1):+.1f} %), "
          f"axial ratio {r.diagnostics.axial_energy_ratio:.4f}")
    # measured (amplitude / frequency): 10 % tip 19.5 m/s -0.17 % / +0.01 %, 26 m/s +0.09 % / -0.15 %;
    # 30 % tip 10 m/s +0.03 % / 0.00 %, 12 m/s -0.01 % / 0.00 %; no tip 30 m/s -0.14 % / +0.09 %
    assert amp == pytest.approx(ref_amp, rel=5e-3)
    assert f == pytest.approx(ref_f, rel=5e-3)
    # the axial dynamics the growth was about: the largest stretch of the cycle is EXUDYN's to
    # 5 % (measured -2.7 … +1.3 %; EXUDYN's own 16 → 32-element change at 19.5 m/s: 2.5 %)
    assert strain == pytest.approx(ref_strain, rel=5e-2)
    assert abs(amp / prev - 1) <= 2e-3
    assert r.diagnostics.axial_energy_ratio < AXIAL_ENERGY_LIMIT / 3


def test_heavy_tip_cycle_is_converged_in_dt_within_the_mesh_error():
    """10 % tip, 19.5 m/s, 20 elements at the default step (0.25 ms with a tip mass): halving Δt
    changes the amplitude by less than doubling the elements does, and the 20-element cycle is
    within 1 % of EXUDYN's."""
    p = pipe(20, 0.1)
    amp, *_ = cycle(p, 19.5)
    half, *_ = cycle(p, 19.5, dt=pf.Simulation(p, 19.5, 8.0).dt / 2)
    finer, *_ = cycle(pipe(40, 0.1), 19.5)
    assert abs(half - amp) <= abs(finer - amp)
    assert amp == pytest.approx(EXUDYN[0.1, 19.5][32][0], rel=1e-2)


CASES = [
    # (tip share, speed [m/s], pipe options)
    (0.0, 22.0, {}),
    (0.0, 26.0, {}),
    (0.0, 30.0, {}),
    (0.1, 18.5, {}),
    (0.1, 21.0, {}),
    (0.1, 24.0, {}),
    (0.3, 10.0, {}),
    (0.3, 12.0, {}),
    (0.0, 26.0, dict(orientation="hanging")),
    (0.0, 26.0, dict(orientation="standing")),
    (0.1, 22.0, dict(orientation="hanging")),
    (0.0, 26.0, dict(internal_damping=2e4)),
    (0.1, 22.0, dict(internal_damping=2e4)),
]


@pytest.mark.parametrize("tip, v, options", CASES)
def test_default_scheme_gives_a_periodic_converged_cycle_without_a_warning(tip, v, options):
    """20 elements, Δt = 1 ms, 8 s: above the critical speed, the last two seconds' amplitudes
    within 0.2 %, the axial energy far below the warning's limit, and the amplitude at
    40 elements within 1 % (the mesh error at 20 elements: 0.1-0.7 % in benches/axial_matrix.py)."""
    p = pipe(20, tip, **options)
    assert v > pf.critical_flow_speed(p)
    amp, f, prev, r = cycle(p, v)
    finer, *_ = cycle(pipe(40, tip, **options), v)
    print(f"\n[{tip:.0%} tip {options} {v} m/s] {amp * 1e3:.2f} mm {f:.3f} Hz; 40 el {finer * 1e3:.2f} mm; "
          f"ratio {r.diagnostics.axial_energy_ratio:.4f}")
    assert abs(amp / prev - 1) <= 2e-3
    assert r.diagnostics.axial_energy_ratio < AXIAL_ENERGY_LIMIT / 3
    assert finer == pytest.approx(amp, rel=1e-2)


@pytest.mark.parametrize("q", [1.0, 2.0, 4.0, 6.0])
def test_tip_actuator_at_the_papers_weights_runs_without_a_warning(q):
    """The paper's instantaneous optimal control with one actuator at the tip, Q*/W = 1 … 6 at
    22 m/s, 20 elements (on 10 the run at Q*/W = 5-6 is not mesh-converged, 12-18 %, and
    warns: benches/axial_matrix.py): no warning (the axial energy ratio 0.0002-0.0063), the
    response at 40 elements within 5 % (the tip moment does not settle this pipe: the
    amplitude grows to 0.15-0.48 m)."""
    kw = dict(control=pf.Control(actuators=(1.0,), q_over_w=q), record=("tip",), progress=False)
    r = pf.simulate(pipe(20), 22.0, 6.0, **kw)
    fine = pf.simulate(pipe(40), 22.0, 6.0, **kw)
    w, wf = (np.abs(x.tip_displacement[x.t > 5.0]).max() for x in (r, fine))
    print(f"\n[tip actuator Q*/W = {q}] {w:.4f} m (40 el {wf:.4f} m), ratio {r.diagnostics.axial_energy_ratio:.4f}")
    assert r.diagnostics.axial_energy_ratio < AXIAL_ENERGY_LIMIT
    assert wf == pytest.approx(w, rel=5e-2)


# -- the warnings' remedies ------------------------------------------------------------------


def test_the_axial_warnings_remedy_on_the_default_scheme_lowers_the_axial_energy():
    """A default-scheme run on 10 elements that warns of strong stretching (a tip actuator at
    Q*/W = 6, 22 m/s; its response 12-18 % off the 20-element one) names the refined mesh as
    the remedy: the same run on 20 elements has a lower axial energy ratio, below the limit,
    and its response is within 5 % of the 40-element one."""
    kw = dict(record=("tip",), progress=False, control=pf.Control(actuators=(1.0,), q_over_w=6.0))
    with pytest.warns(pf.NumericalWarning, match="refine the mesh") as caught:
        r = pf.simulate(pipe(10), 22.0, 3.0, **kw)
    assert "n_elements=20" in str(caught[0].message)
    fixed = pf.simulate(pipe(20), 22.0, 3.0, **kw)
    finer = pf.simulate(pipe(40), 22.0, 3.0, **kw)
    print(f"\n[remedy] ratio {r.diagnostics.axial_energy_ratio:.4f} -> {fixed.diagnostics.axial_energy_ratio:.4f}")
    assert fixed.diagnostics.axial_energy_ratio < r.diagnostics.axial_energy_ratio
    assert fixed.diagnostics.axial_energy_ratio < AXIAL_ENERGY_LIMIT
    w10, w20, w40 = (np.abs(x.tip_displacement[x.t > 2.0]).max() for x in (r, fixed, finer))
    assert abs(w20 / w40 - 1) < 5e-2 < abs(w10 / w40 - 1)


def test_the_axial_warnings_remedy_on_the_paper_scheme_lowers_the_axial_energy():
    """The paper's scheme at 22.5 m/s, 20 elements, warns of the parasitic axial oscillation and
    names the accurate scheme: with it the ratio falls below the limit."""
    with pytest.warns(pf.NumericalWarning, match="accurate scheme") as caught:
        r = pf.simulate(pipe(20), 22.5, 10.0, scheme="paper", record=("tip",), progress=False)
    assert "parasitic axial oscillation" in str(caught[0].message)
    fixed = pf.simulate(pipe(20), 22.5, 10.0, scheme="accurate", record=("tip",), progress=False)
    print(f"\n[remedy, paper] ratio {r.diagnostics.axial_energy_ratio:.4f} -> {fixed.diagnostics.axial_energy_ratio:.4f}")
    assert fixed.diagnostics.axial_energy_ratio < min(r.diagnostics.axial_energy_ratio, AXIAL_ENERGY_LIMIT)


@pytest.mark.filterwarnings("ignore:.*did not converge within:RuntimeWarning")
def test_the_unconverged_steps_remedy_lowers_the_unconverged_count():
    """Fixed-point passes at Δt = 2 ms, 22 m/s: with iterations=2 most steps do not converge and
    the diagnostics name "raise `iterations` or use a smaller dt"; either lowers the count."""
    kw = dict(scheme="custom", formulation="consistent", integrator="generalized_alpha", rho_inf=0.9,
              corrector="fixed_point", record=("tip",), progress=False)
    r = pf.simulate(pipe(10), 22.0, 3.0, dt=2e-3, iterations=2, **kw)
    problem = r.diagnostics.problems("custom")[-1]
    assert "did not converge" in problem and "raise `iterations` or use a smaller dt" in problem
    more = pf.simulate(pipe(10), 22.0, 3.0, dt=2e-3, iterations=4, **kw)
    finer = pf.simulate(pipe(10), 22.0, 3.0, dt=1e-3, iterations=2, **kw)
    print(f"\n[unconverged] {r.stats.unconverged} of {r.stats.steps}; iterations=4: {more.stats.unconverged}; "
          f"dt/2: {finer.stats.unconverged} of {finer.stats.steps}")
    assert more.stats.unconverged < r.stats.unconverged
    assert finer.stats.unconverged / finer.stats.steps < r.stats.unconverged / r.stats.steps


def test_the_high_frequency_warnings_remedy_lowers_the_high_frequency_share():
    """The default scheme at Δt = 8 ms (22 m/s, 10 elements; a quarter of the sampling rate is
    31 Hz, three times the ~10 Hz flutter) warns of unresolved high-frequency motion and, being
    on the accurate scheme already, names "a smaller dt": at Δt = 4 ms the share of the response
    energy above a quarter of the sampling rate falls below the limit."""
    from pipeflow.results import HIGH_FREQUENCY_LIMIT

    with pytest.warns(pf.NumericalWarning, match="use a smaller dt") as caught:
        r = pf.simulate(pipe(10), 22.0, 5.0, dt=8e-3, record=("tip",), progress=False)
    assert "unresolved high-frequency motion" in str(caught[0].message)
    fixed = pf.simulate(pipe(10), 22.0, 5.0, dt=4e-3, record=("tip",), progress=False)
    print(f"\n[remedy, high frequency] share {r.diagnostics.high_frequency_share:.3g} -> "
          f"{fixed.diagnostics.high_frequency_share:.3g}")
    assert r.diagnostics.high_frequency_share > HIGH_FREQUENCY_LIMIT
    assert fixed.diagnostics.high_frequency_share < HIGH_FREQUENCY_LIMIT


def test_a_heavy_tip_far_above_its_critical_speed_stretches_strongly_with_no_converged_cycle_in_exudyn_either():
    """A 30 % tip at 15 m/s (1.8 v_cr): EXUDYN has no converged cycle (102-244 mm, 4.5-12.9 Hz
    over its meshes and steps, irregular at 1 ms) and stretches more than 10 times as much as its
    periodic cycle at 12 m/s (axial strain 7e-3 to 1.1e-2 against 4.4e-4). The default scheme
    says the same: its response is no limit cycle at 20 and 40 elements, its largest axial strain
    is more than 10 times EXUDYN's at 12 m/s, and the run warns that the pipe stretches more than
    its cycle explains; the warning's own test (refine the mesh) keeps the ratio above the limit
    on 40 elements, which the warning reads as physical."""
    ref = EXUDYN_STRETCHING
    amps = [a for a, *_ in ref.values()]
    assert max(amps) / min(amps) > 2.0
    assert all(strain > 10 * EXUDYN_STRAIN[0.3, 12.0][1] for *_, strain in ref.values())
    for n in (20, 40):
        p = pipe(n, 0.3)
        with pytest.warns(pf.NumericalWarning, match="refine the mesh"):
            r = pf.simulate(p, 15.0, 8.0, record=("tip", "displacement"), progress=False)
        lc = limit_cycle(r, window=1.0)
        strain = chord_strain(r, p)
        print(f"\n[30 % tip, 15 m/s, {n} el] {lc.state}, {lc.amplitude * 1e3:.1f} mm, strain {strain:.2e}, "
              f"ratio {r.diagnostics.axial_energy_ratio:.3f}")
        assert lc.state != "limit cycle"
        assert strain > 10 * EXUDYN_STRAIN[0.3, 12.0][1]
        assert r.diagnostics.axial_energy_ratio > AXIAL_ENERGY_LIMIT


def test_a_divergence_names_a_smaller_dt_and_the_smaller_dt_runs_through():
    """A 30 % tip at 22 m/s (2.6 v_cr), 20 elements: at Δt = 1 ms (explicit; the default with a tip
    mass is 0.25 ms) the accurate scheme loses the motion within 0.6 s (the state passes 10 L)
    and the error's note names a smaller dt (1/4); at Δt = 0.25 ms the same 2 s run stays
    bounded (|tip| < L). (EXUDYN's axial motion
    runs away at this case: no reference says what the bounded motion should be.)"""
    p = pipe(20, 0.3)
    with pytest.raises(pf.DivergenceError) as caught:
        pf.simulate(p, 22.0, 2.0, dt=1e-3, record=("tip",), progress=False)
    notes = " ".join(getattr(caught.value, "__notes__", []))
    assert "use a smaller dt" in notes and "0.00025" in notes
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pf.NumericalWarning)  # it stretches strongly: see above
        r = pf.simulate(p, 22.0, 2.0, dt=2.5e-4, record=("tip",), progress=False)
    assert r.stats.steps == r.inputs.n_steps
    assert np.abs(r.tip[:, :2]).max() < p.length  # (u, w) of the tip


#: EXUDYN (settings above) near the first axial mode's resonance, a 10 % tip at 26 m/s, 8 s:
#: {(elements, Δt [s]): max |tip w| over the last second [m]}. At Δt = 1 ms the step detunes the
#: axial mode (the integrator's frequency error there is 7-9 %) and the cycle is 9-10 % smaller.
EXUDYN_RESONANCE = {(16, 1.25e-4): 0.22895, (32, 1.25e-4): 0.22107, (16, 1e-3): 0.20855, (32, 1e-3): 0.20876}


def test_near_the_axial_resonance_the_default_step_follows_exudyns_converged_step():
    """A 10 % tip at 26 m/s: EXUDYN at Δt = 0.125 ms gives 228.95 and 221.07 mm at 16 and 32
    elements, 9.8 % and 5.9 % above its own 1-ms cycles: a 1-ms step misses the resonance of
    the first axial mode with the cycle's harmonics. The default step (0.25 ms with a tip
    mass) has it: 20 and 40 elements within 2 % of EXUDYN's 16 and 32 elements at its fine
    step, while an explicit 1-ms step gives the detuned cycle (within 0.5 % of EXUDYN's)."""
    fine = {n: cycle(pipe(n, 0.1), 26.0)[0] for n in (20, 40)}
    coarse = cycle(pipe(20, 0.1), 26.0, dt=1e-3)[0]
    print(f"\n[10 % tip, 26 m/s] default step: {fine[20] * 1e3:.2f} / {fine[40] * 1e3:.2f} mm at 20 / 40 el; "
          f"1 ms: {coarse * 1e3:.2f} mm at 20 el")
    assert fine[20] == pytest.approx(EXUDYN_RESONANCE[16, 1.25e-4], rel=2e-2)
    assert fine[40] == pytest.approx(EXUDYN_RESONANCE[32, 1.25e-4], rel=2e-2)
    assert coarse == pytest.approx(EXUDYN_RESONANCE[32, 1e-3], rel=5e-3)


def test_near_the_axial_resonance_under_gravity_the_response_is_irregular_as_exudyns():
    """Hanging, a 10 % tip at 26 m/s: EXUDYN at Δt = 0.125 ms is not a clean cycle
    (``limit_cycle``: irregular; 214.93 and 213.78 mm at 16 and 32 elements). The default scheme
    at 40 elements is within 1 % of EXUDYN's 32 elements and not a limit cycle either."""
    r = cycle(pipe(40, 0.1, orientation="hanging"), 26.0)[3]
    lc = limit_cycle(r, window=1.0)
    print(f"\n[hanging, 10 % tip, 26 m/s, 40 el] {lc.amplitude * 1e3:.2f} mm, {lc.state}")
    assert lc.amplitude == pytest.approx(0.21378, rel=1e-2)
    assert lc.state == "irregular"
