"""Names are declared once: each choice the core declares (``pipeflow._core.FORMULATIONS``,
``INERTIAS``, …) is exactly what the package accepts where it takes that choice, a value
reports back the name it was made from, an unknown name is an ``InvalidParameterError``
that names the argument, the value and every choice, and every option of
:class:`pipeflow.Simulation` reaches the core spec under its own name.
"""

from __future__ import annotations

import dataclasses
import inspect

import pipeflow as pf
import pytest
from pipeflow import _core

PIPE = pf.Pipe.lin_tsai_1997()


def _sim(**kw):
    return pf.Simulation(PIPE, 22.0, 0.01, **kw)


def _numerics(argument):
    # the numerics choices are free under the custom scheme; a corrector needs passes
    extra = dict(iterations=1) if argument == "corrector" else {}
    return lambda name: _sim(scheme="custom", **{argument: name}, **extra)


def _control(argument):
    return lambda name: _sim(control=pf.Control([0.5], q_over_w=6.0, **{argument: name}))


#: (tuple of names, argument, a call that takes one name, where the made value reports it)
CHOICES = [
    (_core.FORMULATIONS, "formulation", _numerics("formulation"), lambda s: s.formulation),
    (_core.INTEGRATORS, "integrator", _numerics("integrator"), lambda s: s.integrator),
    (_core.CORRECTORS, "corrector", _numerics("corrector"), lambda s: s.corrector),
    (_core.INERTIAS, "inertia", lambda n: pf.Pipe.lin_tsai_1997(inertia=n), lambda p: p._core_pipe.fields()["inertia"]),
    (_core.ORIENTATIONS, "orientation", lambda n: pf.Pipe.lin_tsai_1997(orientation=n),
     lambda p: p._core_pipe.fields()["orientation"]),
    (_core.WEIGHTINGS, "weighting", _control("weighting"), lambda s: s.control._core_control.fields()["weighting"]),
    # "gain" needs a gain matrix and "external" a callable: the two laws chosen by name alone
    (_core.LAWS[:2], "law", _control("law"), lambda s: s.control._core_control.fields()["law"]),
]


@pytest.mark.parametrize(("names", "argument", "make", "named"), CHOICES, ids=[c[1] for c in CHOICES])
def test_every_declared_name_is_accepted_and_reported_back(names, argument, make, named):
    assert len(names) >= 2 and len(set(names)) == len(names)
    for name in names:
        assert named(make(name)) == name


@pytest.mark.parametrize(("names", "argument", "make", "named"), CHOICES, ids=[c[1] for c in CHOICES])
def test_an_unknown_name_is_an_error_naming_the_argument_the_value_and_every_choice(names, argument, make, named):
    all_names = _core.LAWS if argument == "law" else names
    with pytest.raises(pf.InvalidParameterError) as exc:
        make("no_such_choice")
    message = str(exc.value)
    assert f"`{argument}`" in message and "no_such_choice" in message, message
    for name in all_names:
        assert f'"{name}"' in message, message


def test_every_record_channel_is_recorded_alone():
    for channel in _core.RECORD_CHANNELS:
        res = _sim(record=(channel,), control=pf.Control([0.5], q_over_w=6.0)).run(progress=False)
        recorded = [c for c in _core.RECORD_CHANNELS if getattr(res, c) is not None]
        assert recorded == [channel]
    with pytest.raises(pf.InvalidParameterError) as exc:
        _sim(record=("tip", "no_such_channel"))
    assert "`record`" in str(exc.value) and "no_such_channel" in str(exc.value)
    assert all(c in str(exc.value) for c in _core.RECORD_CHANNELS)


def test_reproduce_refuses_an_unknown_inertia_with_the_package_error(tmp_path):
    from pipeflow.paper.reproduce import reproduce

    with pytest.raises(pf.InvalidParameterError) as exc:
        reproduce(tmp_path / "out", inertia="no_such_inertia", progress=False)
    assert "`inertia`" in str(exc.value) and "no_such_inertia" in str(exc.value)
    assert all(name in str(exc.value) for name in _core.INERTIAS)
    assert not (tmp_path / "out").exists()


def test_every_simulation_option_reaches_the_core_under_its_own_name():
    """The core spec's keywords are the fields of pipeflow.Simulation, but `duration`
    (the core takes n_steps) and `scheme` (resolved into the numerics fields here)."""
    core_keywords = set(inspect.signature(_core.Simulation).parameters)
    fields = {f.name for f in dataclasses.fields(pf.Simulation) if f.init}
    assert core_keywords == (fields - {"duration", "scheme"}) | {"n_steps"}
    sim = _sim()
    assert set(sim._core_kwargs(sim.n_steps)) == core_keywords
