"""The default scheme over the model options: periodic, converged, and without a warning?

    python benches/axial_matrix.py [--duration 8] [--cases tip10,control,...] [--spectrum]

The matrix of the default scheme (consistent formulation with the axial Coriolis term,
generalized-α ρ∞ = 0.9, Newton) that the axial growth behind heavy tips was about: the paper's
pipe (``pf.Pipe.lin_tsai_1997``) with a tip mass of 0, 10 and 30 % of (μp + μf)L, hanging and
standing under its weight, with Kelvin–Voigt damping (E* = 2e4 Pa·s), at speeds from just above
its own critical speed to 30 m/s; and the 10 %-tip pipe, and the bare pipe, under the paper's
instantaneous optimal control with a tip actuator at Q*/W = 1 … 6 (W = 1). Every case runs from
the default 0.05 m static start at 10, 20 and 40 elements with the default Δt, and at 20
elements with half of it.

Per case and mesh the table prints: the tip amplitude max |w| over the last second [mm] and
the cycle's frequency [Hz] (``pipeflow.analysis.limit_cycle``), at the default step
(``pipeflow.simulation.default_dt``: 1 ms, 0.25 ms with a tip mass); "per" the change of the
amplitude from the second-to-last to the last second [%] (periodic: ≤ 0.2 %); "mesh" the
change from n to 2n elements [%]; "Δt" the change from the default Δt to half of it at 20
elements [%]; the diagnostics' axial energy ratio; the largest chord strain over the last 2 s; the
``limit_cycle`` state; whether the run raised a ``pipeflow.NumericalWarning``; and a verdict:
"clean" (periodic, a limit cycle, no warning, the Δt change within the 20 → 40-element one
or 0.2 %), "10 el unresolved" (the 10-element run warns and
the 20-element one is clean: the warning's remedy), or "no periodic reference" (EXUDYN's
response is irregular too, or runs away, or its solver stops). Controlled runs decay to rest or
settle: their amplitude is max |w| over the last second, and no frequency or periodicity is given.
Cases just above v_cr run 40 s (``Case.durations``).

The EXUDYN references (ALE-ANCF cable, ``benches/exudyn_tip.py``: ``EXUDYN`` and
``EXUDYN_IRREGULAR``) are printed beside their rows.
A few seconds of CPU per case (``--duration`` 8 s by default).
"""

from __future__ import annotations

import argparse
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import pipeflow as pf
from pipeflow.analysis import limit_cycle
from pipeflow.simulation import default_dt

from axial_growth import peaks  # the spectral peaks of benches/axial_growth.py (run from benches/)

#: EXUDYN 1.13.6 (ALE-ANCF cable, settings in tests/test_default_scheme_matrix.py's EXUDYN; Δt from
#: 0.125 ms with a tip mass, 1 ms without): (tip share, v) → (amplitude [m], frequency [Hz]) at
#: its finest mesh (32 or 16 elements)
EXUDYN = {(0.1, 19.5): (0.10408, 12.978), (0.0, 30.0): (0.19530, 14.992), (0.3, 10.0): (0.13008, 4.573),
          (0.3, 12.0): (0.21527, 4.393), (0.3, 8.8): (0.04922, 5.043),
          (0.1, 22.0, "hanging"): (0.15064, 13.034), (0.0, 26.0, "hanging"): (0.22998, 11.199)}
#: … and where EXUDYN has no converged periodic answer: irregular, not mesh-converged, runs away
#: or stops (the last second, the second before, the largest axial strain over the last 2 s)
EXUDYN_IRREGULAR = {
    (0.1, 26.0): "not mesh-converged near the axial resonance: 228.95 mm (16 el), 221.07 mm (32 el) at 0.125 ms "
                 "(208.6 mm at 1 ms)",
    (0.1, 26.0, "hanging"): "irregular near the axial resonance: 214.93 mm (16 el), 213.78 mm (32 el) at 0.125 ms",
    (0.3, 15.0): "no converged cycle: 102-244 mm, 4.5-12.9 Hz over 16/32 el and 1/0.125 ms, strain 7e-3-1.1e-2",
    (0.3, 22.0): "runs away at 1 ms: strain 29.5, 412 Hz (16 el, 3 s)",
    (0.3, 30.0): "its solver stops (16 el, 1 ms)",
    (0.1, 30.0): "runs away at 1 ms: strain 20.7 (8 el, 4 s), 23 (16 el, 3 s)",
}


def ref_key(c, v: float):
    """The key of a case's EXUDYN reference: (tip share, v) horizontal, (tip share, v, orientation)
    under gravity; None where EXUDYN has no such model (damping, control)."""
    if c.controlled or set(c.pipe_kw) - {"orientation"}:
        return None
    o = c.pipe_kw.get("orientation", "horizontal")
    return (c.tip, v) if o == "horizontal" else (c.tip, v, o)


def pipe(n: int, tip: float = 0.0, **kw) -> pf.Pipe:
    """The paper's pipe at n elements with a tip mass of `tip` (μp + μf)L."""
    base = pf.Pipe.lin_tsai_1997(n_elements=n)
    mu = base.pipe_mass_per_length + base.fluid_mass_per_length
    return pf.Pipe.lin_tsai_1997(n_elements=n, tip_mass=tip * mu * base.length, **kw)


@dataclass
class Case:
    label: str
    tip: float
    speeds: tuple[float, ...]
    pipe_kw: dict = field(default_factory=dict)
    sim_kw: dict = field(default_factory=dict)
    controlled: bool = False
    #: run length [s] where the cycle takes longer than ``--duration`` to settle (just above v_cr)
    durations: dict = field(default_factory=dict)


def cases(v_cr: dict[str, float]) -> dict[str, list[Case]]:
    def above(key, *vs):
        return (round(v_cr[key] + 0.3, 1), *vs)

    kv = dict(internal_damping=2e4)
    return {
        "tip0": [Case("no tip", 0.0, above("tip0", 24.0, 26.0, 30.0))],
        "tip10": [Case("tip 10 %", 0.1, (18.5, 19.0, 19.5, 21.0, 24.0, 26.0, 30.0))],
        "tip30": [Case("tip 30 %", 0.3, above("tip30", 10.0, 12.0, 15.0, 22.0, 30.0),
                       durations={above("tip30")[0]: 40.0})],
        "gravity": [Case("hanging", 0.0, above("hanging", 26.0, 30.0), dict(orientation="hanging")),
                    Case("standing", 0.0, above("standing", 26.0, 30.0), dict(orientation="standing")),
                    Case("hanging, tip 10 %", 0.1, (above("hanging10")[0], 22.0, 26.0), dict(orientation="hanging"))],
        "kv": [Case("Kelvin-Voigt", 0.0, above("kv", 26.0, 30.0), kv),
               Case("Kelvin-Voigt, tip 10 %", 0.1, (19.5, 22.0, 26.0), kv)],
        "control": [Case(f"tip actuator Q*/W = {q:g}", tip, (22.0,),
                         sim_kw=dict(control=pf.Control(actuators=(1.0,), q_over_w=q)), controlled=True)
                    for tip in (0.0, 0.1) for q in (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)],
    }


def run(p: pf.Pipe, v: float, duration: float, dt: float, sim_kw: dict, record=("tip",)):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            r = pf.simulate(p, v, duration, dt=dt, record=record, progress=False, **sim_kw)
        except pf.DivergenceError:
            return None, True
    return r, any(issubclass(w.category, pf.NumericalWarning) for w in caught)


def chord_strains(d: np.ndarray, p: pf.Pipe) -> np.ndarray:
    """Chord strain ε of every element at every sample of the displacement record d (n, nodes, 3)."""
    l = p.length / p.n_elements
    return np.hypot(l + d[:, 1:, 0] - d[:, :-1, 0], d[:, 1:, 1] - d[:, :-1, 1]) / l - 1


def chord_strain(r, p: pf.Pipe) -> float:
    """Largest chord strain |ε| of any element over the last two seconds (from the record)."""
    return float(np.abs(chord_strains(r.displacement[r.t > r.t[-1] - 2.0], p)).max())


def measure(r, controlled: bool):
    """(amplitude [m], frequency [Hz] or nan, change second-to-last → last second [%] or nan,
    limit_cycle's state or "controlled")."""
    t, w = r.t, r.tip_displacement
    last = np.abs(w[t > t[-1] - 1.0]).max()
    if controlled:
        return last, float("nan"), float("nan"), "controlled"
    lc = limit_cycle(r, window=1.0)
    prev = np.abs(w[(t > t[-1] - 2.0) & (t <= t[-1] - 1.0)]).max()
    return lc.amplitude, lc.frequency, 100 * abs(lc.amplitude / prev - 1), lc.state


def spectrum() -> None:
    """The 10 %-tip pipe at 30 m/s, 20 elements, Δt = 0.25 ms, 6 s, ρ∞ = 0.9 and 0: the root
    element's chord strain (largest per second, its spectral peaks early and late), the tip's
    peaks, the axial energy ratio; and the straight pipe's axial modes (``pf.modes``)."""
    dt, v = 2.5e-4, 30.0
    p = pipe(20, 0.1)
    for rho in (0.9, 0.0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pf.NumericalWarning)
            r = pf.simulate(p, v, 6.0, dt=dt, scheme="custom", formulation="consistent", integrator="generalized_alpha",
                            rho_inf=rho, iterations=4, corrector="newton", record=("tip", "displacement"),
                            progress=False)
        d = r.displacement
        strain = chord_strains(d, p)
        k = int(round(1.0 / dt))
        per_s = np.abs(strain[:len(strain) // k * k]).max(-1).reshape(-1, k).max(-1)
        print(f"ρ∞ = {rho}: axial energy ratio {r.diagnostics.axial_energy_ratio:.4f}; largest chord strain per second "
              + " ".join(f"{x:.1e}" for x in per_s))
        for a, b in ((0.5, 2.0), (4.5, 6.0)):
            sel = (r.t >= a) & (r.t < b)
            print(f"   {a}-{b} s: tip w peaks " + ", ".join(f"{f:.2f} Hz ({h:.3f})" for f, h in peaks(r.tip[sel, 1], dt, 1.0, count=6))
                  + "\n            root strain peaks " + ", ".join(f"{f:.1f} Hz ({h:.3f})" for f, h in peaks(strain[sel, 0], dt, 1.0, count=6)))
    for tip, v_ in ((0.1, 30.0), (0.3, 15.0)):
        m = pf.modes(pipe(20, tip), v_)
        lam = np.asarray(m.eigenvalues)[np.asarray(m.is_axial)]
        lam = lam[lam.imag > 0]
        lam = lam[np.argsort(lam.imag)][:3]
        print(f"straight pipe, tip {tip:.0%}, {v_} m/s: axial modes " + ", ".join(
            f"{z.imag / (2 * np.pi):.1f} Hz ({z.real:+.2f}/s)" for z in lam))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=8.0)
    ap.add_argument("--cases", default="tip0,tip10,tip30,gravity,kv,control")
    ap.add_argument("--spectrum", action="store_true", help="only the spectra of the 10 %%-tip case at 30 m/s")
    args = ap.parse_args()
    if args.spectrum:
        spectrum()
        return
    t0 = time.process_time()
    v_cr = {
        "tip0": pf.critical_flow_speed(pipe(40)),
        "tip30": pf.critical_flow_speed(pipe(40, 0.3)),
        "hanging": pf.critical_flow_speed(pipe(40, orientation="hanging")),
        "standing": pf.critical_flow_speed(pipe(40, orientation="standing")),
        "hanging10": pf.critical_flow_speed(pipe(40, 0.1, orientation="hanging")),
        "kv": pf.critical_flow_speed(pipe(40, internal_damping=2e4)),
    }
    print("critical speeds (40 el) [m/s]: " + ", ".join(f"{k} {v:.2f}" for k, v in v_cr.items())
          + f", tip10 {pf.critical_flow_speed(pipe(40, 0.1)):.2f}")
    print(f"{'case':30s} {'v':>5s} {'n':>3s} {'amp [mm]':>9s} {'f [Hz]':>7s} {'per %':>6s} {'mesh %':>7s} "
          f"{'Δt %':>6s} {'ratio':>7s} {'strain':>8s} {'state':12s} warned  verdict")
    tally: dict[str, int] = {}
    for key in args.cases.split(","):
        for c in cases(v_cr)[key]:
            for v in c.speeds:
                res = {}
                duration = c.durations.get(v, args.duration)
                dt0 = default_dt(pipe(10, c.tip, **c.pipe_kw))
                for n, dt in ((10, dt0), (20, dt0), (40, dt0), (20, dt0 / 2)):
                    p = pipe(n, c.tip, **c.pipe_kw)
                    r, warned = run(p, v, duration, dt, c.sim_kw, record=("tip", "displacement"))
                    res[n, dt] = (None if r is None else measure(r, c.controlled), warned,
                                  None if r is None else r.diagnostics.axial_energy_ratio,
                                  None if r is None else chord_strain(r, p))
                # converged in Δt: the 20-element change at Δt/2 within the 20 → 40 change (or 0.2 %)
                a20, a40, ah = (res[k][0] for k in ((20, dt0), (40, dt0), (20, dt0 / 2)))
                dt_ok = None not in (a20, a40, ah) and abs(ah[0] / a20[0] - 1) <= max(abs(a40[0] / a20[0] - 1), 2e-3)
                for n in (10, 20, 40):
                    m, warned, ratio, strain = res[n, dt0]
                    clean = (m is not None and not warned and dt_ok
                             and (c.controlled or (m[2] <= 0.2 and m[3] == "limit cycle")))
                    m20 = res[20, dt0]
                    finer_clean = (m20[0] is not None and not m20[1] and dt_ok
                                   and (c.controlled or (m20[0][2] <= 0.2 and m20[0][3] == "limit cycle")))
                    key = ref_key(c, v)
                    ref_irregular = key in EXUDYN_IRREGULAR
                    if clean:
                        verdict = "clean"
                    elif n == 10 and warned and finer_clean:
                        verdict = "10 el unresolved: warns, 20 el clean"
                    elif ref_irregular:
                        verdict = "no periodic reference" + (" (diverges; its note: a smaller dt)" if m is None
                                                            else " (warns)" if warned else "")
                    elif not dt_ok and m is not None and not warned:
                        verdict = "FAIL: not converged in dt"
                    else:
                        verdict = "FAIL"
                    tally[verdict.split(" (")[0]] = tally.get(verdict.split(" (")[0], 0) + 1
                    if m is None:
                        print(f"{c.label:30s} {v:5.1f} {n:3d}   diverged{'':74s}{verdict}  EXUDYN {EXUDYN_IRREGULAR[key]}"
                              if ref_irregular else f"{c.label:30s} {v:5.1f} {n:3d}   diverged{'':74s}{verdict}")
                        continue
                    nxt = res.get((2 * n, dt0), (None,))[0]
                    mesh = f"{100 * abs(nxt[0] / m[0] - 1):7.2f}" if nxt else " " * 7
                    half = res[20, dt0 / 2][0]
                    dtc = f"{100 * abs(half[0] / m[0] - 1):6.2f}" if (n == 20 and half) else " " * 6
                    ref = ""
                    if key in EXUDYN:
                        ea, ef = EXUDYN[key]
                        ref = (f"  EXUDYN {ea * 1e3:.2f} mm, {ef:.3f} Hz: "
                               f"{100 * (m[0] / ea - 1):+.2f} %, {100 * (m[1] / ef - 1):+.2f} %")
                    elif ref_irregular:
                        ref = f"  EXUDYN {EXUDYN_IRREGULAR[key]}"
                    print(f"{c.label:30s} {v:5.1f} {n:3d} {m[0] * 1e3:9.2f} {m[1]:7.3f} {m[2]:6.3f} {mesh} {dtc} "
                          f"{ratio:7.4f} {strain:8.1e} {m[3]:12s} {'yes' if warned else 'no ':3s}     {verdict}{ref}",
                          flush=True)
    print("\n" + ", ".join(f"{k}: {v}" for k, v in tally.items()) + f" case-meshes; CPU {time.process_time() - t0:.0f} s")


if __name__ == "__main__":
    main()
