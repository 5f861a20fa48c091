"""Lin & Tsai (1997) §4: every figure function, the claims of §4 and the report.

Settings (SI units): flow speed v = 22 m/s (18 m/s for Fig 3), Δt = 1e-3 s,
0.9 s, initial disturbance the static tip-loaded shape with tip w = 0.05 m
(an assumption: the paper gives none), base excitation white Gaussian with
std 1 m/s² and seed ``paper.BASE_SEED`` (an assumption), actuator at
x/L = 0.5 unless stated. Every Q*/W is at Δt = 1e-3 s: the controlled
response depends on Δt at a fixed Q*/W.

The smoke tests run each figure on a short horizon; the claim tests run
the paper's full settings (about 5 s in all) and assert explicit criteria.
A claim that pipeflow does not reproduce would be listed in ``NOT_REPRODUCED``
and become a strict xfail carrying its numbers; at present all reproduce.
"""

from __future__ import annotations

import math

import numpy as np
import pipeflow as pf
import pytest
from matplotlib.figure import Figure
from pipeflow import paper
from pipeflow.paper.reproduce import reproduce, run_sets, select_figures
from pipeflow.spectral import peak_frequency

#: The paper's lagged scheme gains energy at its step on a limit cycle (uncontrolled): the
#: diagnostics warn (pipeflow.results.ENERGY_IMBALANCE_LIMIT); tests of other properties of such runs
#: leave that warning out.
ENERGY_DRIFT = "ignore:.*the work–energy balance is off:pipeflow.NumericalWarning"


#: claim id -> reason with its numbers, for claims pipeflow does not reproduce (strict xfail).
NOT_REPRODUCED: dict[str, str] = {}

SHORT = {"fig4": 0.2, "fig5": 0.2, "fig13": 0.2}


def _mark(cid: str):
    if cid in NOT_REPRODUCED:
        return pytest.mark.xfail(strict=True, reason=NOT_REPRODUCED[cid])
    return []


# --------------------------------------------------------------------------------------
# constants and smoke tests
# --------------------------------------------------------------------------------------


def test_caption_constants():
    assert paper.FLOW_SPEED == 22.0 and paper.FLOW_SPEED_STABLE == 18.0
    assert paper.DT == 1e-3 and paper.DURATION == 0.9
    assert paper.LOCATIONS == pytest.approx([0.1 * k for k in range(1, 11)])
    assert paper.FIG6_LOCATIONS == (0.2, 0.4, 0.5, 0.7) and paper.FIG6_Q_OVER_W == 6
    assert paper.FIG8_WEIGHTS == (1, 2, 4, 5, 6) and paper.FIG11_WEIGHTS == (1, 2, 6)
    assert paper.INITIAL_TIP == 0.05 and paper.BASE_STD == 1.0 and paper.SPECTRUM_DURATION == 10.0
    assert list(paper.FIGURES) == [f"fig{k}" for k in range(2, 14)]


@pytest.mark.parametrize("name", list(paper.FIGURES))
def test_figure_runs_on_short_horizon(name, tmp_path):
    res = paper.FIGURES[name](duration=SHORT.get(name, 0.15))
    assert isinstance(res, paper.FigureResult)
    assert isinstance(res.figure, Figure) and res.figure.axes
    assert isinstance(res.data, dict) and res.data
    assert all(isinstance(c, paper.Claim) and c.id in paper.CLAIM_TEXT for c in res.claims)
    res.figure.savefig(tmp_path / f"{name}.png", format="png")
    assert (tmp_path / f"{name}.png").stat().st_size > 1000


def test_figure_draws_on_given_axes():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    res = paper.figure_10(duration=0.1, ax=ax)
    assert res.figure is fig and ax.lines


def test_figure_accepts_thin_wall_pipe():
    res = paper.figure_2(pf.Pipe.lin_tsai_1997(inertia="thin_wall"), duration=0.1)
    assert np.all(np.isfinite(res.data["cost"]))


@pytest.mark.filterwarnings("ignore::pipeflow.NumericalWarning")  # Q*/W = 1e4 is meant to break the scheme
def test_cost_sweep_reports_divergence_without_aborting():
    # Q*/W = 1e4 at the tip is far outside the stable range; whatever happens, every location is reported.
    data = paper.cost_sweep(locations=(0.5, 1.0), q_over_w=1e4, duration=0.3)
    assert data["cost"].shape == (2,)
    for x, c in zip(data["locations"], data["cost"], strict=True):
        assert math.isfinite(c) or float(x) in data["diverged"]


def test_diverged_run_is_reported_not_raised():
    """A failed run (a divergence) leaves the other runs, the figure and its claim intact: the
    figure lists it under ``diverged`` and the claim that needs it is not reproduced (NaN)."""
    computed = paper.run_scenarios(names=["fig8"], durations={"fig8": 0.35})
    ((key, weights),) = computed.scenarios.items()
    case = paper.Case(location=0.5, q_over_w=5.0)
    failed = pf.FailedCase(0, weights.simulations[case], "DivergenceError", "diverged at step 7 (t = 0.007 s)")
    results = {**weights.results, case: failed}
    runs = paper.Runs(computed.pipe, {key: paper.ScenarioRuns(*key, weights.simulations, results)}, 0)
    res = paper.figure_result("fig8", runs, duration=0.35)
    assert res.data["diverged"] == {case: failed.message} and case not in res.data["runs"]
    assert len(res.data["runs"]) == len(weights) - 1
    (claim,) = res.claims
    assert not claim.reproduced and math.isnan(claim.numbers["max_tip_after_0_3s_over_initial_q5"])
    assert math.isfinite(claim.numbers["max_tip_after_0_3s_over_initial_q6"])


# --------------------------------------------------------------------------------------
# the claims of §4 at the paper's settings (Δt = 1e-3 s, 0.9 s)
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def full():
    names = ["fig2", "fig3", "fig4", "fig6", "fig8", "fig9", "fig11", "fig13"]
    return {n: paper.FIGURES[n]() for n in names}


def _claim(full, cid):
    found = [c for r in full.values() for c in r.claims if c.id == cid]
    assert len(found) == 1
    return found[0]


@pytest.mark.parametrize("cid", [pytest.param(c, marks=_mark(c)) for c in ("a", "a6", "b", "c", "d", "e", "f", "g",
                                                                            "g10", "h", "lc", "m")])
def test_claim_reproduced(full, cid):
    """The package's own verdict (pipeflow.paper.claims). It is paired with a check of the
    paper's own statement computed in this file from the runs' arrays (PAPER_CHECKS), so
    the claim code does not judge itself alone."""
    claim = _claim(full, cid)
    assert claim.reproduced, claim.numbers


# --------------------------------------------------------------------------------------
# the paper's own numbers, checked directly (not through pipeflow.paper.claims)
# --------------------------------------------------------------------------------------
# Each statement of §4 that the report judges is checked here from the results' arrays, or
# from runs of this file's own, against what the paper prints, with a tolerance from its
# printed precision: "21·2 m/s" (three figures: the half-unit of the last, 0.05 m/s),
# "less than 0.04 N m", "after 0.3 s", "around 10 Hz" (two figures: 0.5 Hz). Where the paper
# states an ordering (cheapest, more, less) the check is that ordering.

#: claim id -> the test of this file that checks its statement of §4 directly.
PAPER_CHECKS = {
    "vcr": "test_paper_critical_speed_21_2_with_the_thin_wall_I",
    "a": "test_claim_a_midspan_cheapest_at_22",
    "b": "test_claim_b_variation_larger_at_22",
    "h": "test_claim_h_zero_crossing_travels",
    "a6": "test_paper_fig6_midspan_actuator_gives_the_smallest_tip_response",
    "lc": "test_paper_uncontrolled_vibration_grows_to_a_steady_amplitude",
    "m": "test_paper_higher_weight_more_control_less_vibration",
    "c": "test_claim_c_vibration_eliminated_after_0_3_s",
    "d": "test_claim_d_peak_moment_below_0_04",
    "e": "test_claim_e_less_control_first_more_later",
    "f": "test_paper_spectrum_peak_around_10_hz",
    "g": "test_paper_control_lowers_the_base_excited_response_over_0_9_s",
    "g10": "test_control_lowers_tip_rms",
}


def test_every_statement_of_section_4_has_a_direct_check():
    ids = {cid for st in paper.claims.STATEMENTS for cid in st.ids}
    assert set(PAPER_CHECKS) == ids
    assert all(callable(globals().get(name)) for name in PAPER_CHECKS.values())


def test_paper_critical_speed_21_2_with_the_thin_wall_I():
    """§4: "The critical flow speed can be shown to be 21·2 m/s" (the paper's 10 elements,
    its thin-wall I = π r_m³ t); and 22 m/s, the speed of Figs 2, 4–13, is post-critical
    while 18 m/s (Fig 3) is not, with either I."""
    thin = pf.Pipe.lin_tsai_1997(inertia="thin_wall")
    assert thin.n_elements == 10
    assert pf.flutter(thin).flow_speed == pytest.approx(21.2, abs=0.05)
    for inertia in ("thin_wall", "exact"):
        assert 18.0 < pf.flutter(pf.Pipe.lin_tsai_1997(inertia=inertia)).flow_speed < 22.0


def _rms(w):
    return float(np.sqrt(np.mean(np.square(w))))


def test_paper_fig6_midspan_actuator_gives_the_smallest_tip_response(full):
    """Fig 6 (Q*/W = 6, 22 m/s): "the actuator located at the mid-point of the pipe performs
    better than those located at other places" (x/L = 0.2, 0.4, 0.7): the smallest RMS tip w."""
    runs = full["fig6"].data["runs"]
    tip = {c.location: _rms(r.tip_displacement) for c, r in runs.items() if c.controlled}
    assert sorted(tip) == [0.2, 0.4, 0.5, 0.7]
    assert all(c.q_over_w == 6 for c in runs if c.controlled)
    assert all(tip[0.5] < v for x, v in tip.items() if x != 0.5), tip


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_paper_uncontrolled_vibration_grows_to_a_steady_amplitude():
    """Fig 6: without control "the pipe vibration, when subjected to disturbance, grows and
    reaches a steady state amplitude, known as the limit cycle" (22 m/s, the paper's scheme,
    Δt = 1 ms, from the 0.05 m start; 2 s, long enough to settle). Grows: the peaks of the
    last 0.5 s exceed the 0.05 m disturbance by 10 % or more; steady: the largest |w| of each
    of the last five 0.1 s windows (about one 10 Hz cycle each) agree within 1 %."""
    r = pf.simulate(pf.Pipe.lin_tsai_1997(), 22.0, 2.0, dt=1e-3, scheme="paper", initial_tip_displacement=0.05,
                    record=("tip",))
    w = r.tip_displacement
    assert abs(w[0]) == pytest.approx(0.05, rel=1e-9)
    peaks = np.array([np.abs(w[(r.t > 1.5 + 0.1 * k + 1e-9) & (r.t <= 1.6 + 0.1 * k + 1e-9)]).max()
                      for k in range(5)])
    assert peaks.min() >= 1.1 * 0.05, peaks
    assert np.ptp(peaks) < 0.01 * peaks.mean(), peaks


def test_paper_higher_weight_more_control_less_vibration(full):
    """Figs 8–9 (22 m/s, x/L = 0.5, Q*/W = 1, 2, 4, 5, 6): "For higher weighting parameter …
    more control input is exerted on the system to further suppress vibration": the peak
    |F| of the first 0.1 s rises and the RMS tip w falls with each step of Q*/W (the first
    0.1 s because a small Q*/W needs a larger input afterwards, as the paper adds)."""
    moments, tips = full["fig9"].data["runs"], full["fig8"].data["runs"]
    qs = sorted(c.q_over_w for c in moments)
    assert qs == [1, 2, 4, 5, 6]
    early = [np.abs(moments[paper.Case(location=0.5, q_over_w=q)].control_input[
        moments[paper.Case(location=0.5, q_over_w=q)].t <= 0.1 + 1e-9]).max() for q in qs]
    tip = [_rms(tips[paper.Case(location=0.5, q_over_w=q)].tip_displacement) for q in qs]
    assert all(a < b for a, b in zip(early, early[1:])), early
    assert all(a > b for a, b in zip(tip, tip[1:])), tip


def test_paper_spectrum_peak_around_10_hz(base_runs, full):
    """Fig 13: "The peak at around 10 Hz corresponds to the second mode …, which dominates
    vibration of the system as the flow speed exceeds the critical value": the uncontrolled
    spectrum's peak, the frequency of the limit cycle of Figs 4–5 and that of the one mode
    that grows at 22 m/s (linear model) are 10 ± 0.5 Hz."""
    pipe, runs = base_runs
    assert abs(peak_frequency(pf.spectrum(runs[None]), fmin=1.0) - 10.0) <= 0.5
    assert abs(full["fig4"].data["frequency"] - 10.0) <= 0.5
    eigenvalues = pf.modes(pipe, 22.0).bending.eigenvalues
    growing = eigenvalues[eigenvalues.real > 0]
    assert growing.size == 1
    assert abs(abs(growing[0].imag) / (2 * np.pi) - 10.0) <= 0.5


def test_paper_control_lowers_the_base_excited_response_over_0_9_s(full):
    """Figs 11–12 (22 m/s, x/L = 0.5, Q*/W = 1, 2, 6, the 0.9 s record): "the control scheme is
    also capable of mitigating excessive vibration of the pipe when it is subjected to a
    random base excitation": each controlled RMS tip w (relative to the base) is below the
    uncontrolled one."""
    runs = full["fig11"].data["runs"]
    free = [r for c, r in runs.items() if not c.controlled]
    assert len(free) == 1
    held = {c.q_over_w: _rms(r.tip_displacement) for c, r in runs.items() if c.controlled}
    assert sorted(held) == [1, 2, 6]
    assert all(v < _rms(free[0].tip_displacement) for v in held.values()), (held, _rms(free[0].tip_displacement))


@pytest.mark.parametrize("_", [pytest.param(0, marks=_mark("a"))])
def test_claim_a_midspan_cheapest_at_22(full, _):
    d = full["fig2"].data
    assert d["dt"] == 1e-3 and d["q_over_w"] == 1.0 and d["duration"] == 0.9
    costs = dict(zip(np.round(d["locations"], 1), d["cost"], strict=True))
    assert all(costs[0.5] < c for x, c in costs.items() if x != 0.5), costs
    # measured: 146.5, 148.8, 178.8, 63.0, 24.4, 80.7, 144.6, 69.8, 61.1, 847
    assert costs[0.5] == pytest.approx(24.43, rel=1e-2)


def test_at_18_the_cheapest_location_is_not_midspan(full):
    """Claim (a) is made for 22 m/s only: at 18 m/s x/L = 0.6 is cheapest (Q*/W = 1, Δt = 1e-3 s)."""
    d = full["fig3"].data
    assert d["locations"][np.argmin(d["cost"])] == pytest.approx(0.6)


@pytest.mark.parametrize("_", [pytest.param(0, marks=_mark("b"))])
def test_claim_b_variation_larger_at_22(full, _):
    d = full["fig3"].data
    r22 = np.max(d["cost_22"]) / np.min(d["cost_22"])
    r18 = np.max(d["cost"]) / np.min(d["cost"])
    assert r22 > r18, (r22, r18)


@pytest.mark.parametrize("_", [pytest.param(0, marks=_mark("c"))])
def test_claim_c_vibration_eliminated_after_0_3_s(full, _):
    runs = full["fig8"].data["runs"]
    for q in (5, 6):
        r = runs[paper.Case(location=0.5, q_over_w=q)]
        assert r.inputs.dt == 1e-3
        late = np.abs(r.tip_displacement[r.t >= 0.3]).max()
        assert late < 0.05 * abs(r.tip_displacement[0]), (q, late)


@pytest.mark.parametrize("_", [pytest.param(0, marks=_mark("d"))])
def test_claim_d_peak_moment_below_0_04(full, _):
    runs = full["fig9"].data["runs"]
    for q in (5, 6):
        assert np.abs(runs[paper.Case(location=0.5, q_over_w=q)].control_input).max() < 0.04
    n = _claim(full, "d").numbers
    # peak |F| scales about linearly with the disturbance; the limit is passed between 0.06 and 0.07 m
    assert n["holds_up_to_initial_tip_m"] == pytest.approx(0.06)
    assert 0.06 <= n["linear_estimate_limit_initial_tip_m"] < 0.07
    scan = np.array(n["scan_peak_moment_Nm"]) / np.array(n["scanned_initial_tip_m"])
    assert np.ptp(scan) < 0.05 * scan.mean()  # peak/disturbance constant within 5 %


@pytest.mark.parametrize("_", [pytest.param(0, marks=_mark("e"))])
def test_claim_e_less_control_first_more_later(full, _):
    runs = full["fig9"].data["runs"]
    r1, r6 = runs[paper.Case(location=0.5, q_over_w=1)], runs[paper.Case(location=0.5, q_over_w=6)]
    first = lambda r: np.abs(r.control_input[r.t <= 0.1]).max()
    later = lambda r: np.abs(r.control_input[r.t > 0.3]).max()
    assert first(r1) < first(r6)
    assert later(r1) > later(r6)


def test_claim_h_zero_crossing_travels(full):
    d = full["fig4"].data
    crossings = [c for cs in d["zero_crossings_w"] for c in cs]
    assert len(d["t"]) == paper.CYCLE_INSTANTS
    assert set(d["direction"]) == {-1, 1}
    length = pf.Pipe.lin_tsai_1997().length
    assert max(crossings) - min(crossings) > 0.1 * length, crossings
    assert d["frequency"] == pytest.approx(10.1, abs=0.3)


# --------------------------------------------------------------------------------------
# base excitation: spectrum peak and RMS reduction (10 s records, from rest)
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def base_runs():
    pipe = pf.Pipe.lin_tsai_1997()
    a = pf.random_base_acceleration(paper.SPECTRUM_DURATION, paper.DT, std=paper.BASE_STD, seed=paper.BASE_SEED)
    runs = {None: pf.simulate(pipe, 22.0, paper.SPECTRUM_DURATION, initial_tip_displacement=0.0, base_acceleration=a)}
    for q in (1.0, 2.0, 6.0):
        runs[q] = pf.simulate(pipe, 22.0, paper.SPECTRUM_DURATION, initial_tip_displacement=0.0,
                              base_acceleration=a, control=pf.Control([0.5], q))
    return pipe, runs


def _zero_crossing_frequency(t, w):
    w = w - w.mean()
    i = np.flatnonzero((w[:-1] < 0) & (w[1:] >= 0))
    tc = t[i] - w[i] * (t[i + 1] - t[i]) / (w[i + 1] - w[i])
    return (tc.size - 1) / (tc[-1] - tc[0])


@pytest.mark.parametrize("_", [pytest.param(0, marks=_mark("f"))])
def test_spectrum_peak_at_limit_cycle_and_flutter_frequency(base_runs, _):
    pipe, runs = base_runs
    r = runs[None]
    assert np.abs(r.tip_displacement[r.t < 0.5]).max() < 0.01  # starts from rest, small
    assert np.abs(r.tip_displacement[r.t > 7]).max() > 0.05  # grown into the limit cycle
    late = r.t >= r.t[-1] - 3.0
    f_lc = _zero_crossing_frequency(r.t[late], r.tip_displacement[late])
    spec = pf.spectrum(r)
    peak = peak_frequency(spec, fmin=1.0)
    assert abs(peak - f_lc) <= spec.resolution, (peak, f_lc, spec.resolution)
    assert abs(peak - pf.flutter(pipe).frequency) <= 0.5, (peak, pf.flutter(pipe).frequency)
    assert f_lc == pytest.approx(paper.limit_cycle_frequency(r), rel=1e-12)


@pytest.mark.parametrize("q", [1.0, 2.0, 6.0])
def test_control_lowers_tip_rms(base_runs, q):
    _, runs = base_runs
    rms = lambda r: float(np.sqrt(np.mean(r.tip_displacement**2)))
    assert rms(runs[q]) < 0.1 * rms(runs[None]), (q, rms(runs[q]), rms(runs[None]))


# --------------------------------------------------------------------------------------
# report
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def full_report(tmp_path_factory):
    """A full ``reproduce`` (extras included), recording every ``pipeflow.sweep`` call and
    every simulation run outside a sweep."""
    out = tmp_path_factory.mktemp("paper")
    sweeps, outside, inside = [], [], []
    sweep, run, simulate = pf.sweep, pf.Simulation.run, pf.simulate

    def recording_sweep(cases, *args, **kwargs):
        sweeps.append(list(cases))
        inside.append(True)
        try:
            return sweep(sweeps[-1], *args, **kwargs)
        finally:
            inside.pop()

    def recording_run(self, *args, **kwargs):
        if not inside:
            outside.append(self)
        return run(self, *args, **kwargs)

    def recording_simulate(*args, **kwargs):
        if not inside:
            outside.append(args)
        return simulate(*args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pf, "sweep", recording_sweep)
        mp.setattr(pf.Simulation, "run", recording_run)
        mp.setattr(pf, "simulate", recording_simulate)
        path = reproduce(out, progress=False)
    assert path == out / "report.md"
    return out, sweeps, outside


@pytest.fixture(scope="module")
def report_dir(full_report):
    return full_report[0]


def test_full_reproduce_computes_every_run_once_in_one_sweep(full_report):
    """Every distinct simulation of all figures, claims, the cost table and the bifurcation
    diagram is computed exactly once, in a single sweep. The only runs outside it are the
    controller comparison's (beyond the paper), whose search for the LQR with the paper law's
    peak moment is sequential: each at one of its flow speeds, and none a paper run."""
    from pipeflow.paper import controllers

    _, sweeps, outside = full_report
    assert len(sweeps) == 1
    assert outside and all(isinstance(s, pf.Simulation) and s.flow_speed in controllers.CONTROLLER_SPEEDS
                           and s.control is not None and s.duration == paper.DURATION for s in outside)
    assert not {paper.runs.identity(s) for s in outside} & {paper.runs.identity(s) for s in sweeps[0]}
    computed = [paper.runs.identity(s) for s in sweeps[0]]
    assert len(set(computed)) == len(computed)  # no simulation twice
    needed = set()
    # the paper's pipe (figures, cost table, bifurcation) and the sensitivity sets (other inertia, other disturbances)
    for rs in run_sets("exact", list(paper.FIGURES), extras=True).values():
        for name, d in paper.runs.requests_for(rs.names):
            scenario = paper.SCENARIOS[name][0](rs.pipe, d)
            if rs.initial_tip is not None and name != "disturbances":
                scenario = paper.runs.with_initial_tip(scenario, rs.initial_tip)
            needed |= {paper.runs.identity(sim) for sim in scenario.values()}
    assert set(computed) == needed


@pytest.mark.parametrize("names", [
    ["fig2", "fig3"],  # Fig 3 reuses the 22 m/s cost sweep of Fig 2
    ["fig6", "fig7", "fig8", "fig9"],  # uncontrolled run, Q*/W = 6 at x/L = 0.5, claim (d)'s 0.05 m runs
    ["fig11", "fig12", "fig13"],  # records of one length: one set of base-excited runs
])
def test_figures_sharing_runs_compute_them_once(names):
    """Runs that several figures (or a figure and a claim) need are computed once (0.05 s runs)."""
    pipe = pf.Pipe.lin_tsai_1997()
    runs = paper.run_scenarios(pipe, names, durations={n: 0.05 for n in names})
    per_figure = [sim for n in names for s in paper.FIGURE_SCENARIOS[n]
                  for sim in paper.SCENARIOS[s][0](pipe, 0.05).values()]
    distinct = {paper.runs.identity(sim) for sim in per_figure}
    assert runs.n_simulations == len(distinct) < len(per_figure)
    for n in names:  # every figure is built from the shared runs
        assert paper.figure_result(n, runs, duration=0.05).figure.axes


def test_report_files_written(report_dir):
    names = {p.name for p in report_dir.iterdir()}
    assert {f"fig{k}.png" for k in range(2, 14)} | {"report.md", "report.html"} <= names
    assert not [n for n in names if ".tmp-" in n]  # atomic writes leave no temporary files


def test_report_contents(report_dir):
    md = (report_dir / "report.md").read_text(encoding="utf-8")
    for inertia in ("exact", "thin_wall"):
        fl = pf.flutter(pf.Pipe.lin_tsai_1997(inertia=inertia))
        assert f"| {inertia} |" in md and f"{fl.flow_speed:.3f}" in md and f"{fl.frequency:.3f}" in md
    assert "cost at 22 m/s" in md and "cost at 18 m/s" in md
    assert "| 0.5 | 24.43 |" in md  # 22 m/s, x/L = 0.5, Q*/W = 1, Δt = 1 ms
    for st in paper.claims.STATEMENTS:  # every statement of §4, numbered in the paper's order, with a verdict
        assert f"- **({st.number})**" in md
    assert md.count("  - **reproduced**") + md.count("  - **NOT reproduced**") >= len(paper.claims.STATEMENTS)
    assert "holds_up_to_initial_tip_m" in md
    for word in ("Initial disturbance", "standard deviation 1 m/s²", "seed", "Cost scale", "\"paper\" formulation",
                 "Δt with Q*/W", "Young's modulus"):
        assert word in md, word
    html = (report_dir / "report.html").read_text(encoding="utf-8")
    assert '<img src="fig2.png"' in html and '<img src="fig13.png"' in html and "<table>" in html


def test_report_subset_svg_thin_wall(tmp_path):
    reproduce(tmp_path, only="fig2,fig10", fmt="svg", inertia="thin_wall", progress=False)
    assert (tmp_path / "fig2.svg").read_text().lstrip().startswith("<?xml")
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "**thin_wall**" in md and "Figures not run" in md and "fig13" in md


def test_select_figures_rejects_unknown():
    assert select_figures("fig2, fig6") == ["fig2", "fig6"]
    with pytest.raises(ValueError, match="fig99"):
        select_figures("fig2,fig99")
    with pytest.raises(ValueError, match="fmt"):
        reproduce("unused", only="fig2", fmt="jpg")


def test_report_compares_the_papers_law_with_lqr_and_two_actuators(report_dir):
    from pipeflow.paper import controllers

    md = (report_dir / "report.md").read_text(encoding="utf-8")
    head = "## Beyond the paper: the paper's law, LQR and two actuators"
    assert head in md
    section = md.split(head, 1)[1].split("\n## ", 1)[0]
    rows = [line.split(" | ") for line in section.splitlines() if line[:4] in ("| 18", "| 22", "| 24")]
    assert len(rows) == 3 * len(controllers.CONTROLLERS)
    by = {(r[0].strip("| "), r[1]): r for r in rows}
    # at 22 m/s the LQR is tuned to the paper law's peak moment (to 1e-3), at the same actuator
    p, q = float(by["22", "paper (21)"][4]), float(by["22", "LQR"][4])
    assert by["22", "LQR"][2] == "0.5" and q == pytest.approx(p, rel=2e-3)
    assert (report_dir / "controllers.png").exists()
