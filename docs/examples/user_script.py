"""A user's script against the public API, type-checked by ``mypy --strict`` in CI.

It is also run by the docs build (``docs/getting-started.md`` includes it), so what it
prints there is what it prints for you::

    python docs/examples/user_script.py
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pipeflow as pf


def tip_amplitude(result: pf.SimulationResult, window: float = 0.3) -> float:
    """Largest transverse tip displacement [m] over the last `window` seconds of a run."""
    tip = result.tip  # None when the run did not record "tip"
    if tip is None:
        raise ValueError("the run did not record the tip")
    late: npt.NDArray[np.bool_] = result.t >= result.t[-1] - window
    return float(np.abs(tip[late, 1]).max())


def main() -> None:
    pipe = pf.Pipe.lin_tsai_1997()
    first: pf.Flutter = pf.flutter(pipe)
    print(f"flutter at {first.flow_speed:.2f} m/s, {first.frequency:.2f} Hz")

    free = pf.simulate(pipe, 22.0, 0.9, record=("tip",))
    control = pf.Control(actuators=[0.5], q_over_w=6.0)
    held = pf.Simulation(pipe, 22.0, 0.9, control=control, record=("tip", "control_input")).run()
    print(f"tip amplitude over the last 0.3 s: {tip_amplitude(free):.4f} m free, {tip_amplitude(held):.4f} m controlled")
    moment = held.control_input
    assert moment is not None  # recorded above
    print(f"cost (15) {held.cost:.3f}, peak moment {np.abs(moment).max():.4f} N·m")

    results = pf.sweep([pf.Simulation(pipe, v, 0.5, record=("tip",)) for v in (18.0, 22.0)])
    for r in results:
        if isinstance(r, pf.FailedCase):
            print(f"case {r.index} failed: {r.message}")
        else:
            print(f"v = {r.inputs.flow_speed:g} m/s: tip amplitude {tip_amplitude(r, 0.2):.4f} m over the last 0.2 s")


if __name__ == "__main__":
    main()
