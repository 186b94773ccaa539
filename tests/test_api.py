"""The public API (armangle.__all__): its size, no submodule in dir(armangle), every name
resolving, every type a public function returns exported, nothing heavy imported by
``import armangle``, and the 0.2 names working with a DeprecationWarning."""

from __future__ import annotations

import importlib
import inspect
import subprocess
import sys
import types
import typing
import warnings
from pathlib import Path

import numpy as np
import pytest

import armangle
from armangle import presets

SRC = Path(armangle.__file__).parent
#: The most names __all__ may hold (issue 27: about 45 at most).
MAX_PUBLIC = 45


def _submodules() -> set[str]:
    return {p.stem for p in SRC.glob("*.py") if p.stem != "__init__"} | {
        p.name for p in SRC.iterdir() if (p / "__init__.py").is_file()}


def test_public_names_are_few():
    assert len(armangle.__all__) <= MAX_PUBLIC
    assert len(set(armangle.__all__)) == len(armangle.__all__)


def test_dir_shows_no_submodule_even_after_they_are_imported():
    for name in ("presets", "arm.plane", "space.disturbance", "space.dynamics", "search.solver", "objectives",
                 "internals"):
        importlib.import_module(f"armangle.{name}")
    shown = dir(armangle)
    assert sorted(shown) == sorted(armangle.__all__)
    assert not [n for n in shown if isinstance(getattr(armangle, n), types.ModuleType)]
    assert not set(armangle.__all__) & _submodules()  # a submodule's import would shadow the name


@pytest.mark.parametrize("name", armangle.__all__)
def test_every_public_name_resolves(name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        obj = getattr(armangle, name)
    assert not isinstance(obj, types.ModuleType)
    ns: dict[str, object] = {}
    exec(f"from armangle import {name}", ns)
    assert ns[name] is obj


def _classes(annotation: object) -> list[type]:
    """The classes an annotation names (unions and generics unpacked)."""
    origin = typing.get_origin(annotation)
    if origin is None:
        return [annotation] if isinstance(annotation, type) else []
    out = [] if origin in (typing.Union, types.UnionType) else [origin]
    for arg in typing.get_args(annotation):
        out += _classes(arg)
    return out


def test_every_type_a_public_function_returns_is_exported():
    exported = {getattr(armangle, n) for n in armangle.__all__}
    checked = 0
    for name in armangle.__all__:
        fun = getattr(armangle, name)
        if not inspect.isfunction(fun):
            continue
        ret = inspect.signature(fun).return_annotation
        ret = eval(ret, vars(sys.modules[fun.__module__])) if isinstance(ret, str) else ret
        for cls in _classes(ret):
            if cls.__module__.split(".")[0] == "armangle":
                assert cls in exported, f"{name} returns {cls.__qualname__}, which armangle does not export"
                checked += 1
    assert checked >= 15


def test_import_armangle_is_light():
    """import armangle loads numpy and the native core only (its time is measured, not asserted)."""
    code = ("import sys, armangle; heavy = ('casadi', 'scipy.optimize', 'matplotlib', 'dask', 'viser'); "
            "print(','.join(m for m in heavy if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_unknown_names_raise_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        armangle.nope  # noqa: B018
    assert not hasattr(armangle, "_core_nope")


# The 0.2 names: each warns and is (or gives) what replaced it.
MOVED = sorted(armangle._MOVED)


@pytest.mark.parametrize("old", MOVED)
def test_each_0_2_name_warns_and_is_its_replacement(old):
    module, new = armangle._MOVED[old]
    place = new if new in armangle.__all__ else f"{module}.{new}"
    with pytest.warns(DeprecationWarning, match=rf"armangle\.{old} is deprecated.*armangle\.{place}$"):
        obj = getattr(armangle, old)
    assert obj is getattr(importlib.import_module(f"armangle.{module}"), new)
    assert old not in dir(armangle)


@pytest.fixture(scope="module")
def iiwa_case():
    arm = presets.iiwa14()
    q = np.radians([20, 40, -30, 80, 10, -50, 30])
    return arm, q, armangle.fk(arm, q)


def test_renamed_functions_warn_and_give_the_same_result(iiwa_case):
    from armangle.arm import feasible, limit_avoidance

    arm, _, pose = iiwa_case
    poses = np.stack([pose, pose])
    with pytest.warns(DeprecationWarning, match="feasible_arm_angles_batch"):
        old = feasible.feasible_batch(arm, poses)
    new = armangle.feasible_arm_angles_batch(arm, poses)
    for field in new._fields:
        np.testing.assert_array_equal(getattr(old, field), getattr(new, field))
    with pytest.warns(DeprecationWarning, match="limit_avoiding_arm_angle_batch"):
        old_l = limit_avoidance.limit_avoiding_arm_angles(arm, poses)
    np.testing.assert_array_equal(old_l, armangle.limit_avoiding_arm_angle_batch(arm, poses))


def test_renamed_attitude_sets_warn_and_give_the_same_result():
    from armangle.search import solver

    robot, pose, q0 = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    with pytest.warns(DeprecationWarning, match="attitude_feasible_arm_angles_all"):
        old = solver.attitude_feasible_arm_angles(robot, pose, q0, 0.2)
    new = armangle.attitude_feasible_arm_angles_all(robot, pose, q0, 0.2)
    assert old.keys() == new.keys()
    for gc in new:
        np.testing.assert_array_equal(old[gc].intervals, new[gc].intervals)


def test_the_0_2_path_cost_name_limits_warns_and_is_joint_limits(iiwa_case):
    arm, q, _ = iiwa_case
    path = armangle.fk(arm, q + np.linspace(0, 0.2, 8)[:, None] * np.array([1, -1, 1, 0.5, 1, -1, 1]))
    with pytest.warns(DeprecationWarning, match="'limits'.*'joint_limits'"):
        old = armangle.plan_path(arm, path, q, max_step=0.2, cost="limits")
    new = armangle.plan_path(arm, path, q, max_step=0.2, cost="joint_limits")
    np.testing.assert_array_equal(old.q, new.q)
    assert old.cost == new.cost
