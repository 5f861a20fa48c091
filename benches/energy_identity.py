"""The work–energy identity's measures on the paper's model (issue 27's figures), as a table:
closure to round-off on a linear vibration, the order in Δt of ``energy_residual`` on a limit
cycle and on a damped free vibration, its independence of the run length, and the same for
``energy_imbalance`` (the share of the work that flowed), the paper's own 0.9-s run at
Δt = 1, 0.5, 0.25 and 0.125 ms included. Both measures are estimated from the sampled steps
of ``pipe_core::diagnostics::ENERGY_STRIDE``; ``tests/test_numerics.py`` asserts the same
properties. Takes about a second:

    python benches/energy_identity.py
"""

from __future__ import annotations

import warnings

import pipeflow as pf

PIPE = pf.Pipe.lin_tsai_1997()


def diagnostics(v: float, duration: float, dt: float = 1e-3, scheme: str = "paper",
                tip: float = 0.05) -> pf.results.Diagnostics:
    return pf.simulate(PIPE, v, duration, dt=dt, scheme=scheme, initial_tip_displacement=tip,
                       record=("tip",)).diagnostics


def main() -> None:
    warnings.simplefilter("ignore", pf.NumericalWarning)  # the paper's scheme on a cycle warns: measured here
    for v in (0.0, 10.0):
        r = diagnostics(v, 1.0, scheme="custom", tip=1e-8).energy_residual
        print(f"closure, trapezoidal rule, tip 1e-8 m, {v:g} m/s: energy_residual {r:.3g} 1/s")
    for v, tip, what in ((22.0, 0.05, "limit cycle"), (10.0, 1e-3, "damped free vibration")):
        for scheme in ("paper", "accurate"):
            a, b = (diagnostics(v, 1.0, dt, scheme, tip).energy_residual for dt in (5e-4, 2.5e-4))
            print(f"order, {what} at {v:g} m/s, {scheme}: {a:.3g} -> {b:.3g} 1/s at dt 0.5 -> 0.25 ms, "
                  f"ratio {a / b:.2f}")
    short, long = diagnostics(22.0, 5.0).energy_residual, diagnostics(22.0, 10.0).energy_residual
    print(f"run length, paper 22 m/s: energy_residual {short:.3g} (5 s), {long:.3g} (10 s) 1/s")
    paper = [diagnostics(22.0, 0.9, dt).energy_imbalance for dt in (1e-3, 5e-4, 2.5e-4, 1.25e-4)]
    print("energy_imbalance, the paper's 0.9-s run at 22 m/s, dt 1/0.5/0.25/0.125 ms: "
          + " / ".join(f"{x:.3g}" for x in paper))
    short, long = diagnostics(22.0, 5.0).energy_imbalance, diagnostics(22.0, 10.0).energy_imbalance
    print(f"run length, paper 22 m/s: energy_imbalance {short:.4g} (5 s), {long:.4g} (10 s)")


if __name__ == "__main__":
    main()
