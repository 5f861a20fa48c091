"""Writes the API reference pages (``docs/api/*.rst``) at the start of every build.

One page per topic: every name in ``pipeflow.__all__`` goes to the page of the module that
defines it (``TOPICS`` gives the pages their titles and order; a module not listed gets a page
of its own, titled by the first sentence of its docstring), and every module in ``conf.API_MODULES`` gets a page of its
public names (its ``__all__``). Nothing is listed by hand, so a new public object or module is
documented, and its docstring validated by numpydoc, as soon as it is exported.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx

#: page name -> (title, defining modules, introduction)
TOPICS: dict[str, tuple[str, tuple[str, ...], str]] = {
    "model": ("Pipe and control", ("pipeflow.model",), "The pipe's data and the control law's settings."),
    "simulation": (
        "Simulations",
        ("pipeflow.simulation",),
        "One run of the non-linear model: its spec, the driver and the step-by-step interface.",
    ),
    "results": ("Results", ("pipeflow.results",), "What a run returns, its counters and diagnostics."),
    "linear": (
        "Linear analysis",
        ("pipeflow.linear",),
        "Eigenvalues, modes, flutter and stability boundaries of the linearised pipe, and the "
        "closed-loop map of a control setting.",
    ),
    "control": (
        "Control design",
        ("pipeflow.statespace", "pipeflow.design"),
        "The linear plant in state-space form, discrete LQR and actuator placement.",
    ),
    "sweeps": ("Sweeps and grids", ("pipeflow.sweep", "pipeflow._store"), "Many runs at once, in Rust or on an executor."),
    "convergence": ("Convergence", ("pipeflow.convergence",), "Is a mesh and a time step fine enough?"),
    "spectral": ("Base excitation and spectra", ("pipeflow.spectral",), "Random base acceleration and Welch spectra."),
    "errors": ("Errors and warnings", ("pipeflow.errors", "pipeflow._core"), "What pipeflow raises and warns."),
}


def _untitled(modname: str) -> tuple[str, tuple[str, ...], str]:
    """A module not in TOPICS: titled by the first line of its docstring (or its name)."""
    doc = (importlib.import_module(modname).__doc__ or "").strip()
    first = doc.split("\n\n", 1)[0].replace("\n", " ").strip().rstrip(".")
    return (first or modname, (modname,), f"Defined in ``{modname}``.")


def _module_all(modname: str) -> list[str]:
    """The classes and functions a module exports (its ``__all__``), defined there."""
    module = importlib.import_module(modname)
    return [
        n
        for n in getattr(module, "__all__", [])
        if (inspect.isclass(getattr(module, n)) or inspect.isfunction(getattr(module, n)))
        and getattr(getattr(module, n), "__module__", None) == modname
    ]


def _directive(obj: Any) -> str:
    if inspect.isclass(obj):
        return "autoexception" if issubclass(obj, BaseException) else "autoclass"
    return "autofunction"


def _entry(obj: Any, path: str) -> list[str]:
    """The directive of one object. A dataclass documents its fields once, in its
    docstring's Attributes section: autodoc would list each again as a bare attribute
    below it, so they are excluded from its members."""
    lines = [f".. {_directive(obj)}:: {path}"]
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        names = [f.name for f in dataclasses.fields(obj)]
        if names:
            lines.append(f"   :exclude-members: {', '.join(names)}")
    return [*lines, ""]


def _title(text: str, char: str = "=") -> str:
    return f"{text}\n{char * len(text)}\n"


def write_pages(app: Sphinx) -> None:
    import pipeflow

    out = Path(app.srcdir) / "api"
    out.mkdir(exist_ok=True)
    by_page: dict[str, list[str]] = {}
    module_page = {m: page for page, (_, mods, _) in TOPICS.items() for m in mods}
    for name in pipeflow.__all__:
        obj = getattr(pipeflow, name)
        if not (inspect.isclass(obj) or callable(obj)):
            continue  # __version__
        module = getattr(obj, "__module__", "pipeflow")
        by_page.setdefault(module_page.get(module, module), []).append(name)

    pages: list[str] = []
    for page in [*TOPICS, *sorted(set(by_page) - set(TOPICS))]:
        names = by_page.get(page)
        if not names:
            continue
        title, _, intro = TOPICS.get(page) or _untitled(page)
        lines = [_title(title), intro, "", ".. currentmodule:: pipeflow", ""]
        for name in names:
            obj = getattr(pipeflow, name)
            lines += _entry(obj, f"pipeflow.{name}")
        # the rest of each module's own __all__ (classes and functions), under the module's path
        for modname in TOPICS.get(page, (None, (page,), None))[1]:
            if any(part.startswith("_") for part in modname.split(".")):
                continue  # a private module: only what pipeflow re-exports is public
            extra = [n for n in _module_all(modname) if n not in pipeflow.__all__]
            if extra:
                lines += [_title(f"Also in ``{modname}``", "-"), f".. currentmodule:: {modname}", ""]
                module = importlib.import_module(modname)
                lines += [line for n in extra for line in _entry(getattr(module, n), f"{modname}.{n}")]
        _write(out / f"{page.replace('.', '_')}.rst", "\n".join(lines))
        pages.append(page.replace(".", "_"))

    for modname in app.config.api_modules:
        module = importlib.import_module(modname)
        title = _untitled(modname)[0]
        title = f"``{modname}``" if title == modname else f"{title} (``{modname}``)"
        lines = [_title(title), f".. automodule:: {modname}", "   :no-members:", "",
                 f".. currentmodule:: {modname}", ""]
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if inspect.isclass(obj) or inspect.isfunction(obj):
                lines += _entry(obj, f"{modname}.{name}")
        _write(out / f"{modname.replace('.', '_')}.rst", "\n".join(lines))
        pages.append(modname.replace(".", "_"))

    index = [
        _title("API reference"),
        "The topic pages document what ``import pipeflow as pf`` exports, as ``pf.X`` whichever "
        "module defines it, and then the rest of each module's own exports under the module's path. "
        "The plotting functions and the analysis helpers have pages of their own "
        "(``pipeflow.plots``, ``pipeflow.analysis``). The compiled core ``pipeflow._core`` is private.",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
        *[f"   {p}" for p in pages],
        "",
    ]
    _write(out / "index.rst", "\n".join(index))


def _write(path: Path, text: str) -> None:
    # Rewrite only on change, so that Sphinx's incremental build stays incremental.
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_config_value("api_modules", [], "env")
    app.connect("builder-inited", write_pages)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
