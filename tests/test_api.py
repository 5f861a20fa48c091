"""API hygiene: type stubs match the extension, objects pickle, errors are typed.

The stubs check is a light stand-in for ``mypy.stubtest`` (which ``.ci/run`` runs in
full): every public name of ``pipeflow._core`` is declared in ``_core.pyi`` and vice
versa, and the parameter names of each function/method agree with the compiled
signatures.
"""

from __future__ import annotations

import ast
import inspect
import pickle
from pathlib import Path

import numpy as np
import pipeflow as pf
import pytest
from pipeflow import _core

STUB = Path(pf.__file__).with_name("_core.pyi")


def _stub_tree():
    return ast.parse(STUB.read_text())


def _stub_signatures():
    sigs = {}
    for node in _stub_tree().body:
        if isinstance(node, ast.FunctionDef):
            sigs[node.name] = node
        elif isinstance(node, ast.ClassDef):
            sigs[node.name] = node
            for sub in node.body:
                if isinstance(sub, ast.FunctionDef):
                    sigs[f"{node.name}.{sub.name}"] = sub
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            sigs[node.target.id] = node
    return sigs


def _params(fn: ast.FunctionDef) -> list[str]:
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    return [n for n in names if n not in ("self", "cls", "args", "kwargs", "type")]


def test_stub_declares_every_public_name():
    public = {n for n in dir(_core) if not n.startswith("_")} | {"__version__"}
    declared = {k for k in _stub_signatures() if "." not in k and (not k.startswith("_") or k == "__version__")}
    assert public == declared, (public ^ declared)


def test_stub_parameter_names_match_compiled_signatures():
    sigs = _stub_signatures()
    checked = 0
    for name, node in sigs.items():
        if not isinstance(node, ast.FunctionDef):
            continue
        owner, _, attr = name.rpartition(".")
        if owner:
            cls = getattr(_core, owner)
            if isinstance(inspect.getattr_static(cls, attr, None), property):
                continue
            obj = cls if attr in ("__init__", "__new__") else getattr(cls, attr)
        else:
            obj = getattr(_core, name)
        try:
            sig = inspect.signature(obj)
        except (TypeError, ValueError):
            continue
        compiled = [p for p in sig.parameters if p not in ("self", "cls", "args", "kwargs", "type")]
        assert compiled == _params(node), name
        checked += 1
    assert checked >= 10


def test_objects_pickle_round_trip():
    pipe = pf.Pipe.lin_tsai_1997(n_elements=6)
    ctl = pf.Control(actuators=[0.5], q_over_w=2.0, weighting="nodal")  # a 6-element mesh
    assert pickle.loads(pickle.dumps(pipe)) == pipe
    assert pickle.loads(pickle.dumps(ctl)) == ctl
    res = pf.simulate(pipe, 22.0, 0.01, control=ctl)
    back = pickle.loads(pickle.dumps(res))
    assert back == res
    assert back.inputs == res.inputs and back.inputs.pipe == pipe
    sim = res.inputs
    assert pickle.loads(pickle.dumps(sim)) == sim


def test_exceptions_pickle():
    """Exceptions cross process boundaries (multiprocessing, dask) intact."""
    for cls in (pf.InvalidParameterError, pf.NoInstabilityError, pf.DivergenceError, pf.SolverError):
        assert cls.__module__ == "pipeflow._core"
        back = pickle.loads(pickle.dumps(cls("message")))
        assert type(back) is cls and str(back) == "message"


def test_error_hierarchy():
    assert issubclass(pf.InvalidParameterError, ValueError)
    assert issubclass(pf.NoInstabilityError, ValueError)
    assert issubclass(pf.DivergenceError, RuntimeError)
    assert issubclass(pf.SolverError, RuntimeError)


@pytest.mark.parametrize(
    "call",
    [
        lambda p: pf.eigenvalues(pf.Pipe.lin_tsai_1997(n_elements=401), 1.0),
        lambda p: pf.closed_loop(pf.Pipe.lin_tsai_1997(n_elements=151), 22.0, model="dense"),
        lambda p: pf.stability_boundaries(p, v_max=30.0, n_scan=1),
        lambda p: pf.dimensionless_critical_speed(float("nan")),
        lambda p: pf.Simulation(p, 22.0, 0.1, initial_displacement=np.zeros(3)),
        lambda p: pf.Simulation(p, 22.0, 0.1, initial_displacement=np.full((p.n_nodes, 3), np.nan)),
        lambda p: pf.simulate(p, 22.0, 0.1, scheme="custom", beta=0.0),
        lambda p: pf.simulate(p, 22.0, 0.1, scheme="custom", gamma=float("inf")),
        lambda p: pf.simulate(p, 22.0, 0.1, base_acceleration=np.zeros(5)),
        lambda p: pf.simulate(p, 22.0, 0.1, base_acceleration=np.full(101, np.nan)),
    ],
)
def test_bad_input_is_a_value_error_not_a_panic(call):
    with pytest.raises(ValueError):
        call(pf.Pipe.lin_tsai_1997())


def test_large_static_load_fails_cleanly():
    """A tip force that is not a finite number is an argument outside its valid range:
    InvalidParameterError (a ValueError) naming it, as for every argument (pipeflow.errors)."""
    pipe = pf.Pipe.lin_tsai_1997()
    for force in (float("inf"), -float("inf"), float("nan")):
        with pytest.raises(pf.InvalidParameterError, match="`tip_force`"):
            pf.static_deflection(pipe, force)


def test_import_loads_no_heavy_optional_modules():
    """`import pipeflow` stays light (~0.1 s): SciPy, matplotlib, tqdm and pandas are
    imported by the functions that use them, not with the package."""
    import subprocess
    import sys

    code = ("import sys, pipeflow\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'scipy', 'matplotlib', 'tqdm', 'pandas', 'xarray'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def _run_with_cpu_path(value: str) -> "subprocess.CompletedProcess[str]":
    import os
    import subprocess
    import sys

    code = ("import numpy as np, pipeflow as pf\n"
            "r = pf.simulate(pf.Pipe.lin_tsai_1997(), 22.0, 0.2, initial_tip_displacement=0.05,\n"
            "                control=pf.Control(actuators=(0.5,), q_over_w=6.0, w=1.0))\n"
            "print(repr(float(r.tip[-1, 1])), repr(float(np.abs(r.displacement).sum())))")
    env = dict(os.environ, PIPEFLOW_CPU=value)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)


def test_cpu_code_paths_give_the_same_numbers_and_a_bad_choice_is_a_value_error():
    """PIPEFLOW_CPU=baseline keeps the stepper on baseline x86-64 code (for valgrind and
    comparisons); the default uses AVX2 where the CPU has it, with the same operations in
    the same order, so both print the same digits (a consistency check: the physics of
    either path is verified by the rest of the suite). Any other value is an error that
    names the variable and the choices."""
    auto, baseline = _run_with_cpu_path("auto"), _run_with_cpu_path("baseline")
    assert auto.returncode == 0 and baseline.returncode == 0, auto.stderr + baseline.stderr
    tip = float(auto.stdout.split()[0])
    assert 1e-4 < abs(tip) < 0.1  # a controlled 0.2 s run from the 0.05 m start
    assert auto.stdout == baseline.stdout
    bad = _run_with_cpu_path("avx9000")
    assert bad.returncode != 0
    assert "ValueError" in bad.stderr or "InvalidParameterError" in bad.stderr, bad.stderr
    assert "PIPEFLOW_CPU" in bad.stderr and "'auto' or 'baseline'" in bad.stderr, bad.stderr
