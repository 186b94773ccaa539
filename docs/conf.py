"""Sphinx configuration of armangle's documentation: the guide (Markdown, through
myst-parser), the examples gallery (sphinx-gallery over examples/) and the API reference
(docs/api, built from the docstrings).

Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
# The installed package (pip install -e ".[test]" builds its native core), else the checkout's
# src/ where a development build has put armangle/_core*.so (cpp/README.md).
try:
    import armangle
except ImportError:
    sys.path.insert(0, str(HERE.parent / "src"))
    import armangle

project = "armangle"
author = "armangle contributors"
copyright = "armangle contributors, MIT license"
release = version = armangle.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
    "armangle_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_ext", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "auto_examples/*.zip", "auto_examples/*.json", "auto_examples/*.md5",
                    "auto_examples/*.codeobj.json"]

# Markdown: ::: fences for directives, $...$ math, and anchors for every heading down to
# level 3, so that pages link to each other's sections as [text](page.md#section).
myst_enable_extensions = ["colon_fence", "dollarmath", "attrs_inline"]
myst_heading_anchors = 3

# Google-style docstrings (Args:, Returns:, Raises:, Attributes:). Attributes become
# :ivar: fields of the class, so a NamedTuple's or dataclass's fields are described once.
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
napoleon_attr_annotations = False

# |delta_q| is the docstrings' name of the objective, the norm of the vector part of the base
# attitude's error quaternion; it renders as math, and reads as text in help().
rst_prolog = r"""
.. |delta_q| replace:: :math:`|\delta q|`
"""

autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
autodoc_default_options = {"members": True}

# The examples gallery: every examples/*.py run once per build (headless matplotlib), its
# printed output and figures shown under its code (the files the scripts write themselves go
# to _build/examples-out: armangle_docs.example_argv). ARMANGLE_DOCS_GALLERY=0 skips running them.
sphinx_gallery_conf = {
    "examples_dirs": str(HERE.parent / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/[^_][^/]*\.py$",
    "plot_gallery": os.environ.get("ARMANGLE_DOCS_GALLERY", "1") != "0",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "reset_argv": "armangle_docs.example_argv",
}

html_theme = "alabaster"
html_title = f"armangle {release}"
html_static_path: list[str] = []
html_theme_options = {
    "description": "Exact arm-angle IK of 7-DOF SRS arms",
    "fixed_sidebar": True,
    "sidebar_width": "240px",
    "page_width": "1100px",
}
html_sidebars = {"**": ["about.html", "navigation.html", "relations.html", "searchbox.html"]}
# The docs are offline: no intersphinx, and numpy/CasADi types in signatures stay text.
nitpicky = False
