"""Simulation results: arrays with time first, saved together with their inputs."""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import pipeflow._core as _core
from pipeflow._io import atomic_write_bytes

if TYPE_CHECKING:
    import pandas
    import xarray
    from matplotlib.axes import Axes

__all__ = ["SimulationResult", "Stats", "Diagnostics", "load", "ResultFileError", "MAX_LOAD_BYTES",
           "SETTLING_THRESHOLD", "AXIAL_ENERGY_LIMIT", "HIGH_FREQUENCY_LIMIT", "ENERGY_IMBALANCE_LIMIT"]

#: The recorded channels (None when a run did not record them).
_CHANNELS: tuple[str, ...] = tuple(_core.RECORD_CHANNELS)
_ARRAYS = ("t", "cost_history") + _CHANNELS
#: Settling means |w_tip| stays below this share of the initial disturbance.
SETTLING_THRESHOLD = 0.02
_FORMAT = 3


@dataclass(frozen=True)
class Stats:
    """Work counters of a run.

    Attributes
    ----------
    steps : int
        Steps taken.
    solves : int
        Factorisations and solves of K̂ (one per pass).
    iterations : int
        Corrector passes beyond the first solve of each step.
    unconverged : int
        Steps whose corrector did not converge within ``iterations`` passes.
    saturated : int
        Samples where the actuator saturation clipped a moment.
    """

    steps: int
    solves: int
    iterations: int
    unconverged: int
    saturated: int

    def to_dict(self) -> dict[str, int]:
        """The counters as a dict.

        Returns
        -------
        dict of str to int
            Counter name to value; ``Stats(**d)`` rebuilds it.
        """
        return dict(steps=self.steps, solves=self.solves, iterations=self.iterations,
                    unconverged=self.unconverged, saturated=self.saturated)


#: A run warns (:class:`pipeflow.NumericalWarning`) when its axial strain energy exceeds
#: this share of its bending and kinetic energy (physically ~1e-4 … 1e-3 for this nearly
#: inextensible pipe; the parasitic axial oscillation of the paper's scheme at 22.5 m/s,
#: 20 elements, reaches 0.15).
AXIAL_ENERGY_LIMIT = 1e-2
#: … or when more than this share of its response energy lies above a quarter of the
#: sampling rate (physical runs: ~1e-6 at Δt = 1 ms).
HIGH_FREQUENCY_LIMIT = 1e-3
#: … or when the work–energy identity is out of balance by more than this share of the
#: work the forces did (:attr:`Diagnostics.energy_imbalance`), on the runs it judges
#: (:attr:`pipeflow.Simulation.energy_limit_applies`: no control, a non-dissipative
#: integrator). Measured in benches/warning_matrix.py: ≤ 1.1e-3 where the run's amplitude
#: moves by < 1 % at Δt/4, ≥ 5.0e-3 where it moves by > 3 % (the paper's lagged scheme on a
#: limit cycle: 1.1e-2 on its own 22 m/s run, its amplitude 10 % off Δt → 0).
ENERGY_IMBALANCE_LIMIT = 3e-3


def divergence_remedy(scheme: str | None, dt: float) -> str:
    """The remedy a :class:`pipeflow.DivergenceError` of a run carries as a note.

    A pipe whose motion stays bounded never reaches 10 L: a divergence is the time
    integration losing the motion (measured: a 30 % tip mass at 22 m/s, 20 elements,
    diverges at Δt = 1 ms within 0.6 s and runs bounded at 0.25 ms; docs/theory.md).

    Parameters
    ----------
    scheme : str or None
        The run's ``scheme``.
    dt : float
        The run's time step [s].

    Returns
    -------
    str
        One sentence naming a smaller step (and the accurate scheme off it).
    """
    text = (f"the time integration lost the motion (a bounded pipe never reaches 10 L): use a smaller dt "
            f"(dt = {dt:g} s; try {dt / 4:g} s)")
    if scheme != "accurate":
        text += ' or the accurate scheme (scheme="accurate")'
    return text


@dataclass(frozen=True)
class Diagnostics:
    """What a run says about its own trustworthiness, from the full-rate internal state
    (see ``pipe_core::diagnostics``; never from a decimated record).

    Attributes
    ----------
    max_axial_strain : float
        Largest chord stretch |ε| of any element at any step.
    max_mean_stretch : float
        Largest mean chord stretch Σ_j |ε_j| l / L over the run.
    max_inextensible_shortening : float
        Largest shortening Σ_j l (1 − cos θ_j) / L of the chords' projection on the
        undeformed axis: what an inextensible pipe shows at the same chord angles θ_j, the
        inextensible estimate of axial motion. See :attr:`stretch_ratio`.
    axial_energy_ratio : float
        max_t E_axial / max_t (E_bending + E_kinetic); a NumericalWarning above
        :data:`AXIAL_ENERGY_LIMIT`.
    energy_residual : float
        Imbalance of the work–energy identity of the forces the stepper assembles, per
        unit simulated time [1/s]: Σ_k |r_k| / (t · max_t E), r_k = T_{k+1} − T_k − W_k with
        T = ½ ḊᵀMḊ and W_k the work over the step of every assembled force (elastic with the
        fictitious loads (A7), fluid, damping, springs, weight, base, control, end load,
        and the rotating mass matrix), by the trapezoidal rule in ΔD of average-acceleration
        Newmark (see ``pipe_core::diagnostics``); E = T + strain energy. It closes to
        round-off for the trapezoidal rule on a linear vibration, falls with Δt at the
        scheme's order (first for the paper's lagged scheme, second or better with converged
        correctors) and does not grow with the run length on a limit cycle. Estimated from
        every one of the first 128 steps and then one pair of consecutive steps in each
        block of 8, at a pseudo-random place in the block, each sample standing for its
        block (``pipe_core::diagnostics::ENERGY_STRIDE``): within 1 % of the every-step sum
        on the paper's runs.
        Reported, not a warning (per unit time, it reads large on short runs: see
        :attr:`energy_imbalance`).
    high_frequency_share : float
        Share of the response energy above a quarter of the sampling rate; a
        NumericalWarning above :data:`HIGH_FREQUENCY_LIMIT`.
    high_frequency_share_late : float
        The second half's high-frequency energy over the whole run's response energy.
    passes_per_step : float
        Solves per step (1 + corrector passes).
    unconverged_steps : int
        Steps whose corrector did not converge.
    energy_imbalance : float
        The same imbalance as a share of the work that flowed, Σ_k |r_k| / Σ_k |W_k|
        (dimensionless): the part of the energy exchanged between the forces and the motion
        that the time integration does not account for. It needs no time scale (it reads
        the same on a 0.01-s start and a 10-s cycle) and falls with Δt at the scheme's order;
        a NumericalWarning above :data:`ENERGY_IMBALANCE_LIMIT` on the runs it judges
        (:attr:`pipeflow.Simulation.energy_limit_applies`: no control, a non-dissipative
        integrator). Both sums over the sampled steps of :attr:`energy_residual` (within
        3 % of the every-step ratio on the paper's runs, a median 0.9 % over the 243 runs of
        ``benches/warning_matrix.py --scatter``). NaN in a result saved
        before it was measured.
    """

    max_axial_strain: float
    max_mean_stretch: float
    max_inextensible_shortening: float
    axial_energy_ratio: float
    energy_residual: float
    high_frequency_share: float
    high_frequency_share_late: float
    passes_per_step: float
    unconverged_steps: int
    energy_imbalance: float = float("nan")

    @property
    def stretch_ratio(self) -> float:
        """The axial stretch against its inextensible estimate,
        ``max_mean_stretch / max_inextensible_shortening`` (0 for a run that never bends).

        A nearly inextensible pipe stretches by a small fraction of the shortening that its
        bending implies: about 2.5e-3 on the limit cycles at 18–26 m/s and 10–40 elements
        (bounded by the estimate 6 μf v²/EA ≈ 9e-3 at 22 m/s). The parasitic axial
        oscillation of the paper's scheme at 22.5 m/s, 20 elements, reaches 0.045, and 55
        where it diverges at 23 m/s. Reported, not a warning: at tiny amplitudes (a pipe
        barely moved by a base excitation) the elastic stretch no longer scales with the
        bending and the ratio says little; the axial energy ratio warns instead.
        """
        if self.max_inextensible_shortening > 0.0:
            return self.max_mean_stretch / self.max_inextensible_shortening
        return 0.0

    def problems(self, scheme: str | None = None, n_elements: int | None = None,
                 energy_limit: bool = True) -> list[str]:
        """What makes the run untrustworthy, each with its remedy.

        Parameters
        ----------
        scheme : str, optional
            The run's ``scheme``; the remedy suggests the accurate scheme only to a run
            that is not on it.
        n_elements : int, optional
            The run's mesh; the axial warning of the accurate scheme names the refined one.
        energy_limit : bool, optional
            Whether :data:`ENERGY_IMBALANCE_LIMIT` judges the run
            (:attr:`pipeflow.Simulation.energy_limit_applies`: uncontrolled runs on a
            non-dissipative integrator).

        Returns
        -------
        list of str
            One sentence per problem; empty when nothing is wrong.
        """
        out = []
        if scheme == "accurate":
            remedy = "use a smaller dt (the run is already on the accurate scheme)"
        else:
            remedy = ("use the accurate scheme (scheme=\"accurate\": generalized-α with Newton iterations) or a "
                      "smaller dt")
        if self.axial_energy_ratio > AXIAL_ENERGY_LIMIT:
            head = (f"axial strain energy is {self.axial_energy_ratio:.3g} of the bending and kinetic energy "
                    f"(limit {AXIAL_ENERGY_LIMIT:g}; ~1e-3 on the limit cycles of this nearly inextensible pipe)")
            if scheme == "accurate":
                # measured (benches/axial_matrix.py, docs/theory.md): where the accurate scheme
                # warns on 10 elements (a 10 % tip at 26 m/s: 0.0144; a tip actuator at Q*/W = 6:
                # 0.0128) 20 elements are clean (0.0025, 0.0063) and off the 10-element response
                # by 10-18 %; where it warns on every mesh (a 30 % tip at 15 m/s: 0.078 at 20 el,
                # 0.070 at 40) EXUDYN's ALE-ANCF pipe stretches as much (chord strain 1.5e-2) and
                # moves as irregularly: the stretching is physical. A smaller dt is no remedy
                # (0.0128 → 0.0127), nor ρ∞ = 0, which hides both and picks another cycle at 15 m/s.
                finer = f"n_elements={2 * n_elements}" if n_elements else "twice the elements"
                out.append(f"{head}: the pipe stretches more than its cycle explains — axial motion the mesh does "
                           f"not resolve, or real axial motion (a heavy tip far above its critical speed moves "
                           f"irregularly and stretches strongly; see docs/theory.md); refine the mesh ({finer}): "
                           f"if the ratio stays above the limit on the finer mesh, the stretching is physical")
            else:
                out.append(f"{head}: a parasitic axial oscillation; {remedy}")
        if self.high_frequency_share > HIGH_FREQUENCY_LIMIT:
            out.append(f"{self.high_frequency_share:.3g} of the response energy lies above a quarter of the sampling "
                       f"rate (limit {HIGH_FREQUENCY_LIMIT:g}): unresolved high-frequency motion; {remedy}")
        if self.energy_imbalance > ENERGY_IMBALANCE_LIMIT and energy_limit:
            out.append(f"the work–energy balance is off by {self.energy_imbalance:.3g} of the work the forces did "
                       f"(limit {ENERGY_IMBALANCE_LIMIT:g}; ≤ 1.1e-3 on runs within 1 % of their Δt/4 response): "
                       f"the time integration gains or loses energy, and the response carries a Δt error of a per cent "
                       f"or more (the paper's lagged scheme is first order: at 22 m/s and Δt = 1 ms its cycle is "
                       f"10 % above the Δt → 0 one, its imbalance 0.011; Δt/4: 0.0024); {remedy}")
        if self.unconverged_steps:
            out.append(f"{self.unconverged_steps} steps did not converge within the corrector passes; raise "
                       f"`iterations` or use a smaller dt")
        return out


@dataclass(frozen=True, eq=False, repr=False)
class SimulationResult:
    """The response of one :func:`pipeflow.simulate` run (time first).

    Samples are k = 0, e, 2e, … ≤ N for ``every`` = e (e = 1: every step, t = 0 included).

    Attributes
    ----------
    t : ndarray (n,)
        Times t_k = k Δt [s].
    displacement, velocity, acceleration : ndarray (n, n_nodes, 3) or None
        Global (u, w, θ) of every node, root row included, measured from the straight
        configuration relative to the base (w up, θ counter-clockwise) [m, m, rad] and
        their rates; None when not recorded (``record=``).
    bending_moment : ndarray (n, n_nodes) or None
        EI times the deformational curvature at each node [N·m].
    control_input : ndarray (n, r) or None
        Control moments F [N·m] (r = 0 without control), F⁰ = 0.
    tip : ndarray (n, 3) or None
        (u, w, θ) of the free end [m, m, rad].
    cost_history : ndarray (n,)
        J^k = Yᵀ Q Y + Fᵀ W F, eq. (15), at every kept sample (zeros without control).
    cost : float
        Σ_{k=1..N} J^k over every step (J⁰ is in ``cost_history[0]`` but not in the sum),
        the paper's sum; with ``Control(weighting="consistent")`` Σ J^k Δt/Δt_ref, which
        equals it at Δt_ref = 1 ms and converges as Δt → 0.
    cost_integral : float
        The time integral Σ_{k=1..N} J^k Δt [cost units · s].
    stats : Stats
        Work counters.
    inputs : Simulation
        The simulation that produced this result (``result.inputs.run()`` reruns it).
    initial_tip_force : float
        Tip force of the static start shape [N].
    success : bool
        Every step was taken, every corrector converged and no numerical warning was
        raised.
    status : int
        How the run ended, as SciPy's ``OptimizeResult.status``/``solve_ivp``'s:
        0 success; 1 every step taken but the numbers are not trustworthy (an
        unconverged corrector or a numerical warning, see ``diagnostics``); −1 the
        state diverged and this is the partial result of ``on_failure="return"`` (or
        ``err.result`` of the :class:`pipeflow.DivergenceError`). ``success`` is
        ``status == 0``.
    message : str
        The reason for ``status``, in words (for −1 the divergence's message, as
        :class:`pipeflow.FailedCase` reports it).
    diagnostics : Diagnostics
        Axial strain, energy balance, high-frequency share, corrector passes.
    """

    t: np.ndarray
    cost_history: np.ndarray
    stats: Stats
    #: The :class:`pipeflow.Simulation` that produced it, typed ``Any`` here: the spec
    #: module builds results and sits above this one, which never imports it back (not
    #: even for typing: the import graph stays free of cycles).
    inputs: Any
    cost: float
    displacement: np.ndarray | None = None
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    bending_moment: np.ndarray | None = None
    control_input: np.ndarray | None = None
    tip: np.ndarray | None = None
    initial_tip_force: float = 0.0
    success: bool = True
    diagnostics: Diagnostics | None = None
    cost_integral: float = 0.0
    #: The message of the error that stopped a diverged run (None: it ran to its end).
    _failure: str | None = field(default=None, compare=False)

    # ------------------------------------------------------------------------------
    @property
    def status(self) -> int:
        """0 success, 1 finished but not trustworthy, −1 diverged (see the class docs)."""
        if self._failure is not None or self.stats.steps < self.inputs.n_steps:
            return -1
        return 0 if self.success else 1

    @property
    def message(self) -> str:
        """Why the run ended as ``status`` says, in words."""
        status = self.status
        if status == -1:
            if self._failure is not None:
                return self._failure
            return (f"the run diverged: {self.stats.steps} of {self.inputs.n_steps} steps taken, the state became "
                    "non-finite or exceeded 10 L in the next")
        if status == 0:
            return "the run finished: every step taken, every corrector converged, no numerical warning"
        problems = ([] if self.diagnostics is None
                    else self.diagnostics.problems(self.inputs.scheme, self.inputs.pipe.n_elements,
                                                   self.inputs.energy_limit_applies))
        return "the run finished, but its numbers are not trustworthy: " + ("; ".join(problems) or "see diagnostics")

    # ------------------------------------------------------------------------------
    @property
    def tip_displacement(self) -> np.ndarray:
        """Global transverse displacement w of the free end [m], (n,)."""
        if self.tip is not None:
            w: np.ndarray = self.tip[:, 1]
            return w
        if self.displacement is not None:
            w = self.displacement[:, -1, 1]
            return w
        raise ValueError("the tip displacement was not recorded: include \"tip\" in `record`")

    @property
    def base_acceleration(self) -> np.ndarray | None:
        """The base acceleration record a_g(t_k) [m/s²] of the inputs, if any."""
        a: np.ndarray | None = self.inputs.base_acceleration
        return a

    @property
    def dt(self) -> float:
        """Time step Δt [s]."""
        return float(self.inputs.dt)

    @property
    def n_steps(self) -> int:
        """Number of steps taken."""
        return self.stats.steps

    @property
    def x(self) -> np.ndarray:
        """Node positions along the undeformed pipe [m], (n_nodes,)."""
        return np.asarray(self.inputs.pipe.node_positions)

    @property
    def settling_time(self) -> float:
        """The first time [s] after which |w_tip| stays below 2 % of the initial
        disturbance |w_tip(0)| (of max |w_tip| for a start at rest); NaN if it never does."""
        from pipeflow._data import settling_time

        return settling_time(self.t, self.tip_displacement, SETTLING_THRESHOLD)

    def plot(self, ax: Axes | None = None, **kwargs: Any) -> Any:
        """Tip response against time (see :func:`pipeflow.plots.plot_tip_response`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on (default: a new figure).
        **kwargs
            Passed to :func:`pipeflow.plots.plot_tip_response`.

        Returns
        -------
        matplotlib.axes.Axes
            What :func:`pipeflow.plots.plot_tip_response` returns.
        """
        from pipeflow.plots import plot_tip_response

        return plot_tip_response(self, ax=ax, **kwargs)

    def to_xarray(self) -> xarray.Dataset:
        """The result as an :class:`xarray.Dataset` (needs the ``data`` extra).

        Returns
        -------
        xarray.Dataset
            Dimensions ``time`` and ``x`` (and ``actuator``), units on every variable,
            the inputs as scalar coordinates and as JSON in the attributes, the CF global
            attributes.

        Raises
        ------
        ImportError
            xarray is not installed (the ``data`` extra: ``pip install ".[data]"``).
        """
        from pipeflow._data import to_xarray

        return to_xarray(self)

    def to_pandas(self) -> pandas.DataFrame:
        """Every recorded channel over time as a :class:`pandas.DataFrame` (needs the
        ``data`` extra; see :func:`pipeflow._data.to_pandas`).

        Returns
        -------
        pandas.DataFrame
            Indexed by time ``t [s]``: the tip's u, w, θ, the cost J^k, one column per
            actuator moment, and per node ``w@X``, ``theta_dot@X``, ``moment@X``, … (X = x/L);
            ``df.attrs["units"]`` gives every column's unit.

        Raises
        ------
        ImportError
            pandas is not installed (the ``data`` extra: ``pip install ".[data]"``).
        """
        from pipeflow._data import to_pandas

        return to_pandas(self)

    def __repr__(self) -> str:
        from pipeflow._data import summary_text

        return summary_text(self)

    def _repr_html_(self) -> str:
        from pipeflow._data import summary_html

        return summary_html(self)

    # ------------------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SimulationResult):
            return NotImplemented

        def same(a: Any, b: Any) -> bool:
            return (a is None and b is None) or (a is not None and b is not None and np.array_equal(a, b))

        return (
            all(same(getattr(self, k), getattr(other, k)) for k in _ARRAYS)
            and self.stats == other.stats
            and self.inputs == other.inputs
            and self.initial_tip_force == other.initial_tip_force
            and (self.cost == other.cost or (math.isnan(self.cost) and math.isnan(other.cost)))
            and self.success == other.success
        )

    __hash__ = object.__hash__

    def save(self, path: str | Path) -> Path:
        """Writes an ``.npz`` holding every array and the inputs (as JSON), atomically.

        The file at `path` is replaced only once the new one is complete on disk (see
        :mod:`pipeflow._io`): a symbolic link is followed and stays a link, an existing
        file keeps its permissions, only a regular file is ever written or replaced, and
        an error names `path`. :func:`load` reads it back.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (``.npz``).

        Returns
        -------
        pathlib.Path
            `path`.

        Raises
        ------
        ValueError
            `path` is empty.
        OSError
            `path` cannot be written (its folder is missing or read-only, or it is a
            folder), raised before anything is written. A `path` that exists and is not
            a regular file (a FIFO, a socket, a device) is never replaced: a
            :class:`FileExistsError` names it.
        """
        from pipeflow._io import resolve_target

        resolve_target(path)  # an unwritable name fails before the archive is built
        path = Path(path)
        buf = io.BytesIO()
        arrays = {k: getattr(self, k) for k in _ARRAYS if getattr(self, k) is not None}
        for name in _INPUT_ARRAYS:
            a = getattr(self.inputs, name)
            if isinstance(a, np.ndarray):
                arrays[f"inputs.{name}"] = a
        from pipeflow._core import __version__

        meta = dict(
            inputs=self.inputs.to_dict(arrays=False), stats=self.stats.to_dict(), cost=self.cost,
            diagnostics=None if self.diagnostics is None else asdict(self.diagnostics),
            cost_integral=self.cost_integral,
            initial_tip_force=self.initial_tip_force, success=self.success, format=_FORMAT,
            pipeflow_version=__version__,
        )
        np.savez_compressed(buf, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8), **arrays)
        atomic_write_bytes(path, buf.getvalue())
        return path


# --------------------------------------------------------------------------------------
# load: the file is data from outside, checked against the schema before it is trusted
# --------------------------------------------------------------------------------------


class ResultFileError(ValueError):
    """A file that :func:`load` refuses: not a pipeflow result, damaged, or inconsistent
    (wrong member, dtype, shape or metadata type, oversized or too deeply nested). The
    message names the file and what is wrong with it."""


_INPUT_ARRAYS = ("initial_displacement", "base_acceleration", "flow_speed")  # flow_speed: when unsteady
#: The members an archive may hold (``<name>.npy``).
_MEMBERS = ("meta", *_ARRAYS, *(f"inputs.{n}" for n in _INPUT_ARRAYS))
#: The default of ``load(max_bytes=)``: the largest archive, and the most its arrays may
#: take in memory, that :func:`load` reads (twice the default record limit of a run).
MAX_LOAD_BYTES = 8 * 2**30
_MAX_META_BYTES = 2**20
_MAX_JSON_DEPTH = 32
_MAX_HEADER = 10_000
_META_REQUIRED = ("inputs", "stats", "cost", "initial_tip_force", "success", "format")
_META_OPTIONAL = ("diagnostics", "cost_integral", "pipeflow_version")
_DIAGNOSTIC_FIELDS = tuple(Diagnostics.__dataclass_fields__)
_STATS_FIELDS = tuple(Stats.__dataclass_fields__)

#: How :func:`load` rebuilds the inputs of a result: ``Simulation.from_dict``. The spec
#: module builds results, so it sits above this one and hands this in when it is imported
#: (:func:`_set_inputs_factory`; importing ``pipeflow`` imports it): results never import
#: the spec back.
_inputs_factory: Callable[..., Any] | None = None


def _set_inputs_factory(factory: Callable[..., Any]) -> None:
    """Sets what :func:`load` builds a result's inputs with (by :mod:`pipeflow.simulation`)."""
    global _inputs_factory
    _inputs_factory = factory


def _is_real(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _is_count(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x >= 0


def _json_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in JSON `text` (strings skipped)."""
    import re

    bare = re.sub(r'"(?:[^"\\]|\\.)*"', "", text)
    codes = np.frombuffer(bare.encode("ascii", "replace"), dtype=np.uint8)
    step = np.zeros(codes.shape, dtype=np.int64)
    step[(codes == ord("[")) | (codes == ord("{"))] = 1
    step[(codes == ord("]")) | (codes == ord("}"))] = -1
    return int(np.cumsum(step).max(initial=0))


#: Elements decompressed and checked at a time by :meth:`_Archive.read` (512 KiB of float64).
_CHUNK = 2**16


class _Archive:
    """The members of an ``.npz`` read one by one: every header is checked, and the sizes
    declared by the zip directory matched with it, before any data is decompressed; the
    data is then decompressed a chunk at a time and checked as it arrives, so that a file
    is refused at its first bad chunk, however much more it would decompress to."""

    def __init__(self, path: str | Path, max_bytes: int):
        import stat
        import zipfile

        self.path, self.max_bytes = path, max_bytes
        st = os.stat(path)  # FileNotFoundError, PermissionError: ordinary OSErrors
        if not stat.S_ISREG(st.st_mode):
            # a FIFO would block the read until a writer came; a device never ends
            raise self.error("is not a regular file (a FIFO, socket, device or folder): expected a result file")
        if st.st_size > max_bytes:
            raise self.error(f"the file has {st.st_size} bytes, more than max_bytes = {max_bytes}")
        try:
            self.zip = zipfile.ZipFile(path)
            infos = self.zip.infolist()
        except (zipfile.BadZipFile, EOFError, ValueError, OSError, NotImplementedError) as exc:
            raise self.error(f"not a pipeflow result file (not a readable .npz archive: {exc})") from None
        self.headers: dict[str, tuple[tuple[int, ...], np.dtype, bool, Any]] = {}
        declared = 0
        try:
            for info in infos:
                stem = info.filename[:-4] if info.filename.endswith(".npy") else None
                if stem not in _MEMBERS:
                    raise self.error(f"unexpected member {info.filename!r}: expected members among "
                                     f"{[m + '.npy' for m in _MEMBERS]}")
                if stem in self.headers:
                    raise self.error(f"member {info.filename!r} appears twice")
                if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
                    raise self.error(f"member {info.filename!r} is compressed with method {info.compress_type}; "
                                     f"expected stored or deflated, as numpy.savez writes")
                # the decompressed size, as the zip directory declares it: bounded before
                # anything is decompressed (zipfile never inflates a member past it)
                declared += info.file_size
                if declared > max_bytes:
                    raise self.error(f"its members would decompress to more than max_bytes = {max_bytes} bytes "
                                     f"({info.filename!r} alone declares {info.file_size})")
                self.headers[stem] = self._header(info, stem)
        except BaseException:
            self.zip.close()
            raise

    def error(self, what: str) -> ResultFileError:
        return ResultFileError(f"{os.fspath(self.path)}: {what}")

    def _header(self, info: Any, stem: str) -> tuple[tuple[int, ...], np.dtype, bool, Any]:
        fmt = np.lib.format
        try:
            with self.zip.open(info) as fh:
                version = fmt.read_magic(fh)
                if version == (1, 0):
                    shape, fortran, dtype = fmt.read_array_header_1_0(fh, max_header_size=_MAX_HEADER)
                elif version == (2, 0):
                    shape, fortran, dtype = fmt.read_array_header_2_0(fh, max_header_size=_MAX_HEADER)
                else:
                    raise ValueError(f"unsupported .npy version {version}")
                header_bytes = fh.tell()
        except Exception as exc:  # noqa: BLE001 -- any damage to a header is a damaged file
            raise self.error(f"member {info.filename!r} is not a readable .npy array ({exc})") from None
        expected = np.dtype(np.uint8) if stem == "meta" else np.dtype(np.float64)
        if dtype.hasobject or dtype.kind != expected.kind or dtype.itemsize != expected.itemsize:
            raise self.error(f"array `{stem}` has dtype {dtype}, expected {expected}"
                             + (" (pickled objects are refused)" if dtype.hasobject else ""))
        shape = tuple(int(n) for n in shape)
        nbytes = math.prod(shape) * dtype.itemsize
        if stem == "meta" and nbytes > _MAX_META_BYTES:
            raise self.error(f"the metadata has {nbytes} bytes, more than {_MAX_META_BYTES}")
        if nbytes > self.max_bytes:
            raise self.error(f"its arrays would take more than max_bytes = {self.max_bytes} bytes in memory "
                             f"({info.filename!r} alone asks for {nbytes})")
        if info.file_size != header_bytes + nbytes:
            raise self.error(f"member {info.filename!r} declares {info.file_size} bytes, but its header "
                             f"{shape} of {dtype} makes {header_bytes + nbytes}")
        return shape, dtype, bool(fortran), info

    def shape(self, stem: str) -> tuple[int, ...]:
        """The shape of member `stem` (which must be present)."""
        shape: tuple[int, ...] = self.headers[stem][0]
        return shape

    def read(self, stem: str, check: Callable[[np.ndarray, int], None] | None = None) -> np.ndarray:
        """Member `stem`, decompressed :data:`_CHUNK` elements at a time; every chunk of a
        float array must be finite, and ``check(chunk, start)`` (which raises) sees it
        before the next is decompressed."""
        shape, dtype, fortran, info = self.headers[stem]
        count = math.prod(shape)
        native = np.dtype(dtype.kind + str(dtype.itemsize))
        try:
            flat = np.empty(count, dtype=native)
        except MemoryError:
            raise MemoryError(f"{os.fspath(self.path)}: cannot allocate {count * native.itemsize} bytes for "
                              f"array `{stem}`") from None
        try:
            with self.zip.open(info) as fh:
                fmt = np.lib.format
                version = fmt.read_magic(fh)
                read_header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
                read_header(fh, max_header_size=_MAX_HEADER)
                for start in range(0, count, _CHUNK):
                    n = min(_CHUNK, count - start)
                    data = fh.read(n * dtype.itemsize)
                    if len(data) != n * dtype.itemsize:
                        raise EOFError(f"the data ends after {start * dtype.itemsize + len(data)} of "
                                       f"{count * dtype.itemsize} bytes")
                    chunk = flat[start:start + n]
                    chunk[...] = np.frombuffer(data, dtype=dtype, count=n)
                    if native.kind == "f" and not np.isfinite(chunk).all():
                        raise _BadValues(f"array `{stem}` holds non-finite values (from element {start})")
                    if check is not None:
                        check(chunk, start)
        except _BadValues as exc:
            raise self.error(str(exc)) from None
        except ResultFileError:
            raise
        except Exception as exc:  # noqa: BLE001 -- truncated or corrupt data
            raise self.error(f"member {info.filename!r} is damaged ({type(exc).__name__}: {exc})") from None
        if len(shape) > 1 and fortran:
            return np.ascontiguousarray(flat.reshape(shape[::-1]).T)
        return flat.reshape(shape)

    def close(self) -> None:
        self.zip.close()


class _BadValues(Exception):
    """A chunk of an array that a run cannot have written (turned into a ResultFileError)."""


def _times_check(ar: _Archive) -> Callable[[np.ndarray, int], None]:
    """The check of `t` as it is read: it starts at 0 and increases, across chunks too."""
    last = [-math.inf]

    def check(chunk: np.ndarray, start: int) -> None:
        if (start == 0 and chunk[0] != 0.0) or chunk[0] <= last[0] or (chunk.size > 1 and
                                                                        not np.all(np.diff(chunk) > 0.0)):
            raise ar.error("array `t` must start at 0 and increase")
        last[0] = float(chunk[-1])

    return check


def _check_meta(ar: _Archive, raw: np.ndarray) -> dict[str, Any]:
    """The metadata JSON, its structure and types checked (not yet the inputs)."""
    if raw.ndim != 1:
        raise ar.error(f"array `meta` has shape {raw.shape}, expected a 1-D byte string")
    try:
        text = raw.tobytes().decode("utf-8")
    except UnicodeDecodeError:
        raise ar.error("the metadata is not UTF-8 text") from None
    depth = _json_depth(text)
    if depth > _MAX_JSON_DEPTH:
        raise ar.error(f"the metadata JSON is nested {depth} deep, more than {_MAX_JSON_DEPTH}")
    try:
        meta = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise ar.error(f"the metadata is not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise ar.error(f"the metadata is a JSON {type(meta).__name__}, expected an object")
    missing = [k for k in _META_REQUIRED if k not in meta]
    unknown = sorted(set(meta) - set(_META_REQUIRED) - set(_META_OPTIONAL))
    if meta.get("format") != _FORMAT or isinstance(meta.get("format"), bool):
        raise ar.error(f"not a pipeflow result file of format {_FORMAT} (format = {meta.get('format')!r})")
    if missing or unknown:
        raise ar.error(f"metadata keys missing {missing} or unknown {unknown}")
    for key in ("cost", "initial_tip_force", "cost_integral"):
        if key in meta and not _is_real(meta[key]):
            raise ar.error(f"metadata `{key}` = {meta[key]!r:.60}, expected a number")
    if not isinstance(meta["success"], bool):
        raise ar.error(f"metadata `success` = {meta['success']!r:.60}, expected true or false")
    if "pipeflow_version" in meta and not isinstance(meta["pipeflow_version"], str):
        raise ar.error(f"metadata `pipeflow_version` = {meta['pipeflow_version']!r:.60}, expected a string")
    stats = meta["stats"]
    if not (isinstance(stats, dict) and set(stats) == set(_STATS_FIELDS) and all(map(_is_count, stats.values()))):
        raise ar.error(f"metadata `stats` = {stats!r:.120}, expected integers >= 0 for {list(_STATS_FIELDS)}")
    diag = meta.get("diagnostics")
    if diag is not None:
        ok = isinstance(diag, dict) and set(diag) == set(_DIAGNOSTIC_FIELDS) and all(
            _is_count(v) if k == "unconverged_steps" else _is_real(v) for k, v in diag.items())
        if not ok:
            raise ar.error(f"metadata `diagnostics` = {diag!r:.120}, expected numbers for {list(_DIAGNOSTIC_FIELDS)}")
    if not isinstance(meta["inputs"], dict):
        raise ar.error(f"metadata `inputs` = {meta['inputs']!r:.60}, expected an object")
    return meta


def _inputs(ar: _Archive, meta: dict[str, Any]) -> Any:
    """The Simulation of the file, validated as any other (with its array members)."""
    if _inputs_factory is None:  # pipeflow/__init__ imports pipeflow.simulation, which sets it
        raise RuntimeError("pipeflow.results.load needs pipeflow.simulation, which is not imported")
    d = meta["inputs"]
    arrays = {}
    for name in _INPUT_ARRAYS:
        v, stem = d.get(name), f"inputs.{name}"
        if v is None or (name == "flow_speed" and not isinstance(v, dict)):  # a steady speed is a number
            if stem in ar.headers:
                raise ar.error(f"member `{stem}` is present but inputs.{name} is null")
            continue
        shape = v.get("shape") if isinstance(v, dict) else None
        if not (isinstance(v, dict) and set(v) == {"shape"} and isinstance(shape, list)
                and all(map(_is_count, shape))):
            raise ar.error(f"metadata inputs.{name} = {v!r:.60}, expected {{\"shape\": [...]}} or null")
        if stem not in ar.headers:
            raise ar.error(f"member `{stem}` is missing (the metadata gives its shape {tuple(shape)})")
        if ar.shape(stem) != tuple(shape):
            raise ar.error(f"member `{stem}` has shape {ar.shape(stem)}, the metadata says {tuple(shape)}")
        arrays[name] = ar.read(stem)
    try:
        return _inputs_factory(d, **arrays)
    except (TypeError, ValueError, KeyError, AttributeError, OverflowError) as exc:
        raise ar.error(f"the inputs are not a valid simulation ({type(exc).__name__}: {exc})") from None


def load(path: str | Path, *, max_bytes: int = MAX_LOAD_BYTES) -> SimulationResult:
    """Reads a result written by :meth:`SimulationResult.save`, checked against the schema.

    The archive may hold only the members that ``save`` writes, each a ``.npy`` array
    of float64 (the metadata: bytes), with the shapes its inputs imply: ``t`` and
    ``cost_history`` (n,), the recorded channels (n, n_nodes, 3), (n, n_nodes),
    (n, r), (n, 3), exactly the channels of ``inputs.record``, n no more than the
    inputs' samples (equal when ``success``), ``t`` starting at 0 and increasing, every
    value finite. The metadata JSON (≤ 1 MiB, nested ≤ 32 deep) must have the keys and
    types ``save`` writes; the inputs are validated as a new :class:`Simulation`. Pickled
    objects are refused.

    Nothing is decompressed before every header has been checked: the file's size, and
    the decompressed size that the zip directory declares for its members, are at most
    `max_bytes`, and each member's declared size is what its ``.npy`` header implies.
    The data is then decompressed a chunk at a time, ``t`` first, and checked as it
    arrives (finite values; ``t`` starting at 0 and increasing), so a file that declares
    more samples than it holds (zeros compress about a thousandfold) is refused at its
    first bad chunk rather than after its whole decompression.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.npz`` file.
    max_bytes : int, default 8 GiB
        The largest file, and the most its members may decompress to (the memory its
        arrays take), that is read.

    Returns
    -------
    SimulationResult
        The result as it was saved, its inputs validated again.

    Raises
    ------
    ResultFileError
        (a ``ValueError``) The file is not a pipeflow result, is damaged, or does not
        match the schema; the message names the file and the problem.
        Also when `path` is not a regular file (a FIFO, whose read would wait for a
        writer, a device, a socket).
    OSError
        The file cannot be opened (missing, unreadable).
    MemoryError
        The arrays the file declares (within `max_bytes`) do not fit in memory.
    """
    if not (isinstance(max_bytes, int) and not isinstance(max_bytes, bool) and max_bytes > 0):
        raise ValueError(f"`max_bytes` = {max_bytes!r} is invalid: expected an integer > 0")
    if not isinstance(path, (str, os.PathLike)) or os.fspath(path) in ("", b""):
        raise ValueError(f"`path` = {path!r} is invalid: expected the name of a result file")
    ar = _Archive(path, max_bytes)
    try:
        if "meta" not in ar.headers:
            raise ar.error("not a pipeflow result file (no `meta` member)")
        meta = _check_meta(ar, ar.read("meta"))
        for stem in ("t", "cost_history"):
            if stem not in ar.headers:
                raise ar.error(f"member `{stem}` is missing")
        t_shape = ar.shape("t")
        if len(t_shape) != 1 or t_shape[0] < 1:
            raise ar.error(f"array `t` has shape {t_shape}, expected (n,) with n >= 1")
        # the times first, checked as they are decompressed: a file that declares many
        # samples it does not hold (zeros compress a thousandfold) fails at its first chunk
        t = ar.read("t", _times_check(ar))
        sim = _inputs(ar, meta)
        n = t_shape[0]
        if n > sim.n_samples + 1 or (meta["success"] and n != sim.n_samples):
            raise ar.error(f"array `t` has {n} samples; the inputs keep {sim.n_samples}")
        if meta["stats"]["steps"] > sim.n_steps:
            raise ar.error(f"stats.steps = {meta['stats']['steps']} exceeds the inputs' {sim.n_steps} steps")
        n_nodes = sim.pipe.n_nodes
        r = 0 if sim.control is None else len(sim.control.actuators)
        expected = dict(t=(n,), cost_history=(n,), displacement=(n, n_nodes, 3), velocity=(n, n_nodes, 3),
                        acceleration=(n, n_nodes, 3), bending_moment=(n, n_nodes), control_input=(n, r), tip=(n, 3))
        for stem in _CHANNELS:
            if (stem in ar.headers) != (stem in sim.record):
                raise ar.error(f"channel `{stem}` is {'present' if stem in ar.headers else 'missing'} but "
                               f"inputs.record = {list(sim.record)}")
        for stem in _ARRAYS:  # every shape before any more data is decompressed
            if stem in ar.headers and ar.shape(stem) != expected[stem]:
                raise ar.error(f"array `{stem}` has shape {ar.shape(stem)}, expected {expected[stem]}")
        arrays: dict[str, np.ndarray | None] = {"t": t}
        for stem in _ARRAYS[1:]:
            arrays[stem] = ar.read(stem) if stem in ar.headers else None
    finally:
        ar.close()
    return SimulationResult(
        **arrays,  # type: ignore[arg-type]  # t and cost_history are present (checked above)
        stats=Stats(**meta["stats"]),
        inputs=sim,
        cost=float(meta["cost"]),
        initial_tip_force=float(meta["initial_tip_force"]),
        success=meta["success"],
        diagnostics=None if meta.get("diagnostics") is None else Diagnostics(**meta["diagnostics"]),
        cost_integral=float(meta.get("cost_integral", 0.0)),
    )
