"""Compile CasADi Functions to native code with the system C compiler, cached on disk.

The generated C source is hashed; the shared object lives in ``$SPHERE_OPT_CACHE`` (default
``~/.cache/sphere_opt``), so a second build of the same Function costs only a load. Where no C
compiler is found, or compiling fails, the Function is returned unchanged (CasADi's virtual
machine) with a warning.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

import casadi as ca
import numpy as np


def cache_dir() -> Path:
    d = Path(os.environ.get("SPHERE_OPT_CACHE", Path.home() / ".cache" / "sphere_opt"))
    d.mkdir(parents=True, exist_ok=True)
    return d


@contextmanager
def announce(what: str, enabled: bool = True, after: float = 1.0):
    """Say on stderr that ``what`` is being built, if it takes longer than ``after`` [s], and
    then how long it took; silent for a quick build or when not ``enabled``."""
    if not enabled:
        yield
        return
    t0, said = time.perf_counter(), []

    def start():
        said.append(True)
        print(f"building {what} ...", file=sys.stderr, flush=True)

    timer = threading.Timer(after, start)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        if said:
            print(f"built {what} in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)


def find_compiler() -> str | None:
    """Path of a C compiler (``$CC``, gcc, cc or clang), or None."""
    for name in (os.environ.get("CC"), "gcc", "cc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def compile_function(F: ca.Function, flags: tuple[str, ...] = ("-O3", "-march=native")) -> ca.Function:
    """Return a native-code version of ``F``, or ``F`` itself (with a warning) if that fails."""
    so = compile_to_library(F, flags)
    return F if so is None else ca.external(F.name(), str(so))


def _tag(cc: str, flags: tuple[str, ...]) -> bytes:
    return " ".join(flags).encode() + cc.encode() + ca.__version__.encode()  # type: ignore[attr-defined]  # not in the stubs


def cached_library(name: str, key: bytes, flags: tuple[str, ...]) -> Path | None:
    """Where the library ``name`` keyed by ``key`` is (or would be) cached; None without a
    C compiler."""
    cc = find_compiler()
    return None if cc is None else cache_dir() / f"{name}_{hashlib.sha256(key + _tag(cc, flags)).hexdigest()[:20]}.so"


def compile_to_library(
    F: ca.Function | list[ca.Function],
    flags: tuple[str, ...] = ("-O3", "-march=native"),
    name: str | None = None,
    key: bytes | None = None,
    progress: bool = False,
) -> Path | None:
    """Compile ``F`` (or several Functions into one library called ``name``) to a cached shared
    object; returns its path, or None (with a warning).

    The cache is keyed by the generated C source, or, when given, by ``key`` (bytes that
    determine the Functions, e.g. their serialisation): then a cached library is found without
    generating any code. ``progress``: announce a compile longer than a second on stderr."""
    fns = F if isinstance(F, list) else [F]
    name = name or fns[0].name()

    def generate(folder: str) -> None:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for f in fns:
            cg.add(f)
        cg.generate(folder + os.sep)

    return compile_generated(generate, name, flags, key, progress)


def compile_generated(
    generate,
    name: str,
    flags: tuple[str, ...] = ("-O3", "-march=native"),
    key: bytes | None = None,
    progress: bool = False,
) -> Path | None:
    """Compile the C that ``generate(folder)`` writes as ``folder/<name>.c`` to a cached shared
    object (keyed as in :func:`compile_to_library`); its path, or None (with a warning)."""
    cc = find_compiler()
    if cc is None:
        warnings.warn("no C compiler found: running in CasADi's virtual machine (slower)", RuntimeWarning, stacklevel=3)
        return None
    tag = _tag(cc, flags)
    so = None if key is None else cached_library(name, key, flags)
    if so is not None and so.exists():
        return so
    with tempfile.TemporaryDirectory() as tmp, announce(f"C code of {name} ({cc} {' '.join(flags)})", progress):
        src = Path(tmp, f"{name}.c")
        generate(tmp)
        if so is None:
            so = cache_dir() / f"{name}_{hashlib.sha256(src.read_bytes() + tag).hexdigest()[:20]}.so"
        if not so.exists():
            part = so.with_suffix(f".{os.getpid()}.tmp")
            cmd = [cc, *flags, "-shared", "-fPIC", "-o", str(part), str(src), "-lm"]
            try:
                proc = subprocess.run(cmd, capture_output=True, text=True)
                if proc.returncode != 0 and "-march=native" in flags:
                    cmd.remove("-march=native")
                    proc = subprocess.run(cmd, capture_output=True, text=True)
                if proc.returncode != 0:
                    warnings.warn(
                        f"C compilation failed, using CasADi's virtual machine: {proc.stderr.strip()[:200]}",
                        RuntimeWarning,
                        stacklevel=3,
                    )
                    return None
                os.replace(part, so)  # atomic: concurrent builders never see a half-written file
            finally:  # a failed or stopped (Ctrl-C) compile leaves no partial library
                part.unlink(missing_ok=True)
    return so


# the NLP functions are big (MBs of C) and called tens of times, not millions. Measured once by
# hand on circle_4p5_power's Hessian (N = 200, loaded machine): gcc -O0 compiled it in 7.0 s and
# ran it in 0.10 s, -O1 in 14.5 s and 0.056 s, -O2 ran it in 0.044 s; -O1 is the compromise
NLP_FLAGS = ("-O1",)


def compile_functions(
    make, names: dict[str, str], name: str, key: bytes, flags: tuple[str, ...] = NLP_FLAGS, progress: bool = False
) -> dict[str, ca.Function]:
    """Native versions of several Functions compiled into one library cached under ``key``
    (as in :func:`compile_to_library`). ``make()`` gives the Functions (key -> Function, their
    CasADi names ``names[key]``); it is called only when the library is not cached yet, or when
    compiling fails (then its Functions are returned, with a warning)."""
    so = cached_library(name, key, flags)
    made = None
    if so is None or not so.exists():
        made = make()
        so = compile_to_library([made[k] for k in names], flags, name, key, progress)
        if so is None:
            return made
    return {k: ca.external(n, str(so)) for k, n in names.items()}


class NativeFunction:
    """Call a compiled CasADi Function with dense NumPy buffers through ctypes.

    CasADi's own ``external`` returns DM objects, whose conversion to NumPy costs more than the
    rollout itself for long trajectories; here inputs and outputs are NumPy arrays passed by
    pointer, and ctypes releases the GIL, so several threads evaluate at once. Results are
    bit-identical to ``ca.external`` (the same machine code).
    """

    def __init__(self, so: Path, F: ca.Function):
        self.lib = ctypes.CDLL(str(so))
        name = F.name()
        self.fn = getattr(self.lib, name)
        self.fn.restype = ctypes.c_int
        work = getattr(self.lib, f"{name}_work")
        ints = [ctypes.c_longlong() for _ in range(4)]
        if work(*[ctypes.byref(i) for i in ints]) != 0:
            raise RuntimeError(f"{name}_work failed")
        self.sz_arg, self.sz_res, self.sz_iw, self.sz_w = (i.value for i in ints)
        self.n_in, self.n_out = F.n_in(), F.n_out()
        self.shape_out = [(F.size1_out(i), F.size2_out(i)) for i in range(self.n_out)]
        for i in range(self.n_in):
            if not F.sparsity_in(i).is_dense():
                raise ValueError("NativeFunction needs dense inputs")
        self._local = threading.local()

    def _buffers(self):
        loc = self._local
        if not hasattr(loc, "w"):
            loc.iw = np.zeros(max(self.sz_iw, 1), dtype=np.int64)
            loc.w = np.zeros(max(self.sz_w, 1))
            loc.arg = (ctypes.c_void_p * max(self.sz_arg, 1))()
            loc.res = (ctypes.c_void_p * max(self.sz_res, 1))()
        return loc

    def __call__(self, inputs: list[np.ndarray], outputs: list[np.ndarray]) -> None:
        """Evaluate with C-contiguous float64 ``inputs`` (column-major data of each input) into
        preallocated ``outputs`` (each ``size1 * size2`` doubles, column-major)."""
        loc = self._buffers()
        for i, a in enumerate(inputs):
            loc.arg[i] = a.ctypes.data
        for i, a in enumerate(outputs):
            loc.res[i] = a.ctypes.data
        if (
            self.fn(loc.arg, loc.res, loc.iw.ctypes.data_as(ctypes.c_void_p), loc.w.ctypes.data_as(ctypes.c_void_p), 0)
            != 0
        ):
            raise RuntimeError("compiled function failed")
