"""Meeting users where they work: install hints, python-control, scipy-style outcomes,
labelled data."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pipeflow as pf
import pytest

ROOT = Path(__file__).resolve().parent.parent


# -- install hints ---------------------------------------------------------------------
def _hint_files() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "python").rglob("*.py"))]
    return [f for f in files if f.is_file()]


def test_every_index_install_hint_has_its_clone_form_beside_it() -> None:
    # the distribution is not on the package index yet: a hint `pip install "pipeflow-dynamics[x]"`
    # alone cannot work; every file that gives it also gives the form that works from a clone
    index = re.compile(r"pipeflow-dynamics\[(\w+)\]")
    checked = 0
    for f in _hint_files():
        text = f.read_text(encoding="utf-8")
        for extra in set(index.findall(text)):
            checked += 1
            assert f'".[{extra}]"' in text or "install_hint" in text, f"{f}: [{extra}] without the clone form"
    assert checked >= 3


@pytest.mark.parametrize(("module", "call"), [
    ("xarray", lambda res: res.to_xarray()),
    ("pandas", lambda res: res.to_pandas()),
])
def test_a_missing_data_extra_says_how_to_install_it_from_a_clone(monkeypatch: pytest.MonkeyPatch, module: str,
                                                                  call) -> None:
    res = pf.simulate(pf.Pipe.lin_tsai_1997(), 10.0, 0.004)
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    with pytest.raises(ImportError) as info:
        call(res)
    assert 'pip install ".[data]"' in str(info.value)
    assert 'pip install "pipeflow-dynamics[data]"' in str(info.value)


def test_a_missing_control_extra_says_how_to_install_it_from_a_clone(monkeypatch: pytest.MonkeyPatch) -> None:
    plant = pf.state_space(pf.Pipe.lin_tsai_1997(), 10.0, [0.5])
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match=re.escape('pip install ".[control]"')):
        plant.to_control()


# -- scipy-style outcomes ----------------------------------------------------------------
def _diverging() -> pf.Simulation:
    # 60 m/s, Δt = 0.01 s, the paper's scheme: |w| passes 10 L within a few steps
    return pf.Simulation(pf.Pipe.lin_tsai_1997(), 60.0, 1.0, dt=0.01, scheme="paper")


def test_a_finished_run_has_status_zero_and_says_so() -> None:
    res = pf.simulate(pf.Pipe.lin_tsai_1997(), 10.0, 0.05)
    assert res.success and res.status == 0
    assert "finished" in res.message


def test_on_failure_return_gives_the_partial_result_with_the_errors_message() -> None:
    sim = _diverging()
    with pytest.raises(pf.DivergenceError) as info:
        sim.run()
    res = sim.run(on_failure="return")
    assert isinstance(res, pf.SimulationResult)
    assert not res.success and res.status == -1
    m = re.search(r"step (\d+) \(t = ([0-9.eE+-]+) s\)", res.message)
    assert m, res.message
    assert res.message.startswith(str(info.value))
    # the partial result holds the samples up to the last finite step, all finite
    assert 1 <= res.n_steps < sim.n_steps and res.t.size == res.n_steps + 1
    assert res.t[-1] == pytest.approx(res.n_steps * 0.01, rel=1e-12)
    assert int(m.group(1)) == res.n_steps + 1  # the step that diverged is the next one
    assert np.all(np.isfinite(res.displacement))
    # the same through simulate(), and as a sweep's FailedCase reports it
    again = pf.simulate(sim.pipe, 60.0, 1.0, dt=0.01, scheme="paper", on_failure="return")
    assert again == res and again.message == res.message
    (failed,) = pf.sweep([sim])
    assert isinstance(failed, pf.FailedCase)
    assert failed.status == res.status == -1 and failed.message == res.message
    assert failed.result is not None and failed.result.status == -1


def test_on_failure_takes_raise_or_return_only() -> None:
    with pytest.raises(pf.InvalidParameterError, match="`on_failure` = 'ignore'"):
        _diverging().run(on_failure="ignore")


# -- labelled data -------------------------------------------------------------------------
def test_to_pandas_keeps_every_recorded_channel_with_its_units() -> None:
    pytest.importorskip("pandas")
    pipe = pf.Pipe.lin_tsai_1997()
    res = pf.simulate(pipe, 22.0, 0.02, control=pf.Control([0.5], q_over_w=6.0))
    df = res.to_pandas()
    n = pipe.n_nodes
    # 3 tip + cost + 1 actuator + 9 per node (u, w, θ and their two rates) + 1 moment per node
    assert df.shape == (res.t.size, 5 + 10 * n)
    x_over_l = res.x / res.x[-1]
    assert np.array_equal(df["w@0.5"].to_numpy(), res.displacement[:, np.argmin(abs(x_over_l - 0.5)), 1])
    assert np.array_equal(df["theta_dot@1"].to_numpy(), res.velocity[:, -1, 2])
    assert np.array_equal(df["u_ddot@1"].to_numpy(), res.acceleration[:, -1, 0])
    assert np.array_equal(df["moment@0"].to_numpy(), res.bending_moment[:, 0])
    units = df.attrs["units"]
    assert set(units) == {*df.columns, df.index.name}
    assert (units["w@0.5"], units["theta_dot@1"], units["u_ddot@1"], units["moment@0"]) == \
        ("m", "rad/s", "m/s²", "N·m")
    assert units["control_input[x/L=0.5]"] == "N·m" and units["t [s]"] == "s"
    assert set(df.attrs["long_name"]) == set(units)
    assert df.attrs["Conventions"].startswith("CF-")


def test_to_xarray_and_grid_have_the_cf_global_attributes() -> None:
    pytest.importorskip("xarray")
    res = pf.simulate(pf.Pipe.lin_tsai_1997(), 10.0, 0.01)
    ds = res.to_xarray()
    g = pf.grid(pf.Pipe.lin_tsai_1997(), [10.0], [0.5], [1.0], duration=0.01)
    for attrs in (ds.attrs, g.attrs):
        assert attrs["Conventions"] == "CF-1.10"
        for key in ("title", "history", "source", "institution", "references"):
            assert isinstance(attrs[key], str) and attrs[key], key
        assert re.match(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ: created by pipeflow ", attrs["history"])
        assert pf.__version__ in attrs["source"]
    assert ds.attrs["status"] == 0 and ds.attrs["message"] == res.message


def test_sweep_results_concatenate_with_each_cases_inputs_as_coordinates() -> None:
    xr = pytest.importorskip("xarray")
    import json

    pipe = pf.Pipe.lin_tsai_1997()
    speeds, weights = [10.0, 18.0, 22.0], [1.0, 3.0, 6.0]
    cases = [dict(flow_speed=v, duration=0.01, control=pf.Control([0.5], q_over_w=q)) for v, q in zip(speeds, weights, strict=True)]
    results = pf.sweep(cases, pipe=pipe)
    ds = xr.concat([r.to_xarray() for r in results], dim="case")
    np.testing.assert_array_equal(ds["flow_speed"].values, speeds)
    np.testing.assert_array_equal(ds["q_over_w"].values, weights)
    assert ds["flow_speed"].dims == ("case",) and ds["flow_speed"].attrs["units"] == "m/s"
    for i, r in enumerate(results):
        assert json.loads(str(ds["simulation"].values[i])) == json.loads(r.inputs.to_json())
        np.testing.assert_array_equal(ds["tip_w"].isel(case=i).values, r.tip_displacement)


# -- python-control --------------------------------------------------------------------------
V, ACT, DT = 22.0, [0.5], 1e-3  # above the critical speed 21.2 m/s: the open loop flutters


def _lqr_weights(plant: pf.DiscreteStateSpace, q: float) -> np.ndarray:
    """pf.lqr's scalar state weight: q on the displacements D (the first third of the
    integrator's (D, Ḋ, D̈), the bending DOFs), zero on the rest."""
    nb = 2 * plant.source.pipe.n_elements
    w = np.zeros(plant.A.shape[0])
    w[:nb] = q
    return np.diag(w)


def test_discrete_plant_names_its_matrices_as_python_control_does() -> None:
    plant = pf.state_space(pf.Pipe.lin_tsai_1997(), V, ACT).discretize(DT)
    assert plant.Phi is plant.A and plant.Gamma is plant.B
    assert plant.A.shape == (62, 62) and plant.B.shape == (62, 1)  # 6n + r + 1 (generalized-α)
    assert plant.states[:2] == ("w1", "theta1") and plant.states[20] == "w1_dot"
    assert plant.states[40] == "w1_ddot" and plant.states[-2:] == ("F_prev@0.5", "a_g_prev")


def test_a_control_dlqr_gain_with_lqrs_weights_runs_as_pf_lqr_on_the_nonlinear_pipe() -> None:
    ct = pytest.importorskip("control")
    pipe = pf.Pipe.lin_tsai_1997()
    q, r = 1.0, 1e-4
    plant = pf.state_space(pipe, V, ACT).discretize(DT)
    K, _, poles = ct.dlqr(plant.to_control(), _lqr_weights(plant, q), r * np.eye(1))
    # python-control's Riccati solution (an independent implementation) stabilises the sampled plant
    assert np.max(np.abs(poles)) < 1
    ours = pf.gain_control(plant, K)
    reference = pf.lqr(pipe, V, ACT, q, r, DT)
    np.testing.assert_allclose(ours.gain, reference.gain, rtol=1e-7, atol=1e-9 * np.abs(reference.gain).max())
    runs = [pf.simulate(pipe, V, 0.05, control=c) for c in (ours, reference)]
    w_ours, w_ref = (run.tip_displacement for run in runs)
    assert np.max(np.abs(w_ours - w_ref)) <= 1e-9 * np.max(np.abs(w_ref))
    f_ours, f_ref = (run.control_input[:, 0] for run in runs)
    assert np.max(np.abs(f_ours - f_ref)) <= 1e-9 * np.max(np.abs(f_ref))
    # and the loop does what an LQR should: the tip settles well below its start
    assert abs(w_ref[-1]) < 0.5 * abs(w_ref[0])


def test_a_continuous_control_lqr_gain_maps_onto_the_runs_state() -> None:
    ct = pytest.importorskip("control")
    pipe = pf.Pipe.lin_tsai_1997()
    cont = pf.state_space(pipe, V, ACT)
    n = cont.A.shape[0]
    Q = np.diag(np.r_[np.ones(n // 2), np.zeros(n // 2)])
    K, _, poles = ct.lqr(cont.to_control(), Q, np.eye(1))
    assert np.all(np.real(poles) < 0)
    ctl = pf.gain_control(cont, K)
    z = cont.discretize(DT)
    assert ctl.gain.shape == (1, z.A.shape[0])
    np.testing.assert_array_equal(ctl.gain[:, :n], K)
    assert not np.any(ctl.gain[:, n:])  # D̈, F_prev and a_g_prev are not fed back
    res = pf.simulate(pipe, V, 0.3, control=ctl)
    assert res.success and abs(res.tip_displacement[-1]) < 0.1 * abs(res.tip_displacement[0])


def test_gain_control_refuses_a_gain_of_the_wrong_shape_naming_the_layout() -> None:
    plant = pf.state_space(pf.Pipe.lin_tsai_1997(), V, ACT)
    with pytest.raises(pf.InvalidParameterError, match=r"\(r, n_x\) = \(1, 40\).*w1, theta1, w2, …, theta10_dot"):
        pf.gain_control(plant, np.zeros((1, 60)))


def test_gain_control_refuses_a_gain_that_does_not_stabilise_the_sampled_plant() -> None:
    plant = pf.state_space(pf.Pipe.lin_tsai_1997(), V, ACT)
    k = np.zeros((1, 40))
    k[0, 20:] = 1e4  # a huge rate feedback: far past what a 1 ms hold can follow
    with pytest.raises(pf.InvalidParameterError, match="spectral radius"):
        pf.gain_control(plant, k)


def test_a_runs_gain_shape_error_names_the_state_layout() -> None:
    with pytest.raises(pf.InvalidParameterError, match=r"\(r, m\) = \(1, 62\).*accelerations.*previous moment"):
        pf.Simulation(pf.Pipe.lin_tsai_1997(), V, 0.01,
                      control=pf.Control(ACT, law="gain", gain=np.zeros((1, 40)), sensors="state"))


def test_full_spectrum_matches_the_state_matrix_and_python_control_poles() -> None:
    pipe = pf.Pipe.lin_tsai_1997()
    for dofs, count in (("bending", 40), ("all", 60)):
        lam = pf.eigenvalues(pipe, V, dofs=dofs, conjugates=True)
        assert lam.size == count
        dense = np.linalg.eigvals(pf.state_space(pipe, V, ACT, dofs=dofs).A)  # NumPy on the first-order plant
        for mu in dense:  # every eigenvalue of A is one of ours, to rounding relative to the spectrum
            assert np.min(np.abs(lam - mu)) < 1e-8 * np.max(np.abs(dense)), (dofs, mu)
        assert np.sum(lam.imag > 0) == np.sum(lam.imag < 0)
    assert pf.eigenvalues(pipe, V, dofs="bending").size == 20 and pf.eigenvalues(pipe, V).size == 30
    ct = pytest.importorskip("control")
    poles = ct.poles(pf.state_space(pipe, V, ACT).to_control())
    lam = pf.eigenvalues(pipe, V, dofs="bending", conjugates=True)
    assert poles.size == lam.size
    assert max(np.min(np.abs(lam - p)) for p in poles) < 1e-8 * np.max(np.abs(poles))


def test_state_space_objects_print_in_one_short_line() -> None:
    cont = pf.state_space(pf.Pipe.lin_tsai_1997(), V, ACT)
    for obj in (cont, cont.discretize(DT), cont.discretize(DT, method="zoh")):
        text = repr(obj)
        assert len(text) < 200 and "\n" not in text and "array" not in text, text


def test_the_rust_default_scheme_constructor_matches_the_python_defaults_field_by_field() -> None:
    import pipeflow._core as core

    pipe = pf.Pipe.lin_tsai_1997()
    assert core.accurate_differences(pf.Simulation(pipe, V, 0.02)._core) == []
    # the check sees each numerics field: the paper's scheme differs from it in exactly these
    # (its one solve per step uses no corrector)
    paper = pf.Simulation(pipe, V, 0.02, scheme="paper")._core
    assert sorted(core.accurate_differences(paper)) == ["formulation", "integrator", "iterations"]
    custom = pf.Simulation(pipe, V, 0.02, scheme="custom", iterations=4, corrector="fixed_point")._core
    assert sorted(core.accurate_differences(custom)) == ["corrector", "formulation", "integrator"]
    assert core.accurate_differences(pf.Simulation(pipe, V, 0.02, dt=5e-4)._core) == ["dt"]
