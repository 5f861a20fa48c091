"""The cost of a cold first call: the CPU time the first `pipeflow.simulate()` of a fresh
process takes beyond the second, identical one.

The run is a 10 ms run of the paper's pipe (10 elements, v = 22 m/s, the default numerics,
``progress=False``): so short that the step costs almost nothing and what is left is the
work done once per process (modules imported at the first call, caches filled). Each of
`--processes` fresh Python processes imports pipeflow, then times two calls with
:func:`time.process_time` (CPU time of the process, all threads: the machine may be shared,
and CPU time does not count the time other jobs take the cores); the script prints each
process's two times and the median over the processes of first − second.

    python benches/first_call.py                  # 5 fresh processes (the goal: median ≤ 20 ms)
    python benches/first_call.py --processes 11

A benchmark, not a test: the figure depends on the machine (docs/performance.md gives it
with its date and machine).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

#: What each fresh process runs: import pipeflow (not timed), then two timed calls.
CHILD = """
import json, time
import pipeflow as pf
pipe = pf.Pipe.lin_tsai_1997()
times = []
for _ in range(2):
    t0 = time.process_time()
    pf.simulate(pipe, 22.0, 0.01, progress=False)
    times.append(time.process_time() - t0)
print(json.dumps(times))
"""


def one_process() -> tuple[float, float]:
    """(first, second) CPU time [s] of the two calls in one fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", CHILD], check=True, capture_output=True, text=True).stdout
    first, second = json.loads(out.strip().splitlines()[-1])
    return float(first), float(second)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=5, help="fresh processes (default 5)")
    args = ap.parse_args()
    if args.processes < 1:
        ap.error(f"--processes = {args.processes} is invalid: expected an integer >= 1")
    extra = []
    for k in range(args.processes):
        first, second = one_process()
        extra.append(first - second)
        print(f"process {k + 1}: first call {first * 1e3:7.2f} ms CPU, second {second * 1e3:6.2f} ms, "
              f"extra {extra[-1] * 1e3:7.2f} ms")
    print(f"first-call extra CPU time, median of {args.processes} fresh processes: "
          f"{statistics.median(extra) * 1e3:.1f} ms (goal: <= 20 ms)")


if __name__ == "__main__":
    main()
