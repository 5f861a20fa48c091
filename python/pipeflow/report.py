"""``pipeflow reproduce``: regenerate the figures of Lin & Tsai (1997) §4 and report on its claims.

:func:`reproduce` runs the figure functions of :mod:`pipeflow.paper`, saves
each figure, and writes ``report.md`` and ``report.html`` next to them.
Every file is written atomically (a temporary file in the same folder,
then a rename), so an interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import html
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from pipeflow import paper
from pipeflow._io import atomic_path, atomic_write_text
from pipeflow._progress import progress as _progress
from pipeflow.analysis import bifurcation
from pipeflow.linear import flutter, modes
from pipeflow.model import Pipe

__all__ = ["FORMATS", "reproduce", "select_figures"]

#: Flow speeds [m/s] of the bifurcation diagram (beyond the paper), all above v_cr.
BIFURCATION_SPEEDS = (21.8, 22.0, 22.5, 23.0, 24.0)
#: Its run length [s] and corrector passes (converged steps: amplitudes independent of Δt).
BIFURCATION_DURATION = 10.0
BIFURCATION_ITERATIONS = 20

#: Figure file formats accepted by :func:`reproduce`.
FORMATS = ("png", "pdf", "svg")
_INERTIAS = ("exact", "thin_wall")


def select_figures(only: Any = None) -> list[str]:
    """The figure names to run: all of :data:`pipeflow.paper.FIGURES`, or those in `only`.

    `only` is None, a comma-separated string (``"fig2,fig6"``) or a sequence
    of names. Raises ``ValueError`` naming an unknown figure.
    """
    if only is None:
        return list(paper.FIGURES)
    names = [s.strip() for s in only.split(",")] if isinstance(only, str) else [str(s).strip() for s in only]
    names = [n for n in names if n]
    if not names:
        raise ValueError("`only` is empty: expected figure names such as fig2,fig6")
    unknown = [n for n in names if n not in paper.FIGURES]
    if unknown:
        raise ValueError(f"`only`: unknown figure {', '.join(unknown)}; expected names among {', '.join(paper.FIGURES)}")
    return list(dict.fromkeys(names))


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (float, np.floating)):
        return "NaN" if math.isnan(v) else f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _stability_rows() -> list[tuple[str, float, float, float, list[float]]]:
    rows = []
    for inertia in _INERTIAS:
        pipe = Pipe.lin_tsai_1997(inertia=inertia)
        fl = flutter(pipe)
        bending = np.sort(modes(pipe, 0.0).bending.frequency)[:3]
        rows.append((inertia, pipe.second_moment, fl.flow_speed, fl.frequency, [float(f) for f in bending]))
    return rows


def _cost_table(pipe: Pipe, results: dict[str, paper.FigureResult]) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    if "fig2" in results:
        c22 = results["fig2"].data["cost"]
    else:
        c22 = paper.cost_sweep(pipe, paper.FLOW_SPEED)["cost"]
    if "fig3" in results:
        s18 = results["fig3"].data
    else:
        s18 = paper.cost_sweep(pipe, paper.FLOW_SPEED_STABLE)
    return np.asarray(paper.LOCATIONS), c22, s18["cost"], s18.get("diverged", {})


def _assumptions() -> list[str]:
    return [
        f"Initial disturbance (Figs 2–9): the non-linear static shape at v = 0 under a transverse tip force giving "
        f"tip w = {paper.INITIAL_TIP:g} m, released at rest (the paper gives no disturbance).",
        f"Base excitation (Figs 10–13): white Gaussian acceleration, standard deviation {paper.BASE_STD:g} m/s², "
        f"seed {paper.BASE_SEED} (numpy default_rng), one sample per step; the pipe starts straight and at rest "
        f"(the paper gives no level). Figs 10–12 use the paper's {paper.DURATION:g} s; the spectra of Fig 13 use a "
        f"{paper.SPECTRUM_DURATION:g} s record (Welch, 2048-sample Hann segments, 16384-point FFT).",
        "Cost scale: J of eq. (15) carries the units of Q* and W; the paper gives only Q*/W, so W = 1 "
        "(Q* = Q*/W). Absolute costs are therefore not comparable to the paper's axis, only their variation.",
        f"Fluid terms under large rotation: the \"{paper.FORMULATION}\" formulation ((A6) with its boundary terms, "
        "fictitious load (A7) lagged), one solve per step.",
        f"Δt with Q*/W: the controlled response depends on Δt at a fixed Q*/W (the law (21) contains K̂⁻¹); every "
        f"Q*/W here is at Δt = {paper.DT * 1e3:g} ms, as in the paper.",
        f"Figs 4–5: ten instants of the last full cycle of a {paper.LIMIT_CYCLE_DURATION:g} s uncontrolled run at "
        f"{paper.FLOW_SPEED:g} m/s; the direction is the sign of the tip velocity.",
        "Fig 8 adds Q*/W = 6 (discussed in the text) to the caption's 1, 2, 4, 5.",
    ]


def _claims(results: dict[str, paper.FigureResult]) -> list[tuple[str, paper.Claim]]:
    return [(name, c) for name, r in results.items() for c in r.claims]


def _bifurcation_section(bif: dict, file: str | None) -> list[str]:
    if not bif:
        return []
    first = next(iter(bif.values()))
    out = [
        "",
        "## Beyond the paper: the post-critical bifurcation",
        "",
        f"Uncontrolled limit cycles ({BIFURCATION_DURATION:g} s runs, Δt = {paper.DT * 1e3:g} ms, "
        f"{BIFURCATION_ITERATIONS} corrector passes per step, amplitude = max |tip w| over the last second), "
        f"for both formulations of the fluid terms under large rotation. Linear critical speed "
        f"v_cr = {first.critical_speed:.3f} m/s.",
        "",
        "| v [m/s] | " + " | ".join(f"{f}: amplitude [m] | {f}: frequency [Hz]" for f in bif) + " |",
        "|---|" + "---|---|" * len(bif),
    ]
    for i, v in enumerate(first.flow_speed):
        out.append(f"| {v:g} | " + " | ".join(f"{b.amplitude[i]:.4f} | {b.frequency[i]:.2f}" for b in bif.values()) + " |")
    out.append("")
    for f, b in bif.items():
        hopf = b.r_squared > 0.99 and abs(b.onset - b.critical_speed) < 0.2
        out.append(f"- {f}: amplitude² = {b.slope:.4g}·(v − v_cr) + {b.intercept:.3g} m² (R² = {b.r_squared:.4f}), "
                   f"zero at {b.onset:.3f} m/s: {'close to linear, a supercritical Hopf bifurcation' if hopf else 'not linear'}.")
    if file:
        out += ["", f"![bifurcation]({file})"]
    return out


def _markdown(pipe: Pipe, names: list[str], results: dict[str, paper.FigureResult], files: dict[str, str],
              stab: list, table: tuple, fmt: str, elapsed: float, failures: dict[str, str],
              bif: dict | None = None) -> str:
    from pipeflow import __version__

    loc, c22, c18, _ = table
    out = [
        "# Lin & Tsai (1997), §4 — reproduced with pipeflow",
        "",
        f"pipeflow {__version__}; area moment of inertia: **{pipe.inertia}**; figures: {', '.join(names)}; "
        f"wall time {elapsed:.1f} s.",
        "",
        "## Pipe data (paper §4)",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| Young's modulus E | {pipe.youngs_modulus:.5g} Pa |",
        f"| length L | {pipe.length:.5g} m |",
        f"| outer diameter D | {pipe.outer_diameter:.5g} m |",
        f"| wall thickness | {pipe.wall_thickness:.5g} m |",
        f"| pipe density | {pipe.pipe_density:.5g} kg/m³ |",
        f"| fluid density | {pipe.fluid_density:.5g} kg/m³ |",
        f"| elements | {pipe.n_elements} |",
        f"| I ({pipe.inertia}) | {pipe.second_moment:.5g} m⁴ |",
        f"| μp, μf | {pipe.pipe_mass_per_length:.5g}, {pipe.fluid_mass_per_length:.5g} kg/m |",
        f"| mass ratio β | {pipe.mass_ratio:.4f} |",
        "",
        "## Critical flow speed (linear stability)",
        "",
        "The paper gives 21.2 m/s.",
        "",
        "| I | I [m⁴] | critical speed [m/s] | flutter frequency [Hz] | v = 0 bending frequencies [Hz] |",
        "|---|---|---|---|---|",
    ]
    for inertia, second, v, f, bend in stab:
        out.append(f"| {inertia} | {second:.5g} | {v:.3f} | {f:.3f} | {', '.join(f'{b:.3f}' for b in bend)} |")
    out += [
        "",
        f"## Control cost versus actuator location (Figs 2–3; Q*/W = 1, Δt = {paper.DT * 1e3:g} ms, "
        f"{paper.DURATION:g} s)",
        "",
        f"| x/L | cost at {paper.FLOW_SPEED:g} m/s | cost at {paper.FLOW_SPEED_STABLE:g} m/s |",
        "|---|---|---|",
    ]
    for x, a, b in zip(loc, c22, c18, strict=True):
        out.append(f"| {x:.1f} | {_fmt(a) if math.isfinite(a) else 'diverged'} | "
                   f"{_fmt(b) if math.isfinite(b) else 'diverged'} |")
    if np.isfinite(c18).any() and np.isfinite(c22).any():
        out += ["", f"Cheapest location: x/L = {loc[np.nanargmin(c22)]:.1f} at {paper.FLOW_SPEED:g} m/s, "
                f"x/L = {loc[np.nanargmin(c18)]:.1f} at {paper.FLOW_SPEED_STABLE:g} m/s (claim (a) is made for "
                f"{paper.FLOW_SPEED:g} m/s only)."]
    claims = _claims(results)
    n_ok = sum(c.reproduced for _, c in claims)
    out += ["", f"## Claims of §4 ({n_ok} of {len(claims)} reproduced)", ""]
    for name, c in claims:
        mark = "**reproduced**" if c.reproduced else "**NOT reproduced**"
        out.append(f"- ({c.id}) {mark} — {c.text} [{name}]")
        out.append("  - " + "; ".join(f"{k} = {_fmt(v)}" for k, v in c.numbers.items()))
    missing = [n for n in paper.FIGURES if n not in names]
    if missing:
        out += ["", f"Figures not run (their claims are not checked): {', '.join(missing)}."]
    if failures:
        out += ["", "## Failed figures", ""] + [f"- {k}: {v}" for k, v in failures.items()]
    diverged = {n: r.data.get("diverged") for n, r in results.items() if r.data.get("diverged")}
    out += ["", "## Diverged cases", ""]
    out += [f"- {n}: {d}" for n, d in diverged.items()] if diverged else ["None."]
    out += _bifurcation_section(bif or {}, files.get("bifurcation"))
    out += ["", "## Assumptions where the paper is silent", ""] + [f"- {a}" for a in _assumptions()]
    out += ["", "## Figures", ""]
    for name in names:
        if name in files:
            title = (paper.FIGURES[name].__doc__ or name).strip().splitlines()[0]
            if fmt == "pdf":
                out += [f"- [{name}]({files[name]}): {title}"]
            else:
                out += [f"### {name}", "", title, "", f"![{name}]({files[name]})", ""]
    return "\n".join(out) + "\n"


def _inline(text: str) -> str:
    """Markdown ``**bold**`` to HTML (after escaping)."""
    parts = html.escape(text).split("**")
    return "".join(f"<b>{p}</b>" if i % 2 else p for i, p in enumerate(parts))


def _html(md: str, files: dict[str, str], fmt: str) -> str:
    """A small Markdown-to-HTML conversion sufficient for the report written above."""
    body, in_list, in_table = [], False, False
    for line in md.splitlines():
        if in_table and not line.startswith("|"):
            body.append("</table>")
            in_table = False
        if in_list and not line.startswith(("- ", "  - ")):
            body.append("</ul>")
            in_list = False
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{_inline(line[level:].strip())}</h{level}>")
        elif line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if set("".join(cells)) <= set("-"):
                continue
            if not in_table:
                body.append("<table>")
                in_table = True
                body.append("<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in cells) + "</tr>")
            else:
                body.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
        elif line.startswith("!["):
            name = line[2:line.index("]")]
            src = html.escape(files[name])
            body.append(f'<p><img src="{src}" alt="{html.escape(name)}" style="max-width:100%"></p>')
        elif line.startswith("- [") and fmt == "pdf":
            name = line[3:line.index("]")]
            src = html.escape(files[name])
            body.append(f'<p><a href="{src}">{html.escape(name)}</a><br>'
                        f'<embed src="{src}" type="application/pdf" width="640" height="460"></p>')
        elif line.startswith(("- ", "  - ")):
            if not in_list:
                body.append("<ul>")
                in_list = True
            sub = line.startswith("  - ")
            text = _inline(line[4:] if sub else line[2:])
            body.append(f'<li style="margin-left:{2 if sub else 0}em">{text}</li>')
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if in_table:
        body.append("</table>")
    if in_list:
        body.append("</ul>")
    style = ("body{font-family:sans-serif;max-width:60em;margin:auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #999;padding:2px 6px}")
    return ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>pipeflow: Lin &amp; Tsai (1997) reproduced"
            f"</title><style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def reproduce(
    out_dir: str | os.PathLike[str] = "pipeflow-paper",
    only: Any = None,
    fmt: str = "png",
    inertia: str = "exact",
    progress: bool = True,
    extras: bool | None = None,
) -> Path:
    """Regenerate the figures of Lin & Tsai (1997) §4 and write a report.

    Parameters
    ----------
    out_dir : path, default "pipeflow-paper"
        Output folder, created if missing. It receives ``figN.<fmt>``,
        ``report.md`` and ``report.html``.
    only : str or sequence of str, optional
        Figures to run, e.g. ``"fig2,fig6"`` (default: all of
        :data:`pipeflow.paper.FIGURES`).
    fmt : {"png", "pdf", "svg"}
        Figure file format.
    inertia : {"exact", "thin_wall"}
        Area moment of inertia of the pipe used for every figure. The
        critical speeds of both are always reported.
    progress : bool, default True
        Show a progress bar on standard error.
    extras : bool, optional
        Also compute what goes beyond the paper (the bifurcation diagram of the limit
        cycle for both formulations). Default: only when all figures are run.

    Returns
    -------
    pathlib.Path
        The path of ``report.md``.

    Raises
    ------
    ValueError
        Unknown figure, format or inertia.
    OSError
        The output folder cannot be created or written.
    """
    names = select_figures(only)
    if fmt not in FORMATS:
        raise ValueError(f"`fmt` = {fmt!r} is invalid: expected one of {', '.join(FORMATS)}")
    if inertia not in _INERTIAS:
        raise ValueError(f"`inertia` = {inertia!r} is invalid: expected \"exact\" or \"thin_wall\"")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pipe = Pipe.lin_tsai_1997(inertia=inertia)
    start = time.perf_counter()
    results: dict[str, paper.FigureResult] = {}
    files: dict[str, str] = {}
    failures: dict[str, str] = {}
    bar = _progress(names, desc="pipeflow reproduce", enabled=progress)
    for name in bar:
        bar.set_postfix_str(name)
        try:
            res = paper.FIGURES[name](pipe)
        except Exception as exc:  # noqa: BLE001 -- one failing figure must not abort the others
            failures[name] = f"{type(exc).__name__}: {exc}"
            continue
        results[name] = res
        target = out / f"{name}.{fmt}"
        try:
            with atomic_path(target) as tmp:
                res.figure.savefig(tmp, format=fmt, dpi=120)
        finally:
            plt.close(res.figure)
        files[name] = target.name
    bif = {}
    if extras if extras is not None else only is None:
        for form in ("paper", "consistent"):
            bif[form] = bifurcation(pipe, BIFURCATION_SPEEDS, duration=BIFURCATION_DURATION, formulation=form,
                                    iterations=BIFURCATION_ITERATIONS)
        fig, ax = plt.subplots()
        for form, b in bif.items():
            b.plot(ax=ax, label=f"{form} formulation", marker="o")
        ax.axvline(next(iter(bif.values())).critical_speed, color="0.5", lw=0.8, ls="--")
        ax.set_title("Limit-cycle amplitude above the critical speed (uncontrolled)")
        ax.legend()
        target = out / f"bifurcation.{fmt}"
        try:
            with atomic_path(target) as tmp:
                fig.savefig(tmp, format=fmt, dpi=120)
        finally:
            plt.close(fig)
        files["bifurcation"] = target.name
    stab = _stability_rows()
    table = _cost_table(pipe, results)
    elapsed = time.perf_counter() - start
    md = _markdown(pipe, names, results, files, stab, table, fmt, elapsed, failures, bif)
    report = out / "report.md"
    atomic_write_text(report, md)
    atomic_write_text(out / "report.html", _html(md, files, fmt))
    return report
