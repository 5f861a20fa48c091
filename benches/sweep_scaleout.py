"""Benchmark: a sweep on a Dask cluster in chunks against the built-in parallel path.

    python benches/sweep_scaleout.py [--repeat 5] [--workers 2] [--overhead-cases 10000]

(a) 400 cases of 0.9 s of simulated time (paper pipe, Δt = 1 ms, 900 steps, one actuator
    at x/L = 0.5, v in {20, 22} m/s × 200 values of Q*/W in [0.5, 10], ``record=("tip",)``,
    ``reduce=metrics``):
    - the built-in parallel path, ``pf.sweep(cases, reduce=metrics)`` (Rust on every core);
    - a ``distributed.LocalCluster`` of ``--workers`` processes, one thread each, through
      ``client.get_executor()``, in chunks of ``default_chunksize`` (50 for 400 cases on 2
      workers), and one task per case (``chunksize=1``, the old behaviour).
    Each the median of ``--repeat`` runs after one warm-up (the cluster's start excluded).
    Goal: chunked on Dask ≤ 1.5 × the built-in path.
(b) The per-case overhead at ``--overhead-cases`` cases: cases of 10 steps (10 ms of
    simulated time), chunked on Dask against the built-in path; (T_dask − T_builtin) / n.
(c) Extrapolation to 10⁵ cases of 10 s of simulated time: the CPU time of one such case,
    the bytes that come back per case (``pickle``) with ``record=("tip",)`` and no
    ``reduce``, and with ``reduce=metrics``, and the bytes per case of a store (``out=``,
    8 such cases) without ``reduce`` (``tip_only``) and with ``reduce=metrics``; the time of
    10⁵ cases on ``--workers`` workers (CPU / workers + the overhead of (b)) and the bytes.

Prints the figures and the machine's load (``os.getloadavg``) before and after.
"""

from __future__ import annotations

import argparse
import os
import pickle
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pipeflow as pf
from pipeflow._data import metrics
from pipeflow.sweep import default_chunksize

PIPE = pf.Pipe.lin_tsai_1997()
DT = 1e-3


def cases(n: int, duration: float) -> list[pf.Simulation]:
    speeds = (20.0, 22.0)
    weights = np.linspace(0.5, 10.0, max(1, n // len(speeds)))
    return [pf.Simulation(PIPE, v, duration, dt=DT, control=pf.Control(actuators=(0.5,), q_over_w=float(q)),
                          record=("tip",))
            for v in speeds for q in weights][:n]


def median_time(fn, repeat: int) -> float:
    fn()  # warm-up
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--overhead-cases", type=int, default=10_000)
    args = ap.parse_args(argv)

    from distributed import Client, LocalCluster

    print(load(), f"({os.cpu_count()} cores)")
    sims = cases(400, 0.9)
    tiny = cases(args.overhead_cases, 10 * DT)
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        ex = client.get_executor()
        ref = pf.sweep(sims, reduce=metrics)
        chunked = pf.sweep(sims, executor=ex, reduce=metrics)
        assert chunked == ref or all(  # NaN metrics (not recorded) compare unequal: compare their text
            repr(a) == repr(b) for a, b in zip(chunked, ref, strict=True)), "chunked differs from the built-in path"
        chunk = default_chunksize(len(sims), args.workers)
        t_local = median_time(lambda: pf.sweep(sims, reduce=metrics), args.repeat)
        t_chunked = median_time(lambda: pf.sweep(sims, executor=ex, reduce=metrics), args.repeat)
        t_single = median_time(lambda: pf.sweep(sims, executor=ex, reduce=metrics, chunksize=1), args.repeat)
        print(f"(a) 400 cases × 0.9 s, {args.workers} Dask workers (median of {args.repeat}):")
        print(f"    built-in parallel path           : {t_local:.3f} s")
        print(f"    Dask, chunks of {chunk:<3d}              : {t_chunked:.3f} s  = {t_chunked / t_local:.2f}x "
              f"the built-in path (goal <= 1.5x)")
        print(f"    Dask, one task per case          : {t_single:.3f} s  = {t_single / t_local:.2f}x")
        t_tiny_local = median_time(lambda: pf.sweep(tiny, reduce=metrics), max(1, args.repeat // 2))
        t_tiny_dask = median_time(lambda: pf.sweep(tiny, executor=ex, reduce=metrics), max(1, args.repeat // 2))
        overhead = (t_tiny_dask - t_tiny_local) / len(tiny)
        print(f"(b) {len(tiny)} cases of 10 steps: built-in {t_tiny_local:.3f} s, Dask chunked "
              f"(chunks of {default_chunksize(len(tiny), args.workers)}) {t_tiny_dask:.3f} s: "
              f"overhead {overhead * 1e6:.0f} µs per case")
    long_case = cases(1, 10.0)[0]
    cpu = []
    for _ in range(3):
        c0 = time.process_time()
        res = long_case.run(progress=False)
        cpu.append(time.process_time() - c0)
    cpu_case = statistics.median(cpu)
    b_tip = len(pickle.dumps(res, protocol=pickle.HIGHEST_PROTOCOL))
    b_red = len(pickle.dumps(metrics(res), protocol=pickle.HIGHEST_PROTOCOL))
    with tempfile.TemporaryDirectory() as tip_store, tempfile.TemporaryDirectory() as metric_store:
        eight = cases(8, 10.0)
        pf.sweep(eight, out=tip_store)  # reduce=None: tip_only (t, tip, metrics)
        pf.sweep(eight, out=metric_store, reduce=metrics)
        d_tip, d_red = (sum(f.stat().st_size for f in Path(d).glob("part-*.nc")) / len(eight)
                        for d in (tip_store, metric_store))
    n = 100_000
    t_ext = n * (cpu_case / args.workers + max(overhead, 0.0))
    print(f"(c) one case of 10 s: {cpu_case * 1e3:.1f} ms CPU; back per case: {b_tip:,d} bytes "
          f"(record=('tip',), no reduce), {b_red:,d} bytes (reduce=metrics)")
    print(f"    10^5 such cases on {args.workers} workers: about {t_ext:.0f} s ({t_ext / 3600:.2f} h); "
          f"{n * b_tip / 1e9:.1f} GB back without reduce, {n * b_red / 1e9:.3f} GB with reduce=metrics")
    print(f"    a store (out=): {d_tip:,.0f} bytes per case without reduce (tip_only), {d_red:,.0f} with "
          f"reduce=metrics: {n * d_tip / 1e9:.1f} GB and {n * d_red / 1e9:.3f} GB for 10^5 cases")
    print(load())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
