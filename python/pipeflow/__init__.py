"""pipeflow: a cantilever pipe conveying fluid at post-critical flow speed, with
geometric non-linearity and instantaneous optimal closed-loop control.

Implements Y.-H. Lin and Y.-K. Tsai (1997), *Non-linear active vibration control of a
cantilever pipe conveying fluid*, Journal of Sound and Vibration, with a Rust core.
SI units throughout.
"""

from pipeflow._core import __version__
from pipeflow.convergence import Converged, ConvergenceReport, check_convergence, converge
from pipeflow.design import Placement, dlqe, dlqr, h2_norm, lqg, lqr, place_actuators
from pipeflow.errors import DivergenceError, InvalidParameterError, NoInstabilityError, NumericalWarning, SolverError
from pipeflow.linear import (
    ClosedLoop,
    CriticalLoad,
    EigenvalueLoci,
    Flutter,
    Modes,
    StabilityBoundary,
    axial_flags,
    closed_loop,
    critical_flow_speed,
    critical_load,
    dimensionless_critical_speed,
    dimensionless_stability_boundaries,
    eigenvalue_loci,
    eigenvalues,
    flutter,
    global_matrices,
    modes,
    natural_frequencies,
    stability_boundaries,
)
from pipeflow.model import Control, Pipe
from pipeflow.reduced import ReducedPlant, reduced_plant
from pipeflow.results import Diagnostics, SimulationResult, Stats, load
from pipeflow.simulation import Simulation, Stepper, simulate, static_deflection
from pipeflow.spectral import Spectrum, random_base_acceleration, spectrum
from pipeflow.statespace import DiscreteStateSpace, StateSpace, gain_control, state_space
from pipeflow.sweep import FailedCase, StoredCase, grid, load_sweep, sweep

__all__ = [
    "__version__",
    "Pipe",
    "Control",
    "Simulation",
    "simulate",
    "Stepper",
    "SimulationResult",
    "Stats",
    "load",
    "static_deflection",
    "global_matrices",
    "eigenvalues",
    "axial_flags",
    "modes",
    "Modes",
    "natural_frequencies",
    "critical_flow_speed",
    "critical_load",
    "CriticalLoad",
    "flutter",
    "Flutter",
    "stability_boundaries",
    "StabilityBoundary",
    "eigenvalue_loci",
    "EigenvalueLoci",
    "dimensionless_critical_speed",
    "dimensionless_stability_boundaries",
    "random_base_acceleration",
    "spectrum",
    "Spectrum",
    "DivergenceError",
    "InvalidParameterError",
    "NoInstabilityError",
    "SolverError",
    "NumericalWarning",
    "Diagnostics",
    "ClosedLoop",
    "closed_loop",
    "sweep",
    "FailedCase",
    "grid",
    "load_sweep",
    "StoredCase",
    "check_convergence",
    "ConvergenceReport",
    "converge",
    "Converged",
    "state_space",
    "reduced_plant",
    "ReducedPlant",
    "gain_control",
    "StateSpace",
    "DiscreteStateSpace",
    "dlqr",
    "dlqe",
    "lqr",
    "lqg",
    "h2_norm",
    "place_actuators",
    "Placement",
]
