#!/usr/bin/env python3
"""Smoke test of an installed pipeflow (a wheel, on any platform): run it from a folder
outside the checkout so that the installed package is imported, not python/pipeflow.

    python scripts/smoke-test.py

Checks, each against a number that does not come from pipeflow: the version is the one in
Cargo.toml (when the checkout is there); the flutter speed of the paper's pipe is within
5 % of the paper's v_cr = 21.2 m/s (Lin & Tsai 1997, §4); a free vibration at rest rings at
the Euler-Bernoulli first bending frequency (β₁L = 1.8751) within 0.5 %; a chunked sweep on
a thread pool and a streamed one (a store in a temporary folder, read back) give those same
numbers; the compiled extension is abi3. Exit status 0 when all hold.
"""

from __future__ import annotations

import math
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pipeflow as pf


def ringing_frequency(result: pf.SimulationResult) -> float:
    """Frequency [Hz] of the tip w from its downward zero crossings (interpolated)."""
    assert result.tip is not None
    t, w = result.t, result.tip[:, 1]
    i = np.where((w[:-1] > 0.0) & (w[1:] <= 0.0))[0]
    tc = t[i] + (t[i + 1] - t[i]) * w[i] / (w[i] - w[i + 1])
    return float((len(tc) - 1) / (tc[-1] - tc[0]))


def main() -> int:
    print(f"pipeflow {pf.__version__} from {pf.__file__} on Python {sys.version.split()[0]}")
    cargo = Path(__file__).resolve().parents[1] / "Cargo.toml"
    if cargo.is_file():
        text = cargo.read_text()
        version = text.split("[workspace.package]", 1)[1].split('version = "', 1)[1].split('"', 1)[0]
        assert pf.__version__ == version, (pf.__version__, version)
    import pipeflow._core as core

    assert ".abi3." in Path(core.__file__).name or Path(core.__file__).suffix == ".pyd", core.__file__
    pipe = pf.Pipe.lin_tsai_1997()
    v_cr = pf.flutter(pipe).flow_speed
    assert abs(v_cr / 21.2 - 1.0) < 0.05, v_cr
    m = pipe.pipe_mass_per_length + pipe.fluid_mass_per_length
    f1 = 1.8751040687**2 / (2.0 * math.pi * pipe.length**2) * math.sqrt(pipe.bending_stiffness / m)
    cases = [pf.Simulation(pipe, 0.0, 3.0, dt=5e-3, initial_tip_displacement=w0, record=("tip",))
             for w0 in (0.5e-3, 1e-3, 1.5e-3)]
    local = pf.sweep(cases, reduce=ringing_frequency)
    with ThreadPoolExecutor(2) as pool:
        chunked = pf.sweep(cases, executor=pool, chunksize=2, reduce=ringing_frequency)
    with tempfile.TemporaryDirectory() as store:
        streamed = pf.sweep(cases, out=store, reduce=ringing_frequency)
        stored = sorted(c.value for c in pf.load_sweep(store))
    assert local == chunked == streamed and stored == sorted(local), (local, chunked, streamed, stored)
    assert all(abs(f / f1 - 1.0) < 5e-3 for f in local), (local, f1)
    print(f"flutter at {v_cr:.2f} m/s (paper 21.2); rings at {local[1]:.4f} Hz (Euler-Bernoulli {f1:.4f}); ok")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
