"""A sweep on a Dask cluster as a plain script: chunked, streamed to a store, resumable.

    pip install "pipeflow-dynamics[dask]"
    python docs/examples/dask_sweep.py [STORE]       # default store: dask-sweep-store/

The work sits under ``if __name__ == "__main__":``: a ``LocalCluster`` of processes
starts its workers by importing this file again (``multiprocessing``'s spawn), and without
the guard each of them would start a cluster of its own ("Nanny failed to start"). Run it
twice: the second run finds every case in the store and runs none. Interrupt it (Ctrl-C)
and run it again: it runs only the cases that were not stored. For a real cluster, replace
``LocalCluster(...)`` by the scheduler's address, ``Client("tcp://scheduler:8786")``.
Type-checked by ``mypy --strict`` in CI.
"""

from __future__ import annotations

import sys
import time

import pipeflow as pf
from pipeflow.sweep import default_chunksize


def summary(result: pf.SimulationResult) -> dict[str, float]:
    """What travels back from a worker and is stored: the cost (15) and the final |tip w| [m]."""
    tip = result.tip
    final = float("nan") if tip is None else float(abs(tip[-1, 1]))
    return {"cost": result.cost, "final_tip_w": final}


def cases() -> list[pf.Simulation]:
    """40 cases: 2 flow speeds × 20 weights Q*/W, one actuator at x/L = 0.5, 0.9 s each."""
    pipe = pf.Pipe.lin_tsai_1997()
    return [pf.Simulation(pipe, v, 0.9, control=pf.Control(actuators=(0.5,), q_over_w=0.5 * (k + 1)),
                          record=("tip",))
            for v in (20.0, 22.0) for k in range(20)]


def main(store: str) -> None:
    from dask.distributed import Client, LocalCluster

    sims = cases()
    # dask's LocalCluster and Client are not annotated: mypy --strict wants the two ignores
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,  # type: ignore[no-untyped-call]
                           dashboard_address=None)
    with cluster, Client(cluster) as client:  # type: ignore[no-untyped-call]
        executor = client.get_executor()
        print(f"{len(sims)} cases in chunks of {default_chunksize(len(sims), 2)} on 2 workers")
        t0 = time.perf_counter()
        out = pf.sweep(sims, executor=executor, reduce=summary, out=store, progress=True)
        print(f"done in {time.perf_counter() - t0:.2f} s; the store {store!r} holds {len(pf.load_sweep(store))} cases")
    for sim, value in list(zip(sims, out, strict=True))[::10]:
        if isinstance(value, pf.FailedCase):
            print(f"v = {sim.flow_speed:g} m/s: {value.error_type}: {value.message}")
        else:
            q = sim.control.q_over_w if sim.control is not None else float("nan")
            print(f"v = {sim.flow_speed:g} m/s, Q*/W = {q:g}: cost {value['cost']:.3f}, "
                  f"final |tip w| {value['final_tip_w']:.2e} m")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "dask-sweep-store")
