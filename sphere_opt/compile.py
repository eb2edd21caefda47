"""Compile CasADi Functions to native code with the system C compiler, cached on disk.

The generated C source is hashed; the shared object lives in ``$SPHERE_OPT_CACHE`` (default
``~/.cache/sphere_opt``), so a second build of the same Function costs only a load. Where no C
compiler is found, or compiling fails, the Function is returned unchanged (CasADi's virtual
machine) with a warning.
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


def cache_dir() -> Path:
    d = Path(os.environ.get("SPHERE_OPT_CACHE", Path.home() / ".cache" / "sphere_opt"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def find_compiler() -> str | None:
    """Path of a C compiler (``$CC``, gcc, cc or clang), or None."""
    for name in (os.environ.get("CC"), "gcc", "cc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def compile_function(F: ca.Function, flags: tuple[str, ...] = ("-O3", "-march=native")) -> ca.Function:
    """Return a native-code version of ``F``, or ``F`` itself (with a warning) if that fails."""
    cc = find_compiler()
    if cc is None:
        warnings.warn("no C compiler found: running in CasADi's virtual machine (slower)", RuntimeWarning, stacklevel=2)
        return F
    with tempfile.TemporaryDirectory() as tmp:
        cname = f"{F.name()}.c"
        cg = ca.CodeGenerator(cname, {"with_header": False})
        cg.add(F)
        cg.generate(tmp + os.sep)
        src = Path(tmp, cname).read_bytes()
        key = hashlib.sha256(src + " ".join(flags).encode() + cc.encode()).hexdigest()[:20]
        so = cache_dir() / f"{F.name()}_{key}.so"
        if not so.exists():
            part = so.with_suffix(f".{os.getpid()}.tmp")
            cmd = [cc, *flags, "-shared", "-fPIC", "-o", str(part), str(Path(tmp, cname)), "-lm"]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0 and "-march=native" in flags:
                cmd.remove("-march=native")
                proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                warnings.warn(f"C compilation failed, using CasADi's virtual machine: {proc.stderr.strip()[:200]}",
                              RuntimeWarning, stacklevel=2)
                return F
            os.replace(part, so)  # atomic: concurrent builders never see a half-written file
    return ca.external(F.name(), str(so))
