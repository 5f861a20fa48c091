"""EXUDYN references for the paper's pipe with a tip mass (the data of tests/test_default_scheme_matrix.py).

    pip install exudyn            # the `bench` extra
    python benches/exudyn_tip.py TIP_SHARE V N_ELEMENTS DURATION DT RHO_INF [GRAVITY]
    python benches/exudyn_tip.py 0.1 19.5 32 8 1e-3 0.9     # 104.09 mm, 12.972 Hz (9 s of CPU)

The model of benches/vs_exudyn.py (ALECable2D elements sharing one ALE coordinate held at v,
movingMassFactor μf/(μp + μf), root clamped) with a MassPoint2D of TIP_SHARE (μp + μf)L on the
tip node; released at rest from the static shape under the transverse tip force that gives
tip w = 0.05 m (secant); GRAVITY [m/s²] (> 0 hanging, < 0 standing; default 0) loads pipe, fluid and
tip mass along the pipe's axis in the static start and the run; generalized-α at RHO_INF, full Newton 1e-8/1e-10, adaptive step from DT.
Prints the amplitude max |tip w|, the frequency and ``limit_cycle``'s state over the last second, the amplitude of
the second before, and the largest axial strain |ε| of any element over the last two seconds
(arc length over reference length, ``arc_strain``).
"""
import sys
import time
from types import SimpleNamespace

import exudyn as exu
import numpy as np
import pipeflow as pf
from exudyn.itemInterface import (
    ALECable2D,
    CoordinateConstraint,
    LoadForceVector,
    LoadMassProportional,
    MarkerBodyMass,
    MarkerNodeCoordinate,
    MarkerNodePosition,
    MassPoint2D,
    NodeGenericODE2,
    NodePointGround,
    Point2DS1,
    SensorNode,
)
from pipeflow.analysis import limit_cycle

W0 = 0.05


def model(base, m_tip, v, tip_force, init=None, gravity=0.0):
    """The pipe as ALE-ANCF cables with a point mass at the tip; `init`: (n+1, 4) nodal displacements."""
    n = base.n_elements
    mp, mf = base.pipe_mass_per_length, base.fluid_mass_per_length
    le = base.length / n
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    ale = mbs.AddNode(NodeGenericODE2(numberOfODE2Coordinates=1, referenceCoordinates=[0], initialCoordinates=[0],
                                      initialCoordinates_t=[v]))
    m_ale = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ale, coordinate=0))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, m_ale], offset=v, velocityLevel=v != 0))
    nodes = [mbs.AddNode(Point2DS1(referenceCoordinates=[le * i, 0, 1, 0],
                                   initialCoordinates=[0, 0, 0, 0] if init is None else list(init[i])))
             for i in range(n + 1)]
    cables = []
    for i in range(n):
        cables.append(mbs.AddObject(ALECable2D(length=le, massPerLength=mp + mf, movingMassFactor=mf / (mp + mf),
                                 bendingStiffness=base.bending_stiffness, axialStiffness=base.axial_stiffness,
                                 nodeNumbers=[nodes[i], nodes[i + 1], ale])))
    if gravity:  # the weight of pipe and fluid along the pipe's axis (+x: hanging), and of the tip mass
        for c in cables:
            mbs.AddLoad(LoadMassProportional(markerNumber=mbs.AddMarker(MarkerBodyMass(bodyNumber=c)),
                                             loadVector=[gravity, 0, 0]))
    for c in (0, 1, 3):  # clamped root: x, y and the slope's y component
        mbs.AddObject(CoordinateConstraint(markerNumbers=[ground, mbs.AddMarker(
            MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))]))
    if m_tip > 0:
        mbs.AddObject(MassPoint2D(mass=m_tip, nodeNumber=nodes[-1]))
        if gravity:
            mbs.AddLoad(LoadForceVector(markerNumber=mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1])),
                                        loadVector=[m_tip * gravity, 0, 0]))
    if tip_force:
        mbs.AddLoad(LoadForceVector(markerNumber=mbs.AddMarker(MarkerNodePosition(nodeNumber=nodes[-1])),
                                    loadVector=[0, tip_force, 0]))
    sensors = [mbs.AddSensor(SensorNode(nodeNumber=nd, storeInternal=True,
                                        outputVariableType=exu.OutputVariableType.Displacement)) for nd in nodes]
    sensors += [mbs.AddSensor(SensorNode(nodeNumber=nd, storeInternal=True,
                                         outputVariableType=exu.OutputVariableType.Coordinates)) for nd in nodes]
    mbs.Assemble()
    return mbs, nodes, sensors


def arc_strain(base, coords):
    """Axial strain of every element, (samples, n): its arc length over its reference length, − 1.

    The ANCF cable interpolates the position by cubic Hermite polynomials of the nodal positions
    and slopes (Point2DS1 coordinates: x, y and the slope's two components, as displacements from
    the reference (l·i, 0, 1, 0)); the arc length is Gauss–Legendre quadrature (8 points) of |r′|.
    Its chord would miss the arc's excess over the chord, about (κl)²/24 of the chord on a bent
    element, which on these meshes is of the size of the axial strain itself."""
    le = base.length / base.n_elements
    xi, wq = np.polynomial.legendre.leggauss(8)
    xi = 0.5 * (xi + 1.0)
    # derivatives of the Hermite shape functions in ξ ∈ [0, 1]
    dh = np.stack([6 * xi**2 - 6 * xi, 3 * xi**2 - 4 * xi + 1, -6 * xi**2 + 6 * xi, 3 * xi**2 - 2 * xi])
    out = []
    for i in range(base.n_elements):
        a, b = coords[i], coords[i + 1]
        r1 = np.stack([le * i + a[:, 0], a[:, 1]], -1)
        s1 = np.stack([1.0 + a[:, 2], a[:, 3]], -1)
        r2 = np.stack([le * (i + 1) + b[:, 0], b[:, 1]], -1)
        s2 = np.stack([1.0 + b[:, 2], b[:, 3]], -1)
        # dr/dξ at the quadrature points: (samples, points, 2)
        drdxi = (dh[0][None, :, None] * r1[:, None] + dh[1][None, :, None] * le * s1[:, None]
                 + dh[2][None, :, None] * r2[:, None] + dh[3][None, :, None] * le * s2[:, None])
        out.append(0.5 * (np.linalg.norm(drdxi, axis=-1) * wq).sum(-1) / le - 1.0)
    return np.stack(out, axis=1)


def static(base, m_tip, force, gravity=0.0):
    mbs, nodes, _ = model(base, m_tip, 0.0, force, gravity=gravity)
    s = exu.SimulationSettings()
    s.solution.file.write = False
    s.solution.sensors.writePeriod = 1.0
    s.staticSolver.verboseMode = 0
    s.staticSolver.numberOfLoadSteps = 5
    # with the weight the residual's scale grows with the mesh: 1e-12 absolute is below round-off at 32 el
    s.staticSolver.newton.relativeTolerance = 1e-10
    s.staticSolver.newton.absoluteTolerance = 1e-9 if gravity else 1e-12
    mbs.SolveStatic(s)
    return np.array([mbs.GetNodeOutput(nd, exu.OutputVariableType.Coordinates) for nd in nodes])


def main() -> None:
    tip_share, v, n, duration, dt, rho = (float(x) for x in sys.argv[1:7])
    gravity = float(sys.argv[7]) if len(sys.argv) > 7 else 0.0  # m/s², > 0 hanging, < 0 standing
    base = pf.Pipe.lin_tsai_1997(n_elements=int(n))
    m_tip = tip_share * (base.pipe_mass_per_length + base.fluid_mass_per_length) * base.length
    # the tip force of the 0.05 m static start (secant from the linear beam's)
    fa = 3 * base.bending_stiffness * W0 / base.length ** 3
    wa = static(base, m_tip, fa, gravity)[-1, 1]
    fb = fa * W0 / wa
    for _ in range(6):
        wb = static(base, m_tip, fb, gravity)[-1, 1]
        if abs(wb - W0) < 1e-12:
            break
        fa, wa, fb = fb, wb, fb + (W0 - wb) * (fb - fa) / (wb - wa)
    init = static(base, m_tip, fb, gravity)
    t0 = time.process_time()
    mbs, _, sensors = model(base, m_tip, v, 0.0, init, gravity)
    s = exu.SimulationSettings()
    s.solution.file.write = False
    s.solution.sensors.writePeriod = 0.5 * dt
    ti = s.timeIntegration
    ti.numberOfSteps, ti.endTime, ti.verboseMode = int(round(duration / dt)), duration, 0
    ti.adaptiveStep = True
    ti.newton.useModifiedNewton = False
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = 1e-8, 1e-10
    ti.generalizedAlpha.spectralRadius = rho
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    mbs.SolveDynamic(s)
    n1 = len(sensors) // 2
    data = [mbs.GetSensorStoredData(sn) for sn in sensors[:n1]]
    coords = [mbs.GetSensorStoredData(sn)[:, 1:5] for sn in sensors[n1:]]
    d = data[-1]
    t, w = d[:, 0], d[:, 2]
    strain = arc_strain(base, coords)
    late = t > duration - 2.0
    lc = limit_cycle(SimpleNamespace(t=t, tip_displacement=w), window=1.0)
    prev = np.abs(w[(t > duration - 2.0) & (t <= duration - 1.0)]).max()
    print(f"EXUDYN tip {tip_share:g} (mu_p + mu_f) L, v = {v:g} m/s, {int(n)} elements, dt = {dt:g} s, rho_inf = {rho:g}: "
          f"{lc.amplitude * 1e3:.2f} mm, {lc.frequency:.3f} Hz, {lc.state} (the second before: {prev * 1e3:.2f} mm); "
          f"largest axial strain over the last 2 s {np.abs(strain[late]).max():.2e}; CPU {time.process_time() - t0:.0f} s")


if __name__ == "__main__":
    main()
