"""CPU time of the linear stability analyses against the mesh (the table of the
"linear stability at O(n)" work).

    python benches/linear_scaling.py                 # the default method of each call
    python benches/linear_scaling.py --method dense  # the dense reference path
    python benches/linear_scaling.py --sizes 10 50 100 200 1000

Each cell is the CPU time (``time.process_time``, best of ``--repeat`` calls) of one
call on the paper's pipe ``pf.Pipe.lin_tsai_1997(n_elements=n)`` with default
arguments: ``pf.eigenvalues(pipe, 22.0)`` (every eigenvalue: the dense path; with
``--n-modes k`` the k slowest bending ones), ``pf.flutter(pipe)`` and
``pf.stability_boundaries(pipe)`` (v in (0, 100] m/s). A cell whose time, extrapolated
from the previous mesh as n³ (dense) or n^1.5 (otherwise), would exceed ``--budget``
seconds is skipped and printed as "skipped (> budget)".
"""

from __future__ import annotations

import argparse
import inspect
import time

import pipeflow as pf


def cpu(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def fmt(t: float | None, note: str = "") -> str:
    if t is None:
        return note
    return f"{t * 1e3:.1f} ms" if t < 1.0 else f"{t:.2f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 50, 100, 200, 1000])
    ap.add_argument("--method", default=None, help="method= passed to flutter/stability_boundaries (default: theirs)")
    ap.add_argument("--n-modes", type=int, default=None, help="eigenvalues(..., n_modes=k): the k slowest only")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--budget", type=float, default=60.0, help="skip cells predicted above this many CPU seconds")
    args = ap.parse_args()

    has_method = "method" in inspect.signature(pf.flutter).parameters
    has_n_modes = "n_modes" in inspect.signature(pf.eigenvalues).parameters
    kw = {"method": args.method} if (args.method and has_method) else {}
    dense = (args.method == "dense") or not has_method
    power = 3.0 if dense else 1.5
    ekw = {"n_modes": args.n_modes} if (args.n_modes and has_n_modes) else {}
    calls = {
        "eigenvalues" + (f"(n_modes={args.n_modes})" if ekw else ""): (lambda p: pf.eigenvalues(p, 22.0, **ekw), 3.0 if not ekw else 1.5),
        "flutter": (lambda p: pf.flutter(p, **kw), power),
        "stability_boundaries": (lambda p: pf.stability_boundaries(p, **kw), power),
    }
    label = args.method or ("default" if has_method else "dense (before)")
    print(f"# CPU time per call, method = {label}; paper pipe Pipe.lin_tsai_1997(n_elements=n)")
    print("| call | " + " | ".join(f"{n} el" for n in args.sizes) + " |")
    print("|---|" + "---|" * len(args.sizes))
    for name, (fn, pw) in calls.items():
        cells = []
        prev: tuple[int, float] | None = None
        for n in args.sizes:
            if prev is not None and prev[1] * (n / prev[0]) ** pw > args.budget:
                cells.append(f"skipped (> {args.budget:.0f} s)")
                prev = (n, prev[1] * (n / prev[0]) ** pw)
                continue
            pipe = pf.Pipe.lin_tsai_1997(n_elements=n)
            try:
                t = cpu(lambda: fn(pipe), args.repeat)
                cells.append(fmt(t))
                prev = (n, t)
            except ValueError as e:  # refused (the element cap)
                cells.append("refused: " + str(e).split(":")[0][:40])
        print(f"| `{name}` | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
