"""Newton passes per step and wall clock of the default scheme (issue 28, point 4).

    python benches/newton_passes.py [--repeat 5] [--json PATH]

Case: the paper's pipe, ``pf.Pipe.lin_tsai_1997()`` (10 elements) and at 40 elements, 22, 24
and 26 m/s, 5 s from the default 0.05 m static start, the default (accurate) scheme
(consistent formulation, generalized-α ρ∞ = 0.9, at most 4 Newton passes), recording the tip
only. For each corrector available in this build ("newton", the default; "newton_full", every
step to 1e-9 of the state, where the build has it) and for "newton" capped at 2 passes
(``iterations=2``): ``diagnostics.passes_per_step`` (solves per step, the first solve
included), the limit-cycle amplitude over the last second (``limit_cycle``) and the median
wall-clock time of ``--repeat`` runs (``time.perf_counter`` around ``Simulation.run``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings

import pipeflow as pf
from pipeflow._core import CORRECTORS
from pipeflow.analysis import limit_cycle

CASES = [(10, 22.0), (10, 24.0), (10, 26.0), (40, 22.0)]
DURATION = 5.0


def configs() -> list[tuple[str, dict[str, object]]]:
    out: list[tuple[str, dict[str, object]]] = [("newton (default)", {})]
    if "newton_full" in CORRECTORS:
        out.append(("newton_full", {"scheme": "custom", "formulation": "consistent", "integrator": "generalized_alpha",
                                    "rho_inf": 0.9, "iterations": 4, "corrector": "newton_full"}))
    out.append(("newton, iterations=2", {"scheme": "custom", "formulation": "consistent",
                                         "integrator": "generalized_alpha", "rho_inf": 0.9, "iterations": 2,
                                         "corrector": "newton"}))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rows = []
    for n, v in CASES:
        pipe = pf.Pipe.lin_tsai_1997(n_elements=n)
        for name, opts in configs():
            sim = pf.Simulation(pipe, v, DURATION, record=("tip",), **opts)
            times = []
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", pf.NumericalWarning)
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    r = sim.run()
                    times.append(time.perf_counter() - t0)
            lc = limit_cycle(r, window=1.0)
            row = dict(n_elements=n, flow_speed=v, corrector=name, passes_per_step=r.diagnostics.passes_per_step,
                       amplitude=lc.amplitude, frequency=lc.frequency, seconds=statistics.median(times))
            rows.append(row)
            print(f"{n:3d} el {v:4.0f} m/s  {name:22s} passes/step {row['passes_per_step']:.3f}  "
                  f"A = {lc.amplitude:.9f} m  f = {lc.frequency:.7f} Hz  {row['seconds'] * 1e3:7.1f} ms", flush=True)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
