"""The clean/faulty matrix of the run diagnostics: a run warns (``pipeflow.NumericalWarning``,
or the ``RuntimeWarning`` of unconverged corrector steps) exactly when its numbers are off.

"Off" is judged independently of the diagnostics, by the same run at a quarter of its step
(and, for an unconverged corrector, with passes enough to converge): a case is faulty when
its response moves by more than 3 % of its largest tip displacement, clean when it moves by
less than 1 %; every case of the matrix is one or the other (asserted), and it warns if and
only if it is faulty. The clean cases are the default scheme at the paper's speeds and at
28–30 m/s on 10 and 20 elements, every model option (gravity with a tip mass, damping,
springs, an end load, control, a base excitation, an unsteady flow, a short start) and the
paper's scheme where it is accurate (below v_cr, under control); the faulty ones are the
paper's scheme where it drifts (its own 22 m/s run included: its first-order step error is
10 % at Δt = 1 ms), where its parasitic axial mode grows, a step too coarse for the flutter
and too few corrector passes. The long version is ``benches/warning_matrix.py``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pipeflow as pf
import pytest

CLEAN, FAULTY = 0.01, 0.03


def _pipe(n=10, **kw):
    return pf.Pipe.lin_tsai_1997(n_elements=n, **kw)


def _ramp(t):
    return 20.0 + 4.0 * min(t / 2.0, 1.0)


CASES = {
    "default 22 m/s, 10 el": (_pipe(), 22.0, 5.0, {}),
    "default 26 m/s, 20 el": (_pipe(20), 26.0, 5.0, {}),
    "default 28 m/s, 10 el": (_pipe(), 28.0, 5.0, {}),
    "default 30 m/s, 20 el": (_pipe(20), 30.0, 5.0, {}),
    "default 22 m/s, hanging with a tip mass": (_pipe(orientation="hanging", tip_mass=0.005), 22.0, 3.0, {}),
    "default 22 m/s, standing, damped": (_pipe(orientation="standing", internal_damping=2e4, external_damping=0.01),
                                         22.0, 5.0, {}),
    "default 22 m/s, spring": (_pipe(springs=((0.5, 50.0, 0.1),)), 22.0, 5.0, {}),
    "default 22 m/s, follower end load": (_pipe(end_load=0.05, end_load_kind="follower"), 22.0, 5.0, {}),
    "default 22 m/s, controlled": (_pipe(), 22.0, 2.0, dict(control=pf.Control((0.5,), q_over_w=6.0))),
    "default 18 m/s, base excited": (_pipe(), 18.0, 2.0, dict(initial_tip_displacement=0.0, base=2.0)),
    "default, flow ramped 20 → 24 m/s": (_pipe(), _ramp, 4.0, {}),
    "default 22 m/s, a 0.05 s start": (_pipe(), 22.0, 0.05, {}),
    "paper scheme 18 m/s (below v_cr)": (_pipe(), 18.0, 0.9, dict(scheme="paper")),
    "paper scheme 22 m/s, controlled at mid-span": (_pipe(), 22.0, 0.9,
                                                    dict(scheme="paper", control=pf.Control((0.5,), q_over_w=6.0))),
    "generalized-α at ρ∞ = 1, 26 m/s": (_pipe(), 26.0, 3.0, dict(
        scheme="custom", formulation="consistent", integrator="generalized_alpha", rho_inf=1.0, corrector="newton",
        iterations=4)),
    "paper scheme 22 m/s (the paper's run)": (_pipe(), 22.0, 0.9, dict(scheme="paper")),
    "paper scheme 22 m/s, dt = 0.5 ms": (_pipe(), 22.0, 3.0, dict(scheme="paper", dt=5e-4)),
    "paper scheme 24 m/s, 10 el": (_pipe(), 24.0, 5.0, dict(scheme="paper")),
    "paper scheme 22.5 m/s, 20 el (parasitic axial mode)": (_pipe(20), 22.5, 10.0, dict(scheme="paper")),
    "default 22 m/s, dt = 8 ms": (_pipe(), 22.0, 5.0, dict(dt=8e-3)),
    "fixed-point corrector, 1 pass, dt = 2 ms": (_pipe(), 22.0, 3.0, dict(
        scheme="custom", formulation="consistent", integrator="generalized_alpha", rho_inf=0.9,
        corrector="fixed_point", iterations=1, dt=2e-3)),
}


def _run(pipe, v, duration, kw):
    kw = dict(kw)
    if kw.pop("base", None):
        dt = kw.get("dt", pf.simulation.default_dt(pipe, kw.get("scheme")))
        kw["base_acceleration"] = pf.random_base_acceleration(duration, dt, std=1.0, seed=7)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = pf.simulate(pipe, v, duration, record=("tip",), on_failure="return", progress=False, **kw)
    warned = [str(w.message) for w in caught if issubclass(w.category, (pf.NumericalWarning, RuntimeWarning))]
    return r, warned


def _reference(pipe, v, duration, kw, r):
    """The same run at Δt/4 (a base record refined by holding each sample: the same input
    signal), with passes enough to converge for a fixed-point corrector."""
    kw = dict(kw)
    dt = r.inputs.dt
    if kw.pop("base", None):
        ag = r.inputs.base_acceleration
        kw["base_acceleration"] = np.append(np.repeat(ag[:-1], 4), ag[-1])
    if kw.get("corrector") == "fixed_point":
        kw["iterations"] = 50
    kw["dt"] = dt / 4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pf.simulate(pipe, v, duration, record=("tip",), on_failure="return", progress=False, **kw)


def _error(r, ref):
    """|Δ of the largest tip |w| over the last second (the last half of a shorter run)| over
    the reference's largest |w|; 1 for a run that did not take every step."""
    if r.status == -1:
        return 1.0
    t_end = r.t[-1]
    window = (t_end - 1.0) if t_end >= 2.0 else t_end / 2
    a = np.abs(r.tip_displacement[r.t >= window - 1e-12]).max()
    a4 = np.abs(ref.tip_displacement[ref.t >= window - 1e-12]).max()
    return abs(a - a4) / np.abs(ref.tip_displacement).max()


@pytest.mark.parametrize("label", list(CASES))
def test_a_run_warns_exactly_when_its_step_refined_response_says_it_is_off(label):
    pipe, v, duration, kw = CASES[label]
    r, warned = _run(pipe, v, duration, kw)
    err = _error(r, _reference(pipe, v, duration, kw, r))
    faulty = err > FAULTY or r.stats.unconverged > 0
    print(f"\n[matrix] {label}: error {err:.4f}, unconverged {r.stats.unconverged}, "
          f"imbalance {r.diagnostics.energy_imbalance:.3g}, warned {bool(warned) or r.status == -1}")
    assert faulty or err < CLEAN, f"{label}: between clean and faulty ({err:.4f})"
    # a diverged run's status −1 and message say it in place of a warning
    assert (bool(warned) or r.status == -1) == faulty, (label, err, warned)
