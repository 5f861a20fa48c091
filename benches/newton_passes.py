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

``--accuracy``: whether the default's answer is the converged one, against the run's own
Δt error. For the paper's pipe at 22, 24, 26 m/s (10 elements), with a tip mass of 10 % of
(μp + μf)L at 22 m/s, at 19.5 m/s (below the critical speed: a decaying motion, 1 s run,
the last 0.5 s), at 20 elements and hanging (22 m/s), each at ρ∞ = 0.9 and ρ∞ = 0
(``scheme="custom"``, consistent, generalized-α, ``iterations=4``): the limit-cycle
amplitude and frequency of ``corrector="newton"`` against ``"newton_full"`` (every step to
1e-9 of the state), and of ``"newton_full"`` against the same at Δt/2 (the Δt error).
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


def accuracy() -> list[dict[str, object]]:
    p = pf.Pipe.lin_tsai_1997()
    m_tip = 0.1 * (p.pipe_mass_per_length + p.fluid_mass_per_length) * p.length
    cases = [("plain", p, 22.0, DURATION), ("plain", p, 24.0, DURATION), ("plain", p, 26.0, DURATION),
             ("tip mass 10 %", p.replace(tip_mass=m_tip), 22.0, DURATION), ("plain", p, 19.5, 1.0),
             ("20 elements", p.replace(n_elements=20), 22.0, DURATION),
             ("hanging", p.replace(orientation="hanging"), 22.0, DURATION)]
    rows = []
    for rho in (0.9, 0.0):
        for name, pipe, v, duration in cases:
            out = {}
            for key, corr, dt in (("newton", "newton", 1e-3), ("full", "newton_full", 1e-3),
                                  ("half", "newton_full", 5e-4)):
                sim = pf.Simulation(pipe, v, duration, dt=dt, record=("tip",), scheme="custom",
                                    formulation="consistent", integrator="generalized_alpha", rho_inf=rho,
                                    iterations=4, corrector=corr)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", pf.NumericalWarning)
                    r = sim.run()
                lc = limit_cycle(r, window=min(1.0, duration / 2))
                out[key] = (lc.amplitude, lc.frequency, r.diagnostics.passes_per_step, r.stats.unconverged)
            (a, f, pps, unc), (af, ff, _, _), (ah, fh, _, _) = out["newton"], out["full"], out["half"]
            row = dict(case=name, flow_speed=v, rho_inf=rho, passes_per_step=pps, unconverged=unc,
                       amplitude=a, frequency=f, amplitude_change=abs(a - af), frequency_change=abs(f - ff),
                       amplitude_dt_error=abs(af - ah), frequency_dt_error=abs(ff - fh))
            rows.append(row)
            print(f"ρ∞ = {rho:3.1f} {name:14s} {v:4.1f} m/s  passes/step {pps:.3f} (unconverged {unc})  "
                  f"|ΔA| {row['amplitude_change']:.1e} m = {row['amplitude_change'] / row['amplitude_dt_error']:.1e}"
                  f" of the Δt error {row['amplitude_dt_error']:.1e}  |Δf| {row['frequency_change']:.1e} Hz = "
                  f"{row['frequency_change'] / row['frequency_dt_error']:.1e} of {row['frequency_dt_error']:.1e}",
                  flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", default=None)
    ap.add_argument("--accuracy", action="store_true", help="the default against newton_full and Δt/2 instead")
    args = ap.parse_args(argv)
    if args.accuracy:
        rows = accuracy()
        if args.json:
            with open(args.json, "w", encoding="utf-8") as fh:
                json.dump(rows, fh, indent=1)
        return 0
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
