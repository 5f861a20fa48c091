"""A property-based fuzz of the public API.

Requirement (R-fuzz): generated inputs to Pipe, Control, simulate, Stepper,
static_deflection, the linear analyses, closed_loop, sweep, random_base_acceleration,
spectrum, load (of mutated files and of crafted compressed ones, which must be refused
within 2 s) and raising or slow Python callables (a control law, whose failure must be
its own case's FailedCase naming it, or a flow speed) end in a result that passes shape and finiteness
checks or in a documented exception that names its argument; never a panic, an abort, a
hang, a silent NaN or a wrong shape. The calls run in a long-lived worker process under a
memory limit, restarted when it dies, so that an abort or a hang fails the test instead of
killing pytest. The last test prints the totals (inputs, results, clean errors by type).
"""

from __future__ import annotations

import collections
import io
import json
import math
import os
import pickle
import select
import struct
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
import pipeflow as pf
import pytest
from _archive import members as _members
from _archive import meta as _meta
from _archive import with_meta as _with_meta
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

with warnings.catch_warnings():
    # hypothesis loads this when it reports a failing example; its imports (libcst,
    # mypy_extensions, where installed) warn, which `filterwarnings = error` would turn
    # into an internal error of pytest instead of the failure report
    warnings.simplefilter("ignore", DeprecationWarning)
    try:
        import hypothesis.extra._patching  # noqa: F401
    except ImportError:
        pass


def _quiet_sim(*args, **kw):
    kw.setdefault("progress", False)
    return pf.simulate(*args, **kw)


# ======================================================================================
# R-fuzz: the worker
# ======================================================================================

_WORKER_MEMORY = 3 * 2**30  # address-space limit of the worker [bytes]
_CALL_TIMEOUT = 30.0  # a call that takes longer is a hang

_WORKER_SOURCE = r'''
import os, sys, pickle, struct, warnings, traceback, tempfile
out = os.fdopen(os.dup(1), "wb")
os.dup2(2, 1)  # stray prints go to stderr, never into the protocol
warnings.simplefilter("ignore")
import numpy as np
import pipeflow as pf
from pipeflow.results import ResultFileError

def finite(a):
    return a is None or bool(np.all(np.isfinite(np.asarray(a))))

def check_result(res, sim):
    n = res.t.shape[0]
    problems = []
    if res.success and n != sim.n_samples:
        problems.append(f"{n} samples, expected {sim.n_samples}")
    n_nodes = sim.pipe.n_nodes
    r = 0 if sim.control is None else len(sim.control.actuators)
    shapes = dict(displacement=(n, n_nodes, 3), velocity=(n, n_nodes, 3), acceleration=(n, n_nodes, 3),
                  bending_moment=(n, n_nodes), control_input=(n, r), tip=(n, 3), cost_history=(n,))
    for k, shape in shapes.items():
        a = getattr(res, k)
        if k in sim.record or k == "cost_history":
            if a is None or a.shape != shape:
                problems.append(f"{k} shape {None if a is None else a.shape}, expected {shape}")
            elif not finite(a):
                problems.append(f"{k} has non-finite values")
        elif a is not None:
            problems.append(f"{k} recorded but not asked for")
    if not finite(res.t) or not np.isfinite(res.cost):
        problems.append("t or cost non-finite")
    return problems

def build(kw):
    kw = dict(kw)
    base = kw.get("base_acceleration")
    if isinstance(base, str):  # a record of the right length ("ok"), or a wrong one
        try:
            n = round(float(kw["duration"]) / float(kw.get("dt", 1e-3)))
        except (TypeError, ValueError, OverflowError, ZeroDivisionError):
            n = 2
        n = n if 0 < n < 10**6 else 2
        kw["base_acceleration"] = dict(ok=np.full(n + 1, 0.3), short=np.zeros(n), nan=np.full(n + 1, np.nan),
                                       complex=np.ones(n + 1) * 1j)[base]
    if "pipe" in kw:
        kw["pipe"] = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    if kw.get("control") is not None:
        kw["control"] = pf.Control(**kw["control"])
    return kw

def probe_pipe(kw):
    p = pf.Pipe.lin_tsai_1997(**kw)
    q = [p.area, p.second_moment, p.bending_stiffness, p.axial_stiffness, p.pipe_mass_per_length]
    bad = [x for x in q if not (np.isfinite(x) and x > 0)]
    bad += [] if np.isfinite(p.fluid_mass_per_length) and 0 <= p.mass_ratio <= 1 else ["mu_f/mass ratio"]
    return [f"derived values not finite and positive: {bad}"] if bad else []

def probe_control(kw):
    c = pf.Control(**kw)
    ok = np.isfinite(c.q_star) and c.w > 0 and len(c.actuators) >= 1
    return [] if ok else [f"control accepted with Q* = {c.q_star}"]

def probe_simulate(kw):
    kw = build(kw)
    sim = pf.Simulation(**kw)
    try:
        res = sim.run(progress=False)
    except pf.DivergenceError as e:
        res = getattr(e, "result", None)
        return [] if res is None else check_result(res, sim)
    return check_result(res, sim)

def probe_stepper(kw):
    n = kw.pop("n")
    kw = build(kw)
    s = pf.Stepper(pf.Simulation(**kw))
    for _ in range(n):
        s.step()
    ok = finite(s.displacement) and finite(s.velocity) and s.displacement.shape == (kw["pipe"].n_nodes, 3)
    return [] if ok else ["stepper state non-finite or of the wrong shape"]

def probe_static(kw):
    pipe = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    d = pf.static_deflection(pipe, kw["tip_force"])
    ok = np.asarray(d).size in (pipe.n_nodes * 3, pipe.n_elements * 3) and finite(d)
    return [] if ok else ["static shape non-finite or of the wrong size"]

def probe_linear(kw):
    pipe = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    what, v = kw["what"], kw.get("flow_speed")
    n = 3 * pipe.n_elements
    if what == "eigenvalues":
        lam = pf.eigenvalues(pipe, v)
        return [] if lam.shape == (n,) and finite(lam) else [f"eigenvalues shape {lam.shape}"]
    if what == "modes":
        m = pf.modes(pipe, v)
        ok = m.eigenvalues.shape == (n,) and m.shapes.shape == (n, pipe.n_nodes, 3) and finite(m.shapes)
        return [] if ok else ["modes of the wrong shape or non-finite"]
    if what == "global_matrices":
        mats = pf.global_matrices(pipe, v)
        return [] if all(m.shape == (n, n) and finite(m) for m in mats) else ["matrices"]
    if what == "flutter":
        f = pf.flutter(pipe, v_max=kw["v_max"])
        ok = np.isfinite(f.flow_speed) and 0 < f.flow_speed <= kw["v_max"] * (1 + 1e-9) and np.isfinite(f.frequency)
        return [] if ok else [f"flutter {f}"]
    if what == "loci":
        loci = pf.eigenvalue_loci(pipe, kw["flow_speeds"], n_modes=kw["n_modes"])
        ok = loci.eigenvalues.shape == (len(kw["flow_speeds"]), kw["n_modes"]) and finite(loci.eigenvalues)
        return [] if ok else ["loci"]
    if what == "closed_loop":
        control = None if kw["control"] is None else pf.Control(**kw["control"])
        cl = pf.closed_loop(pipe, v, control=control, dt=kw["dt"])
        ok = np.isfinite(cl.spectral_radius) and finite(cl.multipliers)
        return [] if ok else [f"closed loop radius {cl.spectral_radius}"]
    raise AssertionError(what)

def probe_sweep(kw):
    pipe = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    cases = [build(c) if isinstance(c, dict) else c for c in kw["cases"]]
    out = pf.sweep(cases, pipe=pipe)
    problems = [] if len(out) == len(cases) else ["wrong number of results"]
    for case, r in zip(cases, out):
        if isinstance(r, pf.FailedCase):
            if not r.message:
                problems.append("a FailedCase without a message")
        else:
            problems += check_result(r, r.inputs)
    return problems

def probe_base(kw):
    a = pf.random_base_acceleration(kw["duration"], kw["dt"], std=kw["std"], seed=kw["seed"])
    n = pf.Simulation(pf.Pipe.lin_tsai_1997(), 0.0, kw["duration"], dt=kw["dt"]).n_steps
    return [] if a.shape == (n + 1,) and finite(a) else [f"record shape {a.shape}"]

class Rec:
    pass

def probe_spectrum(kw):
    r = Rec()
    r.t = np.arange(kw["n"]) * kw["dt"]
    r.tip_displacement = np.sin(2 * np.pi * kw["f"] * r.t) * kw["amp"]
    s = pf.spectrum(r, nperseg=kw["nperseg"], nfft=kw["nfft"])
    ok = s.frequency.shape == s.psd.shape == (s.nfft // 2 + 1,) and finite(s.psd) and s.nperseg <= kw["n"]
    return [] if ok else ["spectrum shapes"]

def probe_load(kw):
    with tempfile.NamedTemporaryFile(suffix=".npz", delete=False) as fh:
        fh.write(kw["data"])
    try:
        res = pf.load(fh.name)
    finally:
        os.unlink(fh.name)
    return check_result(res, res.inputs)

def probe_design(kw):
    pipe = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    if kw["what"] == "state_space":
        ss = pf.state_space(pipe, kw["flow_speed"], kw["actuators"], outputs=kw["outputs"], dofs=kw["dofs"])
        n_x, r, m = ss.A.shape[0], ss.B.shape[1], ss.C.shape[0]
        ok = ss.A.shape == (n_x, n_x) and ss.B.shape == (n_x, r) and ss.C.shape == (m, n_x) and all(
            finite(a) for a in (ss.A, ss.B, ss.C, ss.D, ss.E))
        d = ss.discretize(kw["dt"], method=kw["method"])
        ok = ok and all(finite(np.asarray(a)) for a in vars(d).values() if isinstance(a, np.ndarray))
        return [] if ok else ["state space of the wrong shape or non-finite"]
    if kw["what"] == "lqr":
        c = pf.lqr(pipe, kw["flow_speed"], kw["actuators"], q=kw["q"], r=kw["r"], dt=kw["dt"])
        return [] if finite(c.gain) else ["a non-finite LQR gain"]
    g = kw["gain"]
    try:  # a gain of the law's shape (r actuators, m outputs) unless the inputs are hostile
        shape = (len(kw["actuators"]), len(kw["outputs"]))
    except TypeError:
        shape = (1, 1)
    gain = np.full(shape, g) if isinstance(g, float) else g
    c = pf.Control(kw["actuators"], law="gain", gain=gain, sensors=kw["outputs"], weighting="nodal")
    sim = pf.Simulation(pipe, kw["flow_speed"], 0.01, control=c, record=("tip", "control_input"))
    try:
        res = sim.run(progress=False)
    except pf.DivergenceError:
        return []
    return check_result(res, sim)

HOSTILE = dict(
    numpy=lambda v: {"f8": np.float64(v), "f4": np.float32(v), "0d": np.array(v), "1el": np.array([v]),
                     "2d": np.array([[v]]), "i8": np.int64(int(v)) if float(v).is_integer() else np.float64(v)},
)

def hostile(x):
    """A value of the argument tree: ("np", kind, v) builds a NumPy value in the worker."""
    if isinstance(x, tuple) and len(x) == 3 and x[0] == "np":
        return HOSTILE["numpy"](x[2])[x[1]]
    if isinstance(x, dict):
        return {k: hostile(v) for k, v in x.items()}
    if isinstance(x, list):
        return [hostile(v) for v in x]
    return x

def probe_args(kw):
    """One call of the API with hostile argument types (wrong-typed text, bools, NumPy
    scalars and arrays, huge counts); a result passes cheap checks."""
    what, a = kw["what"], hostile(kw["args"])
    p = pf.Pipe.lin_tsai_1997(n_elements=2)
    if what == "pipe":
        pf.Pipe.lin_tsai_1997(**a)
    elif what == "control":
        pf.Control(**a)
    elif what == "simulation":
        sim = pf.Simulation(p, a.pop("flow_speed", 22.0), a.pop("duration", 0.004), **a)
        assert sim.n_steps >= 1
    elif what == "step":
        s = pf.Simulation(p, 22.0, 0.004, record=["tip"]).stepper()
        s.step(*a.get("args", ()), **a.get("kwargs", {}))
        if not finite(s.displacement):
            return ["a non-finite state after a step"]
    elif what == "run":
        s = pf.Simulation(p, 22.0, 0.004, **a["options"]).stepper()
        out = s.run(a["n"])
        if out["t"].shape != (int(a["n"]),):
            return [f"run({a['n']!r}) gave {out['t'].shape[0]} samples"]
    elif what == "linear":
        fn = dict(eigenvalues=pf.eigenvalues, global_matrices=pf.global_matrices, closed_loop=pf.closed_loop,
                  critical_flow_speed=pf.critical_flow_speed, stability_boundaries=pf.stability_boundaries,
                  dimensionless_critical_speed=pf.dimensionless_critical_speed)[a.pop("fn")]
        args = a.pop("args", ())
        fn(*((p,) if fn is not pf.dimensionless_critical_speed else ()), *args, **a)
    else:
        raise AssertionError(what)
    return []

def probe_crafted(kw):
    # a crafted compressed file: refused (or read) quickly, never decompressed whole
    import time
    with tempfile.NamedTemporaryFile(suffix=".npz", delete=False) as fh:
        fh.write(kw["data"])
    t0 = time.monotonic()
    try:
        res = pf.load(fh.name, max_bytes=kw["max_bytes"])
    except ResultFileError:
        if time.monotonic() - t0 > 2.0:
            return [f"refused after {time.monotonic() - t0:.1f} s"]
        raise
    finally:
        os.unlink(fh.name)
    return check_result(res, res.inputs)

class Odd(Exception):
    def __init__(self, a, b):
        super().__init__(a, b)

class BadStr(Exception):
    def __str__(self):
        raise RuntimeError("no message")

FAILURES = dict(ZeroDivisionError=lambda: 1 / 0, ValueError=lambda: float("x"), KeyError=lambda: {}["k"],
                RuntimeError=lambda: (_ for _ in ()).throw(RuntimeError("boom")),
                Odd=lambda: (_ for _ in ()).throw(Odd(1, 2)), BadStr=lambda: (_ for _ in ()).throw(BadStr()))

def probe_callable(kw):
    # a Python controller (or flow speed) that raises at its `at`-th call, or is slow
    import time
    from concurrent.futures import ThreadPoolExecutor
    calls = [0]
    def fn(*args):
        calls[0] += 1
        if kw["delay"]:
            time.sleep(kw["delay"])
        if calls[0] == kw["at"]:
            FAILURES[kw["raises"]]()
        return [0.0] if len(args) == 2 else 22.0
    fn.__qualname__ = "fuzzed_callable"
    pipe = pf.Pipe.lin_tsai_1997(n_elements=4)
    if kw["target"] == "flow_speed":
        pf.Simulation(pipe, fn, 0.01)  # raises InvalidParameterError naming flow_speed, or runs
        return []
    case = dict(flow_speed=22.0, duration=0.01, control=pf.Control([0.5], law=fn, weighting="nodal"))
    pool = ThreadPoolExecutor(2) if kw["executor"] else None
    try:
        out = pf.sweep([dict(flow_speed=22.0, duration=0.01), case], pipe=pipe, executor=pool)
    finally:
        if pool is not None:
            pool.shutdown()
    problems = []
    if not isinstance(out[0], pf.SimulationResult):
        problems.append(f"the good case became {out[0]!r:.200}")
    raised = 1 <= kw["at"] <= 10  # 10 steps: calls 1 … 10
    if raised:
        r = out[1]
        if not (isinstance(r, pf.FailedCase) and r.error_type == kw["raises"] and "fuzzed_callable" in r.message):
            problems.append(f"the raising case became {r!r:.300}")
    elif not isinstance(out[1], pf.SimulationResult):
        problems.append(f"the case whose law never raised became {out[1]!r:.300}")
    else:
        problems += check_result(out[1], out[1].inputs)
    return problems

PROBES = {k[6:]: v for k, v in globals().items() if k.startswith("probe_")}

def send(obj):
    data = pickle.dumps(obj)
    out.write(struct.pack("<Q", len(data)) + data)
    out.flush()

send("ready")
while True:
    head = sys.stdin.buffer.read(8)
    if len(head) < 8:
        break
    name, kw = pickle.loads(sys.stdin.buffer.read(struct.unpack("<Q", head)[0]))
    try:
        problems = PROBES[name](kw)
        send(("ok", problems))
    except BaseException as e:
        if isinstance(e, KeyboardInterrupt):
            raise
        send(("error", type(e).__module__ + "." + type(e).__qualname__, [c.__name__ for c in type(e).__mro__],
              str(e)[:2000]))
'''


class WorkerDied(Exception):
    pass


class _Worker:
    """A long-lived subprocess running probes under an address-space limit."""

    def __init__(self):
        self.proc = None
        self.stderr = None
        self.restarts = -1

    def start(self):
        import resource

        def limit():
            resource.setrlimit(resource.RLIMIT_AS, (_WORKER_MEMORY, _WORKER_MEMORY))

        self.stderr = tempfile.TemporaryFile()
        env = dict(os.environ, RAYON_NUM_THREADS="2", RUST_BACKTRACE="0")
        self.proc = subprocess.Popen([sys.executable, "-c", _WORKER_SOURCE], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self.stderr, preexec_fn=limit, env=env)
        self.restarts += 1
        assert self._receive(60.0) == "ready"

    def _receive(self, timeout):
        fd = self.proc.stdout.fileno()
        deadline = time.monotonic() + timeout

        def read(n):
            buf = b""
            while len(buf) < n:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([fd], [], [], left)[0]:
                    raise TimeoutError
                chunk = os.read(fd, n - len(buf))
                if not chunk:
                    raise EOFError
                buf += chunk
            return buf

        (size,) = struct.unpack("<Q", read(8))
        return pickle.loads(read(size))

    def _tail(self):
        self.stderr.seek(0)
        return self.stderr.read()[-1500:].decode(errors="replace")

    def call(self, name, kw):
        if self.proc is None or self.proc.poll() is not None:
            self.start()
        data = pickle.dumps((name, kw))
        try:
            self.proc.stdin.write(struct.pack("<Q", len(data)) + data)
            self.proc.stdin.flush()
            return self._receive(_CALL_TIMEOUT)
        except (TimeoutError, EOFError, BrokenPipeError) as exc:
            hung = isinstance(exc, TimeoutError)
            self.proc.kill()
            self.proc.wait()
            rc = self.proc.returncode
            tail = self._tail()
            self.proc.stdin.close()
            self.proc.stdout.close()
            self.stderr.close()
            self.proc = self.stderr = None
            what = f"hung for {_CALL_TIMEOUT} s" if hung else f"died (exit status {rc})"
            raise WorkerDied(f"the worker {what} on {name}({kw!r:.600}):\n{tail}") from None

    def close(self):
        if self.proc is not None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
            self.proc.stdout.close()
        if self.stderr is not None:
            self.stderr.close()


@pytest.fixture(scope="module")
def worker():
    w = _Worker()
    yield w
    w.close()


#: Outcomes of the whole fuzz run, by probe (printed at the end with -s, asserted on).
COUNTS: collections.Counter = collections.Counter()
_ERRORS_BY_TYPE: collections.Counter = collections.Counter()

#: Exceptions each probe may raise (besides a result): documented, named classes.
_VALUE = ("ValueError",)
_RUNTIME = ("DivergenceError", "SolverError")
_ALLOWED = {
    "pipe": _VALUE, "control": _VALUE, "simulate": _VALUE + _RUNTIME, "stepper": _VALUE + _RUNTIME,
    "static": _VALUE + ("SolverError",), "linear": _VALUE + ("SolverError",), "sweep": _VALUE,
    "base": _VALUE + ("TypeError",), "spectrum": _VALUE + ("TypeError",), "load": ("ResultFileError",),
    "crafted": ("ResultFileError",), "callable": _VALUE,
    "design": _VALUE + ("SolverError", "TypeError"),
    "args": _VALUE + ("NoInstabilityError",),
}


#: The argument names of the public API that an error may name.
_API_NAMES = (
    {f.name for f in __import__("dataclasses").fields(pf.Pipe)}
    | {f.name for f in __import__("dataclasses").fields(pf.Control)}
    | {f.name for f in __import__("dataclasses").fields(pf.Simulation)}
    | {"n_steps", "tip_force", "v_max", "resolution", "flow_speeds", "n_modes", "std", "seed", "nperseg", "nfft"}
    | {"outputs", "dofs", "method", "q", "r", "gain", "sensors", "springs x_over_L", "springs k_w",
       "springs k_theta"}
)


def _names(kw):
    """Every argument name in a probe's keyword tree."""
    out = set()
    for k, v in kw.items():
        out.add(k)
        if isinstance(v, dict):
            out |= _names(v)
        elif isinstance(v, list):
            for x in v:
                if isinstance(x, dict):
                    out |= _names(x)
    return out


def run_probe(worker, probe, kw, *, names=None):
    """Run one generated input and check its outcome (see R-fuzz)."""
    COUNTS["inputs"] += 1
    outcome = worker.call(probe, kw)
    COUNTS[f"{probe}: {'results' if outcome[0] == 'ok' else 'errors'}"] += 1
    if outcome[0] == "ok":
        COUNTS["results"] += 1
        assert outcome[1] == [], f"{probe}({kw!r:.500}): result fails its checks: {outcome[1]}"
        return
    _, qualname, mro, message = outcome
    short = qualname.rsplit(".", 1)[-1]
    COUNTS["clean errors"] += 1
    _ERRORS_BY_TYPE[short] += 1
    assert not any(c in mro for c in ("PanicException",)), f"{probe}({kw!r:.500}): panic: {message}"
    allowed = _ALLOWED[probe]
    assert any(c in mro for c in allowed), f"{probe}({kw!r:.500}): {qualname} is not documented: {message}"
    if any(c in mro for c in ("ValueError", "TypeError")) and "ResultFileError" not in mro:
        wanted = (names if names is not None else _names(kw)) | _API_NAMES
        if not any(f"`{n}`" in message for n in wanted):
            COUNTS["errors not naming the argument"] += 1
        assert any(f"`{n}`" in message for n in wanted), \
            f"{probe}({kw!r:.500}): {short} does not name its argument: {message}"
    elif "ResultFileError" in mro:
        assert message, f"{probe}: empty message"


# ======================================================================================
# R-fuzz: strategies
# ======================================================================================

_SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 5e-324, 1e-310, 1e-200, 1e200, 1e308, 10**400, True,
            np.bool_(False), 1 + 1j, np.complex128(2.0), "1.0", None, np.float32(1.5), np.int64(3), [1.0]]


def wild(typical):
    """Mostly a typical value (7 in 8), sometimes something hostile."""
    return st.one_of(*([typical] * 7), st.sampled_from(_SPECIAL))


def real(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def pipe_fields(max_elements=6):
    return st.fixed_dictionaries({}, optional={
        "youngs_modulus": wild(real(1e5, 1e12)),
        "length": wild(real(0.05, 5.0)),
        "outer_diameter": wild(real(5e-3, 0.1)),
        "wall_thickness": wild(real(1e-5, 2e-3)),
        "pipe_density": wild(real(10.0, 1e4)),
        "fluid_density": wild(real(0.0, 2e3)),
        "n_elements": wild(st.integers(1, max_elements)),
        "inertia": st.sampled_from(["exact", "thin_wall", "exact", "nope"]),
        **model_options(),
    })


def model_options(hostile=True):
    """The options beyond the paper: orientation and gravity, damping, a tip mass, springs
    (with ``hostile=False`` only valid values, for the probes that should mostly run)."""
    w = wild if hostile else (lambda s: s)
    places = [0.5, 1.0, 0.25, 1e-300, 1.5, 0.3] if hostile else [0.5, 1.0]
    return {
        "orientation": st.sampled_from(["horizontal", "hanging", "standing"] + (["sideways"] if hostile else [])),
        "gravity": w(real(0.0, 20.0)),
        "internal_damping": w(real(0.0, 1e6)),
        "external_damping": w(real(0.0, 1.0)),
        "tip_mass": w(real(0.0, 0.5)),
        "tip_rotary_inertia": w(real(0.0, 1e-3)),
        "springs": st.lists(st.tuples(w(st.sampled_from(places)), w(real(0.0, 1e4)), w(real(0.0, 10.0))),
                            max_size=1 if not hostile else 2, unique_by=lambda t: repr(t[0])),
    }


def control_fields():
    return st.fixed_dictionaries({}, optional={
        "actuators": wild(st.lists(st.sampled_from([0.5, 1.0, 0.5, 1.0, 0.3, 0.0, 1.5]), min_size=1, max_size=2,
                                   unique=True) | st.just([])),
        "q_over_w": wild(real(0.0, 50.0)),
        "w": wild(real(1e-3, 10.0)),
        "t_on": wild(real(0.0, 0.01)),
        "max_moment": wild(st.none() | real(1e-3, 10.0)),
        "law": st.sampled_from(["instantaneous", "lagged", "instantaneous", "bogus"]),
    })


def small_pipe():
    return st.fixed_dictionaries({"n_elements": st.sampled_from([1, 2, 4, 10])},
                                 optional={"youngs_modulus": real(1e7, 1e10), "length": real(0.2, 2.0),
                                           **model_options(hostile=False)})


def simulation_fields(pipe=None):
    return st.fixed_dictionaries(
        {"pipe": pipe if pipe is not None else small_pipe(), "flow_speed": wild(real(0.0, 40.0)),
         "duration": wild(st.sampled_from([0.004, 0.01, 0.02, 0.006]))},
        optional={
            "dt": wild(st.sampled_from([1e-3, 5e-4, 1e-3, 2e-3, 3e-3])),
            "initial_tip_displacement": wild(real(-0.1, 0.1)),
            "scheme": st.sampled_from(["accurate", "paper", "accurate", "paper", "custom", "fast"]),
            "control": st.none() | control_fields(),
            "record": st.sampled_from([("tip",), ("displacement", "tip"), (), ("control_input", "bending_moment"),
                                       ("velocity", "acceleration"), ("nope",)]),
            "every": wild(st.integers(1, 5)),
            "base_acceleration": st.sampled_from([None, "ok", None, "ok", "short", "nan", "complex"]),
        },
    )


_FUZZ = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow,
                                                                     HealthCheck.function_scoped_fixture])


# ======================================================================================
# R-fuzz: the properties
# ======================================================================================


@settings(max_examples=300, **_FUZZ)
@given(kw=pipe_fields(max_elements=12000))
def test_fuzz_pipe_is_valid_or_refused_naming_a_field(worker, kw):
    run_probe(worker, "pipe", kw)


@settings(max_examples=150, **_FUZZ)
@given(kw=control_fields())
def test_fuzz_control_is_valid_or_refused_naming_a_field(worker, kw):
    run_probe(worker, "control", kw)


@settings(max_examples=300, **_FUZZ)
@given(kw=simulation_fields())
def test_fuzz_simulate_gives_a_checked_result_or_a_documented_error(worker, kw):
    run_probe(worker, "simulate", kw)


@settings(max_examples=60, **_FUZZ)
@given(kw=simulation_fields(), n=st.integers(0, 8))
def test_fuzz_stepper_steps_to_a_finite_state_or_a_documented_error(worker, kw, n):
    run_probe(worker, "stepper", dict(kw, n=n), names=_names(kw))


#: tip_force goes to the binding as a plain f64 (PyO3's conversion, not the core's typed
#: one): a complex, a string or None is a TypeError there and True is 1 N, so only real
#: values are generated here.
_FORCE_SPECIAL = [x for x in _SPECIAL if isinstance(x, (float, np.float32))]


@settings(max_examples=80, **_FUZZ)
@given(pipe=pipe_fields(max_elements=8),
       force=st.one_of(real(-50.0, 50.0), real(-50.0, 50.0), st.sampled_from(_FORCE_SPECIAL)))
def test_fuzz_static_deflection_is_finite_or_a_documented_error(worker, pipe, force):
    run_probe(worker, "static", dict(pipe=pipe, tip_force=force))


@settings(max_examples=200, **_FUZZ)
@given(pipe=pipe_fields(max_elements=6),
       what=st.sampled_from(["eigenvalues", "modes", "global_matrices", "flutter", "loci"]),
       v=wild(real(0.0, 60.0)), v_max=wild(real(1.0, 200.0)), n_modes=wild(st.integers(0, 30)),
       speeds=st.lists(real(0.0, 40.0), min_size=0, max_size=4))
def test_fuzz_linear_analyses_have_fixed_shapes_or_a_documented_error(worker, pipe, what, v, v_max, n_modes, speeds):
    kw = dict(pipe=pipe, what=what, flow_speed=v)
    if what == "flutter":
        kw = dict(pipe=pipe, what=what, v_max=v_max)
    elif what == "loci":
        kw = dict(pipe=pipe, what=what, flow_speeds=speeds, n_modes=n_modes)
    run_probe(worker, "linear", kw, names=_names(kw) | {"flow_speeds", "n_modes"})


@settings(max_examples=60, **_FUZZ)
@given(pipe=small_pipe(), v=wild(real(0.0, 40.0)), control=st.none() | control_fields(),
       dt=wild(st.sampled_from([1e-3, 5e-4, None])))
def test_fuzz_closed_loop_is_finite_or_a_documented_error(worker, pipe, v, control, dt):
    kw = dict(pipe=pipe, what="closed_loop", flow_speed=v, control=control, dt=dt)
    run_probe(worker, "linear", kw)


@settings(max_examples=60, **_FUZZ)
@given(pipe=small_pipe(), cases=st.lists(simulation_fields(pipe=small_pipe()), min_size=1, max_size=3))
def test_fuzz_sweep_returns_one_outcome_per_case(worker, pipe, cases):
    # a bad value in one case becomes its FailedCase; the others still run
    run_probe(worker, "sweep", dict(pipe=pipe, cases=cases))


@settings(max_examples=60, **_FUZZ)
@given(duration=wild(st.sampled_from([0.9, 0.01, 1.0, 0.0031])), dt=wild(st.sampled_from([1e-3, 1e-4, 0.1])),
       std=wild(real(0.0, 10.0)), seed=st.integers(0, 2**32))
def test_fuzz_random_base_acceleration_has_one_sample_per_step(worker, duration, dt, std, seed):
    run_probe(worker, "base", dict(duration=duration, dt=dt, std=std, seed=seed))


@settings(max_examples=100, **_FUZZ)
@given(n=st.integers(2, 5000), dt=st.sampled_from([1e-3, 1e-4]), f=real(0.1, 200.0), amp=real(0.0, 1.0),
       nperseg=wild(st.integers(-4, 8192)), nfft=st.none() | wild(st.integers(0, 2**22)))
def test_fuzz_spectrum_has_consistent_shapes_or_a_documented_error(worker, n, dt, f, amp, nperseg, nfft):
    run_probe(worker, "spectrum", dict(n=n, dt=dt, f=f, amp=amp, nperseg=nperseg, nfft=nfft),
              names={"nperseg", "nfft", "result.t", "result.tip_displacement"})


@settings(max_examples=120, **_FUZZ)
@given(pipe=st.fixed_dictionaries({"n_elements": st.sampled_from([2, 10, 10])},  # 10: the reference mesh
                                  optional=model_options(hostile=False)),
       what=st.sampled_from(["state_space", "lqr", "gain"]), v=wild(real(0.0, 30.0)),
       actuators=wild(st.sampled_from([[0.5], [1.0], [0.5, 1.0], [0.5], [1.0], [0.3], [1e-300], []])),
       outputs=wild(st.sampled_from([["tip_w"], ["tip_w", "tip_theta"], ["w@0.5"], ["moment@0.5"], ["tip_w"],
                                     ["bogus"], []])),
       dofs=st.sampled_from(["bending", "all", "bending", "some"]),
       method=st.sampled_from(["integrator", "zoh", "integrator", "x"]),
       dt=wild(st.sampled_from([1e-3, 5e-4])), q=wild(st.sampled_from([1.0, 10.0])),
       r=wild(st.sampled_from([1.0, 1e-3, 1e3])), gain=wild(real(-1.0, 1.0)))
def test_fuzz_plant_export_lqr_and_gain_law_are_finite_or_a_documented_error(worker, pipe, what, v, actuators, outputs,
                                                                              dofs, method, dt, q, r, gain):
    kw = dict(pipe=pipe, what=what, flow_speed=v, actuators=actuators, outputs=outputs, dofs=dofs, method=method,
              dt=dt, q=q, r=r, gain=gain)
    run_probe(worker, "design", kw, names=_names(kw) | {"actuators", "flow_speed", "sensors", "gain"})


@pytest.fixture(scope="module")
def archive_bytes(tmp_path_factory):
    res = _quiet_sim(pf.Pipe.lin_tsai_1997(), 22.0, 0.005, control=pf.Control([1.0]),
                     record=("tip", "displacement", "control_input"), every=2,
                     base_acceleration=np.linspace(0, 1, 6))
    path = tmp_path_factory.mktemp("fuzz") / "a.npz"
    res.save(path)
    members = _members(path)
    return path.read_bytes(), members


def _json_leaves(obj, path=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _json_leaves(v, (*path, k))
    else:
        yield path


def _set(obj, path, value):
    for k in path[:-1]:
        obj = obj[k]
    obj[path[-1]] = value


_JSON_VALUES = [None, True, "x", -1, 0, 1.5, 1e308, [], {}, [1, 2], {"shape": [2]}, 2**70, "NaN"]


@settings(max_examples=200, **_FUZZ)
@given(data=st.data(), kind=st.sampled_from(["bytes", "truncate", "member", "meta"]))
def test_fuzz_load_of_a_mutated_file_is_a_checked_result_or_a_result_file_error(worker, archive_bytes, data, kind):
    raw, members = archive_bytes
    if kind == "bytes":  # flip a few bytes anywhere
        b = bytearray(raw)
        for _ in range(data.draw(st.integers(1, 4))):
            i = data.draw(st.integers(0, len(b) - 1))
            b[i] = data.draw(st.integers(0, 255))
        blob = bytes(b)
    elif kind == "truncate":
        blob = raw[: data.draw(st.integers(0, len(raw) - 1))]
    else:
        m = dict(members)
        if kind == "member":
            name = data.draw(st.sampled_from(sorted(m) + ["inputs.base_acceleration", "velocity"]))
            dtype = data.draw(st.sampled_from(["f8", "f4", "i8", "u1", ">f8", "c16", "U3"]))
            shape = tuple(data.draw(st.lists(st.integers(0, 12), min_size=0, max_size=3)))
            m[name] = data.draw(st.sampled_from([None, "array"])) and np.zeros(shape, dtype=dtype)
            if m[name] is None:
                del m[name]
        else:
            meta = _meta(m)
            leaf = data.draw(st.sampled_from(list(_json_leaves(meta))))
            _set(meta, leaf, data.draw(st.sampled_from(_JSON_VALUES)))
            m = _with_meta(m, meta)
        buf = io.BytesIO()
        np.savez(buf, **m)
        blob = buf.getvalue()
    run_probe(worker, "load", dict(data=blob))


# --------------------------------------------------------------------------------------
# R-fuzz: hostile argument types (the one conversion layer)
# --------------------------------------------------------------------------------------

#: Values for a text option that are not a str (and a str subclass, which is accepted).
_NOT_TEXT = [1.0, None, 1j, 1, True, b"exact", ["exact"], ("np", "f8", 1.0), ("np", "1el", 1.0), {"a": 1},
             np.str_("paper")]


def numpy_number(v):
    """A NumPy form of the number v: a scalar, a 0-d array, a 1-element or 2-D array."""
    return st.sampled_from(["f8", "f4", "0d", "1el", "2d", "i8"]).map(lambda kind: ("np", kind, v))


_BOOLS = [True, False, np.bool_(True), ("np", "0d", True)]


def number(typical):
    """A number option: typical, a NumPy form of it, a bool, a complex or a string."""
    return st.one_of(typical, typical.flatmap(numpy_number), st.sampled_from(_BOOLS + [1j, "1.0", None]))


_TEXT_OPTIONS = {"pipe": ["inertia", "orientation"], "control": ["weighting", "law"],
                 "simulation": ["formulation", "integrator", "corrector", "scheme"]}


@settings(max_examples=120, **_FUZZ)
@given(data=st.data(), what=st.sampled_from(["pipe", "control", "simulation"]))
def test_fuzz_args_wrong_typed_text_options_are_refused_naming_them(worker, data, what):
    name = data.draw(st.sampled_from(_TEXT_OPTIONS[what]))
    args = {name: data.draw(st.sampled_from(_NOT_TEXT))}
    if what == "simulation" and name != "scheme":
        args["scheme"] = "custom"
    if what == "simulation" and data.draw(st.booleans()):
        args["record"] = data.draw(st.sampled_from([[1], "tip", ["tip", None], [("np", "f8", 1.0)]]))
    run_probe(worker, "args", dict(what=what, args=args), names=set(args))


_NUMBER_OPTIONS = {
    "pipe": {"length": real(0.3, 1.0), "n_elements": st.integers(1, 4), "tip_mass": real(0.0, 0.1)},
    "control": {"q_over_w": real(0.0, 10.0), "w": real(0.1, 2.0), "t_on": real(0.0, 0.01), "delay": st.integers(0, 2),
                "actuators": st.just(0.5)},
    "simulation": {"flow_speed": real(0.0, 30.0), "dt": st.just(1e-3), "initial_tip_displacement": real(0.0, 0.05),
                   "every": st.integers(1, 3), "max_record_bytes": st.just(2**30)},
}


@settings(max_examples=150, **_FUZZ)
@given(data=st.data(), what=st.sampled_from(["pipe", "control", "simulation"]))
def test_fuzz_args_numpy_scalars_arrays_and_bools_are_numbers_or_refused_naming_them(worker, data, what):
    name = data.draw(st.sampled_from(sorted(_NUMBER_OPTIONS[what])))
    args = {name: data.draw(number(_NUMBER_OPTIONS[what][name]))}
    run_probe(worker, "args", dict(what=what, args=args), names=set(args))


@settings(max_examples=80, **_FUZZ)
@given(fn=st.sampled_from(["eigenvalues", "global_matrices", "closed_loop", "critical_flow_speed",
                           "stability_boundaries", "dimensionless_critical_speed", "step"]),
       value=number(real(0.0, 25.0)), res=number(st.sampled_from([0.01, 0.05, 0.2])),
       text=st.sampled_from(_NOT_TEXT + ["paper"]))
def test_fuzz_args_linear_analyses_and_step_convert_numbers_and_texts_naming_them(worker, fn, value, res, text):
    if fn == "step":
        kw = dict(what="step", args={"args": [value]})
        names = {"base_acceleration"}
    elif fn in ("eigenvalues", "closed_loop"):
        kw = dict(what="linear", args={"fn": fn, "args": [value]})
        names = {"flow_speed"}
    elif fn == "global_matrices":
        kw = dict(what="linear", args={"fn": fn, "args": [value], "formulation": text})
        names = {"flow_speed", "formulation"}
    elif fn == "dimensionless_critical_speed":
        kw = dict(what="linear", args={"fn": fn, "args": [value], "u_max": 5.0})
        names = {"beta"}
    else:
        kw = dict(what="linear", args={"fn": fn, "v_max": 30.0, "resolution": res})
        names = {"resolution", "v_max"}
    run_probe(worker, "args", kw, names=names)


_HUGE_COUNTS = [0, 1, 7, 2**31, 10**9, 4 * 10**9, 2**63, 2**64, 10**30, -1, True, 1.0, "5",
                ("np", "i8", 10**12), ("np", "1el", 3), ("np", "0d", 3)]


@settings(max_examples=60, **_FUZZ)
@given(n=st.sampled_from(_HUGE_COUNTS),
       record=st.sampled_from([["tip"], ["displacement", "velocity", "acceleration", "bending_moment", "tip"], []]),
       max_bytes=st.sampled_from([None, 2**20, 2**40]))
def test_fuzz_args_huge_counts_on_stepper_run_are_refused_before_allocating(worker, n, record, max_bytes):
    options = {"record": record}
    if max_bytes is not None and max_bytes < 2**40:  # a raised limit is the RLIMIT's to refuse: MemoryError
        options["max_record_bytes"] = max_bytes
    run_probe(worker, "args", dict(what="run", args={"n": n, "options": options}),
              names={"n_steps", "max_record_bytes"})


@pytest.fixture(scope="module")
def small_meta():
    """The metadata of a small run that records only t and the cost."""
    path = os.path.join(tempfile.mkdtemp(), "m.npz")
    _quiet_sim(pf.Pipe.lin_tsai_1997(n_elements=2), 22.0, 0.005, record=()).save(path)
    meta = _meta(_members(path))
    os.unlink(path)
    os.rmdir(os.path.dirname(path))
    return meta


@settings(max_examples=60, **_FUZZ)
@given(n=st.sampled_from([1, 2, 10**3, 10**5, 10**6, 2 * 10**7]),
       declared_n=st.sampled_from(["same", "same", 10, 10**8]),
       t_kind=st.sampled_from(["zeros", "first chunk right", "right"]),
       lie=st.sampled_from([None, None, "smaller", "larger", "huge"]),
       members=st.sampled_from([("t", "cost_history"), ("t",), ("t", "cost_history", "tip")]),
       max_bytes=st.sampled_from([2**33, 2**33, 10**6]))
def test_fuzz_load_of_a_crafted_compressed_file_is_quick(worker, small_meta, n, declared_n, t_kind, lie, members,
                                                         max_bytes):
    # small files that decompress to up to 0.5 GB, or whose zip directory lies about sizes
    from _archive import npy_header, write_crafted

    meta = json.loads(json.dumps(small_meta))
    steps = (n if declared_n == "same" else declared_n) - 1
    meta["inputs"]["duration"] = max(steps, 1) * meta["inputs"]["dt"]
    text = json.dumps(meta).encode()
    crafted = {"meta.npy": (npy_header((len(text),), "|u1") + text, 0)}
    whole = t_kind == "right" and n <= 10**5  # sample times compress little: kept short
    right = np.arange(n if whole else min(n, 2**16)) * meta["inputs"]["dt"]
    if t_kind == "zeros":
        right = right[:1]
    for m in members:
        shape = (n, 3) if m == "tip" else (n,)
        head = npy_header(shape)
        prefix = right.tobytes() if m == "t" else b""
        crafted[f"{m}.npy"] = (head + prefix, 8 * math.prod(shape) - len(prefix))
    true_size = len(crafted["t.npy"][0]) + crafted["t.npy"][1]
    declared = {None: None, "smaller": {"t.npy": max(true_size // 2, 1)}, "larger": {"t.npy": true_size + 8},
                "huge": {"t.npy": 2**32 - 1}}[lie]
    with tempfile.TemporaryDirectory() as d:
        with open(write_crafted(os.path.join(d, "c.npz"), crafted, declared), "rb") as fh:
            blob = fh.read()
    run_probe(worker, "crafted", dict(data=blob, max_bytes=max_bytes))


@settings(max_examples=40, **_FUZZ)
@given(target=st.sampled_from(["law", "law", "law", "flow_speed"]), at=st.integers(0, 12),
       raises=st.sampled_from(sorted(["ZeroDivisionError", "ValueError", "KeyError", "RuntimeError", "Odd",
                                      "BadStr"])),
       delay=st.sampled_from([0.0, 0.0, 0.0, 1e-3]), executor=st.booleans())
def test_fuzz_a_raising_or_slow_callable_fails_only_its_own_run_naming_itself(worker, target, at, raises, delay,
                                                                                executor):
    run_probe(worker, "callable", dict(target=target, at=at, raises=raises, delay=delay, executor=executor),
              names={"flow_speed"})


def test_fuzz_totals_and_no_worker_deaths(worker):
    """The fuzz run as a whole: enough inputs, every outcome classified, no restarts."""
    if COUNTS["inputs"] == 0:
        pytest.skip("the fuzz tests were not run")
    print(f"\nfuzz: {COUNTS['inputs']} inputs, {COUNTS['results']} results, {COUNTS['clean errors']} clean errors "
          f"({dict(_ERRORS_BY_TYPE.most_common())}), worker restarts {worker.restarts}")
    print("by probe:", {k: v for k, v in sorted(COUNTS.items()) if ":" in k})
    print(f"errors not naming the argument: {COUNTS['errors not naming the argument']} of "
          f"{COUNTS['clean errors']}")
    assert COUNTS["results"] + COUNTS["clean errors"] == COUNTS["inputs"]
    if COUNTS["inputs"] >= 1500:  # the whole suite ran
        assert COUNTS["results"] > 100 and COUNTS["clean errors"] > 100
    assert worker.restarts == 0
