"""Sphinx configuration of the uvms documentation site.

Build it with ``python -m sphinx -W --keep-going -b html docs docs/_build/html``
(CONTRIBUTING.md).  Sphinx with numpydoc, because the docstrings are numpydoc
already and ``tests/test_docstrings.py`` validates them with numpydoc's own
checker; MyST-NB, so that the guide stays the Markdown pages under ``docs/``
and the tutorials stay notebooks; the PyData theme, maintained by the
community whose libraries (NumPy, SciPy, pandas) researchers already read.
"""

from __future__ import annotations

import uvms

project = "uvms"
author = "the uvms developers"
copyright = "2026, the uvms developers"
release = uvms.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_nb",
]

# The guide is the Markdown pages, the tutorials are notebooks.
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "jupyter_execute"]

# Notebooks are not executed here: CI runs them first with nbmake, in the venv that
# installed the wheel, and writes their outputs into the throw-away clone
# (.ci/run).  A local build shows them as written unless they were executed.
nb_execution_mode = "off"
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# Every cross-reference must resolve: a broken reference fails the build (-W).
nitpicky = True
# Except references to other projects: their inventories would need the network (no
# intersphinx here), so they render as plain names.
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|pandas|scipy|sympy|numba|matplotlib|dask|os|sys|tomllib|pathlib)(\..*)?"),
]

autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc sections give every type, in words a reader knows
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "pydata_sphinx_theme"
html_title = f"uvms {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_static_path: list[str] = []
