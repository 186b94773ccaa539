"""Global configurations (GC2, GC4, GC6) and the joint tables that depend on them.

A global configuration is the triple of signs of theta_2, theta_4 and theta_6
(docs/conventions.md). Every batched result has a GC axis of length 8 in the order of
:data:`GCS`; this module is the one place that fixes that order and the tables derived
from it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from armangle.exceptions import InvalidArgumentError

__all__ = [
    "COS_SIGN",
    "COS_TYPE",
    "GC4_INDEX",
    "GCS",
    "GC_SIGNS",
    "PSI_JOINTS",
    "TAN_FLIP",
    "GC",
    "GCChoice",
    "as_gc",
    "as_gc_list",
    "gc_index",
    "gc_label",
    "parse_gc",
]

#: A global configuration: the signs (+1 or -1) of theta_2, theta_4, theta_6.
GC = tuple[int, int, int]
#: What functions that search GCs accept: None (all 8), one GC (three signs, or their
#: text such as "+-+"), or a sequence of them.
GCChoice = Sequence[Sequence[int] | str] | Sequence[int] | str | None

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


def gc_index(gc: Sequence[int] | str) -> int:
    """Index of a global configuration in :data:`GCS`.

    Args:
        gc: Three signs (GC2, GC4, GC6), each +1 or -1 (ints or floats equal to them), or
            their text form ("+-+" or "(+,-,+)", as :func:`parse_gc` reads it).

    Raises:
        InvalidArgumentError: Not three entries, each +1 or -1 (a ValueError).
    """
    if type(gc) is tuple:  # the common case, a tuple of ints: one dictionary look-up
        k = _INDEX.get(gc)
        if k is not None:
            return k
    key = parse_gc(gc) if isinstance(gc, str) else _signs(gc)
    return GCS.index(key)


_INDEX = {g: k for k, g in enumerate(GCS)}


def _signs(gc: Sequence[int]) -> GC:
    expected = "three signs (GC2, GC4, GC6), each +1 or -1, or a text such as '+-+'"
    try:
        values = [float(v) for v in gc]
    except (TypeError, ValueError):
        raise InvalidArgumentError("gc", gc, expected) from None
    if len(values) != 3 or any(v not in (1.0, -1.0) for v in values):
        raise InvalidArgumentError("gc", gc, expected)
    return (int(values[0]), int(values[1]), int(values[2]))


def as_gc(gc: Sequence[int] | str) -> GC:
    """``gc`` (three signs or their text) as the canonical tuple of :data:`GCS`.

    Raises:
        InvalidArgumentError: See :func:`gc_index`.
    """
    return GCS[gc_index(gc)]


def as_gc_list(gcs: GCChoice) -> list[GC]:
    """A list of GCs from None (all 8, in the order of :data:`GCS`), one GC (three signs
    or a text) or a sequence of them; duplicates are dropped.

    Raises:
        InvalidArgumentError: An entry is no GC, or the list is empty.
    """
    if gcs is None:
        return list(GCS)
    if isinstance(gcs, str) or (len(gcs) == 3 and all(isinstance(v, (int, float, np.integer, np.floating))
                                                       for v in gcs)):
        return [as_gc(gcs)]  # type: ignore[arg-type]
    out: list[GC] = []
    for g in gcs:
        key = as_gc(g)  # type: ignore[arg-type]
        if key not in out:
            out.append(key)
    if not out:
        raise InvalidArgumentError("gcs", gcs, "at least one global configuration (None: all 8)")
    return out


def gc_label(gc: Sequence[int], compact: bool = False) -> str:
    """Text form of a GC: (1, -1, 1) -> "(+,-,+)", or "+-+" with ``compact``.

    Examples:
        >>> from armangle import GCS, gc_label
        >>> print(gc_label((1, -1, 1)), gc_label(GCS[7], compact=True))
        (+,-,+) ---
    """
    signs = ["+" if g > 0 else "-" for g in gc]
    return "".join(signs) if compact else "(" + ",".join(signs) + ")"


def parse_gc(text: str) -> GC:
    """Parse "+-+" (or "(+,-,+)") into (1, -1, 1).

    Raises:
        InvalidArgumentError: Not three signs (a ValueError).
    """
    signs = text.strip().strip("()").replace(",", "") if isinstance(text, str) else ""
    if len(signs) != 3 or set(signs) - {"+", "-"}:
        raise InvalidArgumentError("gc", text, "three signs such as +++ or +-+")
    return (1 if signs[0] == "+" else -1, 1 if signs[1] == "+" else -1, 1 if signs[2] == "+" else -1)
