"""Sphinx configuration of the geardyn documentation.

Build (from the repository root): ``sphinx-build -W --keep-going -b html docs docs/_build/html``.
Every page with code is a MyST-Markdown notebook executed at each build, so every example
runs against the current API; the study-file reference is rendered from the schema the
validator uses (``docs/_ext/studyschema.py``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
# The kernels of the notebooks import the geardyn being documented: this checkout first (it
# may not be the one installed), for autodoc too.
ROOT = str(DOCS.parent)
sys.path.insert(0, ROOT)
os.environ["PYTHONPATH"] = os.pathsep.join(
    [ROOT] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
os.environ.setdefault("MPLBACKEND", "Agg")

import geardyn  # noqa: E402

project = "geardyn"
author = "geardyn developers"
copyright = "2026, geardyn developers"  # noqa: A001
release = version = geardyn.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "myst_nb",
    "studyschema",
]

exclude_patterns = ["_build", "**.ipynb_checkpoints", "jupyter_execute"]
templates_path = ["_templates"]
html_static_path = ["_static"]

# -- MyST and notebook execution --------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = "force"          # every notebook runs at every build
nb_execution_raise_on_error = True   # a failing cell fails the build
nb_execution_timeout = 600           # seconds per cell
nb_execution_in_temp = True          # files a tutorial writes go to a temporary folder
nb_execution_show_tb = True
nb_merge_streams = True

# -- API reference ----------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"           # numpydoc Parameters sections carry the types
autodoc_member_order = "bysource"
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
napoleon_use_ivar = True

intersphinx_mapping = {}             # no network at build time

# -- HTML -------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"geardyn {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_context = {"default_mode": "light"}
