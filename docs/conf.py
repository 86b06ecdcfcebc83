"""Sphinx configuration: the API reference from the numpydoc docstrings and the user guide.

Build with ``make docs`` (warnings are errors).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import resvib  # noqa: E402

project = "resvib"
author = "the resvib developers"
release = version = resvib.__version__
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
master_doc = "index"
exclude_patterns = ["_build"]
autosummary_generate = True
autosummary_ignore_module_all = True  # a module documents what it defines, not re-exports
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False,
                           "ignore-module-all": True}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_validation_checks: set[str] = set()
myst_heading_anchors = 3
html_theme = "alabaster"
html_title = f"resvib {release}"
suppress_warnings = ["myst.header"]
nitpicky = False


def _plain_text(app, what, name, obj, options, lines) -> None:
    """The docstrings write |x| for magnitudes and [*,0,2t1h,2] for profiles: plain text
    for readers of ``help()``, escaped here so reStructuredText reads neither as markup."""
    import re

    for i, line in enumerate(lines):
        stripped = line.lstrip()
        row = stripped.rstrip()
        if row.startswith(("+-", "+=")) or (len(row) > 1 and row[0] == row[-1] == "|"):
            continue  # a grid table's border or row
        line = line.replace("|", r"\|")
        line = re.sub(r"(?<=[\[,(])\*|\*(?=[,\]])", r"\\*", line)
        lines[i] = line


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _plain_text, priority=100)
