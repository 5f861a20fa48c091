"""Sphinx configuration of the pipeflow docs site.

Build (warnings are errors; the tutorial notebook is executed)::

    pip install ".[docs]"
    sphinx-build -W --keep-going -b html docs docs/_build/html

The API reference is generated at build time from ``pipeflow.__all__`` and the public
submodules listed in ``api_modules`` (one page per defining module), so a new public object
appears once it is exported; numpydoc validates the docstring of every documented object.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pipeflow

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))  # docs/_ext
# the executed pages' kernel reads its configuration from docs/_ipython (see the file there)
os.environ["IPYTHONDIR"] = str(HERE / "_ipython")

project = "pipeflow"
author = "The pipeflow developers"
copyright = "2026, The pipeflow developers"
release = pipeflow.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_nb",
    "_ext.api_pages",
    "_ext.plain_text",
]

exclude_patterns = ["_build", "jupyter_execute", "examples/README.md", "**.ipynb_checkpoints", "_ipython"]
html_theme = "furo"
html_static_path = ["_static"]
html_css_files = ["tables.css"]  # wide tables wrap in their cells (the theory page's map)
html_title = f"pipeflow {release}"
nitpicky = False

# -- autodoc / numpydoc ---------------------------------------------------------------
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
# Every documented object is validated (GL08: each has a docstring; PR01/PR02: every parameter
# documented and none made up; RT01: a Returns section; ...). Left out are matters of taste
# rather than of a reader missing something: a See Also and an Examples section on every object
# (the tutorial is the examples), an extended summary, summaries that start with a verb (the
# package's summaries say what an object *is*) or fit on one line, the position of the closing
# quotes, and a full stop after every parameter and return description. A summary or a
# description may start with the symbol it defines ("μp = ρp A [kg/m].", "u = v L √(μf/EI).",
# "max |μ| ..."), which has no capital: SS02, PR08 and RT04 are left out for that.
numpydoc_validation_checks = {
    "all", "SA01", "EX01", "ES01", "SS05", "SS06", "GL02", "RT02", "PR09", "RT05", "SS02", "PR08", "RT04",
}
# A value class (a dataclass) documents its fields, which are its constructor's parameters,
# once, as Attributes: that section stands for the Parameters section PR01 asks for.
numpydoc_validation_overrides = {"PR01": [r"\n\s*Attributes\n\s*-{10}"]}
numpydoc_validation_exclude = {
    r"\.__init__$",  # documented on the class (numpydoc convention)
    r"\.__new__$",
    r"\.__post_init__$",
}

# -- myst-nb: execute the tutorial at build time --------------------------------------
nb_execution_mode = "force"
nb_execution_timeout = 300
nb_execution_raise_on_error = True  # a failing cell fails the build
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3

intersphinx_mapping = {
    "python": ("https://docs.python.org/3", None),
}
# The build must work offline (CI has no network beyond the package index): no inventories.
intersphinx_mapping = {} if os.environ.get("PIPEFLOW_DOCS_ONLINE") != "1" else intersphinx_mapping

# Modules whose public objects are documented beside ``pipeflow.__all__`` (one page each).
api_modules = ["pipeflow.analysis", "pipeflow.plots"]

