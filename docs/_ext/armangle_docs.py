"""Sphinx directives of armangle's documentation site.

* ``armangle-reexports``: the top-level package's names, each linked to the API page of the
  module that defines it (in the order of ``armangle.__all__``).
* ``armangle-results``: one benchmark result file of ``benchmarks/results/`` (Markdown) read
  at build time and parsed into the page, so that no measured number is copied by hand. A
  result whose ``Measured`` stamp predates the native core, or that has no stamp, is shown
  under a note saying that it was measured on the numba build.
"""

from __future__ import annotations

import importlib
import inspect
import re
from datetime import datetime
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util.docutils import SphinxDirective

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results"

#: The documented modules (one API page each), in the order of the API index's toctrees.
MODULES = ["armangle." + m for m in re.findall(r"^   (\w[\w.]*)$", (ROOT / "docs" / "api" / "index.rst").read_text(),
                                                re.M)]

#: When the kernels became the native core (``armangle._core``); results measured before ran
#: on the numba build.
NATIVE_CORE_SINCE = datetime(2026, 12, 21, 16, 26)
_STAMP = re.compile(r"[Mm]easured (\d{4}-\d{2}-\d{2} \d{2}:\d{2}:\d{2}) UTC")


class ReexportsDirective(SphinxDirective):
    """``.. armangle-reexports::``: the top-level names by the module that documents them."""

    def run(self) -> list[nodes.Node]:
        """One bullet per documenting module, and one for the submodules."""
        import armangle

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
    defined_in = getattr(obj, "__module__", None)
    if defined_in in MODULES:
        return defined_in
    for mod in MODULES:
        if name in getattr(importlib.import_module(mod), "__all__", ()):
            return mod
    raise ValueError(f"armangle.{name} is in no documented module's __all__")


def measured_at(text: str) -> datetime | None:
    """The ``Measured YYYY-MM-DD HH:MM:SS UTC`` stamp of a result file, if it has one."""
    m = _STAMP.search(text)
    return datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S") if m else None


class ResultsDirective(SphinxDirective):
    """``{armangle-results} NAME.md``: a result file of benchmarks/results, parsed in place.

    Options: ``optional`` (a missing file prints a note instead of failing the build),
    ``heading-offset`` (levels added to the file's own headings, default 2), ``timing``
    (the file holds speed figures: mark it when it ran on the numba build).
    """

    required_arguments = 1
    option_spec = {"optional": directives.flag, "heading-offset": directives.nonnegative_int,
                   "timing": directives.flag}

    def run(self) -> list[nodes.Node]:
        """The file's Markdown, its headings moved down, under a note where it is needed."""
        path = RESULTS / self.arguments[0]
        rel = path.relative_to(ROOT).as_posix()
        if not path.exists():
            if "optional" in self.options:
                return self.parse_text_to_nodes(
                    f"*`{rel}` does not exist yet: its script writes it (see above).*")
            raise self.error(f"{rel} does not exist")
        self.env.note_dependency(str(path))
        text = path.read_text()
        offset = self.options.get("heading-offset", 2)
        text = re.sub(r"^(#+) ", lambda m: "#" * (len(m.group(1)) + offset) + " ", text, flags=re.M)
        when = measured_at(text)
        note = []
        if "timing" in self.options and (when is None or when < NATIVE_CORE_SINCE):
            stamp = f"on {when:%Y-%m-%d}" if when else "before the native core (no date stamp)"
            note = [f"```{{note}}\nMeasured {stamp} on the numba build, before the kernels "
                    f"became the native core: its timings are the numba build's, not the "
                    f"current build's.\n```\n"]
        return self.parse_text_to_nodes("\n".join([*note, f"*From `{rel}`:*\n", text]))


class ExampleArgv:
    """The gallery's command line for every example: ``--out docs/_build/examples-out``, so that
    a build writes the examples' own files outside the source tree."""

    def __repr__(self) -> str:
        return "ExampleArgv"

    def __call__(self, gallery_conf: dict, script_vars: dict) -> list[str]:
        """The arguments of every example (the same for all)."""
        return ["--out", str(ROOT / "docs" / "_build" / "examples-out")]


#: The instance that ``sphinx_gallery_conf["reset_argv"]`` names.
example_argv = ExampleArgv()


def _skip_namedtuple_fields(app, what, name, obj, skip, options):
    """Skip the generated ``Alias for field number N`` properties of NamedTuple fields
    (their descriptions are in the class docstring's Attributes section)."""
    doc = getattr(obj, "__doc__", None) or ""
    if what == "class" and doc.startswith("Alias for field number"):
        return True
    return None


def setup(app):
    """Register the directives and the member filter."""
    app.connect("autodoc-skip-member", _skip_namedtuple_fields)
    app.add_directive("armangle-reexports", ReexportsDirective)
    app.add_directive("armangle-results", ResultsDirective)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
