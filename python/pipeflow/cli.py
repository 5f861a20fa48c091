"""The ``pipeflow`` command line (also ``python -m pipeflow``).

Subcommands
-----------
``pipeflow reproduce [--out DIR] [--only fig2,fig6] [--format png|pdf|svg] [--inertia exact|thin_wall]``
    Regenerate the figures of Lin & Tsai (1997) §4 and write ``DIR/report.md``
    and ``DIR/report.html`` (see :func:`pipeflow.paper.reproduce.reproduce`).
``pipeflow simulate --flow-speed 22 --actuator 0.5 --q-over-w 6 --duration 0.9 --out run.npz``
    One simulation, saved with every input and the pipeflow version
    (load it back with :func:`pipeflow.load`).
``pipeflow stability``
    Critical flow speed, flutter frequency and the v = 0 bending frequencies.
``pipeflow animate --out flutter.gif [--flow-speed 22 --q-over-w 6 --actuator 0.5 --duration 0.9]``
    A GIF (or, where ffmpeg is installed, an MP4) of the fluttering pipe,
    uncontrolled beside controlled.

``simulate``, ``stability`` and ``animate`` take the pipe options
``--pipe FILE`` (Pipe fields in TOML or JSON; fields not given keep the
paper's values), ``--n-elements N`` and ``--inertia exact|thin_wall``, which
override the file. ``pipeflow --version`` prints the version.

Output names are checked before any computation: ``simulate`` writes ``.npz``
(a name without a suffix gets ``.npz``, with a note on stderr; another suffix
is an error), ``animate`` writes ``.gif``, or ``.mp4`` where ffmpeg is found.

Errors (bad arguments, unknown figure, invalid parameter, unreadable pipe
file, unwritable file) print one line ``pipeflow: error: …`` to standard error
and return exit status 2. A simulation that diverges returns status 1.
"""

from __future__ import annotations

import argparse
import errno
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:
    from pipeflow.model import Control, Pipe

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 (the `tomli` dependency)
    import tomli as tomllib

__all__ = ["main"]

_PROG = "pipeflow"


class _UsageError(Exception):
    """An argument error (argparse's would print usage and exit)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return value


def _sim_default(name: str) -> Any:
    """A simulation option's default, from its one home (:class:`pipeflow.Simulation`)."""
    from dataclasses import fields

    from pipeflow.simulation import Simulation

    return next(f.default for f in fields(Simulation) if f.name == name)


_EPILOG = ("Exit status: 0 success, 2 bad arguments or unwritable output (one line on stderr), "
           "1 a simulation that diverged. 'pipeflow COMMAND --help' describes each command.")


def _parser() -> argparse.ArgumentParser:
    import pipeflow._core as _core

    fmt = argparse.RawDescriptionHelpFormatter
    parser = _Parser(
        prog=_PROG, formatter_class=fmt, epilog=_EPILOG,
        description="Cantilever pipe conveying fluid: Lin & Tsai (1997) reproduced (non-linear dynamics, "
                    "flutter, instantaneous optimal control). SI units throughout.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_core.__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)

    rep = sub.add_parser(
        "reproduce", help="regenerate Figs 2-13 and write report.md / report.html",
        description="Regenerate the figures of Lin & Tsai (1997) §4 from the paper's pipe and write a report "
                    "(report.md and report.html) that checks each of the paper's claims against the runs.")
    rep.add_argument("--out", default="pipeflow-paper", metavar="DIR",
                     help="output folder, created if missing (default ./pipeflow-paper)")
    rep.add_argument("--only", default=None, metavar="FIGS",
                     help="comma-separated figures, e.g. fig2,fig6: fig2 … fig13 and, beyond the paper, "
                          "bifurcation, controllers, gravity_map (default: all)")
    rep.add_argument("--format", dest="fmt", default="png", choices=("png", "pdf", "svg"),
                     help="figure file format (default png)")
    rep.add_argument("--inertia", default=_core.INERTIAS[0], choices=_core.INERTIAS,
                     help=f"area moment of inertia of the pipe (default {_core.INERTIAS[0]}; "
                          "thin_wall gives the paper's critical speed of 21.2 m/s)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")

    sim = sub.add_parser(
        "simulate", help="run one simulation and save it (.npz)",
        description="Run the non-linear model once (from the static shape with the given tip deflection, at "
                    "rest) and save the trajectory with every input in an .npz archive; load it with "
                    "pipeflow.load(). Without --q-over-w and --actuator the run is uncontrolled.")
    _pipe_options(sim)
    _run_options(sim, q_default=None)
    from pipeflow.simulation import SCHEMES

    num = sim.add_argument_group("numerics", "Time step and scheme (defaults from pipeflow.Simulation).")
    num.add_argument("--dt", type=_finite_float, default=None, metavar="S",
                     help="time step [s] (default: pipeflow.simulation.default_dt, the paper's 1 ms, "
                          "or a step that resolves the first axial mode with a tip mass)")
    num.add_argument("--scheme", default=None, choices=(*SCHEMES, "custom"),
                     help=f"numerical scheme (default {_sim_default('scheme')}; \"custom\" to set the options below)")
    num.add_argument("--formulation", default=None, choices=_core.FORMULATIONS,
                     help="fluid terms under large rotation (default: the scheme's)")
    num.add_argument("--iterations", type=_count, default=None, metavar="K",
                     help="corrector passes per step (default: the scheme's)")
    num.add_argument("--initial-tip", type=_finite_float, default=None, metavar="M",
                     help=f"initial tip displacement [m] (default {_sim_default('initial_tip_displacement'):g})")
    sim.add_argument("--out", required=True, metavar="FILE.npz",
                     help="output file; .npz is added to a name without a suffix")

    stab = sub.add_parser(
        "stability", help="critical flow speed and natural frequencies of a pipe",
        description="Linear stability of the pipe (the paper's by default): the critical flow speed where "
                    "flutter sets in, the flutter frequency, and the first bending frequencies at v = 0.")
    _pipe_options(stab)

    ani = sub.add_parser(
        "animate", help="GIF of the fluttering pipe, uncontrolled beside controlled",
        description="Simulate the pipe twice, uncontrolled and controlled, and write an animation of both "
                    "side by side: .gif always, .mp4 where ffmpeg is installed.")
    _pipe_options(ani)
    _run_options(ani, q_default=6.0)
    ani.add_argument("--fps", type=_count, default=25, help="frames per second of the animation (default 25)")
    ani.add_argument("--frame-step", type=_finite_float, default=0.01, metavar="S",
                     help="simulated time per frame [s] (default 0.01)")
    ani.add_argument("--out", required=True, metavar="FILE", help="output file: .gif, or .mp4 (needs ffmpeg)")
    return parser


def _pipe_options(p: argparse.ArgumentParser) -> None:
    import pipeflow._core as _core

    g = p.add_argument_group("pipe", "The pipe: the paper's (§4) unless changed here; "
                                     "--n-elements and --inertia override the file.")
    g.add_argument("--pipe", default=None, metavar="FILE", type=Path,
                   help="pipe data, .toml or .json: Pipe fields (youngs_modulus [Pa], length [m], "
                        "outer_diameter [m], wall_thickness [m], pipe_density and fluid_density [kg/m^3], "
                        "n_elements, inertia) at the top level or under [pipe]; fields not given keep "
                        "the paper's values")
    g.add_argument("--n-elements", type=_count, default=None, metavar="N",
                   help="number of finite elements (default 10, the paper's)")
    g.add_argument("--inertia", default=None, choices=_core.INERTIAS,
                   help=f"area moment of inertia (default {_core.INERTIAS[0]}; thin_wall gives the "
                        "paper's critical speed of 21.2 m/s)")


def _read_pipe_file(path: Path) -> dict[str, Any]:
    """The Pipe fields of a TOML or JSON file (top level or a ``pipe`` table)."""
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise ValueError(f"`--pipe {path}`: expected a .toml or .json file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"`--pipe {path}`: cannot read it: {exc.strerror or exc}") from None
    try:
        if suffix == ".json":
            data = json.loads(raw)
        else:
            data = tomllib.loads(raw.decode())
    except (ValueError, UnicodeDecodeError) as exc:  # TOMLDecodeError, JSONDecodeError are ValueErrors
        raise ValueError(f"`--pipe {path}`: not valid {suffix[1:].upper()}: {exc}") from None
    if isinstance(data, dict) and set(data) == {"pipe"} and isinstance(data["pipe"], dict):
        data = data["pipe"]
    if not isinstance(data, dict):
        raise ValueError(f"`--pipe {path}`: expected a table of Pipe fields")
    return data


def _pipe(args: argparse.Namespace) -> Pipe:
    """The pipe of the pipe options: the paper's, then the file, then --n-elements / --inertia."""
    import pipeflow as pf

    data = {} if args.pipe is None else _read_pipe_file(args.pipe)
    if args.n_elements is not None:
        data["n_elements"] = args.n_elements
    if args.inertia is not None:
        data["inertia"] = args.inertia
    where = "" if args.pipe is None else f"`--pipe {args.pipe}`: "
    try:
        return pf.Pipe.lin_tsai_1997(**data)
    except (TypeError, ValueError) as exc:  # unknown field names, invalid values
        raise ValueError(f"{where}{exc}") from None


def _check_out(path: Path, suffixes: tuple[str, ...], what: str) -> None:
    """Refuses, before any computation, an output whose suffix or folder cannot work."""
    if path.suffix.lower() not in suffixes:
        raise ValueError(f"`--out {path}`: {what}")
    folder = path.parent
    if not folder.exists():
        raise OSError(errno.ENOENT, os.strerror(errno.ENOENT), str(path))
    if not folder.is_dir():
        raise OSError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(path))


def _run_options(p: argparse.ArgumentParser, q_default: float | None) -> None:
    g = p.add_argument_group("run", "The flow and the control.")
    g.add_argument("--flow-speed", type=_finite_float, default=22.0, metavar="V",
                   help="flow speed v [m/s] (default 22)")
    g.add_argument("--actuator", type=_finite_float, action="append", default=None, metavar="X_OVER_L",
                   help="actuator position x/L, on a node (repeatable; default 0.5 when --q-over-w is given)")
    g.add_argument("--q-over-w", type=_finite_float, default=q_default, metavar="Q",
                   help="weighting parameter Q*/W (omit for an uncontrolled run)" if q_default is None
                   else f"weighting parameter Q*/W (default {q_default:g})")
    g.add_argument("--duration", type=_finite_float, default=0.9, metavar="S",
                   help="simulated time [s] (default 0.9)")


def _control(args: argparse.Namespace) -> Control | None:
    import pipeflow as pf

    if args.q_over_w is None and args.actuator is None:
        return None
    q = 1.0 if args.q_over_w is None else args.q_over_w
    return pf.Control(actuators=args.actuator or [0.5], q_over_w=q)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from pipeflow.paper.reproduce import reproduce, select_figures

    select_figures(args.only)  # unknown names fail before any work
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {str(out)!r} exists and is not a folder")
    report = reproduce(out, only=args.only, fmt=args.fmt, inertia=args.inertia, progress=not args.no_progress)
    print(f"wrote {report} and {report.with_suffix('.html')}")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    import pipeflow as pf

    out = Path(args.out)
    if out.suffix == "":
        out = out.with_name(out.name + ".npz")
        print(f"{_PROG}: note: --out {args.out!r} has no suffix: writing {out}", file=sys.stderr)
    _check_out(out, (".npz",), "a result is an .npz archive: name it *.npz (or give no suffix)")
    args.out = str(out)
    pipe = _pipe(args)
    given = dict(dt=args.dt, initial_tip_displacement=args.initial_tip, scheme=args.scheme,
                 formulation=args.formulation, iterations=args.iterations)
    options = {k: v for k, v in given.items() if v is not None}  # the rest: Simulation's defaults
    result = pf.simulate(pipe, args.flow_speed, args.duration, control=_control(args), **options)
    path = result.save(out)
    tip = result.tip_displacement
    print(f"wrote {path}: {result.n_steps} steps, final tip w = {tip[-1]:.6g} m, max |tip w| = "
          f"{abs(tip).max():.6g} m, cost = {result.cost:.6g}")
    return 0


def _cmd_stability(args: argparse.Namespace) -> int:
    import numpy as np

    import pipeflow as pf

    pipe = _pipe(args)
    fl = pf.flutter(pipe)
    bending = np.sort(pf.modes(pipe, 0.0).bending.frequency)[:4]
    source = "Lin & Tsai (1997) §4" if args.pipe is None else f"{args.pipe} (other fields: Lin & Tsai (1997) §4)"
    print(f"pipe: {source}, {pipe.n_elements} elements, I ({pipe.inertia}) = {pipe.second_moment:.6g} m^4")
    print(f"critical flow speed: {fl.flow_speed:.4f} m/s (dimensionless u = {fl.dimensionless_speed:.4f})")
    print(f"flutter frequency: {fl.frequency:.4f} Hz")
    print("bending frequencies at v = 0: " + ", ".join(f"{f:.4f}" for f in bending) + " Hz")
    return 0


def _cmd_animate(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    import pipeflow as pf
    from pipeflow._io import atomic_path

    if args.fps < 1:
        raise ValueError(f"`--fps` = {args.fps} is invalid: expected an integer >= 1")
    if not args.frame_step > 0:
        raise ValueError(f"`--frame-step` = {args.frame_step!r} is invalid: expected a time > 0 s")
    out = Path(args.out)
    mp4 = FFMpegWriter.isAvailable()
    if out.suffix.lower() == ".mp4" and not mp4:
        raise ValueError(f"`--out {out}`: writing .mp4 needs ffmpeg, which was not found; write a .gif instead")
    _check_out(out, (".gif", ".mp4") if mp4 else (".gif",),
               "expected a .gif" + (" or .mp4" if mp4 else " (or .mp4 where ffmpeg is installed)"))
    pipe = _pipe(args)
    control = pf.Control(actuators=args.actuator or [0.5], q_over_w=args.q_over_w)
    free = pf.simulate(pipe, args.flow_speed, args.duration)
    ctrl = pf.simulate(pipe, args.flow_speed, args.duration, control=control)
    stride = max(1, round(args.frame_step / free.dt))
    frames = np.arange(0, free.t.size, stride)
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2), sharey=True)
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.16, top=0.82, wspace=0.08)  # fixed: no per-frame layout
    lim = 1.1 * max(np.abs(free.tip_displacement).max(), np.abs(ctrl.tip_displacement).max(), 1e-6)
    lines = []
    titles = ("uncontrolled", f"Q*/W = {args.q_over_w:g} (Δt = {free.dt * 1e3:g} ms), "
              f"x/L = {', '.join(f'{a:g}' for a in control.actuators)}")
    for ax, title in zip(axes, titles, strict=True):
        ax.set_xlim(-0.05 * pipe.length, 1.05 * pipe.length)
        ax.set_ylim(-lim, lim)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x [m]")
        ax.axhline(0.0, color="0.8", linewidth=0.6)
        (line,) = ax.plot([], [], "o-", color="C0", markersize=3)
        lines.append(line)
    axes[0].set_ylabel("w [m]")
    stamp = fig.suptitle("")

    def draw(k: int) -> list[Any]:
        for line, res in zip(lines, (free, ctrl), strict=True):
            assert res.displacement is not None  # recorded above
            d = res.displacement[k]
            line.set_data(res.x + d[:, 0], d[:, 1])
        stamp.set_text(f"v = {args.flow_speed:g} m/s, t = {free.t[k]:.3f} s")
        return [*lines, stamp]

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    try:
        with atomic_path(args.out) as tmp:
            writer = FFMpegWriter(fps=args.fps) if out.suffix.lower() == ".mp4" else PillowWriter(fps=args.fps)
            anim.save(tmp, writer=writer, dpi=72)
    finally:
        plt.close(fig)
    print(f"wrote {args.out}: {frames.size} frames")
    return 0


_COMMANDS = {"reproduce": _cmd_reproduce, "simulate": _cmd_simulate, "stability": _cmd_stability,
             "animate": _cmd_animate}


def _error(message: str | BaseException, status: int = 2) -> int:
    one_line = " ".join(str(message).split())
    print(f"{_PROG}: error: {one_line}", file=sys.stderr)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``pipeflow`` command line; returns the exit status (0 success, 2 error, 1 divergence)."""
    import matplotlib

    matplotlib.use("Agg")  # files only, never a window
    try:
        args = _parser().parse_args(None if argv is None else list(argv))
    except _UsageError as exc:
        return _error(exc)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    from pipeflow.errors import DivergenceError, SolverError

    if getattr(args, "out", None) == "":  # Path("") would silently be the current folder
        return _error("`--out` = '' is invalid: expected " + ("a folder" if args.command == "reproduce" else
                                                              "a file name"))
    try:
        return _COMMANDS[args.command](args)
    except (DivergenceError, SolverError) as exc:
        return _error(exc, status=1)
    except (ValueError, TypeError, OSError) as exc:
        text = str(exc)
        if isinstance(exc, OSError) and exc.strerror:
            target = exc.filename or getattr(args, "out", None)  # the file that failed, else --out
            text = f"cannot write {target!s}: {exc.strerror}"
        return _error(text or type(exc).__name__)
    except KeyboardInterrupt:
        return _error("interrupted", status=130)


if __name__ == "__main__":
    raise SystemExit(main())
