"""Compile CasADi functions to native code once and reuse them.

The arm-angle search evaluates a few small CasADi graphs a few hundred times per
task. CasADi's SX virtual machine interprets them; the same graph generated as C
and compiled runs 3-5x faster. :func:`compiled` writes the C code, compiles it with
the system C compiler into a shared library named by the hash of the code (so a
changed graph never reuses a stale library; robots are inputs of the graphs, so every
robot shares one library), caches it on disk, and loads it
with ``casadi.external``. Where no compiler works, or ``ARMANGLE_COMPILE=0``, the
interpreted function is returned unchanged: the results are the same either way, to the
rounding of the fused multiply-adds that the compiled code uses (tested to 1e-12).

Cache directory: ``$ARMANGLE_CACHE``, else ``$XDG_CACHE_HOME/armangle``, else
``~/.cache/armangle``.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import NamedTuple

import casadi as ca

__all__ = [
    "CFLAGS",
    "PORTABLE_CFLAGS",
    "RawFunction",
    "cache_dir",
    "compiled",
    "compiled_by_key",
    "compile_flags",
    "compiling_enabled",
    "cpu_tag",
    "find_compiler",
    "library_path",
    "raw_function",
    "source_digest",
]

#: -O2 for this CPU's own instruction set: its fused multiply-adds make the graphs ~1.6x
#: faster (measured: the 2-step objective 2.2 -> 1.4 us a column, its 6-step derivative 13 ->
#: 8.6 us; -O2 or -O3 alone gain nothing), and the three objective graphs compile in ~18 s.
#: A library is built for, and keyed by, the CPU it runs on (:func:`cpu_tag`).
CFLAGS = ("-O2", "-march=native", "-fPIC", "-shared")
#: The flags where the CPU's features are unknown (no /proc/cpuinfo: a cache shared by
#: different CPUs could not tell their libraries apart) or the compiler rejects CFLAGS.
PORTABLE_CFLAGS = ("-O1", "-fPIC", "-shared")


@functools.cache
def _cpu_features() -> str:
    """The feature flags line of /proc/cpuinfo ("" where there is none)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            return next((line for line in f if line.startswith(("flags", "Features"))), "")
    except OSError:
        return ""


def compile_flags() -> tuple[str, ...]:
    """CFLAGS where the CPU's feature flags are known (they key the cache), else
    PORTABLE_CFLAGS."""
    return CFLAGS if _cpu_features() else PORTABLE_CFLAGS


def cpu_tag() -> str:
    """This CPU's identity in the cache keys (a library built with -march=native runs only on
    CPUs with its instruction set): the machine type and the feature flags."""
    tag = f"{platform.machine()} {platform.processor()} {_cpu_features()}"
    return hashlib.sha1(tag.encode()).hexdigest()[:12]


def _build_key() -> str:
    """What of the build enters every cache key: the compiler flags and the CPU."""
    return f"{' '.join(compile_flags())} {cpu_tag()}"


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


def source_digest(files: Iterable[str | os.PathLike[str]]) -> str:
    """A digest of source files' contents (the modules that build a graph), of CasADi's
    version and of the compiler flags: a cache key that changes whenever the graph can."""
    h = hashlib.sha1(f"{ca.__version__} {_build_key()}".encode())
    for f in files:
        h.update(Path(f).read_bytes())
    return h.hexdigest()[:16]


def _compile(fun: ca.Function, lib: Path, cc: str) -> bool:
    """Generate ``fun``'s C code and compile it into ``lib``; False (with a warning) on failure."""
    name = fun.name()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / f"{name}.c"
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fun)
        cg.generate(tmp + os.sep)
        try:
            lib.parent.mkdir(parents=True, exist_ok=True)
            part = lib.parent / f".{lib.name}.{os.getpid()}.tmp"
            try:
                subprocess.run([cc, *compile_flags(), str(src), "-o", str(part), "-lm"], check=True,
                               capture_output=True, timeout=600)
            except subprocess.CalledProcessError:
                subprocess.run([cc, *PORTABLE_CFLAGS, str(src), "-o", str(part), "-lm"], check=True,
                               capture_output=True, timeout=600)
            part.replace(lib)  # atomic: concurrent processes never load a partial file
        except (OSError, subprocess.SubprocessError) as err:
            warnings.warn(f"compiling {name} failed ({err}); using the interpreted function", stacklevel=3)
            return False
    return True


def compiled_by_key(name: str, key: str, build: Callable[[], ca.Function]) -> ca.Function:
    """The function ``name`` compiled, cached on disk under ``key`` (e.g. a
    :func:`source_digest` plus the build options): a process that finds the library loads
    it without calling ``build`` (no graph construction, no code generation). Without a
    compiler, or with compiling disabled, ``build()`` itself."""
    if not compiling_enabled():
        return build()
    cc = find_compiler()
    if cc is None:
        warnings.warn("no C compiler found: armangle uses interpreted CasADi functions", stacklevel=2)
        return build()
    lib = library_path(name, key)
    if lib.exists():
        return ca.external(name, str(lib))
    fun = build()
    if fun.name() != name:
        raise ValueError(f"build() made {fun.name()!r}, expected {name!r}")
    return ca.external(name, str(lib)) if _compile(fun, lib, cc) else fun


def compiled(fun: ca.Function) -> ca.Function:
    """``fun`` as a compiled external function, cached on disk under the hash of its C
    code, or ``fun`` itself when compiling is disabled or fails (with a warning)."""
    if not compiling_enabled():
        return fun
    cc = find_compiler()
    if cc is None:
        warnings.warn("no C compiler found: armangle uses interpreted CasADi functions", stacklevel=2)
        return fun
    name = fun.name()
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fun)
        cg.generate(tmp + os.sep)
        code = (Path(tmp) / f"{name}.c").read_bytes()
    key = code + _build_key().encode()
    lib = cache_dir() / f"{name}_{hashlib.sha1(key).hexdigest()[:16]}.so"
    if lib.exists() or _compile(fun, lib, cc):
        return ca.external(name, str(lib))
    return fun


def library_path(name: str, key: str) -> Path:
    """Where :func:`compiled_by_key` keeps the library of ``name`` under ``key``."""
    return cache_dir() / f"{name}_{hashlib.sha1(key.encode()).hexdigest()[:16]}.so"


class RawFunction(NamedTuple):
    """A generated C function loaded from its library, to be called from compiled code.

    Attributes:
        address: The address of ``int name(const double** arg, double** res, long long* iw,
            double* w, int mem)``.
        sizes: Its work sizes (arg, res, iw, w): the lengths of the pointer and work arrays.
        n_in: Its number of inputs.
        n_out: Its number of outputs.
        handle: The loaded library (kept open while the function is in use).
    """

    address: int
    sizes: tuple[int, int, int, int]
    n_in: int
    n_out: int
    handle: ctypes.CDLL


@functools.cache
def raw_function(name: str, lib: Path) -> RawFunction | None:
    """The function ``name`` of the library ``lib`` (None where the library is missing or
    its integer or real types are not 8 bytes)."""
    if not lib.exists():
        return None
    handle = ctypes.CDLL(str(lib))
    widths = (getattr(handle, f"{name}_casadi_int_size")(), getattr(handle, f"{name}_casadi_real_size")())
    if widths != (8, 8):
        return None
    work = getattr(handle, f"{name}_work")
    sz = [ctypes.c_longlong(0) for _ in range(4)]
    work.argtypes = [ctypes.POINTER(ctypes.c_longlong)] * 4
    if work(*[ctypes.byref(v) for v in sz]) != 0:
        return None
    fn = ctypes.cast(getattr(handle, name), ctypes.c_void_p).value
    if fn is None:
        return None
    counts = []
    for what in ("n_in", "n_out"):
        count = getattr(handle, f"{name}_{what}")
        count.restype = ctypes.c_longlong
        counts.append(int(count()))
    sizes = (sz[0].value, sz[1].value, sz[2].value, sz[3].value)
    return RawFunction(int(fn), sizes, counts[0], counts[1], handle)
