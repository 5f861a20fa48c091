"""Benchmark: pipeflow against the NumPy/SciPy baseline (tests/reference/numpy_pipe.py)
on the same 900-step controlled paper case, the per-step cost against one dense LU of
the same K̂, and a 100-case sweep on 1 and 2 rayon threads.

    python benches/bench.py [--repeat 7]

Case: paper pipe, v = 22 m/s, Δt = 1e-3 s, 900 steps, "paper" formulation, actuator at
x/L = 0.5 (node 5), Q*/W = 6, w = 1, from pipeflow.simulation.initial_state(pipe, 0.05).
Medians of ≥ 5 runs (after one warm-up run).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pipeflow as pf
import scipy.linalg as sla
from pipeflow.simulation import initial_state
from pipeflow.sweep import FailedCase, sweep

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from reference.numpy_pipe import simulate_reference  # noqa: E402

V, DT, N = 22.0, 1e-3, 900
PIPE = pf.Pipe.lin_tsai_1997()
CTL = pf.Control(actuators=(0.5,), q_over_w=6.0, w=1.0, weighting="nodal")
#: the paper's scheme: the case the NumPy reference implements
SCHEME = "paper"


def median_time(fn, repeat):
    fn()  # warm-up
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def sweep_cases():
    locs = [k / 10 for k in range(1, 11)]
    weights = [1.0, 2.0, 4.0, 6.0, 8.0]
    speeds = [22.0, 25.0]
    return [dict(flow_speed=v, duration=N * DT, dt=DT, scheme=SCHEME,
                 control=pf.Control(actuators=(x,), q_over_w=q, w=1.0, weighting="nodal"))
            for x in locs for q in weights for v in speeds]


def sweep_worker(repeat):
    cases = sweep_cases()
    out = sweep(pipe=PIPE, cases=cases)
    failed = sum(isinstance(r, FailedCase) for r in out)  # diverging cases are flagged, not fatal
    print(json.dumps([median_time(lambda: sweep(pipe=PIPE, cases=cases), repeat), failed]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--sweep-worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.sweep_worker:
        return sweep_worker(args.repeat)
    rep = max(5, args.repeat)
    force, d0 = initial_state(PIPE, 0.05)
    p = PIPE

    def numpy_run():
        return simulate_reference(p.youngs_modulus, p.length, p.outer_diameter, p.wall_thickness, p.pipe_density,
                                  p.fluid_density, p.n_elements, V, d0, DT, N, formulation="paper",
                                  actuators=[5], q_star=CTL.q_star, w=CTL.w)

    def simulate_call():
        return pf.simulate(PIPE, V, N * DT, dt=DT, initial_tip_displacement=0.05, control=CTL, scheme=SCHEME)

    def rust_loop():
        s = pf.Stepper(pf.Simulation(PIPE, V, N * DT, dt=DT, control=CTL, scheme=SCHEME))
        return s.run(N)

    # same physics: the two trajectories agree
    ref, res = numpy_run(), simulate_call()
    d_rust = res.displacement[:, 1:, :].reshape(N + 1, -1)
    rel = np.max(np.abs(d_rust - ref["D"]).max(axis=1)) / np.max(np.abs(ref["D"]).max(axis=1))
    t_np = median_time(numpy_run, rep)
    t_sim = median_time(simulate_call, rep)
    t_loop = median_time(rust_loop, rep)
    t_init = median_time(lambda: initial_state(PIPE, 0.05), rep)

    # per step against one dense LU of the same K̂ (K̂ = K + a0 M + a1 C, straight pipe)
    m, c, k = pf.global_matrices(PIPE, V)
    a0, a1 = 1.0 / (0.25 * DT**2), 0.5 / (0.25 * DT)
    khat = np.asarray(k + a0 * m + a1 * c)
    n_lu = 2000
    t_lu = median_time(lambda: [sla.lu_factor(khat) for _ in range(n_lu)], rep) / n_lu

    step_py = pf.Stepper(pf.Simulation(PIPE, V, N * DT, dt=DT, control=CTL, scheme=SCHEME))
    n_py = 900
    t_pystep = median_time(lambda: [step_py.step() for _ in range(n_py)], rep) / n_py

    print(f"machine: {os.cpu_count()} logical CPUs; medians of {rep} runs")
    print(f"case: paper pipe, v = {V} m/s, dt = {DT} s, {N} steps, actuator x/L = 0.5, Q*/W = 6, w = 1")
    print(f"max_t |D - D_ref|inf / max_t |D_ref|inf = {rel:.2e}")
    print(f"NumPy/SciPy baseline           {t_np * 1e3:9.2f} ms   ({t_np / N * 1e6:7.2f} us/step)")
    print(f"pipeflow simulate() (whole)    {t_sim * 1e3:9.2f} ms   ratio {t_np / t_sim:6.1f}x")
    print(f"  Rust loop alone (Stepper.run){t_loop * 1e3:9.2f} ms   ratio {t_np / t_loop:6.1f}x   "
          f"({t_loop / N * 1e6:.2f} us/step incl. recording)")
    print(f"  static initial state         {t_init * 1e3:9.2f} ms")
    print(f"  Python Stepper.step()        {t_pystep * 1e6:9.2f} us/step")
    print(f"dense LU of K̂ ({khat.shape[0]}x{khat.shape[0]}, scipy lu_factor) {t_lu * 1e6:7.2f} us;  "
          f"pipeflow step / dense LU = {t_loop / N / t_lu:.2f}")

    times = {}
    for threads in (1, 2):
        env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
        outp = subprocess.run([sys.executable, __file__, "--sweep-worker", "--repeat", str(rep)], env=env,
                              check=True, capture_output=True, text=True).stdout
        times[threads], failed = json.loads(outp.strip().splitlines()[-1])
    n_cases = len(sweep_cases())
    print(f"sweep of {n_cases} cases (10 locations x 5 weights x 2 speeds, {N} steps each):")
    print(f"  ({failed} diverging cases flagged as FailedCase)")
    print(f"  1 thread  {times[1]:.3f} s   2 threads {times[2]:.3f} s   speed-up {times[1] / times[2]:.2f}x")


if __name__ == "__main__":
    main()
