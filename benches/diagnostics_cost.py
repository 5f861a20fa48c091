"""Instructions per step of the whole `pipeflow.simulate()` path of the paper's controlled
10-element run (v = 22 m/s, Δt = 1 ms, actuator at x/L = 0.5, Q*/W = 6, from the 0.05 m static
start, ``record=("tip",)``), and of its run diagnostics, counted by callgrind on the portable
baseline path (``PIPEFLOW_CPU=baseline``) as the difference of two run lengths, so that the
start, the static shape and Python's fixed costs cancel:

    python benches/diagnostics_cost.py                 # runs valgrind twice (900 and 2700 steps)
    python benches/diagnostics_cost.py --cpu native    # the same on the path this CPU selects
    python benches/diagnostics_cost.py --steps 900     # one call, nothing printed (what valgrind runs)

Per step = (I(2700) − I(900)) / 1800. The wheel has no symbols: the diagnostics' share is
counted by ``crates/pipe-core/examples/diagnostics_cost.rs`` (``run`` against ``steps``).

NumPy's OpenBLAS is held to one thread (``OPENBLAS_NUM_THREADS=1``): its idle worker thread
spins for as long as the process runs, so under valgrind it added instructions in proportion
to the wall-clock time, not to the steps (about 800 per step on a quiet machine and several
thousand on a loaded one; ``valgrind --separate-threads=yes`` shows it as
``blas_thread_server``), none of them on the ``simulate()`` path.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile

STEPS = (900, 2700)


def call(n_steps: int) -> None:
    import pipeflow as pf

    pf.simulate(pf.Pipe.lin_tsai_1997(), 22.0, n_steps * 1e-3, dt=1e-3, initial_tip_displacement=0.05,
                control=pf.Control(actuators=(0.5,), q_over_w=6.0, w=1.0, weighting="nodal"),
                scheme="paper", record=("tip",))


def count(n_steps: int, cpu: str = "baseline") -> int:
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "cg.out")
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        if cpu == "baseline":
            env["PIPEFLOW_CPU"] = "baseline"
        else:  # the path this CPU selects (AVX2 + FMA where it has them)
            env.pop("PIPEFLOW_CPU", None)
        run = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable,
                              __file__, "--steps", str(n_steps)], env=env, check=True, capture_output=True, text=True)
    return int(re.search(r"Collected : (\d+)", run.stderr).group(1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, help="make one call of this many steps and print nothing")
    ap.add_argument("--cpu", choices=("baseline", "native"), default="baseline",
                    help="the portable SSE2 path (the goal's measure, default) or the one this CPU selects")
    args = ap.parse_args()
    if args.steps is not None:
        if args.steps < 1:
            ap.error(f"--steps = {args.steps} is invalid: expected an integer >= 1")
        call(args.steps)
        return
    t1, t2 = count(STEPS[0], args.cpu), count(STEPS[1], args.cpu)
    print(f"simulate() path ({args.cpu}): {(t2 - t1) / (STEPS[1] - STEPS[0]):.0f} instructions per step")


if __name__ == "__main__":
    main()
