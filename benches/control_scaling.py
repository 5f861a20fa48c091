"""CPU time of the control designs against the mesh (the table of the "control design on
any mesh" work, docs/performance.md).

    python benches/control_scaling.py                # the default model of each call ("auto")
    python benches/control_scaling.py --model dense  # the dense reference path
    python benches/control_scaling.py --skip-comparison

Each cell is the CPU time (``time.process_time``, best of ``--repeat`` calls) of one call
on the paper's pipe ``pf.Pipe.lin_tsai_1997(n_elements=n)`` at 22 m/s, Δt = 1 ms:

- ``pf.lqr(pipe, 22.0, [0.5], q=6.0, r=1.0, dt=1e-3)``: one actuator at midspan, the
  paper's weights Q* = 6 on the displacements and W = 1 (Figs 6–7), at ``--lqr-sizes``;
- ``pf.closed_loop(pipe, 22.0, control=pf.Control([0.5], q_over_w=6.0))``: law (21) at
  ``--loop-sizes``, printed with its growth rate;
- the controller comparison of ``pipeflow reproduce``
  (:func:`pipeflow.paper.controllers.compare_controllers` on the paper's 10-element pipe:
  26 LQR designs, 150 runs), once, with the share of its CPU spent in ``dlqr``.

The first call of a process pays the imports (SciPy): hence the best of three. A dense
cell whose time, extrapolated from the previous mesh as n³, would exceed
``--budget`` seconds, or that the dense guard refuses, is printed as such.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from typing import Any

import pipeflow as pf


def cpu(fn: Any, repeat: int) -> tuple[float, Any]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def fmt(t: float) -> str:
    return f"{t * 1e3:.1f} ms" if t < 1.0 else f"{t:.2f} s"


def row(name: str, sizes: list[int], call: Any, model: str, repeat: int, budget: float,
        show: Any = None) -> None:
    prev: tuple[int, float] | None = None
    for n in sizes:
        if model == "dense" and prev is not None and prev[1] * (n / prev[0]) ** 3 > budget:
            print(f"{name:<12}{n:>6}   skipped (> {budget:g} s extrapolated)")
            continue
        pipe = pf.Pipe.lin_tsai_1997(n_elements=n)
        try:
            t, out = cpu(lambda pipe=pipe: call(pipe), repeat)
        except pf.InvalidParameterError as e:
            print(f"{name:<12}{n:>6}   refused: {str(e)[:70]}")
            continue
        prev = (n, t)
        extra = f"   {show(out)}" if show else ""
        print(f"{name:<12}{n:>6}{fmt(t):>12}{extra}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="auto", choices=["auto", "dense", "reduced"])
    ap.add_argument("--lqr-sizes", type=int, nargs="+", default=[50, 100, 200])
    ap.add_argument("--loop-sizes", type=int, nargs="+", default=[100, 200, 400])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--budget", type=float, default=120.0)
    ap.add_argument("--skip-comparison", action="store_true")
    a = ap.parse_args()
    print(f"model={a.model!r}   (CPU seconds, time.process_time)")
    print(f"{'call':<12}{'n':>6}{'CPU':>12}")
    row("lqr", a.lqr_sizes, lambda p: pf.lqr(p, 22.0, [0.5], q=6.0, r=1.0, dt=1e-3, model=a.model),
        a.model, a.repeat, a.budget)
    law = pf.Control([0.5], q_over_w=6.0)
    row("closed_loop", a.loop_sizes, lambda p: pf.closed_loop(p, 22.0, control=law, model=a.model),
        a.model, a.repeat, a.budget,
        show=lambda cl: (f"growth rate {cl.growth_rate:.3f} /s ({cl.model})" if cl.physical.any()
                         else f"no physical multiplier ({cl.model})"))
    if not a.skip_comparison:
        from pipeflow.paper.controllers import compare_controllers

        prof = cProfile.Profile()
        t0 = time.process_time()
        prof.runcall(compare_controllers, pf.Pipe.lin_tsai_1997())
        total = time.process_time() - t0
        st = pstats.Stats(prof)
        dlqr = sum(v[3] for k, v in st.stats.items() if k[2] == "dlqr")  # type: ignore[attr-defined]
        print(f"{'comparison':<12}{10:>6}{fmt(total):>12}   dlqr {fmt(dlqr)} ({100 * dlqr / total:.0f} %; "
              "cProfile on, so a little above the plain run)")


if __name__ == "__main__":
    main()
