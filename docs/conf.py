"""Sphinx configuration of the rpms documentation.

Build (warnings are errors)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

The pages are Markdown (MyST); the API reference is generated from the
numpydoc docstrings of the installed package, so ``import rpms`` must work.
"""

from __future__ import annotations

import importlib
import os
import sys

import rpms

project = "rpms"
author = "the rpms authors"
copyright = "the rpms authors, MIT licence"
release = rpms.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]

# MyST: the Markdown pages stay Markdown; $...$ and amsmath environments for
# equations, anchors on headings to level 3 for links such as model.md#...
myst_enable_extensions = ["dollarmath", "amsmath", "deflist", "colon_fence"]
myst_heading_anchors = 3

# autodoc + numpydoc: one entry per public name, documented where the stage
# package exports it (rpms.roads.Road, not rpms.roads.road.Road).
# The API pages ask for inherited members too (the vehicles share a linear
# base), except those of tuples and exceptions (count, index, ...).
autodoc_default_options = {"member-order": "groupwise"}
autodoc_typehints = "none"  # the numpydoc Parameters sections give the types
autodoc_preserve_defaults = True
autosummary_generate = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "furo"
html_title = f"rpms {release}"
html_static_path: list[str] = []

PUBLIC_NAMES = "<!-- public names -->"


def public_names(app, docname, source):
    """Replace the marker line of an API page by an autosummary table of
    every class and function in the page's package ``__all__``, and a table
    of its constants, so that neither can drift from the package."""
    if not docname.startswith("api/") or PUBLIC_NAMES not in source[0]:
        return
    module = importlib.import_module(f"rpms.{docname.split('/', 1)[1]}")
    names = sorted((n for n in module.__all__ if not n.startswith("_")), key=str.lower)
    values = {n: getattr(module, n) for n in names}
    code = [n for n in names if callable(values[n])]
    data = [n for n in names if not callable(values[n])]
    text = "```{eval-rst}\n.. currentmodule:: %s\n\n.. autosummary::\n\n%s\n```\n" % (
        module.__name__, "\n".join(f"   {n}" for n in code))
    if data:
        rows = []
        for n in data:
            v = repr(values[n])
            v = v if len(v) <= 70 else f"{type(values[n]).__name__} of {len(values[n])}" if hasattr(values[n], "__len__") else v[:67] + "..."
            rows.append(f"| `{n}` | `{v}` |")
        text += "\n| constant | value |\n|---|---|\n" + "\n".join(rows) + "\n"
    source[0] = source[0].replace(PUBLIC_NAMES, text)


def setup(app):
    app.connect("source-read", public_names)


# Figures are made headless.
os.environ.setdefault("MPLBACKEND", "Agg")
sys.dont_write_bytecode = True
