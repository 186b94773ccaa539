"""Sphinx configuration of armangle's API reference (built from the docstrings).

Build: ``sphinx-build -W --keep-going -b html docs/api docs/_build/html``.
"""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))

import armangle  # noqa: E402
from docutils import nodes  # noqa: E402
from sphinx.util.docutils import SphinxDirective  # noqa: E402

#: The documented modules in the order of the package's layers (one page each).
MODULES = [f"armangle.{m}" for m in (
    "configurations", "exceptions", "intervals", "dh", "motion", "core_args", "validation", "robots", "arm_plane", "kinematics", "feasible",
    "limit_avoidance", "nearest", "band", "path_graph", "urdf_chain", "urdf", "presets", "native", "dynamics",
    "disturbance", "objective", "path_costs", "path_local", "chebyshev_poly", "chebyshev", "search", "baseline", "disturbance_search", "compiled_search", "attitude_search", "joint_objectives", "solver",
    "batch", "paths", "tracking", "map_values", "maps", "arm_scene", "manoeuvre", "viewer.nodes", "viewer.app",
    "viewer", "plots.animation", "bench.dh_urdf", "bench.numeric_peers", "bench.peer_rows", "cli_view",
    "cli",
)]

project = "armangle"
author = "armangle contributors"
copyright = "armangle contributors, MIT license"
release = version = armangle.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]

# Google-style docstrings (Args:, Returns:, Raises:, Attributes:). Attributes become
# :ivar: fields of the class, so a NamedTuple's or dataclass's fields are described once.
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
# The field types are in the class signature; the fields' descriptions stay text.
napoleon_attr_annotations = False

# |delta_q| is the docstrings' name of the objective, the norm of the base attitude's
# error quaternion's vector part (README); it renders as math, and reads as text in help().
rst_prolog = r"""
.. |delta_q| replace:: :math:`|\delta q|`
"""

autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
autodoc_default_options = {"members": True}

html_theme = "alabaster"
html_static_path: list[str] = []
exclude_patterns = ["_build"]
# The docs are offline: no intersphinx, and numpy/CasADi types in signatures stay text.
nitpicky = False


class ReexportsDirective(SphinxDirective):
    """``.. armangle-reexports::``: the top-level package's names, each linked to the page
    of the module that defines it (the list follows ``armangle.__all__``)."""

    def run(self) -> list[nodes.Node]:
        by_module: dict[str, list[str]] = {mod: [] for mod in MODULES}
        submodules = []
        for name in armangle.__all__:
            obj = getattr(armangle, name)
            if inspect.ismodule(obj):
                submodules.append(f":mod:`{obj.__name__}`")
            elif name != "__version__":
                home = _home(name, obj)
                by_module[home].append(f":obj:`~{home}.{name}`")
        lines = [f"* :mod:`{mod}`: " + ", ".join(refs) for mod, refs in by_module.items() if refs]
        lines.append("* the modules " + ", ".join(submodules))
        return self.parse_text_to_nodes("\n".join(lines))


def _home(name: str, obj: object) -> str:
    """The documented module that defines ``obj`` (for data: the first whose ``__all__``
    lists ``name``)."""
    import importlib

    defined_in = getattr(obj, "__module__", None)
    if defined_in in MODULES:
        return defined_in
    for mod in MODULES:
        if name in getattr(importlib.import_module(mod), "__all__", ()):
            return mod
    raise ValueError(f"armangle.{name} is in no documented module's __all__")


def _skip_namedtuple_fields(app, what, name, obj, skip, options):
    """Skip the generated ``Alias for field number N`` properties of NamedTuple fields.

    Their descriptions are in the class docstring's Attributes section.
    """
    doc = getattr(obj, "__doc__", None) or ""
    if what == "class" and doc.startswith("Alias for field number"):
        return True
    return None


def setup(app):
    """Connect the member filter and add the re-exports directive."""
    app.connect("autodoc-skip-member", _skip_namedtuple_fields)
    app.add_directive("armangle-reexports", ReexportsDirective)
