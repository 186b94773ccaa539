"""The package's structure: layers without import cycles, no private names across
modules, module size, the arm/CasADi seam, no numba anywhere, and no Any in public signatures."""

from __future__ import annotations

import ast
import importlib
import inspect
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "armangle"

#: The modules bottom-up: each may import only modules before it in this list
#: (docs/design.md). Subpackage modules are named with dots.
LAYERS = [
    "arm", "space", "paths", "search", "viz", "_deprecation", "exceptions",
    "arm.configurations", "arm.intervals", "arm.dh", "space.motion", "arm._core_args", "_validation",
    "_parallel", "robots", "arm.plane", "arm.feasible_results", "arm.window", "arm.window_nearest",
    "arm.kinematics",
    "arm.feasible", "arm.limit_avoidance", "arm.nearest", "paths.band", "paths.checks", "paths.graph",
    "arm._urdf_chain", "arm.urdf",
    "presets", "collision.shapes", "collision.distance", "collision.scene", "collision.rates",
    "collision.model", "collision.segment", "collision.free", "collision.band",
    "collision.nearest", "collision.nearest_api", "collision.urdf", "collision", "_native",
    "space.dynamics", "space.disturbance",
    "space._codegen", "space.objective",
    "paths.costs", "paths.local", "paths.start", "paths.layers", "search.chebyshev", "search.grid",
    "space.baseline",
    "search.disturbance", "search.native", "search.attitude", "search.joint_objectives", "objectives",
    "search.solver", "search.batch", "paths.plan", "paths.tracking", "maps.values", "maps.layout",
    "maps.store", "maps",
    "viz.scene", "space.manoeuvre", "internals", "__init__", "cli.support", "bench.common", "viz.plots.style",
    "viz.plots.data", "viz.plots.profile_search", "viz.plots.arm_3d", "viz.plots.attitude",
    "viz.plots.benchmark", "viz.plots.disturbance", "viz.plots.feasible_sets", "viz.plots.joint_curves",
    "viz.plots.profile_types", "viz.plots.maps", "viz.plots.regenerate", "viz.plots.animation",
    "viz.plots.plan_attitude",
    "viz.plots", "bench.kinematics", "bench.threads", "bench.hot_path", "bench.dynamics",
    "bench.paper_disturbance", "bench.dh_urdf", "bench.numeric_peers", "bench.analytic_peers",
    "bench.peer_rows", "bench.peers", "bench.paths", "bench.maps", "bench.metaheuristics",
    "bench.solve_costs", "bench.run", "bench.searches", "bench", "viz.viewer.nodes", "viz.viewer.collision",
    "viz.viewer.session",
    "viz.viewer.app", "viz.viewer", "cli.view", "cli.commands", "cli", "cli.__main__",
]
#: The arm side (numpy and the native core) never imports CasADi; the space side starts at dynamics.
ARM_SIDE = LAYERS[: LAYERS.index("presets") + 1]
MAX_LINES = 450
#: The compiled extension module (cpp/): below every Python module, importable from any.
NATIVE = "_core"


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _resolve(current: str, level: int, target: str | None, is_package: bool) -> str:
    base = current.split(".")
    if not is_package:
        base = base[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    if base == ["__init__"]:
        base = []
    return ".".join([*base, *( [target] if target else [])])


def _imports(name: str, path: Path) -> list[tuple[str, list[str], int]]:
    """(imported armangle module, names, line) of every import, function-level included."""
    tree = ast.parse(path.read_text())
    is_package = path.name == "__init__.py"
    known = _modules()
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                mod = _resolve(name, node.level, node.module, is_package)
            elif node.module and node.module.startswith("armangle"):
                mod = node.module[len("armangle."):] if node.module != "armangle" else ""
            else:
                continue
            names = [a.name for a in node.names]
            if mod in ("", "__init__") and NATIVE in names:  # "from . import _core" (or from armangle)
                out.append((NATIVE, [], node.lineno))
                names = [n for n in names if n != NATIVE]
                if not names:
                    continue
            # "from . import x" imports submodules.
            subs = [f"{mod}.{n}".strip(".") for n in names if f"{mod}.{n}".strip(".") in known]
            if subs:
                out += [(s, [], node.lineno) for s in subs]
            else:
                out.append((mod or "__init__", names, node.lineno))
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("armangle"):
                    out.append((a.name[len("armangle."):] or "__init__", [], node.lineno))
    return out


def test_every_module_is_in_a_layer():
    assert sorted(_modules()) == sorted(LAYERS)


@pytest.mark.parametrize("name", LAYERS)
def test_imports_go_down_only(name):
    """Every import (function-level ones too) names a module earlier in LAYERS: no cycle."""
    path = _modules()[name]
    rank = LAYERS.index(name)
    for mod, _, line in _imports(name, path):
        if mod == NATIVE:
            continue
        assert mod in LAYERS, f"{name}:{line} imports unknown module {mod}"
        assert LAYERS.index(mod) < rank, f"{name}:{line} imports {mod}, which is not below it"


@pytest.mark.parametrize("name", LAYERS)
def test_no_private_names_across_modules(name):
    for mod, names, line in _imports(name, _modules()[name]):
        private = [n for n in names if n.startswith("_")]
        assert not private, f"{name}:{line} imports private {private} from {mod}"
        # a private module (a part named _x) is its package's own: only modules inside that
        # package import it (a top-level one, such as _validation, is the whole library's)
        parts = mod.split(".")
        for k, part in enumerate(parts):
            if part.startswith("_") and part != "__init__":
                owner = ".".join(parts[:k])
                inside = not owner or name == owner or name.startswith(owner + ".")
                assert inside, f"{name}:{line} imports {mod}, private to {owner}"


@pytest.mark.parametrize("name", LAYERS)
def test_module_size(name):
    lines = len(_modules()[name].read_text().splitlines())
    assert lines <= MAX_LINES, f"{name} has {lines} lines"


@pytest.mark.parametrize("name", ARM_SIDE)
def test_arm_side_does_not_import_casadi(name):
    tree = ast.parse(_modules()[name].read_text())
    for node in ast.walk(tree):
        mods = [a.name for a in node.names] if isinstance(node, ast.Import) else (
            [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
        assert not any(m.split(".")[0] == "casadi" for m in mods), f"{name} imports casadi"


LIBRARY = [n for n in LAYERS if not n.startswith(("viz.plots", "bench")) and n != "__init__"]


@pytest.mark.parametrize("name", LIBRARY)
def test_no_any_in_public_signatures(name):
    """Public functions and methods of every library module are typed without Any."""
    module = importlib.import_module(f"armangle.{name}" if name else "armangle")
    for public in getattr(module, "__all__", []):
        obj = getattr(module, public)
        if getattr(obj, "__module__", None) != module.__name__:
            continue
        targets = [obj]
        if inspect.isclass(obj):
            targets = [m for k, m in vars(obj).items() if callable(m) and not k.startswith("_")]
        for fun in targets:
            try:
                sig = inspect.signature(fun)
            except (TypeError, ValueError):
                continue
            texts = [str(p.annotation) for p in sig.parameters.values()] + [str(sig.return_annotation)]
            assert not any("Any" in t.replace("AnyStr", "") for t in texts), f"{name}.{public}: {sig}"


def test_nothing_imports_numba():
    """The compiled code is the native core (cpp/); numba is no dependency of any module."""
    for name, path in _modules().items():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            mods = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(m.split(".")[0] in ("numba", "llvmlite") for m in mods), f"{name} imports numba"
