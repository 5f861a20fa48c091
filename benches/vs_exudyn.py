"""Benchmark: pipeflow against EXUDYN's ALE-ANCF cable (the same pipe, the same case, equal accuracy).

    pip install exudyn            # the `bench` extra of pyproject.toml
    python benches/vs_exudyn.py [--repeat 5] [--json PATH]

Case (issue 14): the paper's pipe, ``pf.Pipe.lin_tsai_1997(n_elements=20)`` (E = 2.5217e8 Pa,
L = 0.6858 m, D = 9.525 mm, t = 1.5875 mm, ρp = 852.59, ρf = 1000, exact annulus I, horizontal,
no gravity, undamped), 20 elements, v = 22 m/s, 5 s from the 0.05 m static start. Measured: the
limit cycle over the last second (max |tip w|, frequency from the upward crossings of the
mean), ``pipeflow.analysis.limit_cycle`` on both sides.

EXUDYN model: 21 ``Point2DS1`` nodes (position + slope), 20 ``ALECable2D`` elements sharing one
``NodeGenericODE2`` ALE coordinate (the fluid's axial motion), mass per length ρpAp + ρfAf with
``movingMassFactor`` = ρfAf / (ρpAp + ρfAf), EI and EA of the pipe, root clamped (x, y, y-slope),
the ALE velocity held at v by a velocity-level ``CoordinateConstraint``; the fluid leaves at the
free end (the element's ALE terms, no end constraint). Start: a static solve at v = 0 under the
transverse dead tip force that gives tip w = 0.05 m (found once by secant iterations, untimed),
released at rest with the fluid at v. The timed EXUDYN run is: build the static model, solve it,
build the dynamic model with that start, ``SolveDynamic`` (generalized-α) — one process-CPU
figure (``time.process_time``). The timed pipeflow run is ``pf.simulate(..., record=("tip",))``,
its static start (with its own force search) included.

Steps:
1. EXUDYN reference: full Newton, tolerances 1e-8/1e-10 (EXUDYN's defaults; 1e-10 relative is
   below its round-off floor and makes it cut the step), EigenSparse, fixed Δt = ``--ref-dt``.
   Also pipeflow's own reference (accurate scheme, Δt = ``--pf-ref-dt``).
2. EXUDYN grid (``--exu-dt``, ``--exu-newton``, ``--exu-tol``, ``--exu-solver``, ``--exu-rho``):
   one run each; of those within ``--tol`` (0.5 %) of the EXUDYN reference amplitude (and, as a
   second criterion, also within it in frequency) the ``--finalists`` fastest are timed again,
   median of ``--repeat`` (≥ 5) runs; the fastest median wins.
3. pipeflow grid (``--pf-dt`` × the configurations in ``PF_CONFIGS``), the same selection
   against the same EXUDYN reference.
Prints the table; ``--json PATH`` also writes the numbers. The defaults take about 2 minutes; a
quick check (~15 s) of the settings found on 2026-12-15:

    python benches/vs_exudyn.py --ref-dt 1e-3 --pf-ref-dt 1e-3 --exu-dt 2.5e-3 --exu-newton modified \
        --exu-tol 1e-2/1e-4 --exu-solver EigenSparse --pf-dt 5e-3,2.5e-3 \
        --pf-configs "gα0.8 + 1 fixed-point,gα0.9 + 1 fixed-point"
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pipeflow as pf
from pipeflow.analysis import limit_cycle
from pipeflow.simulation import initial_state

V, T, N_EL, W0 = 22.0, 5.0, 20, 0.05
PIPE = pf.Pipe.lin_tsai_1997(n_elements=N_EL)

#: pipeflow configurations searched (with each Δt of --pf-dt); "accurate" is the default scheme
PF_CONFIGS: dict[str, dict] = {
    "accurate": dict(scheme="accurate"),
    "gα0.9 + 1 fixed-point": dict(scheme="custom", formulation="consistent", integrator="generalized_alpha",
                                  rho_inf=0.9, iterations=1, corrector="fixed_point"),
    "gα0.8 + 1 fixed-point": dict(scheme="custom", formulation="consistent", integrator="generalized_alpha",
                                  rho_inf=0.8, iterations=1, corrector="fixed_point"),
    "gα0.8 + 1 Newton": dict(scheme="custom", formulation="consistent", integrator="generalized_alpha",
                             rho_inf=0.8, iterations=1, corrector="newton"),
    "gα0.9 + 1 Newton": dict(scheme="custom", formulation="consistent", integrator="generalized_alpha",
                             rho_inf=0.9, iterations=1, corrector="newton"),
    "Newmark + 1 fixed-point": dict(scheme="custom", formulation="consistent", integrator="newmark",
                                    iterations=1, corrector="fixed_point"),
    "gα0.8 one solve": dict(scheme="custom", formulation="consistent", integrator="generalized_alpha",
                             rho_inf=0.8, iterations=0),
}


def floats(s: str) -> list[float]:
    return [float(x) for x in s.split(",") if x]


# ---------------------------------------------------------------- EXUDYN


def exudyn_model(exu, v, tip_force, init=None):
    """The pipe as EXUDYN ALE-ANCF cables; `init`: (n+1, 4) nodal coordinates (displacements) or None."""
    from exudyn.itemInterface import (
        ALECable2D,
        CoordinateConstraint,
        LoadForceVector,
        MarkerNodeCoordinate,
        MarkerNodePosition,
        NodeGenericODE2,
        NodePointGround,
        Point2DS1,
        SensorNode,
    )

    p = PIPE
    mp, mf = p.pipe_mass_per_length, p.fluid_mass_per_length
    le = p.length / p.n_elements
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    mG = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    nALE = mbs.AddNode(NodeGenericODE2(numberOfODE2Coordinates=1, referenceCoordinates=[0], initialCoordinates=[0],
                                       initialCoordinates_t=[v]))
    mALE = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nALE, coordinate=0))
    # static (v = 0): ALE coordinate fixed; dynamic: its velocity held at v
    mbs.AddObject(CoordinateConstraint(markerNumbers=[mG, mALE], offset=v, velocityLevel=v != 0))
    nodes = [mbs.AddNode(Point2DS1(referenceCoordinates=[le * i, 0, 1, 0],
                                   initialCoordinates=[0, 0, 0, 0] if init is None else list(init[i])))
             for i in range(p.n_elements + 1)]
    for i in range(p.n_elements):
        mbs.AddObject(ALECable2D(length=le, massPerLength=mp + mf, movingMassFactor=mf / (mp + mf),
                                 bendingStiffness=p.bending_stiffness, axialStiffness=p.axial_stiffness,
                                 nodeNumbers=[nodes[i], nodes[i + 1], nALE]))
    for c in (0, 1, 3):  # clamped root: x, y and the slope's y component
        mbs.AddObject(CoordinateConstraint(markerNumbers=[mG, mbs.AddMarker(
            MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))]))
    if tip_force:
        mbs.AddLoad(LoadForceVector(markerNumber=mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1])),
                                    loadVector=[0, tip_force, 0]))
    sensor = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Displacement))
    mbs.Assemble()
    return mbs, nodes, sensor


def exudyn_static(exu, tip_force):
    mbs, nodes, _ = exudyn_model(exu, 0.0, tip_force)
    s = exu.SimulationSettings()
    s.solution.file.write = False
    s.solution.sensors.writePeriod = 1.0
    s.staticSolver.verboseMode = 0
    s.staticSolver.numberOfLoadSteps = 5
    s.staticSolver.newton.relativeTolerance = 1e-10
    s.staticSolver.newton.absoluteTolerance = 1e-12
    mbs.SolveStatic(s)
    return np.array([mbs.GetNodeOutput(nd, exu.OutputVariableType.Coordinates) for nd in nodes])


def exudyn_tip_force(exu, f0):
    """The tip force whose EXUDYN static tip w is W0 (secant from pipeflow's force)."""
    fa, wa = f0, exudyn_static(exu, f0)[-1, 1]
    fb = f0 * W0 / wa
    for _ in range(5):
        wb = exudyn_static(exu, fb)[-1, 1]
        if abs(wb - W0) < 1e-12 * PIPE.length:
            break
        fa, wa, fb = fb, wb, fb + (W0 - wb) * (fb - fa) / (wb - wa)
    return fb, wb


def exudyn_run(exu, force, dt, newton="modified", rtol=1e-8, atol=1e-10, solver="EigenSparse", rho=0.9,
               adaptive=True):
    """One timed EXUDYN run: (cpu [s], t, tip w, newton iterations)."""
    t0 = time.process_time()
    init = exudyn_static(exu, force)
    mbs, _, sensor = exudyn_model(exu, V, 0.0, init)
    s = exu.SimulationSettings()
    s.solution.file.write = False
    s.solution.sensors.writePeriod = 0.5 * dt  # every step
    ti = s.timeIntegration
    ti.numberOfSteps, ti.endTime, ti.verboseMode = int(round(T / dt)), T, 0
    ti.adaptiveStep = adaptive
    ti.newton.useModifiedNewton = newton == "modified"
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = rtol, atol
    ti.generalizedAlpha.spectralRadius = rho
    s.linearSolver.solverType = getattr(exu.LinearSolverType, solver)
    mbs.SolveDynamic(s)
    cpu = time.process_time() - t0
    d = mbs.GetSensorStoredData(sensor)
    return cpu, d[:, 0], d[:, 2]


# ---------------------------------------------------------------- pipeflow


def pf_run(dt, cfg):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "unconverged" for the single-pass correctors: by design
        t0 = time.process_time()
        r = pf.simulate(PIPE, V, T, dt=dt, record=("tip",), progress=False, **cfg)
        cpu = time.process_time() - t0
    return cpu, r.t, r.tip_displacement


def cycle(t, w):
    lc = limit_cycle(SimpleNamespace(t=np.asarray(t), tip_displacement=np.asarray(w)))
    return lc.amplitude, lc.frequency


def search(label, cases, ref, tol, finalists, repeat, log):
    """One pass over `cases` [(name, settings, thunk)], then the `finalists` fastest within `tol`, timed
    `repeat` times (median). `ref`: (amplitude, frequency). Returns (all rows, the fastest row within `tol` in
    amplitude, the fastest within `tol` in amplitude and in frequency)."""
    rows = []
    for name, settings, thunk in cases:
        try:
            cpu, t, w = thunk()
            amp, freq = cycle(t, w)
            err, ferr = amp / ref[0] - 1, freq / ref[1] - 1
            rows.append(dict(name=name, settings=settings, amplitude=amp, frequency=freq, cpu_once=cpu,
                             error=err, freq_error=ferr, ok=bool(abs(err) <= tol),
                             ok_freq=bool(abs(err) <= tol and abs(ferr) <= tol)))
            log(f"  {label} {name:<48} A = {amp:.6f} m ({100 * err:+.3f} %)  f = {freq:.4f} Hz  {cpu:.3f} s")
        except Exception as e:  # diverged / solver failure: not a candidate
            rows.append(dict(name=name, settings=settings, error=None, ok=False, failure=f"{type(e).__name__}: {e}"[:200]))
            log(f"  {label} {name:<48} failed: {type(e).__name__}")
    thunks = {name: thunk for name, _, thunk in cases}
    best = []
    for key in ("ok", "ok_freq"):
        ok = sorted((r for r in rows if r.get(key)), key=lambda r: r["cpu_once"])[:finalists]
        for r in ok:
            if "cpu" not in r:
                ts = [thunks[r["name"]]()[0] for _ in range(repeat)]
                r["cpu"], r["cpu_runs"] = statistics.median(ts), ts
                log(f"  {label} finalist {r['name']:<39} median {r['cpu']:.4f} s of {repeat}")
    for key in ("ok", "ok_freq"):  # over every re-timed row that meets the criterion
        timed = [r for r in rows if r.get(key) and "cpu" in r]
        best.append(min(timed, key=lambda r: r["cpu"]) if timed else None)
    return rows, best[0], best[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5, help="timed repetitions of each finalist (>= 5), median")
    ap.add_argument("--finalists", type=int, default=5, help="fastest candidates within --tol re-timed per side")
    ap.add_argument("--tol", type=float, default=5e-3, help="relative tolerance against the EXUDYN reference (amplitude; frequency too in the (A & f) rows)")
    ap.add_argument("--ref-dt", type=float, default=2.5e-4, help="EXUDYN reference Δt (full Newton, 1e-8/1e-10)")
    ap.add_argument("--pf-ref-dt", type=float, default=1e-4, help="pipeflow reference Δt (accurate scheme)")
    ap.add_argument("--exu-dt", type=floats, default=floats("5e-3,4e-3,2.5e-3,2e-3,1.25e-3"), help="comma list [s]")
    ap.add_argument("--exu-newton", default="modified,full", help="comma list of modified, full")
    ap.add_argument("--exu-tol", default="1e-2/1e-4,1e-4/1e-6", help="comma list of rel/abs Newton tolerances")
    ap.add_argument("--exu-solver", default="EigenSparse,EXUdense", help="comma list of exudyn.LinearSolverType")
    ap.add_argument("--exu-rho", type=floats, default=floats("0.9"), help="generalized-α spectral radii")
    ap.add_argument("--pf-dt", type=floats, default=floats("6.25e-3,5e-3,4e-3,2.5e-3,2e-3,1e-3"), help="comma list [s]")
    ap.add_argument("--pf-configs", default=",".join(PF_CONFIGS), help="comma list of: " + ", ".join(PF_CONFIGS))
    ap.add_argument("--json", type=Path, help="also write the numbers here")
    args = ap.parse_args(argv)
    repeat = max(5, args.repeat)
    try:
        import exudyn as exu
    except ImportError:
        sys.exit("EXUDYN is not installed: pip install exudyn (or the `bench` extra)")
    warnings.filterwarnings("ignore", category=DeprecationWarning, module="exudyn")
    log = lambda s: print(s, flush=True)  # noqa: E731
    t_start = time.perf_counter()

    f_pf, _ = initial_state(PIPE, W0)
    force, w_static = exudyn_tip_force(exu, f_pf)
    log(f"static start: pipeflow tip force {f_pf:.9g} N; EXUDYN {force:.9g} N gives tip w = {w_static:.12f} m "
        f"(pipeflow's force gives {exudyn_static(exu, f_pf)[-1, 1]:.9f} m)")

    log(f"EXUDYN reference: full Newton 1e-8/1e-10, EigenSparse, Δt = {args.ref_dt:g} s ...")
    cpu, t, w = exudyn_run(exu, force, args.ref_dt, newton="full", rtol=1e-8, atol=1e-10, adaptive=False)
    ref_amp, ref_freq = cycle(t, w)
    exu_ref = dict(name=f"full Newton 1e-8/1e-10, EigenSparse, Δt = {args.ref_dt:g}", amplitude=ref_amp,
                   frequency=ref_freq, cpu=cpu, error=0.0, freq_error=0.0)
    log(f"  A = {ref_amp:.7f} m, f = {ref_freq:.5f} Hz, {cpu:.2f} s")
    log(f"pipeflow reference: accurate scheme, Δt = {args.pf_ref_dt:g} s ...")
    cpu, t, w = pf_run(args.pf_ref_dt, PF_CONFIGS["accurate"])
    a, f = cycle(t, w)
    pf_ref = dict(name=f"accurate, Δt = {args.pf_ref_dt:g}", amplitude=a, frequency=f, cpu=cpu, error=a / ref_amp - 1,
                  freq_error=f / ref_freq - 1)
    log(f"  A = {a:.7f} m ({100 * (a / ref_amp - 1):+.3f} % of EXUDYN's), f = {f:.5f} Hz, {cpu:.3f} s")

    exu_cases = []
    for dt in args.exu_dt:
        for newton in args.exu_newton.split(","):
            for tol in args.exu_tol.split(","):
                rtol, atol = (float(x) for x in tol.split("/"))
                for solver in args.exu_solver.split(","):
                    for rho in args.exu_rho:
                        st = dict(dt=dt, newton=newton, rtol=rtol, atol=atol, solver=solver, rho=rho)
                        name = f"Δt={dt:g} {newton} {tol} {solver} ρ∞={rho:g}"
                        exu_cases.append((name, st, lambda st=st: exudyn_run(exu, force, **st)))
    log(f"EXUDYN grid ({len(exu_cases)} settings):")
    exu_rows, exu_fast, exu_fast_f = search("EXUDYN", exu_cases, (ref_amp, ref_freq), args.tol, args.finalists, repeat, log)

    pf_cases = []
    for dt in args.pf_dt:
        for cname in args.pf_configs.split(","):
            cfg = PF_CONFIGS[cname]
            pf_cases.append((f"Δt={dt:g} {cname}", dict(dt=dt, **cfg), lambda dt=dt, cfg=cfg: pf_run(dt, cfg)))
    log(f"pipeflow grid ({len(pf_cases)} settings):")
    pf_rows, pf_fast, pf_fast_f = search("pipeflow", pf_cases, (ref_amp, ref_freq), args.tol, args.finalists, repeat, log)

    # the split of pipeflow's fastest run: static start against stepping
    split = None
    if pf_fast:
        ts = []
        for _ in range(repeat):
            t0 = time.process_time()
            initial_state(PIPE, W0)
            ts.append(time.process_time() - t0)
        split = dict(static_start=statistics.median(ts))

    print()
    print(f"pipe: Lin & Tsai (1997), {N_EL} elements, v = {V} m/s, {T} s from the {W0} m static start; limit cycle "
          f"over the last 1 s; CPU = time.process_time, median of {repeat}; within {100 * args.tol:g} % of the "
          "EXUDYN reference amplitude")
    print(f"{'':<9} {'settings':<62} {'amplitude [m]':>13} {'vs ref':>8} {'freq [Hz]':>9} {'vs ref':>8} "
          f"{'CPU [s]':>8} {'EXUDYN/this':>11}")
    base = exu_fast["cpu"] if exu_fast else None
    table = [("EXUDYN", "reference", exu_ref), ("EXUDYN", "fastest", exu_fast), ("EXUDYN", "fastest (A & f)", exu_fast_f),
             ("pipeflow", "reference", pf_ref), ("pipeflow", "fastest", pf_fast), ("pipeflow", "fastest (A & f)", pf_fast_f)]
    for side, kind, r in table:
        if r is None:
            print(f"{side:<9} {kind}: none within the tolerance")
            continue
        ratio = f"{base / r['cpu']:.3g}×" if base else ""
        print(f"{side:<9} {kind + ': ' + r['name']:<62} {r['amplitude']:>13.7f} {100 * r['error']:>+7.3f}% "
              f"{r['frequency']:>9.4f} {100 * r['freq_error']:>+7.3f}% {r['cpu']:>8.4f} {ratio:>11}")
    print("fastest: amplitude within the tolerance (issue 14's criterion); (A & f): frequency too; "
          "EXUDYN/this: CPU of EXUDYN's fastest over this row's")
    if pf_fast and exu_fast:
        print(f"equal accuracy, EXUDYN's CPU over pipeflow's: amplitude {exu_fast['cpu'] / pf_fast['cpu']:.1f}×"
              + (f"; amplitude and frequency {exu_fast_f['cpu'] / pf_fast_f['cpu']:.1f}×" if exu_fast_f and pf_fast_f
                 else ""))
    if pf_fast and split:
        print(f"pipeflow fastest: static start {1e3 * split['static_start']:.2f} ms of {1e3 * pf_fast['cpu']:.2f} ms")
    print(f"(whole benchmark: {time.perf_counter() - t_start:.0f} s wall)")
    if args.json:
        out = dict(case=dict(pipe=PIPE.to_dict(), flow_speed=V, duration=T, initial_tip_displacement=W0,
                             exudyn_tip_force=force, pipeflow_tip_force=f_pf),
                   versions=dict(exudyn=exu.__version__, pipeflow=pf.__version__), tolerance=args.tol, repeat=repeat,
                   exudyn=dict(reference=exu_ref, fastest=exu_fast, fastest_amplitude_and_frequency=exu_fast_f,
                               grid=exu_rows),
                   pipeflow=dict(reference=pf_ref, fastest=pf_fast, fastest_amplitude_and_frequency=pf_fast_f,
                                 grid=pf_rows, split=split),
                   ratio=(base / pf_fast["cpu"]) if base and pf_fast else None,
                   ratio_amplitude_and_frequency=(exu_fast_f["cpu"] / pf_fast_f["cpu"]) if exu_fast_f and pf_fast_f
                   else None)
        args.json.write_text(json.dumps(out, indent=1, default=str) + "\n")
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
