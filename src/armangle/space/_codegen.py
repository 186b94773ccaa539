"""Write the C code of the arm-angle objectives that the native core compiles in.

The objective ``|delta_q|^2`` of one (task, arm angle, GC) column
(:func:`armangle.space.disturbance.make_arm_angle_objective`) is a CasADi graph; its C code is
generated here, committed in ``cpp/generated/`` and compiled into ``armangle._core`` when the
package is built, so that no compiler runs when armangle does. The robot is an input of the
graph (its parameters vector), so one compiled function serves every robot and payload.

Generated variants (Magnus steps, with the derivative in psi or not): the search's grid
(2 steps), its refinement (6 steps, with the derivative) and the full objective at the
default 12 steps. Any other variant is evaluated by CasADi's own virtual machine: the same
values, to round-off, and slower.

Run ``python -m armangle.space._codegen`` after changing the graph (tests/test_codegen.py fails
until the committed files equal what this writes).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import casadi as ca

from armangle.space.disturbance import DEFAULT_STEPS, make_arm_angle_objective, make_disturbance_function

__all__ = ["DISTURBANCE_NAME", "GENERATED", "GENERATED_DIR", "generate", "generated_name"]

#: (Magnus steps, derivative) of the objective variants compiled into the native core.
GENERATED: tuple[tuple[int, bool], ...] = ((2, False), (6, True), (DEFAULT_STEPS, False))
#: The disturbance of a straight joint move (q_start, q_end, params) -> (|delta_q|, delta_q,
#: quaternion) at the default steps, compiled in too (the 7-joint comparators evaluate it).
DISTURBANCE_NAME = f"attitude_disturbance_s{DEFAULT_STEPS}"

#: Where the committed C files live, relative to the project's root.
GENERATED_DIR = Path("cpp") / "generated"


def generated_name(n_steps: int, derivative: bool) -> str:
    """The C symbol (and file stem) of a generated variant."""
    return f"arm_angle_objective_s{int(n_steps)}" + ("_d" if derivative else "")


def generate(directory: str | Path) -> list[Path]:
    """Write the C file of every variant of :data:`GENERATED` into ``directory``; returns
    their paths."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    funs = [(generated_name(n, d), make_arm_angle_objective(n, d)) for n, d in GENERATED]
    funs.append((DISTURBANCE_NAME, make_disturbance_function(None, DEFAULT_STEPS)))
    for name, fun in funs:
        args = fun.sx_in()
        renamed = ca.Function(name, args, fun.call(args), fun.name_in(), fun.name_out(), {"cse": True})
        with tempfile.TemporaryDirectory() as tmp:
            cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
            cg.add(renamed)
            cg.generate(tmp + "/")
            code = (Path(tmp) / f"{name}.c").read_text()
        path = out / f"{name}.c"
        path.write_text(code)
        paths.append(path)
    return paths


def main() -> None:
    """Command line: write the generated files (default into ./cpp/generated)."""
    parser = argparse.ArgumentParser(description="Write the generated C of the arm-angle objectives.")
    parser.add_argument("directory", nargs="?", default=str(GENERATED_DIR))
    for path in generate(parser.parse_args().directory):
        print(path)


if __name__ == "__main__":
    main()
