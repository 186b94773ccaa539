"""Text form of a global configuration (GC2, GC4, GC6): "(+,-,+)" or "+-+"."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["gc_label", "parse_gc"]


def gc_label(gc: Sequence[int], compact: bool = False) -> str:
    """(1, -1, 1) -> "(+,-,+)", or "+-+" with ``compact``."""
    signs = ["+" if g > 0 else "-" for g in gc]
    return "".join(signs) if compact else "(" + ",".join(signs) + ")"


def parse_gc(text: str) -> tuple[int, int, int]:
    """"+-+" (or "(+,-,+)") -> (1, -1, 1).

    Raises:
        ValueError: Not three signs.
    """
    signs = text.strip().strip("()").replace(",", "")
    if len(signs) != 3 or set(signs) - {"+", "-"}:
        raise ValueError(f"GC must be three signs such as +++ or +-+, got {text!r}")
    return tuple(1 if ch == "+" else -1 for ch in signs)  # type: ignore[return-value]
