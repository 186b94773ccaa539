"""The names of armangle 0.2 that 0.3 renamed or moved: they keep working, with a
:class:`DeprecationWarning` that names the replacement, until 0.4 (CHANGELOG.md lists them).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import TypeVar

__all__ = ["REMOVED_IN", "deprecated_alias", "warn_renamed"]

#: The release that drops the 0.2 names.
REMOVED_IN = "0.4"

F = TypeVar("F", bound=Callable[..., object])


def warn_renamed(old: str, new: str, stacklevel: int = 3) -> None:
    """Warn that the 0.2 name ``old`` is now ``new``."""
    warnings.warn(f"{old} is deprecated and will be removed in armangle {REMOVED_IN}; use {new}",
                  DeprecationWarning, stacklevel=stacklevel)


def deprecated_alias(fun: F, old: str, new: str) -> F:
    """``fun`` under its 0.2 name ``old``: the same call, after a warning naming ``new``.

    Examples:
        >>> import warnings
        >>> def double(x):
        ...     return 2 * x
        >>> twice = deprecated_alias(double, "twice", "double")
        >>> with warnings.catch_warnings(record=True) as caught:
        ...     warnings.simplefilter("always")
        ...     print(twice(3), caught[0].category.__name__)
        6 DeprecationWarning
    """

    @functools.wraps(fun)
    def alias(*args: object, **kwargs: object) -> object:
        warn_renamed(old, new)
        return fun(*args, **kwargs)

    alias.__name__ = alias.__qualname__ = old.rsplit(".", 1)[-1]
    alias.__doc__ = f"Deprecated 0.2 name of :func:`{new}` (removed in {REMOVED_IN})."
    return alias  # type: ignore[return-value]
