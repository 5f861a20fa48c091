"""The error interval of ``check_convergence`` and the refinement of ``converge`` against
converged references.

The references (``tests/reference/convergence_refs.json``, written by
``benches/convergence_refs.py`` with their settings) are the limit cycles of 5 s runs at 160
elements and Δt = 0.125 ms on the default scheme, with the 80-element, 0.25 ms run beside
each (within 1.5e-5 m, 7e-5 relative, in amplitude): the paper's pipe horizontal and standing under
gravity, at 22, 24 and 26 m/s, the last second; and with a 10 % tip mass at 22 and 24 m/s (10 s
runs; 160 and 320 elements at 0.125 and 0.0625 ms at 24 m/s, 80 and 160 elements at 0.03125 and
0.015625 ms at 22 m/s, where the cycle drifts with Δt at the 1e-3 level until the step resolves
the tip's higher axial modes; at 26 m/s it sits on the first axial mode's resonance and is not
periodic: no reference is written there, see the bench). They come from runs far finer than any level
of the checks below (at most 80 elements at 1 ms), not from the estimator.

Measured when written: from 10 elements the observed mesh order of the amplitude is 4.5 at
22 m/s (the 10-element error, −1.16 %, is almost all in the first halving) and 1.1–1.6 at
24–26 m/s, so those levels are flagged not asymptotic and bounded conservatively; from 20
elements it is 1.8–2.4 (asymptotic) except at 22 m/s horizontal, where the 40- and
80-element values differ by 2e-6 m in the other direction (not monotone: flagged).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pipeflow as pf
import pytest

REFS = json.loads((Path(__file__).parent / "reference" / "convergence_refs.json").read_text())
DURATION, WINDOW = REFS["settings"]["duration"], REFS["settings"]["window"]
CASES = {(c["case"], c["flow_speed"]): c for c in REFS["cases"]}
RTOL = 1e-3


def simulation(case: dict, n_elements: int) -> pf.Simulation:
    pipe = pf.Pipe.lin_tsai_1997(n_elements=n_elements).replace(**case["pipe_changes"])
    return pf.Simulation(pipe, case["flow_speed"], case.get("duration", DURATION))


@pytest.fixture(scope="module")
def checks() -> dict:
    """For every case: ``converge`` from 10 elements and the checks from 10 and 20 elements
    at the default step (1 ms; 0.25 ms with a tip mass), taken from converge's own checks where
    it made them, keyed (n, "default")."""
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pf.NumericalWarning)
        for key, case in CASES.items():
            conv = pf.converge(simulation(case, 10), RTOL, window=WINDOW)
            reports = {(r.simulation.pipe.n_elements, r.simulation.dt): r for r in conv.reports}
            for n in (10, 20):
                dt = simulation(case, n).dt  # the default step (0.25 ms with a tip mass)
                if (n, dt) not in reports:
                    reports[n, dt] = pf.check_convergence(simulation(case, n), metrics=("amplitude", "frequency"),
                                                          window=WINDOW)
                reports[n, "default"] = reports[n, dt]
            out[key] = (conv, reports)
    return out


def test_references_are_periodic_and_agree_with_the_coarser_reference():
    assert {c for c, _ in CASES} >= {"plain", "standing"} and {v for _, v in CASES} == {22.0, 24.0, 26.0}
    for case in CASES.values():
        ref, chk = case["reference"], case["check"]
        assert abs(ref["drift"]) < 1e-4
        assert chk["amplitude"] == pytest.approx(ref["amplitude"], rel=2e-4)
        assert chk["frequency"] == pytest.approx(ref["frequency"], rel=1e-4)


@pytest.mark.parametrize("n_elements", [10, 20])
@pytest.mark.parametrize("key", sorted(CASES), ids=lambda k: f"{k[0]}-{k[1]:g}")
def test_interval_holds_the_converged_amplitude_and_frequency(checks, key, n_elements):
    _, reports = checks[key]
    rep = reports[n_elements, "default"]
    for metric in ("amplitude", "frequency"):
        m = rep[metric]
        lo, hi = m.interval
        ref = CASES[key]["reference"][metric]
        assert lo <= ref <= hi, (metric, m.interval, ref)
        # and the base run's error interval holds its true error
        elo, ehi = m.error_interval
        assert elo <= m.base - ref <= ehi
        assert m.error_bound >= abs(m.base - ref) / abs(ref)


def test_non_asymptotic_mesh_orders_are_flagged(checks):
    """From 10 elements the 24 m/s amplitude converges at an observed order ~1.1 (the
    reference's own differences: 10→20→40 elements halve the error, 20→40→80 quarter it),
    so the levels are flagged; from 20 elements they are asymptotic (order ~1.8)."""
    _, reports = checks["plain", 24.0]
    coarse, fine = reports[10, "default"]["amplitude"], reports[20, "default"]["amplitude"]
    assert not coarse.asymptotic and "not yet asymptotic" in coarse.note
    assert coarse.mesh_order == pytest.approx(1.1, abs=0.2)
    assert fine.asymptotic and fine.mesh_order == pytest.approx(1.85, abs=0.2)
    # the true error of each level against the reference: the order between them grows
    ref = CASES["plain", 24.0]["reference"]["amplitude"]
    err = [abs(reports[n, "default"]["amplitude"].base - ref) for n in (10, 20)]
    assert 1.0 < err[0] / err[1] < 3.0


@pytest.mark.parametrize("key", sorted(CASES), ids=lambda k: f"{k[0]}-{k[1]:g}")
def test_converge_meets_the_tolerance_against_the_reference(checks, key):
    conv, _ = checks[key]
    assert conv.met and conv.report.ok(RTOL)
    ref = CASES[key]["reference"]
    for metric in ("amplitude", "frequency"):
        chosen = conv.report[metric].base
        assert abs(chosen - ref[metric]) <= RTOL * abs(ref[metric]), metric
    # what it chose and what it cost
    n, dt = conv.simulation.pipe.n_elements, conv.simulation.dt
    assert conv.history[-1][:2] == (n, dt) and conv.history[0][:2] == (10, simulation(CASES[key], 10).dt)
    assert conv.runs >= 6 and conv.element_steps > 0 and conv.seconds > 0
    text = conv.to_text()
    assert f"with {n} elements and Δt = {dt:g} s" in text and "met" in text


def test_converge_bad_input():
    sim = simulation(CASES["plain", 22.0], 10)
    with pytest.raises(ValueError, match="rtol"):
        pf.converge(sim, 0.0)
    with pytest.raises(ValueError, match="max_refinements"):
        pf.converge(sim, 1e-3, max_refinements=-1)


def test_a_level_whose_response_is_irregular_gives_no_cycle_metric():
    """A level that does not settle on a cycle (two incommensurate tones: ``limit_cycle`` calls
    it irregular) is not compared: its amplitude and frequency raise, with the level and the
    reason, so the metric has no estimate and ``converge`` cannot meet a tolerance on it."""
    from types import SimpleNamespace

    import numpy as np
    from pipeflow.convergence import _amplitude, _frequency

    t = np.arange(0, 5.0 + 1e-12, 1e-3)
    w = 0.05 * np.sin(2 * np.pi * 10.0 * t) + 0.02 * np.sin(2 * np.pi * 10.0 * (np.sqrt(5) - 1) * t)
    res = SimpleNamespace(t=t, tip_displacement=w,
                          inputs=SimpleNamespace(pipe=SimpleNamespace(n_elements=20), dt=1e-3))
    for fn in (_amplitude, _frequency):
        with pytest.raises(ValueError, match="20 elements, dt = 0.001 s: the cycle peaks do not repeat"):
            fn(res, 1.0)
