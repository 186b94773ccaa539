"""Compile CasADi functions to native code once and reuse them.

The arm-angle search evaluates a few small CasADi graphs a few hundred times per
task. CasADi's SX virtual machine interprets them; the same graph generated as C
and compiled runs 3-5x faster. :func:`compiled` writes the C code, compiles it with
the system C compiler into a shared library named by the hash of the code (so a
changed graph never reuses a stale library; robots are inputs of the graphs, so every
robot shares one library), caches it on disk, and loads it
with ``casadi.external``. Where no compiler works, or ``ARMANGLE_COMPILE=0``, the
interpreted function is returned unchanged: the results are the same either way.

Cache directory: ``$ARMANGLE_CACHE``, else ``$XDG_CACHE_HOME/armangle``, else
``~/.cache/armangle``.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca

__all__ = ["CFLAGS", "cache_dir", "compiled", "compiling_enabled", "find_compiler"]

#: -O1 compiles the ~30k-instruction graphs in seconds; -O2/-O3 take minutes for a
#: few percent more speed.
CFLAGS = ("-O1", "-fPIC", "-shared")


def compiling_enabled() -> bool:
    """Whether compiled functions are used (env ``ARMANGLE_COMPILE``, default on)."""
    return os.environ.get("ARMANGLE_COMPILE", "1").lower() not in ("0", "false", "no", "off")


def cache_dir() -> Path:
    """Where compiled libraries are kept."""
    if "ARMANGLE_CACHE" in os.environ:
        return Path(os.environ["ARMANGLE_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "armangle"


def find_compiler() -> str | None:
    """The C compiler to use: ``$CC``, else the first of cc, gcc, clang on the PATH."""
    for cc in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cc and shutil.which(cc):
            return cc
    return None


def compiled(fun: ca.Function) -> ca.Function:
    """``fun`` as a compiled external function, or ``fun`` itself when compiling is
    disabled or fails (with a warning naming the reason)."""
    if not compiling_enabled():
        return fun
    cc = find_compiler()
    if cc is None:
        warnings.warn("no C compiler found: armangle uses interpreted CasADi functions", stacklevel=2)
        return fun
    name = fun.name()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / f"{name}.c"
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fun)
        cg.generate(tmp + os.sep)
        code = src.read_bytes()
        digest = hashlib.sha1(code + " ".join(CFLAGS).encode()).hexdigest()[:16]
        out_dir = cache_dir()
        lib = out_dir / f"{name}_{digest}.so"
        if not lib.exists():
            try:
                out_dir.mkdir(parents=True, exist_ok=True)
                part = out_dir / f".{lib.name}.{os.getpid()}.tmp"
                subprocess.run([cc, *CFLAGS, str(src), "-o", str(part), "-lm"], check=True,
                               capture_output=True, timeout=600)
                part.replace(lib)  # atomic: concurrent processes never load a partial file
            except (OSError, subprocess.SubprocessError) as err:
                warnings.warn(f"compiling {name} failed ({err}); using the interpreted function", stacklevel=2)
                return fun
    return ca.external(name, str(lib))
