"""What every ``armangle`` subcommand shares: its help's example, the check that an optional
extra is installed, and the one place where an error becomes one line on stderr.

:func:`run` calls a subcommand and turns what it raises into an exit status: the library's
errors (:class:`~armangle.exceptions.ArmAngleError`), a missing optional package and a file
that cannot be read or written are one line and status 2; Ctrl-C is one line and status 130
(the line a map run gives says how far it got). Anything else is a bug: one line naming the
exception and status 1, or the whole traceback with ``ARMANGLE_TRACEBACK=1``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import textwrap
from collections.abc import Callable

from armangle.exceptions import ArmAngleError, MissingDependencyError

__all__ = ["EXAMPLES", "EXTRAS", "HelpFormatter", "count", "example", "positive", "require", "run"]

#: The extra that installs each optional top-level package a subcommand imports.
EXTRAS = {"dask": "maps", "distributed": "maps", "zarr": "maps", "xarray": "maps", "viser": "viewer",
          "imageio": "viewer", "imageio_ffmpeg": "viewer", "yourdfpy": "urdf", "pymoo": "peers"}

#: One example per subcommand (shown at the end of its ``--help``).
EXAMPLES = {
    "armangle": "armangle ik --model zhou2015 --gc +++",
    "ik": "armangle ik --model iiwa14 --xyz 0.5 0 0.6 --rpy-deg 180 0 0 --gc +++",
    "paper": "armangle paper --guesses 10 --json",
    "bench": "armangle bench --quick --out bench-results",
    "figures": "armangle figures --out figures-out --formats png",
    "map": "armangle map capability --model iiwa14 --resolution 0.1 --out iiwa.zarr",
    "map capability": "armangle map capability --model iiwa14 --resolution 0.05 --orientations 64 "
                      "--out iiwa.zarr",
    "map disturbance": "armangle map disturbance --model zhou2015 --resolution 0.2 --bound 0.1 "
                       "--out zhou.zarr",
    "map plot": "armangle map plot iiwa.zarr --slice z=0.4 --field reachability --out reach.png",
    "view": "armangle view --model iiwa14 --port 8080",
    "animate": "armangle animate --out manoeuvre.gif --frames 40",
}


class HelpFormatter(argparse.HelpFormatter):
    """Wraps a description to the terminal's width, paragraph by paragraph, and keeps the
    example's lines as they are."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith("example:"):
            return text
        return "\n\n".join(textwrap.fill(" ".join(part.split()), width, initial_indent=indent,
                                         subsequent_indent=indent, break_on_hyphens=False)
                           for part in text.split("\n\n"))

    def _split_lines(self, text: str, width: int) -> list[str]:
        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)


def count(low: int) -> Callable[[str], int]:
    """An argparse type: an integer of at least ``low`` (argparse exits with status 2 otherwise)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected an integer of at least {low}, got {value}")
        return value
    return parse


def positive(text: str) -> float:
    """An argparse type: a finite number above 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a number above 0, got {text}")
    return value


def example(command: str) -> str:
    """The epilog of ``command``'s help: its example."""
    return f"example:\n  {EXAMPLES[command]}"


def require(extra: str, *packages: str) -> None:
    """Raise MissingDependencyError (naming the pip command) unless every package is importable."""
    for name in packages:
        if importlib.util.find_spec(name) is None:
            raise MissingDependencyError(name, extra)


def _missing_module(err: ModuleNotFoundError) -> str:
    name = (err.name or "").split(".")[0]
    if name in EXTRAS:
        return str(MissingDependencyError(name, EXTRAS[name]))
    return f"{name or err} is not installed"


def _matplotlib_config() -> None:
    """Point matplotlib at a fresh temporary config directory when its own is not writable
    (a read-only HOME), before anything imports it: matplotlib would do the same but print a
    warning on every run."""
    if "MPLCONFIGDIR" in os.environ:
        return
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    probe = os.path.join(base, "matplotlib")
    while probe and not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if probe and os.access(probe, os.W_OK):
        return
    import tempfile

    os.environ["MPLCONFIGDIR"] = tempfile.mkdtemp(prefix="armangle-matplotlib-")


def run(func: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run one subcommand; every error it raises becomes one line on stderr (module docstring)."""
    _matplotlib_config()
    try:
        return int(func(args))
    except BrokenPipeError:  # the reader went away (`armangle ik --json | head`): stop quietly
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (stdout's flush at exit must not fail again)
        return 141
    except KeyboardInterrupt as err:  # Ctrl-C
        print(f"armangle: {err}" if str(err) else "armangle: interrupted", file=sys.stderr)
        return 130
    except ArmAngleError as err:
        message = str(err)
    except ModuleNotFoundError as err:
        message = _missing_module(err)
    except ImportError as err:  # a package whose import fails, e.g. with a message naming the extra
        message = str(err)
    except OSError as err:  # a file that cannot be read or written
        where = f": {err.filename}" if err.filename else ""
        message = f"{err.strerror or err}{where}"
    except Exception as err:
        if os.environ.get("ARMANGLE_TRACEBACK"):
            raise
        print(f"armangle: internal error {type(err).__name__}: {err} (ARMANGLE_TRACEBACK=1 shows where)",
              file=sys.stderr)
        return 1
    print(f"error: {' '.join(message.split())}", file=sys.stderr)
    return 2
