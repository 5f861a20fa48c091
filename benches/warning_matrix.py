"""The clean/faulty matrix of the run diagnostics behind `pipeflow.NumericalWarning`: each
case's axial energy ratio, high-frequency share, energy residual (the work–energy identity's
imbalance per unit time, 1/s), energy imbalance (the same as a share of the work that
flowed), unconverged steps and whether it warns; and, independently of the diagnostics, how
far its tip amplitude moves at Δt/4 (over the last second, as a share of the largest |w|).

    python benches/warning_matrix.py            # the table (seconds)
    python benches/warning_matrix.py --scatter  # the energy limit's calibration (10 s):
                                                # imbalance against the Δt/4 change, by family

A run returned with ``on_failure="return"`` after a divergence does not warn: its status (−1)
and message say it (the "warns" column names that).

benches/warning_matrix.txt is the table of 2026-12-24. No clean case warns; every faulty one
does. The energy-imbalance limit (3e-3 of the work that flowed) judges uncontrolled runs of a
non-dissipative integrator (`Simulation.energy_limit_applies`): there it tells the paper's
scheme on a limit cycle (1.1e-2 … 0.17, its Δt/4 change 8–10 %, the paper's own 22 m/s run
included) from accurate runs (≤ 1.1e-3). benches/warning_scatter.txt (``--scatter``) is its
calibration: 0 of 28 judged runs misjudged, against 4 of 34 on dissipative generalized-α
(numerical dissipation by design) and 11 of 181 under control (the tip actuator's numerical
closed-loop modes: up to 0.23 on runs within 1 %), which it therefore does not judge.

"between": the paper's scheme at Δt = 0.25 ms moves by 1.8 % at Δt/4 (2.4 % off Δt → 0) and
does not warn (imbalance 2.5e-3): the limit sits between that and the 1-ms runs' 8–10 %.

Clean cases: the default (accurate) scheme at the paper's speeds and at 28–30 m/s on 10 and 20
elements, and the model options (gravity, tip mass, springs, damping, end loads, control, the
paper formulation). Faulty: the paper's scheme where its parasitic axial mode grows or it
drifts, a time step too coarse for the flutter, too few corrector passes.
"""

from __future__ import annotations

import warnings

import numpy as np
import pipeflow as pf

T = 5.0


def case(label, v, n=10, kind="clean", duration=T, **kw):
    pipe_kw = kw.pop("pipe", {})
    return label, kind, pf.Pipe.lin_tsai_1997(n_elements=n, **pipe_kw), v, duration, kw


CASES = [
    *[case(f"accurate {v:g} m/s, {n} el", v, n) for v in (18.0, 22.0, 24.0, 26.0, 28.0, 30.0) for n in (10, 20)],
    case("accurate 22 m/s, hanging + tip mass", 22.0, pipe=dict(orientation="hanging", tip_mass=0.005)),
    case("accurate 22 m/s, standing + damping", 22.0, pipe=dict(orientation="standing", internal_damping=2e4,
                                                                external_damping=0.01)),
    case("accurate 22 m/s, spring", 22.0, pipe=dict(springs=((0.5, 50.0, 0.1),))),
    case("accurate 22 m/s, follower end load", 22.0, pipe=dict(end_load=0.05, end_load_kind="follower")),
    case("accurate 22 m/s, controlled", 22.0, control=pf.Control((0.5,), q_over_w=6.0)),
    case("custom (paper formulation, Newmark, 4 Newton passes) 22 m/s", 22.0, scheme="custom", formulation="paper",
         iterations=4, corrector="newton"),
    case("accurate 22 m/s, 0.05 s start", 22.0, duration=0.05),
    case("accurate 18 m/s, base excited", 18.0, duration=2.0, initial_tip_displacement=0.0, base=True),
    case("paper scheme 18 m/s, 10 el", 18.0, scheme="paper", duration=0.9),
    case("paper scheme 22 m/s, controlled at mid-span", 22.0, scheme="paper", duration=0.9,
         control=pf.Control((0.5,), q_over_w=6.0)),
    case("paper scheme 22 m/s, 10 el (the paper's run)", 22.0, 10, "faulty", scheme="paper", duration=0.9,
         initial_tip_displacement=0.05),
    case("paper scheme 22 m/s, 10 el, dt = 0.25 ms", 22.0, 10, "between", scheme="paper", duration=0.9, dt=2.5e-4),
    case("paper scheme 22.5 m/s, 20 el", 22.5, 20, "faulty", scheme="paper"),
    case("paper scheme 24 m/s, 10 el", 24.0, 10, "faulty", scheme="paper"),
    case("accurate 22 m/s, dt = 8 ms", 22.0, 10, "faulty", dt=8e-3),
    case("custom 26 m/s, 1 fixed-point pass, dt = 4 ms", 26.0, 10, "faulty", scheme="custom", iterations=1, dt=4e-3),
]


def _amplitude(res, duration):
    window = duration - 1.0 if duration >= 2.0 else duration / 2
    return np.abs(res.tip_displacement[res.t >= window - 1e-12]).max()


def main() -> None:
    print("| case | kind | axial ratio | HF share | energy residual [1/s] | energy imbalance | unconverged | "
          "Δt/4 change | warns |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, kind, pipe, v, duration, kw in CASES:
        kw = dict(kw)
        dt = kw.get("dt", pf.simulation.default_dt(pipe, kw.get("scheme", "accurate")))
        if kw.pop("base", False):
            kw["base_acceleration"] = pf.random_base_acceleration(duration, dt, std=1.0, seed=7)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = pf.simulate(pipe, v, duration, record=("tip",), on_failure="return", progress=False, **kw)
        fine = dict(kw, dt=dt / 4)
        if "base_acceleration" in kw:  # the same signal, each sample held over four steps
            ag = kw["base_acceleration"]
            fine["base_acceleration"] = np.append(np.repeat(ag[:-1], 4), ag[-1])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = pf.simulate(pipe, v, duration, record=("tip",), on_failure="return", progress=False, **fine)
        change = (abs(_amplitude(res, duration) - _amplitude(ref, duration)) / np.abs(ref.tip_displacement).max()
                  if res.status != -1 and ref.status != -1 else float("nan"))
        d = res.diagnostics
        warned = any(issubclass(w.category, (pf.NumericalWarning, RuntimeWarning)) for w in caught)
        fail = "" if res.success else " (failed)"
        says = "yes" if warned else "diverged (status -1, its message)" if res.status == -1 else "no"
        print(f"| {label}{fail} | {kind} | {d.axial_energy_ratio:.3g} | {d.high_frequency_share:.3g} | "
              f"{d.energy_residual:.3g} | {d.energy_imbalance:.3g} | {d.unconverged_steps} | "
              f"{change * 100:.2f} % | {says} |", flush=True)


def scatter() -> None:
    """The energy imbalance against each run's Δt/4 amplitude change, for the family the limit
    judges (uncontrolled, non-dissipative: the paper's scheme at 20–24 m/s and Δt = 1, 0.5,
    0.25 ms over 0.9 and 3 s; generalized-α at ρ∞ = 1) and for the two it does not
    (generalized-α at ρ∞ < 1 and coarse steps; the paper's scheme under control)."""
    from pipeflow.results import ENERGY_IMBALANCE_LIMIT

    pipe = pf.Pipe.lin_tsai_1997()
    families: dict[str, list[tuple[float, float, str]]] = {"judged": [], "dissipative": [], "controlled": []}

    def add(family, label, v, duration, **kw):
        dt = kw.get("dt", 1e-3)
        runs = []
        for step in (dt, dt / 4):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                runs.append(pf.simulate(pipe, v, duration, record=("tip",), on_failure="return", progress=False,
                                        **dict(kw, dt=step)))
        if any(r.status == -1 for r in runs):
            return
        r, r4 = runs
        change = abs(_amplitude(r, duration) - _amplitude(r4, duration)) / np.abs(r4.tip_displacement).max()
        families[family].append((r.diagnostics.energy_imbalance, change, label))

    for v in (20.0, 22.0, 23.0, 24.0):
        for dt in (1e-3, 5e-4, 2.5e-4):
            for duration in (0.9, 3.0):
                add("judged", f"paper {v:g} m/s, dt {dt * 1e3:g} ms, {duration:g} s", v, duration, scheme="paper", dt=dt)
                for x in (0.2, 0.5, 1.0):
                    for q in (1.0, 3.0, 6.0):
                        add("controlled", f"paper {v:g} m/s, dt {dt * 1e3:g} ms, {duration:g} s, x/L {x:g}, Q*/W {q:g}",
                            v, duration, scheme="paper", dt=dt, control=pf.Control((x,), q_over_w=q))
    for rho in (0.0, 0.3, 0.6, 0.9, 1.0):
        for dt in (1e-3, 2e-3, 4e-3):
            for v in (22.0, 26.0, 30.0):
                add("judged" if rho == 1.0 else "dissipative", f"generalized-α ρ∞ {rho:g}, dt {dt * 1e3:g} ms, {v:g} m/s",
                    v, 3.0, scheme="custom", formulation="consistent", integrator="generalized_alpha", rho_inf=rho,
                    corrector="newton", iterations=4, dt=dt)
    for family, rows in families.items():
        clean = [r for r in rows if r[1] < 0.01]
        faulty = [r for r in rows if r[1] > 0.03]
        print(f"\n## {family}: {len(rows)} runs, {len(clean)} within 1 % of Δt/4, {len(faulty)} off by > 3 %")
        if clean:
            print(f"largest imbalance within 1 %: {max(clean)[0]:.3g} ({max(clean)[2]})")
        if faulty:
            print(f"smallest imbalance off by > 3 %: {min(faulty)[0]:.3g} ({min(faulty)[2]})")
        wrong = sum(r[0] > ENERGY_IMBALANCE_LIMIT for r in clean) + sum(r[0] <= ENERGY_IMBALANCE_LIMIT for r in faulty)
        print(f"at the limit {ENERGY_IMBALANCE_LIMIT:g}: {wrong} misjudged")
        print("| imbalance | Δt/4 change | run |\n|---|---|---|")
        for imb, change, label in sorted(rows):
            print(f"| {imb:.3g} | {change * 100:.2f} % | {label} |")


if __name__ == "__main__":
    import sys

    scatter() if "--scatter" in sys.argv[1:] else main()
