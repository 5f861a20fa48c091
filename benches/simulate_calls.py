"""The `pipeflow.simulate()` call of the README's A/B comparison: the paper's 900-step
controlled run (10 elements, v = 22 m/s, Δt = 1 ms, actuator at x/L = 0.5, Q*/W = 6, w = 1,
from the 0.05 m static start), with every channel recorded and with ``record=("tip",)``.

    python benches/simulate_calls.py                 # wall clock: median and min of 41 calls each
    python benches/simulate_calls.py --calls 15 --record tip --untimed
                                                     # N calls, nothing printed (for callgrind:
                                                     # per call = (count(15) - count(3)) / 12)

Run it under each installed wheel to compare two versions (alternate the runs: the machine's
load changes between them).
"""

from __future__ import annotations

import argparse
import statistics
import time

import pipeflow as pf

V, DT, N = 22.0, 1e-3, 900
PIPE = pf.Pipe.lin_tsai_1997()
CTL = pf.Control(actuators=(0.5,), q_over_w=6.0, w=1.0, weighting="nodal")
RECORDS = {"all": {}, "tip": {"record": ("tip",)}}


def call(record: str) -> None:
    pf.simulate(PIPE, V, N * DT, dt=DT, initial_tip_displacement=0.05, control=CTL, scheme="paper",
                **RECORDS[record])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=41, help="calls per record setting (default 41)")
    ap.add_argument("--record", choices=[*RECORDS, "both"], default="both")
    ap.add_argument("--untimed", action="store_true", help="only make the calls (for callgrind)")
    args = ap.parse_args()
    if args.calls < 1:
        ap.error(f"--calls = {args.calls} is invalid: expected an integer >= 1")
    for record in RECORDS if args.record == "both" else [args.record]:
        if args.untimed:
            for _ in range(args.calls):
                call(record)
            continue
        for _ in range(3):  # warm-up
            call(record)
        ts = []
        for _ in range(args.calls):
            t0 = time.perf_counter()
            call(record)
            ts.append(time.perf_counter() - t0)
        print(f"record={record}: median {statistics.median(ts) * 1e3:.2f} ms, min {min(ts) * 1e3:.2f} ms "
              f"over {args.calls} calls")


if __name__ == "__main__":
    main()
