"""Sphinx configuration of dropsim's documentation.

Build with ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (the README's
command). The key and CLI references are generated from the code by the local extensions in
``docs/_ext`` and the example scripts in ``docs/examples`` are run at every build, so that no
reference and no example can drift from the code.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

import dropsim  # noqa: E402

project = "dropsim"
author = "the dropsim developers"
copyright = "the dropsim developers"
release = dropsim.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "dropsim_docs",
]

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 4
myst_dmath_double_inline = True

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "_generated", "examples", "_ext"]

nitpicky = True
# Types named in numpydoc docstrings that are not cross-referenceable targets.
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|pandas|pd|pyarrow|pa|matplotlib|typer|click)\..*"),
    (r"py:.*", r"(ndarray|array_like|ArrayLike|NDArray|FloatArray|DataFrame|Figure|Axes|Path)"),
]

numpydoc_show_class_members = False
numpydoc_xref_param_type = False
autodoc_typehints = "none"
autodoc_member_order = "bysource"

html_theme = "pydata_sphinx_theme"
html_title = f"dropsim {release}"
html_theme_options = {
    "navigation_depth": 3,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path: list[str] = []
html_show_sourcelink = False
