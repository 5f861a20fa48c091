"""Converged references for the error estimates of ``pipeflow.check_convergence``.

    python benches/convergence_refs.py [--cases plain,standing] [--out tests/reference/convergence_refs.json]

Cases: the paper's pipe, ``pf.Pipe.lin_tsai_1997()`` (horizontal, no gravity: "plain"), the
same standing under gravity (``orientation="standing"``, g = 9.81 m/s²: "standing") and with a
tip mass of 10 % of (μp + μf)L ("tip_mass"), each at 22, 24 and 26 m/s, 5 s from the default
0.05 m static start (10 s for the tip mass: ``DURATIONS``; a case row then carries its
``duration``), the default (accurate) scheme, the limit cycle over the last 1 s
(``pipeflow.analysis.limit_cycle``: max |tip w| and the upward mean-crossing frequency).

Each reference is the run at 160 elements, Δt = 0.125 ms; the run at 80 elements,
Δt = 0.25 ms is written too (their difference is the reference's own uncertainty); for the
tip mass 320 and 160 elements at 0.0625 and 0.125 ms (``FAMILY_LEVELS``). A case is
written only if it is periodic: the 160-element amplitudes over the last two seconds agree to 1e-4
(relative), and the 80-element check agrees with it to 2e-4 (``AGREE``). Every case's
settings are written with its numbers. With a 10 % tip the 22 m/s cycle drifts with Δt at
the 1e-3 level (the tip's axial modes enter as the step resolves them: 156.86, 156.70, 156.64,
156.48, 156.32 mm at 1, 0.5, 0.25, 0.125, 0.0625 ms on 40 elements), so its levels are 80 and
160 elements at 0.03125 and 0.015625 ms; the 26 m/s one sits on the first axial mode's
resonance (not periodic) and is not written. About a minute per case
family on one core.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pipeflow as pf
from pipeflow._io import atomic_write_text
from pipeflow.analysis import limit_cycle

SPEEDS = (22.0, 24.0, 26.0)
DURATION, WINDOW = 5.0, 1.0
#: Run lengths [s] other than DURATION, per case family (a 10 % tip settles more slowly)
DURATIONS = {"tip_mass": 10.0}
LEVELS = ((80, 2.5e-4), (160, 1.25e-4))
#: (check, reference) levels other than LEVELS, per case family: the tip mass's frequency
#: converges more slowly in the mesh (80 → 160 elements: 1.8e-4), so its levels are one finer
FAMILY_LEVELS = {"tip_mass": ((160, 1.25e-4), (320, 6.25e-5)),
                 # at 22 m/s the tip's higher axial modes enter the cycle as the step resolves them:
                 # the amplitude drifts by ~1e-3 per halving down to 0.0625 ms, so the levels are finer
                 "tip_mass 22": ((80, 3.125e-5), (160, 1.5625e-5))}
PERIODIC = 1e-4
#: … and only if the check level's amplitude agrees with the reference's to this (relative)
AGREE = 2e-4


def pipes() -> dict[str, tuple[pf.Pipe, dict[str, float | str]]]:
    p = pf.Pipe.lin_tsai_1997()
    m_tip = 0.1 * (p.pipe_mass_per_length + p.fluid_mass_per_length) * p.length
    return {
        "plain": (p, {}),
        "standing": (p.replace(orientation="standing"), {"orientation": "standing", "gravity": p.gravity}),
        "tip_mass": (p.replace(tip_mass=m_tip), {"tip_mass": m_tip}),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="plain,standing", help="comma-separated among plain, standing, tip_mass")
    ap.add_argument("--speeds", default=",".join(f"{v:g}" for v in SPEEDS), help="comma-separated flow speeds [m/s]")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "tests/reference/convergence_refs.json"))
    args = ap.parse_args(argv)
    table = pipes()
    out: dict[str, object] = {
        "about": "converged limit cycles of the paper's pipe for tests/test_convergence.py, written by "
                 "benches/convergence_refs.py",
        "pipeflow": pf.__version__,
        "settings": {"pipe": "pf.Pipe.lin_tsai_1997() with the changes of each case", "duration": DURATION,
                     "window": WINDOW, "scheme": "accurate (default)", "start": "default static 0.05 m",
                     "reference": {"n_elements": LEVELS[1][0], "dt": LEVELS[1][1]},
                     "check": {"n_elements": LEVELS[0][0], "dt": LEVELS[0][1]},
                     "periodic": f"160-element amplitude over the last two seconds within {PERIODIC:g}",
                     "agree": f"the 80-element check's amplitude within {AGREE:g} of the reference's",
                     "durations": DURATIONS, "levels": {k: [list(x) for x in v] for k, v in FAMILY_LEVELS.items()}},
        "cases": [],
    }
    cases: list[dict[str, object]] = []
    for name in args.cases.split(","):
        pipe, changes = table[name]
        for v in (float(x) for x in args.speeds.split(",")):
            levels = FAMILY_LEVELS.get(f"{name} {v:g}", FAMILY_LEVELS.get(name, LEVELS))
            duration = DURATIONS.get(name, DURATION)
            row: dict[str, object] = {"case": name, "pipe_changes": changes, "flow_speed": v}
            if duration != DURATION:
                row["duration"] = duration
            periodic = True
            for n, dt in levels:
                t0 = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", pf.NumericalWarning)
                    r = pf.Simulation(pipe.replace(n_elements=n), v, duration, dt=dt, record=("tip",)).run()
                lc = limit_cycle(r, window=WINDOW)
                sel = (r.t >= duration - 2 * WINDOW) & (r.t < duration - WINDOW)
                earlier = float(np.max(np.abs(r.tip_displacement[sel])))
                drift = (lc.amplitude - earlier) / lc.amplitude
                key = "reference" if n == levels[1][0] else "check"
                row[key] = {"n_elements": n, "dt": dt, "amplitude": lc.amplitude, "frequency": lc.frequency,
                            "drift": drift, "seconds": round(time.perf_counter() - t0, 2)}
                if key == "reference":
                    periodic = abs(drift) < PERIODIC
                print(f"{name} {v:g} m/s {n} el dt={dt:g}: A = {lc.amplitude:.7f} m, f = {lc.frequency:.6f} Hz, "
                      f"drift {drift:+.1e}", flush=True)
            ref, chk = row["reference"], row["check"]
            agree = abs(chk["amplitude"] / ref["amplitude"] - 1) <= AGREE  # type: ignore[index]
            if periodic and agree:
                cases.append(row)
            elif not periodic:
                print(f"{name} {v:g} m/s: not periodic, not written", flush=True)
            else:
                print(f"{name} {v:g} m/s: the {levels[0][0]}- and {levels[1][0]}-element amplitudes differ by "
                      f"{abs(chk['amplitude'] / ref['amplitude'] - 1):.1e} (more than {AGREE:g}): not converged, "
                      f"not written", flush=True)  # type: ignore[index]
    out["cases"] = cases
    atomic_write_text(args.out, json.dumps(out, indent=1) + "\n")
    print(f"wrote {len(cases)} cases to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
