"""Type stubs of the compiled extension ``pipeflow._core`` (private; use ``pipeflow``)."""

from collections.abc import Callable, Sequence
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "DivergenceError",
    "InvalidParameterError",
    "NoInstabilityError",
    "SolverError",
    "closed_loop",
    "critical_flow_speed",
    "deflection_with_tip_w",
    "dimensionless_critical_speed",
    "dimensionless_eigenvalues",
    "dimensionless_stability_boundaries",
    "eigenvalues",
    "global_matrices",
    "modes",
    "stability_boundaries",
    "static_deflection",
    "lin_tsai_1997",
    "CoreControl",
    "CorePipe",
    "_rebuild",
    "_real",
    "_integer",
    "_text",
    "_flag",
    "_reals",
    "_stepper_from_snapshot",
    "n_steps_for",
    "accurate_differences",
    "run_simulations",
    "run_external",
    "output_matrix",
    "reduced_model",
    "actuator_matrix",
    "base_inertia",
    "discrete_plant",
    "closed_loop_base",
    "dense_guard",
    "Simulation",
    "Stepper",
    "__version__",
    "FORMULATIONS",
    "INERTIAS",
    "ORIENTATIONS",
    "END_LOAD_KINDS",
    "LAWS",
    "INTEGRATORS",
    "RECORD_CHANNELS",
    "SEARCH_METHODS",
    "WEIGHTINGS",
    "CORRECTORS",
]

__version__: str
FORMULATIONS: tuple[str, ...]
INERTIAS: tuple[str, ...]
ORIENTATIONS: tuple[str, ...]
END_LOAD_KINDS: tuple[str, ...]
LAWS: tuple[str, ...]
INTEGRATORS: tuple[str, ...]
RECORD_CHANNELS: tuple[str, ...]
SEARCH_METHODS: tuple[str, ...]
CORRECTORS: tuple[str, ...]
WEIGHTINGS: tuple[str, ...]

class InvalidParameterError(ValueError): ...
class NoInstabilityError(ValueError): ...
class DivergenceError(RuntimeError): ...
class SolverError(RuntimeError): ...

@final
class CorePipe:
    def __new__(
        cls,
        *,
        youngs_modulus: float,
        length: float,
        outer_diameter: float,
        wall_thickness: float,
        pipe_density: float,
        fluid_density: float,
        n_elements: int,
        inertia: str,
        orientation: str,
        gravity: float,
        internal_damping: float,
        external_damping: float,
        tip_mass: float,
        tip_rotary_inertia: float,
        springs: Any,
        end_load: float,
        end_load_kind: str,
    ) -> CorePipe: ...
    def fields(self) -> dict[str, Any]: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    @property
    def bending_stiffness(self) -> float: ...
    @property
    def axial_stiffness(self) -> float: ...
    @property
    def second_moment(self) -> float: ...
    @property
    def area(self) -> float: ...
    @property
    def pipe_mass_per_length(self) -> float: ...
    @property
    def fluid_mass_per_length(self) -> float: ...
    @property
    def mass_ratio(self) -> float: ...
    @property
    def gamma(self) -> float: ...
    @property
    def alpha(self) -> float: ...
    @property
    def end_load_parameter(self) -> float: ...
    @property
    def n_dof(self) -> int: ...

@final
class CoreControl:
    def __new__(
        cls,
        *,
        actuators: Sequence[float],
        q_over_w: float,
        w: float,
        t_on: float,
        max_moment: float | None,
        law: str,
        weighting: str,
        gain: npt.NDArray[np.float64] | None,
        sensors: list[str],
        noise: Sequence[float],
        delay: int,
        seed: int,
        lag: float | None,
        estimator: npt.NDArray[np.float64] | None,
    ) -> CoreControl: ...
    def fields(self) -> dict[str, Any]: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

@final
class Simulation:
    def __new__(
        cls,
        *,
        pipe: CorePipe,
        flow_speed: float | npt.NDArray[np.float64],
        formulation: str,
        dt: float,
        n_steps: int,
        integrator: str,
        beta: float,
        gamma: float,
        rho_inf: float,
        iterations: int,
        corrector: str,
        control: CoreControl | None,
        initial_tip_displacement: float,
        initial_displacement: npt.NDArray[np.float64] | None,
        base_acceleration: npt.NDArray[np.float64] | None,
        record: list[str],
        every: int,
        max_record_bytes: int,
    ) -> Simulation: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def n_samples(self) -> int: ...
    @property
    def record_bytes(self) -> float: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

def _stepper_from_snapshot(
    simulation: Simulation, floats: npt.NDArray[np.float64], ints: npt.NDArray[np.uint64]
) -> Stepper: ...
def _rebuild(cls: type[Any], kwargs: dict[str, Any]) -> Any:
    """Rebuilds a pyclass from its constructor's keyword arguments (pickling)."""
    ...

def _real(name: str, value: object) -> float:
    """``value`` as a float (int, float, NumPy scalar or 0-d array; not a bool, complex, string or array), or an
    ``InvalidParameterError`` naming ``name``."""
    ...
def _integer(name: str, value: object) -> int:
    """``value`` as an int >= 0 (not a bool or a float), or an ``InvalidParameterError`` naming ``name``."""
    ...
def _text(name: str, value: object, expected: str) -> str:
    """``value`` as a str, or an ``InvalidParameterError`` naming ``name`` and ``expected``."""
    ...
def _flag(name: str, value: object) -> bool:
    """``value`` as a bool (a bool or ``numpy.bool_``), or an ``InvalidParameterError`` naming ``name``."""
    ...
def _reals(name: str, value: object) -> list[float]:
    """``value`` as a list of floats (a sequence of real numbers), or an ``InvalidParameterError`` naming ``name``."""
    ...

def lin_tsai_1997() -> dict[str, Any]: ...
def accurate_differences(sim: Simulation) -> list[str]: ...
def n_steps_for(duration: float, dt: float) -> int: ...
def run_simulations(
    simulations: list[Simulation], progress: Callable[[int], object] | None
) -> list[dict[str, Any] | tuple[BaseException, dict[str, Any] | None]]:
    """Result dicts (t, cost_history, displacement/velocity/acceleration (k, n_nodes, 3), bending_moment
    (k, n_nodes), control_input (k, r), tip (k, 3) -- None when not recorded -- stats, initial_tip_force, cost),
    or (exception, partial dict or None) for a run that failed."""
    ...

def run_external(
    simulation: Simulation, law: Callable[[float, npt.NDArray[np.float64]], Any]
) -> dict[str, Any] | tuple[BaseException, dict[str, Any] | None]:
    """One run whose moments come from ``law(t_k, y_k)`` (once per step), as ``run_simulations``."""
    ...

def global_matrices(
    pipe: CorePipe, flow_speed: float, formulation: str, displacement: npt.NDArray[np.float64] | None
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def eigenvalues(
    pipe: CorePipe, flow_speed: float, n_modes: int | None = None
) -> tuple[npt.NDArray[np.complex128], npt.NDArray[np.bool_]]: ...
def modes(
    pipe: CorePipe, flow_speed: float
) -> tuple[npt.NDArray[np.complex128], npt.NDArray[np.complex128], npt.NDArray[np.bool_]]: ...
def critical_flow_speed(
    pipe: CorePipe, v_max: float, resolution: float, method: str | None = None
) -> tuple[float, bool, float]: ...
def stability_boundaries(
    pipe: CorePipe, v_max: float, resolution: float, n_scan: int | None, method: str | None = None
) -> list[tuple[float, bool, float]]: ...
def dimensionless_critical_speed(
    beta: float, n_elements: int, u_max: float, resolution: float, method: str | None = None
) -> tuple[float, bool, float]: ...
def dimensionless_stability_boundaries(
    beta: float, n_elements: int, u_max: float, resolution: float, n_scan: int | None, method: str | None = None
) -> list[tuple[float, bool, float]]: ...
def dimensionless_eigenvalues(u: float, beta: float, n_elements: int) -> npt.NDArray[np.complex128]: ...
def static_deflection(pipe: CorePipe, tip_force: float) -> npt.NDArray[np.float64]: ...
def deflection_with_tip_w(pipe: CorePipe, tip_w: float) -> tuple[float, npt.NDArray[np.float64]]: ...
def closed_loop(
    pipe: CorePipe,
    flow_speed: float,
    *,
    dt: float,
    formulation: str,
    integrator: str,
    beta: float,
    gamma: float,
    rho_inf: float,
    control: CoreControl | None,
) -> tuple[npt.NDArray[np.complex128], float, npt.NDArray[np.complex128], npt.NDArray[np.bool_]]: ...

def output_matrix(
    pipe: CorePipe, outputs: list[str]
) -> tuple[npt.NDArray[np.float64], list[str], list[str]]:
    """(C_D (m, n_dof), names, units): y = C_D D on the straight pipe."""
    ...
def dense_guard(
    pipe: CorePipe, analysis: Literal["global_matrices", "state_space", "state_space_all", "discrete_plant"]
) -> None:
    """Refuses (InvalidParameterError naming ``n_elements``) a mesh too large for the dense ``analysis``."""
    ...
def actuator_matrix(pipe: CorePipe, actuators: list[float]) -> npt.NDArray[np.float64]:
    """H (n_dof, r) of (12)."""
    ...
def base_inertia(pipe: CorePipe) -> npt.NDArray[np.float64]:
    """M r (n_dof,): the base load per unit a_g (r the rigid translation, root included)."""
    ...
def discrete_plant(
    pipe: CorePipe,
    flow_speed: float,
    *,
    dt: float,
    formulation: str,
    integrator: str,
    beta: float,
    gamma: float,
    rho_inf: float,
    actuators: list[float],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], bool]:
    """(Φ, Γ, Γ_g, carries_f): the integrator's one-step map with explicit moments and the base input."""
    ...
def closed_loop_base(
    pipe: CorePipe,
    flow_speed: float,
    *,
    dt: float,
    formulation: str,
    integrator: str,
    beta: float,
    gamma: float,
    rho_inf: float,
    control: CoreControl,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], bool]:
    """(Φ_cl, Γ_g, carries_f): the closed loop of law (21) with the base input."""
    ...
def reduced_model(
    pipe: CorePipe,
    flow_speed: float,
    *,
    dt: float,
    formulation: str,
    integrator: str,
    beta: float,
    gamma: float,
    rho_inf: float,
    n_modes: int,
    actuators: list[float],
    control: CoreControl | None,
) -> tuple[
    tuple[
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.complex128],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        bool,
    ],
    tuple[npt.NDArray[np.complex128], float, npt.NDArray[np.complex128], npt.NDArray[np.bool_]],
]:
    """((V, P, λ, Φ_r, Γ_r, Γ_g, carries_f), closed loop): the reduced (modal) design model."""
    ...

@final
class Stepper:
    def __new__(cls, simulation: Simulation) -> Stepper: ...
    def step(
        self,
        base_acceleration: float | None = None,
        moment: Sequence[float] | None = None,
        law: Callable[[float, npt.NDArray[np.float64]], Any] | None = None,
    ) -> None: ...
    @property
    def measurement(self) -> npt.NDArray[np.float64]: ...
    def __copy__(self) -> Stepper: ...
    def __deepcopy__(self, _memo: Any) -> Stepper: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    def check_steps(self, n_steps: int) -> int:
        """``n_steps`` as a count whose samples fit in the simulation's ``max_record_bytes``."""
        ...
    def run(self, n_steps: int) -> dict[str, Any]:
        """Samples after each step: t (k,), cost_history (k,) and the simulation's recorded channels."""
        ...
    def sample(self) -> dict[str, Any]: ...
    @property
    def t(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def displacement(self) -> npt.NDArray[np.float64]: ...
    @property
    def velocity(self) -> npt.NDArray[np.float64]: ...
    @property
    def acceleration(self) -> npt.NDArray[np.float64]: ...
    @property
    def control_input(self) -> npt.NDArray[np.float64]: ...
    @property
    def sample_cost(self) -> float: ...
    @property
    def energy(self) -> float: ...
    @property
    def initial_tip_force(self) -> float: ...
    @property
    def stats(self) -> dict[str, int]: ...
