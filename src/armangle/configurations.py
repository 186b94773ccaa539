"""Global configurations (GC2, GC4, GC6) and the joint tables that depend on them.

A global configuration is the triple of signs of theta_2, theta_4 and theta_6
(DESIGN.md section 1). Every batched result has a GC axis of length 8 in the order of
:data:`GCS`; this module is the one place that fixes that order and the tables derived
from it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "COS_SIGN",
    "COS_TYPE",
    "GC4_INDEX",
    "GCS",
    "GC_SIGNS",
    "PSI_JOINTS",
    "TAN_FLIP",
    "GC",
    "gc_index",
    "gc_label",
    "parse_gc",
]

#: A global configuration: the signs (+1 or -1) of theta_2, theta_4, theta_6.
GC = tuple[int, int, int]

#: The 8 global configurations (GC2, GC4, GC6), in the order of every batched GC axis.
GCS: tuple[GC, ...] = tuple((g2, g4, g6) for g2 in (1, -1) for g4 in (1, -1) for g6 in (1, -1))
#: :data:`GCS` as an int64 array, shape (8, 3) (for the compiled kernels).
GC_SIGNS: NDArray[np.int64] = np.array(GCS, dtype=np.int64)
#: Index of each GC's elbow sign among the two elbow solutions (0: GC4 = +1, 1: GC4 = -1), shape (8,).
GC4_INDEX: NDArray[np.int64] = np.array([0 if g4 > 0 else 1 for _, g4, _ in GCS], dtype=np.int64)

#: The joints (0-based) that depend on the arm angle, in the order of the coefficient arrays.
PSI_JOINTS: tuple[int, ...] = (0, 1, 2, 4, 5, 6)
#: Which of :data:`PSI_JOINTS` are cos type (theta_2 and theta_6); the rest are tan type.
COS_TYPE: NDArray[np.bool_] = np.array([False, True, False, False, True, False])
#: Sign of each psi joint's acos per GC (GC2 for theta_2, GC6 for theta_6, 1 for the
#: tan-type joints), shape (8, 6).
COS_SIGN: NDArray[np.float64] = np.array([[1.0, g2, 1.0, 1.0, g6, 1.0] for g2, _, g6 in GCS])
#: Sign applied to numerator and denominator of each tan-type psi joint per GC (GC2 for
#: theta_1 and theta_3, GC6 for theta_5 and theta_7, 1 for the cos-type joints), shape (8, 6).
TAN_FLIP: NDArray[np.float64] = np.array([[g2, 1.0, g2, g6, 1.0, g6] for g2, _, g6 in GCS])


def gc_index(gc: Sequence[int]) -> int:
    """Index of a global configuration in :data:`GCS`.

    Args:
        gc: Three signs (GC2, GC4, GC6); any non-zero numbers, only their signs count.

    Raises:
        ValueError: Not three non-zero numbers.
    """
    key = tuple(int(np.sign(v)) for v in gc)
    if len(key) != 3 or key not in GCS:
        raise ValueError(f"gc must be a triple of +1/-1 (GC2, GC4, GC6); got {gc!r}; choices: {GCS}")
    return GCS.index(key)


def gc_label(gc: Sequence[int], compact: bool = False) -> str:
    """Text form of a GC: (1, -1, 1) -> "(+,-,+)", or "+-+" with ``compact``."""
    signs = ["+" if g > 0 else "-" for g in gc]
    return "".join(signs) if compact else "(" + ",".join(signs) + ")"


def parse_gc(text: str) -> GC:
    """Parse "+-+" (or "(+,-,+)") into (1, -1, 1).

    Raises:
        ValueError: Not three signs.
    """
    signs = text.strip().strip("()").replace(",", "")
    if len(signs) != 3 or set(signs) - {"+", "-"}:
        raise ValueError(f"GC must be three signs such as +++ or +-+, got {text!r}")
    return (1 if signs[0] == "+" else -1, 1 if signs[1] == "+" else -1, 1 if signs[2] == "+" else -1)
