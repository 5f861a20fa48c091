"""The clean/faulty matrix of the run diagnostics behind `pipeflow.NumericalWarning`: each
case's axial energy ratio, high-frequency share, energy residual (the work–energy identity's
imbalance per unit time, 1/s), unconverged steps and whether it warns.

    python benches/warning_matrix.py            # the table (about two minutes on one core)

A run returned with ``on_failure="return"`` after a divergence does not warn: its status (−1)
and message say it (the "warns" column names that).

benches/warning_matrix.txt is the table of 2026-12-24 on main after the tangential Coriolis block
(the axial-growth fix): no clean case warns (before it, 28 m/s on 10 elements and the hanging pipe
with a tip mass did); the paper's scheme where it drifts does not warn either. An energy-balance
limit of 0.5/s would separate these rows (the paper's 22 m/s run 0.19/s, the drifting ones
0.9–2.8/s) but fires on the paper's controlled 0.9 s runs (0.73/s), so none is applied.

Clean cases: the default (accurate) scheme at the paper's speeds and at 28–30 m/s on 10 and 20
elements, and the model options (gravity, tip mass, springs, damping, end loads, control, the
paper formulation). Faulty: the paper's scheme where its parasitic axial mode grows or it
drifts, a time step too coarse for the flutter, too few corrector passes.
"""

from __future__ import annotations

import warnings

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
    case("paper scheme 22 m/s, 10 el (the paper's run)", 22.0, scheme="paper", duration=0.9,
         initial_tip_displacement=0.05),
    case("paper scheme 22.5 m/s, 20 el", 22.5, 20, "faulty", scheme="paper"),
    case("paper scheme 24 m/s, 10 el", 24.0, 10, "faulty", scheme="paper"),
    case("accurate 22 m/s, dt = 8 ms", 22.0, 10, "faulty", dt=8e-3),
    case("custom 26 m/s, 1 fixed-point pass, dt = 4 ms", 26.0, 10, "faulty", scheme="custom", iterations=1, dt=4e-3),
]


def main() -> None:
    print("| case | kind | axial ratio | HF share | energy residual [1/s] | unconverged | warns |")
    print("|---|---|---|---|---|---|---|")
    for label, kind, pipe, v, duration, kw in CASES:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = pf.simulate(pipe, v, duration, record=("tip",), on_failure="return", **kw)
        d = res.diagnostics
        warned = any(issubclass(w.category, (pf.NumericalWarning, RuntimeWarning)) for w in caught)
        fail = "" if res.success else " (failed)"
        says = "yes" if warned else "diverged (status -1, its message)" if res.status == -1 else "no"
        print(f"| {label}{fail} | {kind} | {d.axial_energy_ratio:.3g} | {d.high_frequency_share:.3g} | "
              f"{d.energy_residual:.3g} | {d.unconverged_steps} | {says} |", flush=True)


if __name__ == "__main__":
    main()
